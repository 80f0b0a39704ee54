"""Closed-loop stability over the speed range, sensitivity per axis, ISO 14839-3 zones.

``stability(reduced, controller, speeds)`` closes the loop of the reduced plant
and the controller at every speed, labels each closed-loop mode by what moves
(kinetic-energy share of shaft, blade rows and discs, and its family), and
measures per AMB axis the sensitivity ``S = 1 / (1 + L)`` with the loop broken
at that axis and the others closed.

ISO 14839-3:2006 (*Mechanical vibration - Vibration of rotating machinery
equipped with active magnetic bearings - Part 3: Evaluation of stability*)
grades the peak of that sensitivity function into zones; the limits are in
:data:`ISO_14839_3_ZONES`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from rotormodel._threads import one_blas_thread

from .loop import close_loop, sampled_plant

ISO_14839_3_ZONES = (("A", 3.0), ("B", 4.0), ("C", 5.0), ("D", np.inf))
"""Zone and upper limit of the sensitivity peak ``|S|max`` [-] (ISO 14839-3:2006,
Table 1): A below 3 (9.5 dB, newly commissioned machines), B 3 to 4 (12 dB,
unrestricted long-term operation), C 4 to 5 (14 dB, limited operation),
D above 5 (damage may occur)."""


def iso_zone(peak: float) -> str:
    """ISO 14839-3 zone (``"A"`` ... ``"D"``) of a sensitivity peak [-]."""
    for zone, limit in ISO_14839_3_ZONES:
        if peak < limit:
            return zone
    return "D"


def _freqresp(sys, w: np.ndarray) -> np.ndarray:
    """Frequency response (n_freq, n_out, n_in) of a state-space system at ``w`` [rad/s]."""
    A, B, C, D = (np.asarray(x, float) for x in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    if sys.dt not in (0, None):
        z = np.exp(1j * w * sys.dt)
    else:
        z = 1j * w
    out = np.empty((w.size, C.shape[0], B.shape[1]), complex)
    if n == 0:
        out[:] = D
        return out
    eye = np.eye(n)
    for k0 in range(0, w.size, 64):
        zz = z[k0:k0 + 64]
        X = np.linalg.solve(zz[:, None, None] * eye - A, np.broadcast_to(B, (zz.size,) + B.shape))
        out[k0:k0 + 64] = C @ X + D
    return out


@dataclass(frozen=True)
class AxisSensitivity:
    """Sensitivity of one control axis (loop broken at its current input).

    Attributes
    ----------
    axis : str
        The current input, e.g. ``"amb_a_i_x"``.
    frequencies_hz, magnitude : ndarray
        ``|S(j 2 pi f)|`` on the grid [-].
    peak : float
        ``max |S|`` on the grid [-] (the grid's resolution limits it).
    peak_frequency_hz : float
    zone : str
        ISO 14839-3 zone of the peak.
    gain_margin : float
        ``1 / |L|`` at the phase crossovers of ``L`` (smallest; inf if none) [-].
    phase_margin_deg : float
        ``180 + angle(L)`` at the gain crossovers (smallest; inf if none) [deg].
    """

    axis: str
    frequencies_hz: np.ndarray
    magnitude: np.ndarray
    peak: float
    peak_frequency_hz: float
    zone: str
    gain_margin: float
    phase_margin_deg: float

    @property
    def peak_db(self) -> float:
        return 20 * np.log10(self.peak)


def loop_gains(plant, controller, frequencies_hz) -> dict[str, np.ndarray]:
    """``L_j(j omega)`` per controller output, loop broken at ``j``, the others closed.

    With ``G = K P`` from the currents through the plant and the controller back
    to the currents (``K`` carries the feedback sign), ``L_j = -(G_jj +
    G_jo (I - G_oo)^-1 G_oj)``, so that ``1 / (1 + L_j) = [(I - G)^-1]_jj``.
    """
    w = 2 * np.pi * np.asarray(frequencies_hz, float)
    u = list(controller.output_labels)
    y = list(controller.input_labels)
    pin, pout = list(plant.input_labels), list(plant.output_labels)
    iu = [pin.index(s) for s in u]
    iy = [pout.index(s) for s in y]
    if controller.dt:
        # a sampled loop: the law meets the plant as it sees it, hold, analog ends and
        # residualized plant discretized by ZOH, at z = exp(j w dt) (the hold's phase
        # w dt / 2 included), the loop whose eigenvalues close_loop gives
        P = _freqresp(sampled_plant(plant, controller), w)
    else:
        P = _freqresp(plant, w)[:, iy][:, :, iu]      # y <- u
    K = _freqresp(controller, w)                      # u <- y
    G = K @ P                                         # u <- u
    m = len(u)
    out = {}
    for j in range(m):
        o = [k for k in range(m) if k != j]
        gjj = G[:, j, j]
        if o:
            Goo = G[:, o][:, :, o]
            Gjo = G[:, j, o][:, None, :]
            Goj = G[:, o, j][:, :, None]
            corr = (Gjo @ np.linalg.solve(np.eye(len(o)) - Goo, Goj))[:, 0, 0]
        else:
            corr = 0.0
        out[u[j]] = -(gjj + corr)
    return out


def _margins(L: np.ndarray) -> tuple[float, float]:
    ph = np.unwrap(np.angle(L))
    mag = np.abs(L)
    gm, pm = np.inf, np.inf
    # phase crossovers: phase through -180 deg (mod 360)
    k = np.floor((ph + np.pi) / (2 * np.pi))
    for i in np.flatnonzero(np.diff(k) != 0):
        gm = min(gm, 1.0 / max(0.5 * (mag[i] + mag[i + 1]), 1e-300))
    for i in np.flatnonzero(np.diff(np.sign(mag - 1.0)) != 0):
        a = np.degrees(np.angle(0.5 * (L[i] + L[i + 1])))
        pm = min(pm, abs(180.0 + a) if a < 0 else abs(180.0 - a))
    return gm, pm


def sensitivity(plant, controller, *, frequencies_hz=None) -> list[AxisSensitivity]:
    """Sensitivity functions of every control axis of ``controller`` on ``plant``.

    Parameters
    ----------
    plant, controller : control.StateSpace
        Joined by signal names (see :func:`controllers.close_loop`).
    frequencies_hz : array, optional
        Grid [Hz]; default 2000 log-spaced points from 1 Hz to 10 kHz (or to
        the Nyquist frequency of a discrete controller).
    """
    if frequencies_hz is None:
        fmax = 1e4 if not controller.dt else min(1e4, 0.5 / controller.dt)
        frequencies_hz = np.geomspace(1.0, fmax, 2000)
    f = np.asarray(frequencies_hz, float)
    if f.ndim != 1 or f.size < 2 or np.any(f <= 0) or not np.all(np.isfinite(f)):
        raise ValueError("sensitivity: frequencies_hz must be at least two positive finite values [Hz]")
    out = []
    for axis, L in loop_gains(plant, controller, f).items():
        S = np.abs(1.0 / (1.0 + L))
        k = int(np.argmax(S))
        gm, pm = _margins(L)
        out.append(AxisSensitivity(axis, f, S, float(S[k]), float(f[k]), iso_zone(float(S[k])), gm, pm))
    return out


@dataclass(frozen=True)
class ClosedLoopModes:
    """Closed-loop modes at one speed (one per conjugate pair, lowest first)."""

    speed: float
    eigenvalues: np.ndarray
    frequencies_hz: np.ndarray
    damping_ratio: np.ndarray
    labels: tuple


@dataclass(frozen=True)
class StabilityReport:
    """Closed-loop stability of a plant and controller over a speed range.

    Attributes
    ----------
    speeds : ndarray
        [rad/s].
    modes : tuple of ClosedLoopModes
        Per speed.
    min_damping_ratio : float
        Smallest damping ratio over all speeds and modes [-] (negative: unstable).
    min_damping_per_speed : ndarray
    least_damped : tuple of str
        Label of the least-damped mode per speed.
    unstable_speeds : ndarray
        Speeds with a closed-loop eigenvalue in the right half plane [rad/s].
    sensitivity : dict
        Speed -> list of AxisSensitivity (at ``sensitivity_speeds``).
    sensitivity_peaks : dict
        Axis -> worst peak |S| over the speeds checked [-].
    iso_zones : dict
        Axis -> ISO 14839-3 zone of that worst peak.
    """

    speeds: np.ndarray
    modes: tuple
    min_damping_ratio: float
    min_damping_per_speed: np.ndarray
    least_damped: tuple
    unstable_speeds: np.ndarray
    sensitivity: dict = field(default_factory=dict)
    sensitivity_peaks: dict = field(default_factory=dict)
    iso_zones: dict = field(default_factory=dict)

    @property
    def stable(self) -> bool:
        return self.unstable_speeds.size == 0

    def verdict(self, zone: str = "B", min_damping_ratio: float = 0.0) -> tuple[bool, list[str]]:
        """Does the closed loop pass: stable, damped and within the ISO 14839-3 ``zone``?

        Parameters
        ----------
        zone : {"A", "B", "C", "D"}
            Worst acceptable zone of every axis' sensitivity peak (ISO 14839-3:
            A and B for new machines and unrestricted long-term operation).
        min_damping_ratio : float
            Smallest acceptable closed-loop damping ratio in the plant's band [-].

        Returns
        -------
        (bool, list of str)
            The verdict and the reasons it fails (empty when it passes).
        """
        order = [z for z, _ in ISO_14839_3_ZONES]
        if zone not in order:
            raise ValueError(f"verdict: zone = {zone!r}: expected one of {order}")
        reasons = []
        if not self.stable:
            k = int(np.argmin(self.min_damping_per_speed))
            bad = self.unstable_speeds
            reasons.append(f"unstable at {bad.size} of {self.speeds.size} speeds "
                           f"({bad.min():.0f}-{bad.max():.0f} rad/s); worst: {self.least_damped[k]} "
                           f"at {self.speeds[k]:.0f} rad/s")
        elif self.min_damping_ratio < min_damping_ratio:
            k = int(np.argmin(self.min_damping_per_speed))
            reasons.append(f"minimum damping ratio {self.min_damping_ratio:.2e} < "
                           f"{min_damping_ratio:g} ({self.least_damped[k]} at {self.speeds[k]:.0f} rad/s)")
        for axis, z in self.iso_zones.items():
            if order.index(z) > order.index(zone):
                reasons.append(f"{axis}: sensitivity peak {self.sensitivity_peaks[axis]:.2f} in zone "
                               f"{z} (worse than {zone})")
        return not reasons, reasons

    def summary(self) -> str:
        """A few lines for a report."""
        lines = [f"closed loop {'stable' if self.stable else 'UNSTABLE'} over "
                 f"{self.speeds[0]:.0f}-{self.speeds[-1]:.0f} rad/s; minimum damping ratio "
                 f"{self.min_damping_ratio:.2e}"]
        k = int(np.argmin(self.min_damping_per_speed))
        lines.append(f"least damped: {self.least_damped[k]} at {self.speeds[k]:.0f} rad/s")
        for axis, peak in self.sensitivity_peaks.items():
            lines.append(f"{axis}: |S|max = {peak:.2f} ({20 * np.log10(peak):.1f} dB), "
                         f"ISO 14839-3 zone {self.iso_zones[axis]}")
        return "\n".join(lines)

    def plot(self, axes=None):
        """Minimum damping against speed, and |S| per axis with the ISO zone bands."""
        import matplotlib.pyplot as plt

        if axes is None:
            _, axes = plt.subplots(1, 2, figsize=(12, 4.5))
        a0, a1 = axes
        a0.plot(self.speeds * 60 / (2 * np.pi), self.min_damping_per_speed, "o-")
        a0.axhline(0.0, color="r", lw=0.8)
        a0.set_xlabel("speed [rpm]")
        a0.set_ylabel("minimum closed-loop damping ratio [-]")
        a0.set_title("stability over speed")
        a0.grid(True, alpha=0.3)
        lo = 0.0
        colors = {"A": "#d8f0d8", "B": "#f0f0c8", "C": "#f8dcc0", "D": "#f4c8c8"}
        for zone, limit in ISO_14839_3_ZONES:
            hi = min(limit, 10.0)
            a1.axhspan(20 * np.log10(max(lo, 1e-3)) if lo > 0 else -40, 20 * np.log10(hi),
                       color=colors[zone], alpha=0.6, lw=0)
            a1.text(1.05, 20 * np.log10(hi) - 1.5, zone, fontsize=8)
            lo = hi
        for speed, sens in self.sensitivity.items():
            for s in sens:
                a1.semilogx(s.frequencies_hz, 20 * np.log10(s.magnitude),
                            label=f"{s.axis} @ {speed:.0f} rad/s")
        a1.set_ylim(-40, 20)
        a1.set_xlabel("frequency [Hz]")
        a1.set_ylabel("|S| [dB]")
        a1.set_title("sensitivity per axis, ISO 14839-3 zones")
        a1.legend(fontsize="x-small", loc="lower right")
        a1.grid(True, which="both", alpha=0.3)
        return axes


def _labels(reduced, vectors: np.ndarray, coordinates=None) -> list[str]:
    """What each closed-loop mode moves: dominant component and family.

    ``coordinates`` maps the loop's states to the reduced coordinates (carried
    by :func:`close_loop`; default: the first ``n_coordinates`` states).
    """
    from rotormodel.dofs import AXIAL_TORSIONAL, LATERAL

    model = reduced.model
    n = reduced.n_coordinates
    out = []
    M = model.M
    lat = model.dofs.mask(family=LATERAL)
    comps = list(dict.fromkeys(model.dofs.components))
    masks = {c: model.dofs.mask(component=c) for c in comps}
    for v in vectors.T:
        q = v[:n] if coordinates is None else coordinates @ v
        if np.linalg.norm(q) < 1e-9 * max(np.linalg.norm(v), 1e-300):
            out.append("controller")
            continue
        phi = reduced.basis @ q
        e = np.real(np.conj(phi) * (M @ phi))
        tot = max(abs(e.sum()), 1e-300)
        fam = LATERAL if e[lat].sum() / tot > 0.5 else AXIAL_TORSIONAL
        share = {c: e[m].sum() / tot for c, m in masks.items()}
        c = max(share, key=share.get)
        if c == "shaft":
            out.append(f"shaft {fam}")
        else:
            out.append(f"{c} ({'0' if fam == AXIAL_TORSIONAL else '1'} ND)")
    return out


@one_blas_thread
def stability(reduced, controller, speeds: Sequence[float], *,
              sensitivity_speeds: Sequence[float] | None = None,
              frequencies_hz=None, band_hz: float | None = None) -> StabilityReport:
    """Closed-loop stability of a reduced plant and a controller over speeds.

    Parameters
    ----------
    reduced : rotormodel.ReducedModel
    controller : control.StateSpace or callable
        A fixed controller, or ``controller(plant, speed)`` returning one (gain
        scheduling, or a redesign per speed).
    speeds : sequence of float
        [rad/s].
    sensitivity_speeds : sequence of float, optional
        Speeds at which the sensitivity functions are computed (default: the
        first and the last speed).
    frequencies_hz : array, optional
        Grid for the sensitivity functions [Hz].
    band_hz : float, optional
        Modes whose natural frequency exceeds this [Hz] are left out of the
        damping figures (default: the reduced model's cutoff, above which the
        plant is not meant to be accurate; its highest coordinates are static
        corrections with very high, undamped frequencies). Instability is
        flagged for every mode, in the band or not.
    """
    import scipy.linalg as la

    if not hasattr(reduced, "state_space") or not hasattr(reduced, "basis"):
        raise ValueError(f"stability: reduced = {type(reduced).__name__}: expected a rotormodel.ReducedModel "
                         "(rotormodel.reduce(model, ...)); for one plant use sensitivity() or close_loop()")
    speeds = np.asarray(speeds, float)
    if speeds.ndim != 1 or speeds.size < 1 or not np.all(np.isfinite(speeds)):
        raise ValueError(f"stability: speeds = {speeds!r}: expected finite speeds [rad/s]")
    get = controller if callable(controller) and not hasattr(controller, "A") else (lambda p, w: controller)
    band = band_hz if band_hz is not None else getattr(reduced, "cutoff_hz", None)
    band = np.inf if band is None else float(band)
    modes, mins, least, unstable = [], [], [], []
    for w in speeds:
        plant = reduced.state_space(float(w))
        ctrl = get(plant, float(w))
        loop = close_loop(plant, ctrl)
        lam, V = la.eig(np.asarray(loop.A))
        s = np.log(lam) / loop.dt if loop.dt else lam
        keep = s.imag >= -1e-12 * np.abs(s)
        s, V = s[keep], V[:, keep]
        mag = np.abs(s)
        zeta = np.where(mag > 0, -s.real / np.where(mag > 0, mag, 1.0), 0.0)
        order = np.argsort(mag)
        s, V, zeta, mag = s[order], V[:, order], zeta[order], mag[order]
        labels = _labels(reduced, V, getattr(loop, "coordinates", None))
        modes.append(ClosedLoopModes(float(w), s, np.maximum(s.imag, 0) / (2 * np.pi), zeta, tuple(labels)))
        in_band = np.flatnonzero(mag / (2 * np.pi) <= band)
        if in_band.size == 0:
            in_band = np.arange(s.size)
        k = int(in_band[np.argmin(zeta[in_band])])
        mins.append(float(zeta[k]))
        least.append(f"{labels[k]}, {abs(s[k]) / (2 * np.pi):.1f} Hz, zeta {zeta[k]:.2e}")
        if np.any(s.real > 1e-9 * np.maximum(mag, 1.0)):
            unstable.append(float(w))
    sens_speeds = [speeds[0], speeds[-1]] if sensitivity_speeds is None else list(sensitivity_speeds)
    sens, peaks = {}, {}
    for w in dict.fromkeys(float(x) for x in sens_speeds):
        plant = reduced.state_space(w)
        sens[w] = sensitivity(plant, get(plant, w), frequencies_hz=frequencies_hz)
        for a in sens[w]:
            peaks[a.axis] = max(peaks.get(a.axis, 0.0), a.peak)
    zones = {a: iso_zone(p) for a, p in peaks.items()}
    return StabilityReport(speeds=speeds, modes=tuple(modes), min_damping_ratio=float(min(mins)),
                           min_damping_per_speed=np.array(mins), least_damped=tuple(least),
                           unstable_speeds=np.array(unstable), sensitivity=sens,
                           sensitivity_peaks=peaks, iso_zones=zones)


@dataclass(frozen=True)
class StabilityMap:
    """Minimum closed-loop damping against a design parameter and speed.

    Attributes
    ----------
    parameter : str
        Name of the swept parameter.
    values : ndarray
        Its values, shape ``(n_values,)``.
    speeds : ndarray
        [rad/s], shape ``(n_speeds,)``.
    min_damping : ndarray
        Shape ``(n_values, n_speeds)`` [-]; negative where unstable.
    least_damped : tuple of tuple of str
        Label of the least-damped mode per cell.
    """

    parameter: str
    values: np.ndarray
    speeds: np.ndarray
    min_damping: np.ndarray
    least_damped: tuple

    @property
    def stable(self) -> np.ndarray:
        """Boolean map, True where stable."""
        return self.min_damping > 0

    def plot(self, ax=None):
        """Filled contours of the minimum damping ratio with the stability boundary."""
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 4.5))
        rpm = self.speeds * 60 / (2 * np.pi)
        if self.values.size > 1 and self.speeds.size > 1:
            from matplotlib.colors import TwoSlopeNorm

            # zero damping at the middle of the colour scale: red unstable, green stable,
            # however lopsided the two sides are
            lo = min(float(self.min_damping.min()), -1e-9)
            hi = max(float(self.min_damping.max()), 1e-9)
            levels = np.unique(np.concatenate([np.linspace(lo, 0.0, 11), np.linspace(0.0, hi, 11)]))
            cs = ax.contourf(rpm, self.values, self.min_damping, levels=levels, cmap="RdYlGn",
                             norm=TwoSlopeNorm(0.0, lo, hi))
            ax.figure.colorbar(cs, ax=ax, label="minimum damping ratio [-]")
            if np.any(self.min_damping < 0) and np.any(self.min_damping > 0):
                ax.contour(rpm, self.values, self.min_damping, levels=[0.0], colors="k", linewidths=1.5)
        else:
            ax.plot(rpm if self.values.size == 1 else self.values, self.min_damping.ravel(), "o-")
        ax.set_xlabel("speed [rpm]")
        ax.set_ylabel(self.parameter)
        ax.set_title("stability map (black line: stability boundary)")
        return ax


@one_blas_thread
def stability_map(make: Callable, values, speeds, *, parameter: str = "parameter",
                  progress: bool = False) -> StabilityMap:
    """Sweep a design parameter: ``make(value) -> (reduced, controller)``.

    Parameters
    ----------
    make : callable
        Builds the reduced plant and the controller for one parameter value
        (e.g. a blade stagger angle, a controller gain, a structural damping).
    values : sequence of float
    speeds : sequence of float
        [rad/s].
    parameter : str
        Name of the parameter (axis label).
    progress : bool
        Show a progress bar.
    """
    values = np.asarray(values, float)
    speeds = np.asarray(speeds, float)
    if values.ndim != 1 or values.size < 1:
        raise ValueError(f"stability_map: values = {values!r}: expected a non-empty sequence")
    it = values
    if progress:
        from tqdm import tqdm

        it = tqdm(values, desc="stability map", unit="value")
    rows, labels = [], []
    for v in it:
        reduced, controller = make(float(v))
        rep = stability(reduced, controller, speeds, sensitivity_speeds=[])
        rows.append(rep.min_damping_per_speed)
        labels.append(rep.least_damped)
    return StabilityMap(parameter, values, speeds, np.array(rows), tuple(labels))
