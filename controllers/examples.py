"""The paper's warning, reproduced: axial AMB control and staggered blades.

Genta and Tonoli (J. Sound Vib. 1997, introduction and sec. 4.3) warn that the
stagger of the blades couples axial and torsional motion, so that the active
control of the axial bearing can destabilize the rotor. This module builds
that case from the model's physics:

- a shaft on two radial AMBs and a thrust AMB, with a row of the paper's
  example-2 blades (20 prismatic blades, 64 mm long) at stagger ``psi``;
- radial loops: PD with a filtered derivative, tuned for the rigid rotor;
- the axial loop: a typical industrial chain (PD with filtered derivative,
  first-order sensor low-pass and amplifier, a second-order roll-off and a
  1.5-sample delay of a 10 kHz digital controller), tuned for the rigid rotor,
  whose phase is negative from about 300 Hz to 1 kHz;
- structural damping ``zeta_s`` of the rotating structure (modal damping).

Why it goes unstable: the first zero-nodal-diameter blade mode (about 400 Hz
at rest, the blades' tangential bending) is torsional for ``psi = 0`` and the
axial bearing cannot see or move it. With stagger, the product of inertia
``I_vw = (I3 - I2) sin psi cos psi`` gives it an axial component; the axial
loop then acts on it with the controller's phase at that frequency. A
negative phase there means the feedback force lags the motion: negative
damping, which takes from the mode's structural damping an amount that grows
like ``sin^2 psi``. Below that structural damping the mode is unstable, while
a rigid-disc model of the same rotor, which has no such mode, is stable.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from dataclasses import dataclass

if TYPE_CHECKING:  # annotations only
    from rotormodel.rotor import Rotor

    from .stability import StabilityReport



@dataclass(frozen=True)
class WarningCase:
    """One rotor of the example with its plant and controller."""

    rotor: object
    reduced: object
    controller: object
    axial_controller: object


def staggered_rotor(stagger: float, *, rigid_disc: bool = False, n: int = 16) -> Rotor:
    """The example rotor; ``rigid_disc`` replaces the blade row by a rigid disc.

    A 0.5 m steel shaft (40 mm, 60 mm at the hub seat) on two radial AMBs at
    nodes 2 and ``n - 2`` and a thrust AMB at node 0 (``k_i = 120`` N/A,
    ``k_s = 3e5`` and ``1.5e5`` N/m), with a steel hub and the blade row
    ``row1`` (20 aluminium blades from 66 to 130 mm radius, the paper's
    example 2) at mid-span node ``n // 2``.

    Parameters
    ----------
    stagger : float
        Stagger angle ``psi`` of the blades [rad].
    rigid_disc : bool
        Replace the blade row by a rigid disc of its mass and inertias.
    n : int
        Number of shaft elements (even; node ``n // 2`` is mid-span).

    Returns
    -------
    rotormodel.Rotor
    """
    import rotormodel as rm

    steel = rm.Material(E=211e9, rho=7810.0)
    alu = rm.Material(E=72e9, rho=2800.0)
    shaft = [rm.ShaftElement(0.5 / n, 0.06 if i in (n // 2 - 1, n // 2) else 0.04, steel) for i in range(n)]
    row = rm.BladeRow(20, 0.066, 0.130, area=16e-6, i2=16 / 3 * 1e-12, i3=256 / 3 * 1e-12,
                      stagger=stagger, material=alu, n_elements=6, node=n // 2, name="row1")
    hub = rm.RigidDisc.from_geometry(n // 2, 0.06, 0.132, 0.02, steel)
    discs = [hub] + ([rm.RigidDisc(n // 2, row.mass, row.polar_inertia, row.transverse_inertia)]
                     if rigid_disc else [])
    ambs = [rm.MagneticBearing("amb_a", 2, k_i=120.0, k_s=3e5),
            rm.MagneticBearing("amb_b", n - 2, k_i=120.0, k_s=3e5),
            rm.MagneticBearing("amb_z", 0, axes=("z",), k_i=120.0, k_s=1.5e5)]
    return rm.Rotor(shaft=shaft, discs=discs, blade_rows=[] if rigid_disc else [row],
                    magnetic_bearings=ambs)


def _tuned(rotor: Rotor, structural_damping: float, cutoff_hz: float, stiffness: float):
    """``(reduced, gains, plant at rest)`` of a two-radial-AMB example rotor: the modal
    reduction to ``cutoff_hz`` [Hz] with ``structural_damping`` [-], and the PID gains of
    :func:`controllers.tune_pid` for ``stiffness`` [N/m] and damping ratio 0.4 on the plant
    at rest (half the rotor mass per radial bearing, all of it on the thrust bearing)."""
    import rotormodel as rm

    from .pid import tune_pid

    reduced = rm.reduce(rotor.assemble(), cutoff_hz=cutoff_hz, modal_damping=structural_damping)
    m = rotor.mass
    gains = tune_pid(reduced, mass={"amb_a": m / 2, "amb_b": m / 2, "amb_z": m},
                     stiffness=stiffness, damping_ratio=0.4)
    return reduced, gains, reduced.state_space(0.0)


def warning_case(stagger: float, structural_damping: float = 1e-3, *, rigid_disc: bool = False,
                 cutoff_hz: float = 2500.0) -> WarningCase:
    """Rotor, reduced plant (with ``structural_damping``) and the controllers.

    The controllers are those of :data:`WARNING_PID`, tuned by
    :func:`controllers.tune_pid` for 1e6 N/m and damping ratio 0.4 on the
    plant at rest (half the rotor mass per radial bearing, all of it on the
    thrust bearing).

    Parameters
    ----------
    stagger : float
        Stagger angle ``psi`` of the blades [rad] (:func:`staggered_rotor`).
    structural_damping : float
        Modal damping ratio of the flexible modes at rest [-]
        (``rotormodel.reduce(modal_damping=)``).
    rigid_disc : bool
        The rigid-disc model of the same rotor (no blade modes).
    cutoff_hz : float
        Cutoff of the modal reduction [Hz].

    Returns
    -------
    WarningCase
        ``rotor``, ``reduced``, ``controller`` (radial and axial loops joined)
        and ``axial_controller`` (the axial loop alone).
    """
    from .pid import pid
    from .settings import join

    rotor = staggered_rotor(stagger, rigid_disc=rigid_disc)
    reduced, g, P0 = _tuned(rotor, structural_damping, cutoff_hz, 1e6)
    radial_loop, axial_loop = ({k: v for k, v in loop.items() if k != "axes"}
                               for loop in WARNING_PID["loops"])
    radial = pid(P0, kp=g.kp, kd=g.kd, axes=["amb_a", "amb_b"], name="radial", **radial_loop)
    axial = pid(P0, kp=g.kp, kd=g.kd, axes=["amb_z"], name="axial", **axial_loop)
    return WarningCase(rotor, reduced, join([radial, axial]), axial)


#: The controller of :func:`warning_case` as settings (a rotor file's ``[controller]``,
#: ``controllers.settings.design``): radial PD loops with a 3 kHz derivative filter, and
#: the axial industrial chain (1.5 kHz derivative filter, 2 kHz amplifier, 5 kHz sensor,
#: 500 Hz roll-off with damping 0.5, 150 us delay), tuned for 1 MN/m and damping ratio 0.4.
WARNING_PID = {
    "type": "pid", "stiffness": 1e6, "damping_ratio": 0.4,
    "loops": [{"axes": ["amb_a", "amb_b"], "derivative_cutoff_hz": 3000.0},
              {"axes": ["amb_z"], "derivative_cutoff_hz": 1500.0, "amplifier_bandwidth_hz": 2000.0,
               "sensor_cutoff_hz": 5000.0, "rolloff_hz": 500.0, "rolloff_damping": 0.5,
               "delay": 1.5e-4}]}


def disc_rotor(*, rigid_disc: bool = False, n: int = 16) -> Rotor:
    """Second example: a short stiff shaft with one thin flexible steel disc.

    A 0.3 m steel shaft (60 mm, 80 mm at the disc seat) on two radial AMBs at
    nodes 2 and 14 and a thrust AMB at node 0 (same actuators as
    :func:`staggered_rotor`), with a 10 mm thick disc of 150 mm outer radius
    at mid-span. The numbers are representative, not from a machine: they put
    the disc's first one-nodal-diameter (umbrella) mode near 800 Hz and the
    shaft's first free-free bending mode near 2.5 kHz. ``rigid_disc`` replaces
    the flexible disc by a rigid disc of the same mass and inertia.

    Parameters
    ----------
    rigid_disc : bool
        Replace the flexible disc by a rigid disc of its mass and inertias.
    n : int
        Number of shaft elements (even; the disc sits at node ``n // 2``, the
        radial AMBs at nodes 2 and ``n - 2``).

    Returns
    -------
    rotormodel.Rotor
    """
    import rotormodel as rm

    steel = rm.Material(E=211e9, rho=7810.0)
    shaft = [rm.ShaftElement(0.3 / n, 0.08 if i in (n // 2 - 1, n // 2) else 0.06, steel)
             for i in range(n)]
    disc = rm.Disc(n // 2, 0.04, 0.15, 0.01, steel, 6, name="disc1")
    discs = [rm.RigidDisc(n // 2, disc.mass, disc.polar_inertia, disc.transverse_inertia)] if rigid_disc \
        else [disc]
    ambs = [rm.MagneticBearing("amb_a", 2, k_i=120.0, k_s=3e5),
            rm.MagneticBearing("amb_b", n - 2, k_i=120.0, k_s=3e5),
            rm.MagneticBearing("amb_z", 0, axes=("z",), k_i=120.0, k_s=1.5e5)]
    return rm.Rotor(shaft=shaft, discs=discs, magnetic_bearings=ambs)


def radial_case(structural_damping: float = 1e-3, *, rigid_disc: bool = False, rolloff: bool = True,
                cutoff_hz: float = 4000.0) -> WarningCase:
    """The disc rotor with a radial industrial chain tuned for the rigid rotor.

    Radial loops: PD with a 1.5 kHz derivative filter, 2 kHz amplifier,
    5 kHz sensor low-pass, a 1.5-sample delay of a 20 kHz controller
    (75 us) and, with ``rolloff``, a second-order roll-off at 800 Hz
    (damping 0.5) that keeps the shaft's bending mode at 2.5 kHz
    gain-stabilized. Target: 2e6 N/m and damping ratio 0.4 on the rigid rotor.
    The axial loop has the same chain without the roll-off (its phase is
    positive at the disc modes). ``axial_controller`` holds the radial block.

    Parameters
    ----------
    structural_damping : float
        Modal damping ratio of the flexible modes at rest [-].
    rigid_disc : bool
        The rigid-disc model of the same rotor (:func:`disc_rotor`).
    rolloff : bool
        Put the 800 Hz roll-off in the radial loops.
    cutoff_hz : float
        Cutoff of the modal reduction [Hz].

    Returns
    -------
    WarningCase
        ``rotor``, ``reduced``, ``controller`` (radial and axial loops joined)
        and ``axial_controller`` (here the radial loops alone).
    """
    from .pid import pid
    from .settings import join

    rotor = disc_rotor(rigid_disc=rigid_disc)
    reduced, g, P0 = _tuned(rotor, structural_damping, cutoff_hz, 2e6)
    chain = dict(derivative_cutoff_hz=1500.0, amplifier_bandwidth_hz=2000.0, sensor_cutoff_hz=5000.0,
                 delay=7.5e-5)
    roll = dict(rolloff_hz=800.0, rolloff_damping=0.5) if rolloff else {}
    radial = pid(P0, kp=g.kp, kd=g.kd, axes=["amb_a", "amb_b"], name="radial", **chain, **roll)
    axial = pid(P0, kp=g.kp, kd=g.kd, axes=["amb_z"], name="axial", **chain)
    return WarningCase(rotor, reduced, join([radial, axial]), radial)


def least_damped_blade_mode(report: StabilityReport, nodal_diameter: int = 0,
                            max_frequency_hz: float = 2500.0) -> list[tuple[float, float]]:
    """Per speed of a StabilityReport: (frequency [Hz], damping ratio) of the least
    damped mode of blade row ``row1`` with the given nodal diameter below
    ``max_frequency_hz`` (the lower one on a tie).

    Parameters
    ----------
    report : StabilityReport
        A report of :func:`controllers.stability` on a rotor with a blade row
        named ``row1``; its modes are chosen by their dominant component and
        family (``ClosedLoopModes.components``, ``families``: 0 ND is the
        axial-torsional family, 1 ND the lateral), not by their labels' text.
    nodal_diameter : int
        Nodal diameter of the blade modes, 0 or 1.
    max_frequency_hz : float
        Highest frequency of the modes considered [Hz].

    Returns
    -------
    list of (float, float)
        Per entry of ``report.modes``: the mode's frequency [Hz] and damping
        ratio [-].

    Raises
    ------
    ValueError
        For a ``nodal_diameter`` other than 0 or 1, or a report with no such
        mode of ``row1`` below ``max_frequency_hz`` at some speed.
    """
    from rotormodel.dofs import AXIAL_TORSIONAL, LATERAL

    if nodal_diameter not in (0, 1):
        raise ValueError(f"nodal_diameter = {nodal_diameter!r}: allowed 0 or 1")
    family = AXIAL_TORSIONAL if nodal_diameter == 0 else LATERAL
    out = []
    for md in report.modes:
        idx = [k for k, (c, f) in enumerate(zip(md.components, md.families))
               if c == "row1" and f == family and md.frequencies_hz[k] <= max_frequency_hz]
        if not idx:
            raise ValueError(f"report: no {nodal_diameter}-ND mode of blade row 'row1' below "
                             f"max_frequency_hz = {max_frequency_hz} Hz at {md.speed} rad/s")
        k = min(idx, key=lambda k: (round(md.damping_ratio[k], 12), md.frequencies_hz[k]))
        out.append((float(md.frequencies_hz[k]), float(md.damping_ratio[k])))
    return out


# ---------------------------------------------------------------------------
# The AMB engineer's daily checks on the pump live in controllers.pump_examples,
# which imports least_damped_blade_mode from here: its names are names of this
# module too, resolved at attribute access (no import cycle).

_PUMP_NAMES = ("PUMP_REDUCTION", "PUMP_PID", "PUMP_NOTE", "PUMP_C_MIN", "PUMP_BALANCE_GRADE",
               "PUMP_NOTCH", "PumpUnbalance", "NotchExperiment", "pump_unbalance",
               "pump_notch_experiment", "DecoupledComparison", "pump_decoupled_comparison",
               "SynchronousExperiment", "pump_synchronous_rejection")


def __getattr__(name: str):
    """The pump's examples, :mod:`controllers.pump_examples`, under their old path."""
    if name in _PUMP_NAMES:
        from . import pump_examples

        return getattr(pump_examples, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
