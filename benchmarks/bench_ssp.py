"""Microseconds per communication step of the SSP system, per engine.

On the 70-state reduced rotor of ``controllers.examples`` (staggered blades,
five AMB axes) with a discrete PID at 10 kHz (amplifier 3 kHz, sensor
low-pass 5 kHz as analog ends), this times in one run:

* the linear two-FMU loop, plant + controller, through ``fmu.cosimulate``
  (fmpy and libcosimpy engines): the reference;
* the SSP system of :func:`fmu.export_system` without the analog ends (drive,
  plant, controller), with them (plus amplifier and sensor) and, where
  ``fmu.export_actuator`` exists, with the nonlinear actuator FMUs (drive,
  force-input plant, controller, three actuators), each run by ecos
  (ecospy, ``EcosSimulation(ssp_path=...)``, ``step(n)`` in one call), by
  ``fmu.cosimulate`` through fmpy (one output recorded) and by libcosim
  reading ``OspSystemStructure.xml`` (``step(n)``).

Each figure is wall time over ``STEPS`` steps divided by ``STEPS``, the
best of ``REPEAT`` runs, after loading and initialization. The machine is
shared: read the figures as orders of magnitude.

Run::

    OPENBLAS_NUM_THREADS=1 python benchmarks/bench_ssp.py
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

STEPS = 2000
REPEAT = 3
DT = 1e-4          # controller sample time and communication step [s]
SPEED = 1000.0     # [rad/s]


def design():
    import controllers as ct
    import rotormodel as rm
    from controllers.examples import staggered_rotor

    rotor = staggered_rotor(0.5)
    reduced = rm.reduce(rotor.assemble(), cutoff_hz=2000.0, max_speed=3000.0)
    m = rotor.mass
    g = ct.tune_pid(reduced, mass={"amb_a": m / 2, "amb_b": m / 2, "amb_z": m}, stiffness=1e6,
                    damping_ratio=0.4)
    pid = ct.pid(reduced.state_space(SPEED), kp=g.kp, kd=g.kd, derivative_cutoff_hz=2000.0,
                 amplifier_bandwidth_hz=3000.0, sensor_cutoff_hz=5000.0, dt=DT, name="pid")
    return reduced, pid


def best(run) -> float:
    """Best of REPEAT runs of ``run()``, which returns the seconds of its STEPS steps."""
    return min(run() for _ in range(REPEAT)) / STEPS * 1e6


def time_cosimulate(engine, plant, controller, **kw):
    from fmu import cosimulate

    def run():
        t0 = time.perf_counter()
        cosimulate(plant, controller, t_end=STEPS * DT, step=DT, engine=engine,
                   outputs=["plant.amb_a.x"], progress=False, **kw)
        return time.perf_counter() - t0
    # cosimulate loads and initializes inside: time a one-step run and subtract it
    def one():
        t0 = time.perf_counter()
        cosimulate(plant, controller, t_end=DT, step=DT, engine=engine,
                   outputs=["plant.amb_a.x"], progress=False, **kw)
        return time.perf_counter() - t0
    return (min(run() for _ in range(REPEAT)) - min(one() for _ in range(REPEAT))) / (STEPS - 1) * 1e6


def time_ecos(ssp_path):
    from ecospy import EcosLib, EcosSimulation

    from fmu.ssp import PARAMETER_SET

    EcosLib.set_log_level("warn")

    def run():
        with EcosSimulation(ssp_path=str(ssp_path), step_size=DT) as sim:
            sim.init(parameter_set=PARAMETER_SET)
            t0 = time.perf_counter()
            sim.step(STEPS)
            dt = time.perf_counter() - t0
            sim.terminate()
        return dt
    return best(run)


def time_libcosim(osp_xml):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.WARNING)

    def run():
        ex = CosimExecution.from_osp_config_file(str(osp_xml))
        ex.step(1)                        # initialization
        t0 = time.perf_counter()
        ex.step(STEPS)
        return time.perf_counter() - t0
    return best(run)


def main() -> None:
    import fmu
    from fmu.ssp import export_system

    reduced, pid = design()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        plant = fmu.export_native(reduced, tmp / "plant.fmu", speed=SPEED)
        ctrl = fmu.export_native(pid, tmp / "pid.fmu")
        kw = dict(inputs={"plant.speed": SPEED})
        rows.append(("linear loop: plant + controller (2 FMUs)", "-",
                     time_cosimulate("fmpy", plant, ctrl, **kw),
                     time_cosimulate("libcosimpy", plant, ctrl, **kw)))
        systems = [("SSP: drive + plant + controller (3 FMUs)", dict(analog="omit")),
                   ("SSP: + amplifier + sensor (5 FMUs)", dict(analog="fmu"))]
        if getattr(fmu, "export_actuator", None) is not None:
            from controllers.actuators import actuators_for

            systems.append(("SSP: drive + force plant + controller + 3 actuators (6 FMUs)",
                            dict(analog="omit", actuators=actuators_for(reduced, air_gap=5e-4))))
        else:
            print("fmu.export_actuator is not available: no system with actuator FMUs")
        for k, (label, opts) in enumerate(systems):
            sx = export_system(reduced, pid, tmp / f"system{k}.ssp", speed=SPEED,
                               t_end=STEPS * DT, **opts)
            folder = tmp / f"system{k}"
            fmus = sx.extract(folder)
            others = {n: p for n, p in fmus.items() if n not in ("plant", "controller")}
            params = {n: v for n, v in sx.parameters.items() if n not in sx.inputs}
            ins = {n: v for n, v in sx.parameters.items() if n in sx.inputs}
            cw = dict(components=others, parameters=params, inputs=ins)
            rows.append((label, time_ecos(sx.path),
                         time_cosimulate("fmpy", fmus["plant"], fmus["controller"],
                                         connections=list(sx.connections), **cw),
                         time_libcosim(folder / "OspSystemStructure.xml")))
    print(f"\nus per communication step ({STEPS} steps of {DT:g} s, best of {REPEAT}; "
          f"70-state plant)\n")
    print("| system | ecos (ecospy) | fmu.cosimulate, fmpy | libcosim (OSP structure) |")
    print("| --- | --- | --- | --- |")
    for label, ecos, fm, lc in rows:
        cell = (lambda v: v if isinstance(v, str) else f"{v:.1f}")
        print(f"| {label} | {cell(ecos)} | {cell(fm)} | {cell(lc)} |")


if __name__ == "__main__":
    main()
