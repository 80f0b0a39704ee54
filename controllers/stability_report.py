"""Result types of :func:`controllers.stability`: closed-loop modes, onsets, the report."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from rotormodel.signals import Signal

from .axis_sensitivity import ISO_14839_3_ZONES

if TYPE_CHECKING:  # annotations only
    from typing import Sequence

    from matplotlib.axes import Axes

    from rotormodel.elements.magnetic_bearing import MagneticBearing


@dataclass(frozen=True)
class ClosedLoopModes:
    """Closed-loop modes at one speed (one per conjugate pair, lowest first).

    Attributes
    ----------
    speed : float
        Spin speed [rad/s].
    eigenvalues : ndarray
        Closed-loop eigenvalues [rad/s] (continuous-time equivalents for a
        digital loop).
    frequencies_hz : ndarray
        Damped frequencies [Hz].
    damping_ratio : ndarray
        Damping ratios [-].
    labels : tuple of str
        What each mode moves, for reading: ``"shaft lateral"``, ``"row1 (1
        ND)"``, ``"controller"``.
    components : tuple of str
        The structure behind each label: the component with the largest
        share of the mode's kinetic energy (``"shaft"``, a disc's or a
        row's name), or ``"controller"`` for a mode of the controller's
        states alone.
    families : tuple of str or None
        Each mode's family, ``rotormodel.dofs.LATERAL`` or
        ``AXIAL_TORSIONAL`` (a row's or disc's 1-ND and 0-ND modes); ``None``
        for a controller mode.
    """

    speed: float
    eigenvalues: np.ndarray
    frequencies_hz: np.ndarray
    damping_ratio: np.ndarray
    labels: tuple
    components: tuple = ()
    families: tuple = ()


@dataclass(frozen=True)
class Onset:
    """A speed where the closed loop changes stability.

    Attributes
    ----------
    speed : float
        Onset speed [rad/s]: zero of the deciding damping ratio, linear
        between the bracket's ends.
    kind : str
        ``"loses stability"`` (stable below, unstable above) or ``"regains
        stability"``.
    bracket : (float, float)
        Evaluated speeds on either side [rad/s]; the onset lies between them.
    mode : str
        The mode that is unstable on the unstable side.
    """

    speed: float
    kind: str
    bracket: tuple
    mode: str


@dataclass(frozen=True)
class StabilityReport:
    """Closed-loop stability of a plant and controller over a speed range.

    Attributes
    ----------
    speeds : ndarray
        The speeds asked for [rad/s].
    modes : tuple of ClosedLoopModes
        Per speed of ``speeds``.
    min_damping_ratio : float
        Smallest deciding damping ratio over every evaluated speed (those
        asked for and those the refinement added) [-]; negative: unstable.
    min_damping_per_speed : ndarray
        Deciding damping ratio per speed of ``speeds``: that of the most
        unstable mode where one is unstable (in the band or not), else the
        least damped mode in the band [-].
    least_damped : tuple of str
        The deciding mode per speed of ``speeds``.
    unstable_speeds : ndarray
        Speeds of ``speeds`` with a closed-loop eigenvalue in the right half plane [rad/s].
    sensitivity : dict
        Speed -> list of AxisSensitivity (at ``sensitivity_speeds``).
    sensitivity_peaks : AxisTable
        Axis (``"amb_a.x"``, see :attr:`AxisSensitivity.axis`) -> worst peak
        |S| over the speeds checked [-] (NaN when the loop is unstable at one
        of them).
    iso_zones : AxisTable
        Axis -> ISO 14839-3 zone of that worst peak (None: unstable).
    band_hz : float
        Top of the band of the damping figures and the sensitivity peaks [Hz]
        (the reduced model's cutoff unless given).
    evaluated_speeds, evaluated_min_damping : ndarray
        Every speed evaluated, sorted, with its deciding damping ratio.
    onsets : tuple of Onset
        Every change of stability between the evaluated speeds.
    added_speeds : int
        Speeds the refinement added (at most ``max_added_speeds``).
    refinement_capped : bool
        Whether the refinement stopped at its cap with intervals left to split.
    refinement_failures : tuple of (float, str)
        Added speeds where the controller (a ``controller(plant, speed)``
        callable) could not be designed, with the error; their intervals were
        not refined further.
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
    band_hz: float = np.inf
    evaluated_speeds: np.ndarray = field(default_factory=lambda: np.zeros(0))
    evaluated_min_damping: np.ndarray = field(default_factory=lambda: np.zeros(0))
    evaluated_least_damped: tuple = ()
    onsets: tuple = ()
    added_speeds: int = 0
    refinement_capped: bool = False
    refinement_failures: tuple = ()

    @property
    def stable(self) -> bool:
        """Stable at every evaluated speed (those asked for and those added)."""
        ev = self.evaluated_min_damping if self.evaluated_speeds.size else self.min_damping_per_speed
        return self.unstable_speeds.size == 0 and not self.onsets and not np.any(ev < 0) \
            if ev.size else self.unstable_speeds.size == 0

    @property
    def onset_speeds(self) -> np.ndarray:
        """Speeds where the loop changes stability [rad/s], ascending."""
        return np.array([o.speed for o in self.onsets])

    @property
    def unstable_windows(self) -> tuple:
        """``(from, to)`` speed intervals [rad/s] where the loop is unstable."""
        ws, d = self.evaluated_speeds, self.evaluated_min_damping
        if ws.size == 0:
            return tuple((w, w) for w in self.unstable_speeds)
        out, start = [], None
        edges = iter(self.onsets)
        unstable = d < 0
        if unstable[0]:
            start = float(ws[0])
        for o in edges:
            if o.kind == "loses stability":
                start = o.speed
            else:
                out.append((start if start is not None else float(ws[0]), o.speed))
                start = None
        if start is not None:
            out.append((start, float(ws[-1])))
        return tuple(out)

    @property
    def deciding(self) -> tuple[float, str]:
        """``(speed [rad/s], mode)`` that decides the verdict: the most unstable mode where the
        loop is unstable, else the least damped in the band, over every evaluated speed."""
        return self._deciding()

    def _deciding(self) -> tuple[float, str]:
        ws = self.evaluated_speeds if self.evaluated_speeds.size else self.speeds
        d = self.evaluated_min_damping if self.evaluated_speeds.size else self.min_damping_per_speed
        lab = self.evaluated_least_damped if self.evaluated_speeds.size else self.least_damped
        k = int(np.argmin(d))
        return float(ws[k]), lab[k]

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
        w, mode = self._deciding()
        if not self.stable:
            windows = ", ".join(f"{a:.0f}-{b:.0f}" for a, b in self.unstable_windows)
            reasons.append(f"unstable over {windows} rad/s; worst: {mode} at {w:.0f} rad/s")
        elif self.min_damping_ratio < min_damping_ratio:
            reasons.append(f"minimum damping ratio {self.min_damping_ratio:.2e} < "
                           f"{min_damping_ratio:g} ({mode} at {w:.0f} rad/s)")
        for axis, z in self.iso_zones.items():
            if z is None:
                if self.stable:
                    reasons.append(f"{axis}: no sensitivity zone (unstable loop)")
            elif order.index(z) > order.index(zone):
                reasons.append(f"{axis}: sensitivity peak {self.sensitivity_peaks[axis]:.2f} in zone "
                               f"{z} (worse than {zone})")
        return not reasons, reasons

    def summary(self) -> str:
        """A few lines for a report: the verdict's figures and the mode that decides it."""
        extra = f" ({self.added_speeds} speeds added between the {self.speeds.size} asked for)" \
            if self.added_speeds else ""
        lines = [f"closed loop {'stable' if self.stable else 'UNSTABLE'} over "
                 f"{self.speeds[0]:.0f}-{self.speeds[-1]:.0f} rad/s{extra}; minimum damping ratio "
                 f"{self.min_damping_ratio:.2e}"]
        for o in self.onsets:
            lines.append(f"{o.kind} at {o.speed:.0f} rad/s ({o.mode})")
        if self.refinement_capped:
            lines.append(f"speed refinement stopped at its cap ({self.added_speeds} speeds added)")
        for w, _ in self.refinement_failures:
            lines.append(f"no controller design at {w:.0f} rad/s: not refined there")
        w, mode = self._deciding()
        lines.append(f"{'deciding' if not self.stable else 'least damped'}: {mode} at {w:.0f} rad/s")
        if self.sensitivity:
            at = ", ".join(f"{s:.0f}" for s in self.sensitivity)
            band = next(iter(v[0].band_hz for v in self.sensitivity.values() if v), None)
            if band is not None:
                lines.append(f"sensitivity peaks: supremum over {band[0]:g}-{band[1]:g} Hz at {at} rad/s")
        for axis, peak in self.sensitivity_peaks.items():
            z = self.iso_zones[axis]
            if z is None:
                lines.append(f"{axis}: unstable loop, no sensitivity peak or ISO 14839-3 zone")
            else:
                lines.append(f"{axis}: |S|max = {peak:.2f} ({20 * np.log10(peak):.1f} dB), "
                             f"ISO 14839-3 zone {z}")
        return "\n".join(lines)

    def plot(self, axes: Sequence[Axes] | None = None, *,
             bearings: Sequence[MagneticBearing] | None = None) -> list[Axes]:
        """Deciding damping against speed, and ``|S|`` per bearing with the ISO zone bands.

        Speeds are in rad/s (the unit of the API) with rpm on a secondary
        axis; ``|S|`` in dB with its absolute value on a secondary axis.

        Parameters
        ----------
        axes : sequence of matplotlib Axes, optional
            The damping panel, then the sensitivity panels: one per bearing
            (``1 + n_bearings`` axes), or a single one for every axis.
            Default: a new figure with one sensitivity panel per bearing.
        bearings : sequence of rotormodel.MagneticBearing, optional
            Kept for compatibility: each curve is named by its axis
            (``"amb_a.x"``) and grouped by bearing from the pair the axis
            carries (:attr:`AxisSensitivity.axis`); curves of controller
            outputs that are no AMB current share one panel.

        Returns
        -------
        list of matplotlib Axes
            ``[damping panel, sensitivity panel(s)...]``.
        """
        import matplotlib.pyplot as plt

        # (bearing, axis) of each curve, from the pair its axis carries
        where = {s.axis: (s.axis.component, s.axis.signal) for sens in self.sensitivity.values()
                 for s in sens if isinstance(s.axis, Signal)}
        axis_names = list(dict.fromkeys(s.axis for sens in self.sensitivity.values() for s in sens))
        groups = list(dict.fromkeys(where[a][0] for a in axis_names if a in where))
        if any(a not in where for a in axis_names) or not groups:
            groups.append(None)                       # the curves without a known bearing
        if axes is None:
            # damping over speed across the top, one sensitivity panel per bearing below
            n = max(len(groups), 1)
            fig = plt.figure(figsize=(max(10.0, 4.7 * n), 8.4))
            grid = fig.add_gridspec(2, n, height_ratios=[0.8, 1.0], hspace=0.42, wspace=0.6)
            axes = [fig.add_subplot(grid[0, :])] + [fig.add_subplot(grid[1, k]) for k in range(n)]
        axes = list(axes)
        a0, panels = axes[0], axes[1:]
        if len(panels) not in (1, len(groups)):
            raise ValueError(f"StabilityReport.plot: axes has {len(axes)} entries: expected 2 or "
                             f"{1 + len(groups)} (the damping panel, then one per bearing)")
        panel_of = {g: panels[k] if len(panels) == len(groups) else panels[0]
                    for k, g in enumerate(groups)}

        if self.evaluated_speeds.size:
            a0.plot(self.evaluated_speeds, self.evaluated_min_damping, "-", color="C0", lw=1,
                    label="evaluated (refined)")
        a0.plot(self.speeds, self.min_damping_per_speed, "o", color="C0", label="speeds asked for")
        for n, o in enumerate(self.onsets):
            a0.axvline(o.speed, color="r", ls="--", lw=1,
                       label="onset of instability" if n == 0 else None)
            a0.annotate(f"{o.speed:.0f} rad/s", (o.speed, 0.0), fontsize=7, rotation=90,
                        va="bottom", ha="right", color="r")
        a0.axhline(0.0, color="r", lw=0.8)
        a0.set_xlabel("speed [rad/s]")
        rpm = 60.0 / (2 * np.pi)
        sec = a0.secondary_xaxis("top", functions=(lambda w: w * rpm, lambda n: n / rpm))
        sec.set_xlabel("speed [rpm]")
        a0.set_ylabel("deciding closed-loop damping ratio [-]")
        a0.set_title("stability over speed (below 0: unstable)", fontsize=9)
        a0.legend(fontsize="x-small")
        a0.grid(True, alpha=0.3)

        # one colour per axis within its panel, one line style per speed
        color_of = {}
        for g in groups:
            mine = [a for a in axis_names if where.get(a, (None, a))[0] == g]
            color_of.update({a: f"C{k % 10}" for k, a in enumerate(mine)})
        colors = {"A": "#d8f0d8", "B": "#f0f0c8", "C": "#f8dcc0", "D": "#f4c8c8"}
        styles = ["-", "--", "-.", ":"]
        for g in groups:
            ax = panel_of[g]
            lo = 0.0
            for zone, limit in ISO_14839_3_ZONES:
                hi = min(limit, 10.0)
                ax.axhspan(20 * np.log10(lo) if lo > 0 else -40, 20 * np.log10(hi),
                           color=colors[zone], alpha=0.6, lw=0)
                ax.text(1.05, 20 * np.log10(hi) - 1.5, zone, fontsize=8)
                lo = hi
        for k, (speed, sens) in enumerate(self.sensitivity.items()):
            for s in sens:
                bearing = where.get(s.axis, (None, None))[0]
                ax = panel_of[bearing]
                name = str(s.axis)
                with np.errstate(divide="ignore"):
                    db = 20 * np.log10(s.magnitude)
                color = color_of[s.axis]
                ls = styles[k % len(styles)]
                if s.stable:
                    ax.semilogx(s.frequencies_hz, db, ls=ls, color=color, lw=1.1,
                                label=f"{name} at {speed:.0f} rad/s: peak {s.peak:.2f} "
                                      f"({s.peak_db:.1f} dB), zone {s.zone}")
                    ax.plot([s.peak_frequency_hz], [s.peak_db], "v", color=color, ms=4)
                else:
                    ax.semilogx(s.frequencies_hz, db, ls=ls, color=color, lw=0.8, alpha=0.6,
                                label=f"{name} at {speed:.0f} rad/s: unstable loop, no zone")
        for g in groups:
            ax = panel_of[g]
            ax.set_ylim(-40, 20)
            ax.set_xlabel("frequency [Hz]")
            ax.set_ylabel("|S| [dB]")
            abs_ax = ax.secondary_yaxis("right", functions=(lambda d: 10 ** (d / 20.0),
                                                            lambda m: 20 * np.log10(np.maximum(m, 1e-12))))
            abs_ax.set_yticks([0.01, 0.1, 0.5, 1, 2, 3, 4, 5, 10])
            abs_ax.set_yticklabels(["0.01", "0.1", "0.5", "1", "2", "3", "4", "5", "10"])
            abs_ax.set_ylabel("|S| [-]")
            ax.set_title(f"sensitivity, {'bearing ' + g if g is not None else 'per axis'}\n"
                         "(v: converged peak; bands: ISO 14839-3 zones)", fontsize=9)
            if ax.get_lines():
                ax.legend(fontsize="xx-small", loc="lower right")
            mine = [x for sens in self.sensitivity.values() for x in sens
                    if where.get(x.axis, (None, x.axis))[0] == g]
            if mine and not any(x.stable for x in mine):
                ax.text(0.5, 0.36, "unstable loop: |S| drawn for reference only,\n"
                        "no peak, margin or ISO zone", transform=ax.transAxes, ha="center",
                        fontsize=8, color="firebrick")
            ax.grid(True, which="both", alpha=0.3)
        return axes
