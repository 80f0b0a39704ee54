"""Figures of docs/simulation.md, "Nonlinear actuators and touchdown bearings".

Run: ``python tools/actuator_figures.py`` (writes docs/images/actuator_step.png and
docs/images/actuator_drop.png; prints the numbers the text quotes).
"""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import controllers as ct
import rotormodel as rm
from controllers.actuators import actuators_for, simulate_nonlinear
from controllers.settings import design

OUT = Path(__file__).resolve().parents[1] / "docs" / "images"


def rotor():
    steel = rm.STEEL
    amb = dict(k_i=100.0, k_s=2e5, air_gap=5e-4, i_max=1.0, touchdown_clearance=2.5e-4)
    return rm.Rotor(
        shaft=[rm.ShaftElement(0.06, 0.04, steel) for _ in range(6)],
        discs=[rm.RigidDisc.from_geometry(3, 0.04, 0.15, 0.02, steel)],
        magnetic_bearings=[rm.MagneticBearing("amb_a", 1, sensor_node=0, **amb),
                           rm.MagneticBearing("amb_b", 5, sensor_node=6, **amb),
                           rm.MagneticBearing("amb_z", 0, axes=("z",), k_i=100.0, k_s=1e5,
                                              air_gap=5e-4)],
        force_inputs=[rm.ForceInput("unbalance", 3, ("x", "y"))])


def main():
    r = rotor()
    reduced = rm.reduce(r.assemble(), cutoff_hz=2500.0, max_speed=2000.0, modal_damping=1e-3)
    ctrl = design(reduced, {"type": "pid", "stiffness": 5e5, "damping_ratio": 0.5,
                            "derivative_cutoff_hz": 2000.0}, rotor=r)
    acts = actuators_for(reduced, touchdown_stiffness=2e7, touchdown_damping=300.0,
                         touchdown_friction=0.1, touchdown_radius=0.02)
    kw = dict(speed=500.0, t_end=0.01, step_force=150.0)
    lin = ct.simulate(reduced, ctrl, "step", **kw)
    nl = simulate_nonlinear(reduced, ctrl, "step", actuators=acts, **kw)
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    a1.plot(lin.time * 1e3, lin.outputs["amb_a.x"] * 1e6, label="linear loop (controllers.simulate)")
    a1.plot(nl.time * 1e3, nl.outputs["amb_a.x"] * 1e6, label="nonlinear actuators")
    a1.axhline(250, color="k", lw=0.6, ls="--", label="touchdown clearance")
    a1.set_ylabel("amb_a.x [um]")
    a2.plot(lin.time * 1e3, lin.currents["amb_a.i_x"], label="linear: current = command")
    a2.plot(nl.time * 1e3, nl.currents["amb_a.i_x"], label="nonlinear: coil current")
    a2.plot(nl.time * 1e3, nl.info["commands"]["amb_a.i_x"], lw=0.7, label="nonlinear: command")
    a2.axhline(1.0, color="k", lw=0.6, ls="--", label="i_max")
    a2.set_ylabel("amb_a.i_x [A]")
    a2.set_xlabel("time [ms]")
    a1.set_title("150 N step at the disc, 500 rad/s: the 1 A current limit acts")
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(OUT / "actuator_step.png", dpi=110)
    print("step: linear peak current %.3f A, nonlinear %.3f A, peak x linear %.1f um, "
          "nonlinear %.1f um" % (np.max(np.abs(lin.currents["amb_a.i_x"])),
                                 np.max(np.abs(nl.currents["amb_a.i_x"])),
                                 1e6 * np.max(np.abs(lin.outputs["amb_a.x"])),
                                 1e6 * np.max(np.abs(nl.outputs["amb_a.actuator_x"]))))

    d = simulate_nonlinear(reduced, ctrl, "drop", actuators=acts, speed=1000.0, t_end=0.1,
                           drop_time=0.01, unbalance=1e-5)
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.5))
    th = np.linspace(0, 2 * np.pi, 200)
    for amb in ("amb_a", "amb_b"):
        a1.plot(d.outputs[f"{amb}.actuator_x"] * 1e6, d.outputs[f"{amb}.actuator_y"] * 1e6,
                lw=0.6, label=amb)
        fn = np.hypot(d.forces[f"{amb}.touchdown_f_x"], d.forces[f"{amb}.touchdown_f_y"])
        a2.plot(d.time * 1e3, fn, lw=0.7, label=f"{amb} contact force")
    a1.plot(250 * np.cos(th), 250 * np.sin(th), "k--", lw=0.8, label="clearance 250 um")
    a1.set_aspect("equal")
    a1.set_xlabel("x at the actuator [um]")
    a1.set_ylabel("y [um]")
    a1.legend(fontsize=7)
    a1.set_title("orbit after the drop (1000 rad/s)")
    a2.set_xlabel("time [ms]")
    a2.set_ylabel("|touchdown force| [N]")
    a2.set_title("levitation off at 10 ms")
    a2.legend(fontsize=7)
    for a in (a1, a2):
        a.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(OUT / "actuator_drop.png", dpi=110)
    peak = max(np.max(np.hypot(d.forces[f"{a}.touchdown_f_x"], d.forces[f"{a}.touchdown_f_y"]))
               for a in ("amb_a", "amb_b"))
    rad = max(np.max(np.hypot(d.outputs[f"{a}.actuator_x"], d.outputs[f"{a}.actuator_y"]))
              for a in ("amb_a", "amb_b"))
    print("drop: peak contact force %.0f N, largest radius %.1f um" % (peak, rad * 1e6))


if __name__ == "__main__":
    main()
