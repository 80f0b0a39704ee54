"""The main job end to end: ``rotormodel demo``.

On the turbomolecular-pump example (``rotormodel.examples.turbomolecular_pump``,
its shipped rotor file with a PID a rigid-rotor design accepts) the demo

1. builds the FE model (shaft, four flexible bladed discs, AMBs) and its
   rigid-disc equivalent, and draws the Campbell diagram with critical speeds;
2. reduces both to speed-dependent plants;
3. checks the PID on the rigid-disc model and on the bladed model over the
   speed range (stability, damping, ISO 14839-3 zones, margins), and sweeps
   the PID's roll-off frequency against speed (stability map);
4. designs LQG controllers on the bladed plant, once at rest and redesigned
   per speed, and checks them;
5. runs closed-loop time responses (unbalance at the top speed, a step force);
6. exports the plant (LPV, speed input) and the discrete PID as native FMI 2.0
   FMUs (and the plant also with pythonfmu), co-simulates them with fmpy and
   compares the result with the library's own sampled-data simulation;
7. writes PNG plots, the FMUs, ``summary.json`` and ``report.md``.

It lives in ``fmu`` because it uses all three packages (``fmu`` depends on
``rotormodel`` and ``controllers``, never the other way round).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

#: Sample rate of the digital controller exported as an FMU [s].
DT = 5e-5


class _Clock:
    def __init__(self, progress: bool):
        self.t0 = time.perf_counter()
        self.last = self.t0
        self.progress = progress
        self.steps: dict[str, float] = {}

    def step(self, what: str) -> None:
        now = time.perf_counter()
        self.steps[what.split(":")[0].split(" (")[0]] = round(now - self.last, 3)
        self.last = now
        if self.progress:
            print(f"[{now - self.t0:6.1f} s] {what}", flush=True)

    @property
    def total(self) -> float:
        return time.perf_counter() - self.t0


def _save(fig, path: Path, files: list) -> None:
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    files.append(path.name)


def _report_rows(report) -> list[str]:
    rows = []
    for speed, sens in report.sensitivity.items():
        for s in sens:
            if not s.stable:     # an unstable loop has no sensitivity to measure
                rows.append(f"| {speed:.0f} | {s.axis} | - | - | unstable | - | - |")
                continue
            gm = "inf" if not np.isfinite(s.gain_margin) else f"{s.gain_margin:.2f}"
            pm = "inf" if not np.isfinite(s.phase_margin_deg) else f"{s.phase_margin_deg:.0f}"
            rows.append(f"| {speed:.0f} | {s.axis} | {s.peak:.2f} | {s.peak_frequency_hz:.0f} | "
                        f"{s.zone} | {s.lower_gain_margin:.2f} / {gm} | {pm} |")
    return rows


def _worst_zone(report) -> str:
    zones = list(report.iso_zones.values())
    if not zones:
        return "-"
    return "unstable" if any(z is None for z in zones) else max(zones)


def _verdict_line(name, report, zone) -> str:
    passed, _ = report.verdict(zone)
    speed, mode = report.deciding
    return (f"| {name} | {'PASS' if passed else 'FAIL'} | {'yes' if report.stable else 'no'} | "
            f"{report.min_damping_ratio:.2e} | {mode} at {speed:.0f} rad/s "
            f"| {_worst_zone(report)} |")


INCOMPLETE = "INCOMPLETE"
"""Marker file of a demo folder whose run did not finish (interrupted or failed)."""


def run_demo(out, *, force: bool = False, progress: bool = True, quick: bool = False) -> dict:
    """Run the demo into the folder ``out``; returns the summary.

    Parameters
    ----------
    out : str or Path
        Output folder; created if missing. A folder that exists and is not
        empty is refused unless ``force`` (nothing a user saved is overwritten
        without being asked).
    quick : bool
        Fewer speeds, a shorter sweep and shorter responses (the test suite's
        setting; same steps, same files).

    Raises
    ------
    FileExistsError
    """
    import matplotlib

    matplotlib.use("Agg")
    import control
    import matplotlib.pyplot as plt

    import controllers as ct
    from rotormodel.cases import load_case, reduce_case, rigid_disc_case, speeds_of

    from .cosim import cosimulate
    from .native import export_native
    from .pythonfmu_export import export_pythonfmu

    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())) and not force:
        if (out / INCOMPLETE).exists():
            raise FileExistsError(f"{out} holds an incomplete demo (interrupted or failed: the "
                                  f"file {INCOMPLETE}); use --force to run it there again")
        raise FileExistsError(f"{out} exists and is not empty; use --force to write into it")
    out.mkdir(parents=True, exist_ok=True)
    # removed when the report is complete: an interrupted or failed run stays marked
    (out / INCOMPLETE).write_text("rotormodel demo: this run did not finish; its files are "
                                  "partial and report.md is missing.\n")
    (out / "report.md").unlink(missing_ok=True)    # a report of an earlier run (--force)
    clock = _Clock(progress)
    files: list[str] = []

    case = load_case(example="turbomolecular-pump")
    rigid_case = rigid_disc_case(case)
    zone = case.check.get("zone", "B")
    speeds = speeds_of(case)
    if quick:
        speeds = np.linspace(speeds[0], speeds[-1], 3)
    top = float(speeds[-1])
    model = case.rotor.assemble()
    rigid_model = rigid_case.rotor.assemble()
    clock.step(f"model: {model.n_dofs} DOFs (rigid-disc model {rigid_model.n_dofs})")

    # 1. Campbell diagram, on bearings of the controller's design stiffness (the uncontrolled
    # AMBs are negative springs: no critical speeds to read)
    k_design = float(case.controller.get("stiffness", 3e5))
    on_springs = case.rotor.ambs_as_bearings(k_design).assemble()
    n_camp = 5 if quick else 21
    camp = on_springs.campbell(np.linspace(0.0, top, n_camp), n_modes=14, progress=progress)
    crit = camp.critical_speeds()
    ax = camp.plot()
    ax.set_title(f"Campbell diagram, turbomolecular pump on {k_design:.0e} N/m bearings "
                 "(FE blade rows and discs)", fontsize=9)
    _save(ax.figure, out / "campbell.png", files)
    clock.step("Campbell diagram")

    # 2. reduced plants
    reduced = reduce_case(case, model)
    rigid_reduced = reduce_case(rigid_case, rigid_model)
    clock.step(f"reduced: {reduced.n_states} states (rigid-disc model {rigid_reduced.n_states})")

    # 3. PID on both models, and the roll-off sweep
    sens_speeds = [float(speeds[0]), top]
    pid = ct.design(reduced, case.controller, rotor=case.rotor, name="pid")
    pid_rigid = ct.design(rigid_reduced, case.controller, rotor=rigid_case.rotor, name="pid")
    rep_pid = ct.stability(reduced, pid, speeds, sensitivity_speeds=sens_speeds)
    rep_pid_rigid = ct.stability(rigid_reduced, pid_rigid, speeds, sensitivity_speeds=sens_speeds)
    for rep, name in ((rep_pid, "stability_pid.png"), (rep_pid_rigid, "stability_pid_rigid_disc.png")):
        axes = rep.plot()
        axes[0].set_title(("bladed model" if rep is rep_pid else "rigid-disc model")
                          + ": PID, minimum damping over speed")
        _save(axes[0].figure, out / name, files)
    clock.step("PID checked on the bladed and the rigid-disc model")

    rolloffs = np.array([300.0, 450.0, 600.0, 900.0]) if quick else \
        np.array([300.0, 400.0, 500.0, 600.0, 800.0, 1000.0, 1300.0])
    map_speeds = speeds if quick else np.linspace(speeds[0], top, 5)

    def make(rolloff_hz):
        return reduced, ct.design(reduced, dict(case.controller, rolloff_hz=float(rolloff_hz)),
                                  rotor=case.rotor)

    smap = ct.stability_map(make, rolloffs, map_speeds, parameter="PID roll-off frequency [Hz]")
    ax = smap.plot()
    _save(ax.figure, out / "stability_map.png", files)
    stable_rolloffs = [float(v) for v, row in zip(rolloffs, smap.min_damping) if np.all(row > 0)]
    clock.step("stability map (roll-off frequency x speed)")

    # 4. LQG at rest and scheduled
    lq_settings = {"type": "lq"}
    lqg = ct.design(reduced, lq_settings, name="lqg")
    rep_lq = ct.stability(reduced, lqg, speeds, sensitivity_speeds=sens_speeds)
    sched_speeds = speeds if quick else np.linspace(speeds[0], top, 5)
    rep_lq_s = ct.stability(
        reduced, lambda plant, w: ct.design(reduced, dict(lq_settings, design_speed=float(w)),
                                            name="lqg"),
        sched_speeds, sensitivity_speeds=[float(sched_speeds[0]), float(sched_speeds[-1])])
    axes = rep_lq_s.plot()
    axes[0].set_title("bladed model: LQG redesigned per speed")
    _save(axes[0].figure, out / "stability_lqg.png", files)
    clock.step("LQG checked (designed at rest, and per speed)")

    # 5. time responses: unbalance at the top speed under the LQG designed there, and a step
    t_unb = 0.01 if quick else 0.05
    lqg_top = ct.design(reduced, dict(lq_settings, design_speed=top), name="lqg")
    unb = ct.simulate(reduced, lqg_top, "unbalance", speed=top, t_end=t_unb, dt=2e-5, unbalance=1e-5)
    pid_d = ct.design(reduced, dict(case.controller, dt=DT), rotor=case.rotor, name="pid")
    t_step = 0.01 if quick else 0.03
    step = ct.simulate(reduced, pid_d, "step", speed=0.0, t_end=t_step, step_force=10.0,
                       step_input="unbalance.f_x")
    fig, axes = plt.subplots(2, 2, figsize=(13, 7), sharex="col")
    unb.plot(axes=axes[:, 0])
    axes[0, 0].set_title(f"unbalance 1e-5 kg m at {top:.0f} rad/s, LQG designed at that speed",
                         fontsize=9)
    step.plot(axes=axes[:, 1])
    axes[0, 1].set_title("10 N step at the first stage, discrete PID (20 kHz), at rest", fontsize=9)
    _save(fig, out / "time_responses.png", files)
    clock.step("closed-loop time responses")

    # 6. FMUs and co-simulation
    fmus = out / "fmus"
    fmus.mkdir(exist_ok=True)
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plant_fmu = export_native(reduced, fmus / "pump_plant.fmu", overwrite=force)
        ctrl_fmu = export_native(pid_d, fmus / "pump_pid.fmu", overwrite=force)
    compiled = not any("no C compiler" in str(w.message) for w in caught)
    plant_py = export_pythonfmu(reduced, fmus / "pump_plant_pythonfmu.fmu", overwrite=force)
    exported = [plant_fmu, ctrl_fmu, plant_py]
    if not compiled:
        # source-only native FMUs (no C compiler here): co-simulate the pythonfmu exports
        ctrl_py = export_pythonfmu(pid_d, fmus / "pump_pid_pythonfmu.fmu", overwrite=force)
        exported.append(ctrl_py)
    files += [f"fmus/{p.name}" for p in exported]
    clock.step("FMUs exported (native plant and PID" + ("" if compiled else ", sources only: no C "
                                                        "compiler") + "; pythonfmu plant)")
    t_cos = 0.005 if quick else 0.02
    cos_pair = (plant_fmu, ctrl_fmu) if compiled else (plant_py, ctrl_py)
    cos = cosimulate(*cos_pair, t_end=t_cos, step=DT,
                     inputs={"plant.speed": 0.0, "plant.unbalance.f_x": 10.0}, progress=False)
    # the same loop in the library: the master's exchange delays the controller by one step
    # the plant FMU integrates the full reduced plant: the reference does too
    ref = ct.simulate(reduced, _delayed(pid_d, control), "step", speed=0.0, t_end=t_cos,
                      step_force=10.0, step_input="unbalance.f_x", residualize=False)
    y_cos = cos["plant.amb_a.x"]
    y_ref = ref.outputs["amb_a.x"]
    n = min(len(y_cos), len(y_ref))
    cosim_error = float(np.max(np.abs(y_cos[:n] - y_ref[:n])) / max(np.max(np.abs(y_ref[:n])), 1e-300))
    ax = cos.plot(["plant.amb_a.x", "plant.amb_b.x"])
    kind = "native" if compiled else "pythonfmu"
    ax.set_title(f"co-simulation (fmpy): {kind} plant FMU + {kind} discrete PID FMU, 10 N step")
    _save(ax.figure, out / "cosimulation.png", files)
    clock.step(f"co-simulated with fmpy (vs library: {cosim_error:.1e} relative)")

    # 7. summary and report
    pid_ok, pid_reasons = rep_pid.verdict(zone)
    rigid_ok, _ = rep_pid_rigid.verdict(zone)
    lq_ok, _ = rep_lq.verdict(zone)
    lqs_ok, _ = rep_lq_s.verdict(zone)
    summary = {
        "rotor": case.name, "description": case.description,
        "n_dofs": model.n_dofs, "n_dofs_rigid_disc_model": rigid_model.n_dofs,
        "n_states": reduced.n_states, "n_states_rigid_disc_model": rigid_reduced.n_states,
        "speeds": speeds.tolist(), "zone_required": zone,
        "critical_speeds": [{"speed": round(c.speed, 2), "speed_rpm": round(c.speed_rpm, 1),
                             "frequency_hz": round(c.frequency_hz, 3), "whirl": c.whirl}
                            for c in crit],
        "pid": {"rigid_disc_model": {"passed": rigid_ok, "stable": rep_pid_rigid.stable,
                                     "min_damping_ratio": rep_pid_rigid.min_damping_ratio,
                                     "iso_zones": rep_pid_rigid.iso_zones},
                "bladed_model": {"passed": pid_ok, "stable": rep_pid.stable,
                                 "min_damping_ratio": rep_pid.min_damping_ratio,
                                 "least_damped": list(rep_pid.least_damped),
                                 "unstable_speeds": rep_pid.unstable_speeds.tolist(),
                                 "iso_zones": rep_pid.iso_zones, "reasons": pid_reasons}},
        "rolloff_sweep": {"rolloff_hz": rolloffs.tolist(),
                          "min_damping": smap.min_damping.min(axis=1).tolist(),
                          "stable_over_speed_range": stable_rolloffs},
        "lqg_designed_at_rest": {"passed": lq_ok, "stable": rep_lq.stable,
                                 "min_damping_ratio": rep_lq.min_damping_ratio,
                                 "unstable_speeds": rep_lq.unstable_speeds.tolist()},
        "lqg_scheduled": {"passed": lqs_ok, "stable": rep_lq_s.stable,
                          "min_damping_ratio": rep_lq_s.min_damping_ratio,
                          "iso_zones": rep_lq_s.iso_zones},
        "unbalance_response_peak_um": {k: v * 1e6 for k, v in unb.peak("outputs").items()},
        "cosimulation_relative_difference": cosim_error,
        "fmus": [f"fmus/{p.name}" for p in exported], "native_fmus_compiled": compiled,
        "timing_s": clock.steps, "quick": quick,
    }
    lines = [
        "# rotormodel demo: turbomolecular-pump example", "",
        f"Rotor: {case.description}. FE model {model.n_dofs} DOFs (rigid-disc model "
        f"{rigid_model.n_dofs}); reduced plants {reduced.n_states} and {rigid_reduced.n_states} "
        f"states; speeds {speeds[0]:.0f}-{top:.0f} rad/s ({top * 60 / (2 * np.pi):.0f} rpm); "
        f"required: stable, ISO 14839-3 zone {zone} or better on every axis.", "",
        "## Verdicts", "",
        "| controller / model | verdict | stable | min damping ratio | least damped | worst zone |",
        "| --- | --- | --- | --- | --- | --- |",
        _verdict_line("PID (rigid-rotor design), rigid-disc model", rep_pid_rigid, zone),
        _verdict_line("PID (rigid-rotor design), bladed model", rep_pid, zone),
        _verdict_line("LQG designed at rest, bladed model", rep_lq, zone),
        _verdict_line("LQG redesigned per speed, bladed model", rep_lq_s, zone), "",
        "## What the rigid-rotor model missed", "",
    ]
    if rigid_ok and not pid_ok:
        lines += [
            "The rigid-disc model accepts the PID: stable over the whole range with every axis in "
            f"zone {_worst_zone(rep_pid_rigid)}. The bladed model rejects it: "
            + "; ".join(pid_reasons) + ". The one-nodal-diameter modes of the blade rows couple "
            "with the shaft's lateral motion; near 600-800 Hz the PID's roll-off, amplifier and "
            "delay make the bearing force lag the motion (negative damping), and the blades' "
            "structural damping (1e-3) is not enough. The bladed loop, being unstable, has no "
            "sensitivity function to measure and so no ISO zone: the rigid-disc model's zone says "
            "nothing about it.", ""]
    else:
        lines += [f"PID on the rigid-disc model: {'PASS' if rigid_ok else 'FAIL'}; on the bladed "
                  f"model: {'PASS' if pid_ok else 'FAIL'}.", ""]
    lines += [
        "## PID roll-off against speed (stability map)", "",
        "Minimum closed-loop damping over speed for each roll-off frequency of the PID "
        "(everything else unchanged): " + ", ".join(
            f"{r:.0f} Hz: {z:.1e}" for r, z in zip(rolloffs, smap.min_damping.min(axis=1))) + ". "
        + (f"Stable over the whole range for roll-off {', '.join(f'{r:.0f}' for r in stable_rolloffs)} Hz."
           if stable_rolloffs else "No roll-off frequency of the sweep is stable over the whole range."),
        "", "![stability map](stability_map.png)", "",
        "## Sensitivity and margins, PID on the bladed model", "",
        "| speed [rad/s] | axis | peak abs(S) | at [Hz] | ISO zone | gain margins (lower / upper) | phase margin [deg] |",
        "| --- | --- | --- | --- | --- | --- | --- |", *_report_rows(rep_pid), "",
        "![PID, bladed model](stability_pid.png)", "",
        "![PID, rigid-disc model](stability_pid_rigid_disc.png)", "",
        "## LQG", "",
        f"Designed once at rest on the {reduced.n_states}-state bladed plant: "
        + ("stable over the range" if rep_lq.stable else "unstable at "
           + ", ".join(f"{w:.0f}" for w in rep_lq.unstable_speeds) + " rad/s (gyroscopic coupling "
           "moves the plant away from the design)")
        + f". Redesigned per speed (gain scheduling): {'stable' if rep_lq_s.stable else 'UNSTABLE'}, "
        f"minimum damping ratio {rep_lq_s.min_damping_ratio:.2e}.", "",
        "![LQG scheduled](stability_lqg.png)", "",
        "## Critical speeds (lateral, synchronous)", "",
        f"On bearings of the PID's design stiffness ({k_design:.0e} N/m per axis) in place of the "
        "AMBs:", "",
        "| speed [rad/s] | speed [rpm] | frequency [Hz] | whirl |", "| --- | --- | --- | --- |",
        *[f"| {c.speed:.1f} | {c.speed_rpm:.0f} | {c.frequency_hz:.2f} | {c.whirl or c.family} |"
          for c in crit], "", "![Campbell diagram](campbell.png)", "",
        "## Time responses", "",
        f"Unbalance 1e-5 kg m at the first stage, {top:.0f} rad/s, LQG designed at that speed: peak "
        + ", ".join(f"{k} {v * 1e6:.2f} um" for k, v in unb.peak("outputs").items() if v > 0) + ".", "",
        "![time responses](time_responses.png)", "",
        "## FMUs", "",
        "- `fmus/pump_plant.fmu`: the reduced bladed plant, native C, FMI 2.0 co-simulation, spin "
        "speed as the input `speed` [rad/s]; inputs AMB currents and the unbalance force, outputs "
        "the sensor readings.",
        "- `fmus/pump_pid.fmu`: the PID's control law, discrete at 20 kHz, native C, FMI 2.0 "
        "(its analog amplifier and sensor low-pass are not in it).",
        "- `fmus/pump_plant_pythonfmu.fmu`: the same plant built with pythonfmu (the host process "
        "needs a Python with numpy).", "",
        *([] if compiled else ["No C compiler was found: the native FMUs hold their sources only "
                               "(`fmpy compile` builds them where a compiler exists); the "
                               "co-simulation below uses the pythonfmu FMUs.", ""]),
        f"Co-simulated ({'native' if compiled else 'pythonfmu'} FMUs) with fmpy (step {DT:g} s, "
        "10 N step force at rest): the result equals the "
        f"library's sampled-data simulation of the same loop to {cosim_error:.1e} relative "
        "(the master's exchange delays the controller output by one step, modelled in the "
        "reference).", "", "![co-simulation](cosimulation.png)", "",
        f"Run time: {clock.total:.1f} s.", ""]
    files.append("report.md")
    summary["elapsed_s"] = round(clock.total, 2)
    summary["files"] = files + ["summary.json"]
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float))
    (out / "report.md").write_text("\n".join(lines))
    (out / INCOMPLETE).unlink()
    return summary


def _delayed(ctrl, control):
    """The discrete controller as the Jacobi master of :func:`fmu.cosimulate` runs it.

    Its feedthrough sees the measurement of the previous step:
    ``z = (x_c, y[k-1])``, ``u[k] = C_c x_c[k] + D_c y[k-1]`` (see the Notes of
    :func:`fmu.cosimulate`).
    """
    Ac, Bc, Cc, Dc = (np.asarray(m, float) for m in (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
    n, p = Ac.shape[0], Bc.shape[1]
    A = np.block([[Ac, np.zeros((n, p))], [np.zeros((p, n + p))]])
    B = np.vstack([Bc, np.eye(p)])
    C = np.hstack([Cc, Dc])
    return control.ss(A, B, C, np.zeros_like(Dc), ctrl.dt, inputs=ctrl.input_labels,
                      outputs=ctrl.output_labels, name=ctrl.name)
