"""Closed-loop stability over the speed range, sensitivity per axis, ISO 14839-3 zones.

``stability(reduced, controller, speeds)`` closes the loop of the reduced plant
and the controller at every speed, labels each closed-loop mode by what moves
(kinetic-energy share of shaft, blade rows and discs, and its family), and
measures per AMB axis the sensitivity ``S = 1 / (1 + L)`` with the loop broken
at that axis and the others closed.

How the verdict is computed (each number that decides it is a converged
figure, not a grid sample):

- **Stability** at a speed: every closed-loop eigenvalue, in the plant's band
  or not, has a negative real part (``Re s <= 1e-9 max(|s|, 1 1/s)``).
- **Between the sampled speeds**: intervals are bisected where stability
  changes (to :data:`SPEED_TOLERANCE` of the range) and split where the
  deciding damping ratio, or that of any lightly damped mode, is within
  :data:`REFINE_SAFETY` times its change over the step of zero; at most
  ``max_added_speeds`` speeds are added. The steps beside an onset are not
  split for the fast-change test (the damping approaches zero there by
  definition). A window that leaves no such trace
  at the sampled speeds (a dip narrower than the sampling, with flat
  damping on both sides) cannot be found from them: sample more speeds. Every onset speed
  (stable to unstable and back) is reported.
- **Sensitivity peaks**: the supremum of ``|S|`` over the band, not the
  maximum on a plotting grid: a coarse grid, plus a local grid at every
  lightly damped closed-loop and plant pole (where a narrow peak can hide),
  then a bracketing zoom on every candidate maximum until it has converged
  to ``PEAK_RTOL``. The band is the reduced model's cutoff.
- **An unstable loop** has no sensitivity function to measure: no peak, no
  ISO zone (``None``), no margins.

Modules: :mod:`controllers.frequency_response` (loop gains, continuous and
sampled-data), :mod:`controllers.sensitivity_peaks` (converged peaks),
:mod:`controllers.margins`, :mod:`controllers.axis_sensitivity` (per-axis
sensitivity, ISO zones), :mod:`controllers.stability_report` (result types),
:mod:`controllers.stability_map`; this module holds the speed sweep and its
refinement, and re-exports the public names of the others.

ISO 14839-3:2006 (*Mechanical vibration - Vibration of rotating machinery
equipped with active magnetic bearings - Part 3: Evaluation of stability*)
grades the peak of that sensitivity function into zones; the limits are in
:data:`ISO_14839_3_ZONES`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # annotations only
    from numpy.typing import ArrayLike

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from rotormodel._threads import one_blas_thread
from rotormodel.speed_range import check_speed_range

# the parts of the check, one module each; their public names are importable from here
from .axis_sensitivity import (ISO_14839_3_ZONES, AxisSensitivity, AxisTable,  # noqa: F401
                               iso_zone, sensitivity)
from .frequency_response import UNSTABLE_TOL, _unstable, loop_gains  # noqa: F401
from .loop import close_loop
from .sensitivity_peaks import PEAK_RTOL  # noqa: F401
from .stability_report import ClosedLoopModes, Onset, StabilityReport  # noqa: F401

SPEED_TOLERANCE = 0.005
"""Onset speeds are bracketed to this fraction of the speed range [-]."""

MAX_ADDED_SPEEDS = 40
"""Default cap on the speeds :func:`stability` adds between the sampled ones."""

REFINE_SAFETY = 2.0
"""An interval is split when a damping ratio at its ends is within this many times its
change across the interval (or the neighbouring intervals) of zero [-]: a damping ratio
that changes by ``delta`` over a step can reach zero within the next one."""

LIGHT_DAMPING = 0.05
"""Modes below this damping ratio [-] are watched one by one between speeds."""


@dataclass(frozen=True)
class _Point:
    """What the refinement keeps of one speed."""

    speed: float
    unstable: bool
    damping: float                 # deciding damping ratio (negative when unstable)
    label: str                     # the deciding mode
    s: np.ndarray                  # in-band (and unstable) modes, for the mode-by-mode watch
    zeta: np.ndarray
    poles: np.ndarray


def _dominant(reduced, vectors: np.ndarray, coordinates=None) -> list[tuple]:
    """What each closed-loop mode moves: ``(component, family)`` per mode.

    The component with the largest share of the mode's kinetic energy and
    the family holding more than half of it; ``("controller", None)`` for a
    mode of the controller's states alone. ``coordinates`` maps the loop's
    states to the reduced coordinates (carried by :func:`close_loop`;
    default: the first ``n_coordinates`` states).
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
            out.append(("controller", None))
            continue
        phi = reduced.basis @ q
        e = np.real(np.conj(phi) * (M @ phi))
        tot = max(abs(e.sum()), 1e-300)
        fam = LATERAL if e[lat].sum() / tot > 0.5 else AXIAL_TORSIONAL
        share = {c: e[m].sum() / tot for c, m in masks.items()}
        out.append((max(share, key=share.get), fam))
    return out


def _label(component: str, family) -> str:
    """The text of a :func:`_dominant` pair: ``"shaft lateral"``, ``"row1 (0 ND)"``, ``"controller"``."""
    from rotormodel.dofs import AXIAL_TORSIONAL

    if family is None:
        return component
    if component == "shaft":
        return f"shaft {family}"
    return f"{component} ({'0' if family == AXIAL_TORSIONAL else '1'} ND)"


def _labels(reduced, vectors: np.ndarray, coordinates=None) -> list[str]:
    """The labels of :func:`_dominant`'s pairs."""
    return [_label(c, f) for c, f in _dominant(reduced, vectors, coordinates)]


def _eigenvector(A: np.ndarray, lam: complex) -> np.ndarray:
    """Right eigenvector of ``A`` for the eigenvalue ``lam`` (two steps of inverse iteration)."""
    n = A.shape[0]
    shift = lam + 1e-10 * max(abs(lam), 1.0)
    M = A - shift * np.eye(n)
    x = np.ones(n, complex) / np.sqrt(n)
    for _ in range(2):
        x = np.linalg.solve(M, x)
        x /= np.linalg.norm(x)
    return x


def _deciding(s: np.ndarray, zeta: np.ndarray, band: float) -> int:
    """Index of the mode that decides the verdict: the most unstable one (lowest damping
    ratio among the unstable modes, in the band or not), else the least damped in the band."""
    bad = np.flatnonzero(_unstable(s))
    if bad.size:
        return int(bad[np.argmin(zeta[bad])])
    in_band = np.flatnonzero(np.abs(s) / (2 * np.pi) <= band)
    if in_band.size == 0:
        in_band = np.arange(s.size)
    return int(in_band[np.argmin(zeta[in_band])])


def _mode_dips(a: _Point, b: _Point) -> bool:
    """Whether a lightly damped mode, matched between two speeds by its eigenvalue, changes
    its damping ratio by more than its own size (it may cross zero in between)."""
    from scipy.optimize import linear_sum_assignment

    if a.s.size == 0 or b.s.size == 0:
        return False
    cost = np.abs(a.s[:, None] - b.s[None, :]) / np.maximum(np.abs(a.s)[:, None], 1.0)
    i, j = linear_sum_assignment(cost)
    za, zb = a.zeta[i], b.zeta[j]
    light = np.minimum(za, zb) < LIGHT_DAMPING
    return bool(np.any(light & (np.minimum(np.abs(za), np.abs(zb)) < REFINE_SAFETY * np.abs(za - zb))))


def _flag(points: dict, tol: float) -> list:
    """Intervals to split, by priority: 0 stability changes, 1 the deciding damping changes
    by more than its distance to zero (own or neighbouring slope), 2 a light mode dips."""
    ws = sorted(points)
    flips = {i for i in range(len(ws) - 1) if points[ws[i]].unstable != points[ws[i + 1]].unstable}
    out = []
    for i in range(len(ws) - 1):
        a, b = ws[i], ws[i + 1]
        if b - a <= tol:
            continue
        pa, pb = points[a], points[b]
        if i in flips:
            out.append((0, a, b))
            continue
        if i - 1 in flips or i + 1 in flips:
            # beside an onset the damping approaches zero by definition; splitting there
            # would only chase that onset (a second onset inside the same step is missed)
            continue
        rate = abs(pb.damping - pa.damping) / (b - a)
        if i > 0:
            rate = max(rate, abs(pa.damping - points[ws[i - 1]].damping) / (a - ws[i - 1]))
        if i + 2 < len(ws):
            rate = max(rate, abs(points[ws[i + 2]].damping - pb.damping) / (ws[i + 2] - b))
        if min(abs(pa.damping), abs(pb.damping)) < REFINE_SAFETY * rate * (b - a):
            out.append((1, a, b))
        elif not pa.unstable and _mode_dips(pa, pb):
            out.append((2, a, b))
    return sorted(out)


@one_blas_thread
def stability(reduced: Any, controller: Any, speeds: Sequence[float], *,
              sensitivity_speeds: Sequence[float] | None = None,
              frequencies_hz: ArrayLike | None = None, band_hz: float | None = None, refine: bool = True,
              max_added_speeds: int = MAX_ADDED_SPEEDS, extrapolate: bool = False) -> StabilityReport:
    """Closed-loop stability of a reduced plant and a controller over speeds.

    Parameters
    ----------
    reduced : rotormodel.ReducedModel
    controller : control.StateSpace or callable
        A fixed controller, or ``controller(plant, speed)`` returning one (gain
        scheduling, or a redesign per speed).
    speeds : sequence of float
        [rad/s], ascending; within the reduced model's ``max_speed``.
    sensitivity_speeds : sequence of float, optional
        Speeds at which the sensitivity functions are computed (default: the
        first and the last speed).
    frequencies_hz : array, optional
        Plotting grid for the sensitivity functions [Hz].
    band_hz : float, optional
        Top of the band [Hz] (default: the reduced model's cutoff, above which
        the plant is not meant to be accurate; its highest coordinates are
        static corrections with very high, undamped frequencies). Modes above
        it are left out of the damping figures and the sensitivity peaks are
        taken up to it. Instability is flagged for every mode, in the band or
        not.
    refine : bool
        Add speeds between those given (see the module's notes) and report
        every onset speed to ``SPEED_TOLERANCE`` of the range.
    max_added_speeds : int
        Cap on the added speeds (each one is a plant, a closed loop and its
        eigenvalues; for a ``controller`` callable also a design).
    extrapolate : bool
        Accept speeds above the reduced model's ``max_speed``, with a warning
        (:func:`rotormodel.speed_range.check_speed_range`).

    Returns
    -------
    StabilityReport
        ``stable``, ``min_damping_ratio`` [-], ``unstable_speeds`` [rad/s],
        the onsets, the closed-loop modes per speed, and per axis the
        sensitivity peaks [-] and ISO 14839-3 zones (see
        :class:`controllers.stability_report.StabilityReport`).

    Raises
    ------
    ValueError
        If ``reduced`` is not a reduced model, ``speeds`` is not a non-empty
        ascending 1-D array of finite speeds [rad/s], ``max_added_speeds`` is
        not an integer >= 0, or a speed (or sensitivity speed) exceeds the
        reduced model's ``max_speed`` without ``extrapolate``.
    """
    import scipy.linalg as la

    if not hasattr(reduced, "state_space") or not hasattr(reduced, "basis"):
        raise ValueError(f"stability: reduced = {type(reduced).__name__}: expected a rotormodel.ReducedModel "
                         "(rotormodel.reduce(model, ...)); for one plant use sensitivity() or close_loop()")
    speeds = np.asarray(speeds, float)
    if speeds.ndim != 1 or speeds.size < 1 or not np.all(np.isfinite(speeds)):
        raise ValueError(f"stability: speeds = {speeds!r}: expected finite speeds [rad/s]")
    if np.any(np.diff(speeds) <= 0):
        raise ValueError(f"stability: speeds = {speeds!r}: expected ascending speeds [rad/s]")
    if int(max_added_speeds) != max_added_speeds or max_added_speeds < 0:
        raise ValueError(f"stability: max_added_speeds = {max_added_speeds!r}: expected an integer >= 0")
    sens_speeds = [speeds[0], speeds[-1]] if sensitivity_speeds is None else list(sensitivity_speeds)
    check_speed_range(reduced, np.concatenate([speeds, np.asarray(sens_speeds, float)]),
                      extrapolate=extrapolate, owner="stability")
    get = controller if callable(controller) and not hasattr(controller, "A") else (lambda p, w: controller)
    band = band_hz if band_hz is not None else getattr(reduced, "cutoff_hz", None)
    band = np.inf if band is None else float(band)

    def closed(w):
        plant = reduced.state_space(float(w))
        loop = close_loop(plant, get(plant, float(w)))
        # the map from the loop's states to the reduced coordinates (a sampled loop's
        # plant states are not the coordinates themselves): carried by close_loop
        return np.asarray(loop.A, float), loop.dt, getattr(loop, "coordinates", None)

    def to_s(lam, dt):
        s = np.log(lam.astype(complex)) / dt if dt else lam.astype(complex)
        keep = s.imag >= -1e-12 * np.abs(s)
        return s, keep

    def point(w, s, zeta, k, label):
        watch = (np.abs(s) / (2 * np.pi) <= band) | _unstable(s)
        return _Point(float(w), bool(np.any(_unstable(s))), float(zeta[k]),
                      f"{label}, {abs(s[k]) / (2 * np.pi):.1f} Hz, zeta {zeta[k]:.2e}",
                      s[watch], zeta[watch], s)

    def damping(s):
        mag = np.abs(s)
        return np.where(mag > 0, -s.real / np.where(mag > 0, mag, 1.0), 0.0)

    modes, points = [], {}
    for w in speeds:
        A, dt, coords = closed(w)
        lam, V = la.eig(A)
        s, keep = to_s(lam, dt)
        s, V = s[keep], V[:, keep]
        zeta = damping(s)
        order = np.argsort(np.abs(s))
        s, V, zeta = s[order], V[:, order], zeta[order]
        dom = _dominant(reduced, V, coords)
        labels = [_label(c, f) for c, f in dom]
        modes.append(ClosedLoopModes(float(w), s, np.maximum(s.imag, 0) / (2 * np.pi), zeta, tuple(labels),
                                     components=tuple(c for c, _ in dom), families=tuple(f for _, f in dom)))
        k = _deciding(s, zeta, band)
        points[float(w)] = point(w, s, zeta, k, labels[k])

    def evaluate(w):
        A, dt, coords = closed(w)
        s, keep = to_s(la.eigvals(A), dt)
        s = s[keep]
        zeta = damping(s)
        k = _deciding(s, zeta, band)
        lam_k = np.exp(s[k] * dt) if dt else s[k]
        label = _labels(reduced, _eigenvector(A, lam_k)[:, None], coords)[0]
        return point(w, s, zeta, k, label)

    added, capped, failed = 0, False, {}
    tol = SPEED_TOLERANCE * (speeds[-1] - speeds[0])
    if refine and speeds.size > 1:
        while True:
            flagged = [f for f in _flag(points, tol) if 0.5 * (f[1] + f[2]) not in failed]
            if not flagged:
                break
            room = int(max_added_speeds) - added
            if room <= 0:
                capped = True
                break
            for _, a, b in flagged[:room]:
                m = 0.5 * (a + b)
                try:
                    points[m] = evaluate(m)
                except ValueError as exc:
                    # a controller designed per speed may have no design at an added speed
                    # (an LQ Riccati equation without solution): reported, not hidden
                    failed[m] = str(exc)
                    continue
                added += 1
    ws = np.array(sorted(points))
    pts = [points[w] for w in ws]
    onsets = []
    for pa, pb in zip(pts[:-1], pts[1:]):
        if pa.unstable != pb.unstable:
            da, db = pa.damping, pb.damping
            at = pa.speed + (pb.speed - pa.speed) * (da / (da - db) if da != db else 0.5)
            at = float(np.clip(at, pa.speed, pb.speed))
            onsets.append(Onset(at, "loses stability" if pb.unstable else "regains stability",
                                (pa.speed, pb.speed), (pb if pb.unstable else pa).label))
    sens, peaks, aliases = {}, {}, {}
    for w in dict.fromkeys(float(x) for x in sens_speeds):
        plant = reduced.state_space(w)
        poles = points[w].poles if w in points else None
        sens[w] = sensitivity(plant, get(plant, w), frequencies_hz=frequencies_hz,
                              band_hz=band if np.isfinite(band) else None, closed_loop_poles=poles)
        for a in sens[w]:
            prev = peaks.get(a.axis, 0.0)
            peaks[a.axis] = np.nan if (np.isnan(prev) or not a.stable) else max(prev, a.peak)
            if a.current != a.axis:
                aliases[a.current] = a.axis
    zones = AxisTable({a: iso_zone(p) for a, p in peaks.items()}, aliases)
    peaks = AxisTable(peaks, aliases)
    sampled = [points[float(w)] for w in speeds]
    return StabilityReport(
        speeds=speeds, modes=tuple(modes), min_damping_ratio=float(min(p.damping for p in pts)),
        min_damping_per_speed=np.array([p.damping for p in sampled]),
        least_damped=tuple(p.label for p in sampled),
        unstable_speeds=np.array([p.speed for p in sampled if p.unstable]), sensitivity=sens,
        sensitivity_peaks=peaks, iso_zones=zones, band_hz=band, evaluated_speeds=ws,
        evaluated_min_damping=np.array([p.damping for p in pts]),
        evaluated_least_damped=tuple(p.label for p in pts), onsets=tuple(onsets),
        added_speeds=added, refinement_capped=capped,
        refinement_failures=tuple(sorted(failed.items())))


from .stability_map import StabilityMap, stability_map  # noqa: E402,F401 (public here too)
