"""``rotormodel demo`` end to end on its quick setting, and ``export-fmu``: exit codes, files
written, nothing overwritten unasked.

The commands run through ``rotormodel.cli.main`` in this process (tests/cli_run.py); the
checkout runs below, which must not see the installed entry points, are subprocesses.
"""

import json
import subprocess
import sys

import numpy as np
import pytest

from cli_run import in_process

pytestmark = pytest.mark.fmu


def run(*args):
    return in_process(list(args))


@pytest.fixture(scope="module")
def quick_demo(tmp_path_factory):
    """One quick demo run (the CLI, --json) shared by the tests that read what it wrote."""
    out = tmp_path_factory.mktemp("demo") / "demo"
    r = run("demo", "--out", str(out), "--quick", "--json")
    assert r.returncode == 0, r.stderr
    return out, json.loads(r.stdout)


def test_demo_quick_writes_everything_and_never_overwrites(quick_demo):
    out, summary = quick_demo
    for name in ("report.md", "summary.json", "campbell.png", "stability_pid.png",
                 "stability_pid_rigid_disc.png", "stability_map.png", "stability_lqg.png",
                 "time_responses.png", "cosimulation.png", "fmus/pump_plant.fmu",
                 "fmus/pump_pid.fmu", "fmus/pump_plant_pythonfmu.fmu", "unbalance.png", "notch.png",
                 "robust_pid.png", "robust_lqg.png"):
        assert (out / name).stat().st_size > 500, name
    assert json.loads((out / "summary.json").read_text()) == summary
    # the daily checks: the unbalance response graded per bearing against its clearance
    # (zone from the peak over c_min with the ISO 14839-2 limits 0.3/0.4/0.5, recomputed
    # here), and the notch experiment's plain PID is the PID the bladed check rejects
    unb = summary["unbalance_iso_14839_2"]
    for b in unb["bearings"]:
        if b["c_min_um"] is not None:
            r = b["peak_sensor_um"] / b["c_min_um"]
            assert b["zone"] == ("A" if r < 0.3 else "B" if r < 0.4 else "C" if r < 0.5 else "D")
    notch = summary["notch_experiment"]
    assert notch["without"]["passed"] == summary["pid"]["bladed_model"]["passed"]
    assert notch["without"]["min_damping_ratio"] == pytest.approx(
        summary["pid"]["bladed_model"]["min_damping_ratio"], rel=1e-9)
    # the verdicts come from the model (tests/test_cli.py checks the same PID through
    # `rotormodel check`): the rigid-disc model accepts the PID, the bladed model does not
    assert summary["pid"]["rigid_disc_model"]["passed"] is True
    assert summary["pid"]["bladed_model"]["passed"] is False
    assert any("ND" in lbl for lbl in summary["pid"]["bladed_model"]["least_damped"])
    # co-simulation of the two native FMUs equals the library's sampled-data loop
    assert summary["cosimulation_relative_difference"] < 1e-9
    report = (out / "report.md").read_text()
    assert "What the rigid-rotor model missed" in report
    before = report
    r = run("demo", "--out", str(out), "--quick")
    assert r.returncode == 2 and "--force" in r.stderr
    assert (out / "report.md").read_text() == before


def _rightmost(loop):
    """Largest real part of a closed loop's eigenvalues [1/s] and its frequency [Hz] (numpy)."""
    lam = np.linalg.eigvals(np.asarray(loop.A, float))
    k = int(np.argmax(lam.real))
    return lam[k].real, abs(lam[k].imag) / (2 * np.pi)


def test_demo_time_responses_state_their_loops_growth(quick_demo):
    # Oracle: the closed loop of the rotor file's PID on the reduced bladed plant at the top
    # speed, built here with controllers.close_loop and its eigenvalues taken by numpy; the
    # growth rate is the largest real part (an unstable loop's amplitude goes as exp(sigma t)).
    import controllers as ct
    from rotormodel.cases import load_case, reduce_case

    out, summary = quick_demo
    runs = {t["key"]: t for t in summary["time_responses"]}
    assert set(runs) == {"unbalance_lqg", "unbalance_pid"}
    case = load_case(example="turbomolecular-pump")
    reduced = reduce_case(case)
    pid = ct.design(reduced, case.controller, rotor=case.rotor, name="pid")
    top = summary["speeds"][-1]
    sigma, f = _rightmost(ct.close_loop(reduced.state_space(top), pid))
    run_pid = runs["unbalance_pid"]
    assert run_pid["speed"] == top and run_pid["stable"] is False
    # eigenvalues of the same 200-state matrix by two LAPACK calls: 1e-6 relative
    assert run_pid["growth_rate"] == pytest.approx(sigma, rel=1e-6)
    assert run_pid["frequency_hz"] == pytest.approx(f, rel=1e-6)
    assert run_pid["doubling_time_s"] == pytest.approx(np.log(2) / sigma, rel=1e-6)
    # shown long enough for the growth to show: several doubling times, not 10 ms
    assert run_pid["t_end"] >= 5 * run_pid["doubling_time_s"]
    # the LQG designed at the top speed is stable there: a negative growth rate, no doubling
    run_lqg = runs["unbalance_lqg"]
    assert run_lqg["stable"] is True and run_lqg["growth_rate"] < 0
    assert run_lqg["doubling_time_s"] is None
    assert summary["unbalance_response_peak_um"] == run_lqg["peak_um"]
    # the co-simulated loop (discrete PID on the bladed plant at rest) is unstable, and says so
    cos = summary["cosimulation"]
    assert cos["stable"] is False and cos["growth_rate"] > 0
    assert cos["doubling_time_s"] == pytest.approx(np.log(2) / cos["growth_rate"], rel=1e-12)


def _table_rows(report: str, header_start: str) -> list[list[str]]:
    lines = report.splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith(header_start))
    rows = []
    for line in lines[k + 2:]:
        if not line.startswith("|"):
            break
        rows.append([c.strip() for c in line.strip("|").split("|")])
    return rows


def test_demo_report_numbers_are_the_summary_data(quick_demo):
    out, summary = quick_demo
    report = (out / "report.md").read_text()
    # the time-response table: stable flag, growth rate, doubling time as the summary holds them
    rows = {r[0]: r for r in _table_rows(report, "| run | controller |")}
    for t in summary["time_responses"]:
        r = rows[t["key"]]
        assert r[3] == ("yes" if t["stable"] else "NO")
        assert r[4] == f"{t['growth_rate']:.3g}"
        assert r[5] == ("-" if t["stable"] else f"{t['doubling_time_s']:.3g}")
        assert r[6] == f"{t['t_end']:.3g}"
    # the unstable modes of the bladed loop, and the band the text names, from the same data
    modes = summary["pid"]["bladed_model"]["unstable_modes"]
    assert modes and all(m["growth_rate"] > 0 for m in modes)
    got = _table_rows(report, "| speed [rad/s] | mode |")
    assert [(r[0], r[2], r[3]) for r in got] == [
        (f"{m['speed']:.0f}", f"{m['frequency_hz']:.1f}", f"{m['growth_rate']:.3g}") for m in modes]
    lo = min(m["frequency_hz"] for m in modes)
    hi = max(m["frequency_hz"] for m in modes)
    assert f"They lie between {lo:.0f} and {hi:.0f} Hz." in report
    assert "600-800 Hz" not in report
    # verdict table: minimum damping ratios
    verdicts = {r[0]: r for r in _table_rows(report, "| controller / model |")}
    assert verdicts["PID (rigid-rotor design), bladed model"][3] == \
        f"{summary['pid']['bladed_model']['min_damping_ratio']:.2e}"
    assert verdicts["LQG redesigned per speed, bladed model"][3] == \
        f"{summary['lqg_scheduled']['min_damping_ratio']:.2e}"
    # the co-simulation paragraph names its loop unstable with the growth rate
    cos = summary["cosimulation"]
    assert f"grows at {cos['growth_rate']:.3g} 1/s" in report
    assert f"to {cos['relative_difference']:.1e} relative" in report
    # sensitivity rows are named by bearing and axis, not by the current input
    sens = _table_rows(report, "| speed [rad/s] | bearing axis |")
    assert {r[1] for r in sens} == {"amb_a x", "amb_a y", "amb_b x", "amb_b y", "amb_z z"}


def test_demo_robust_section_is_written_from_its_data(quick_demo):
    out, summary = quick_demo
    report = (out / "report.md").read_text()
    rob = summary["robust"]
    assert (out / "robust_pid.png").stat().st_size > 500 and (out / "robust_lqg.png").stat().st_size > 500
    section = report.split("## Robust stability under uncertainty", 1)[1].split("\n## ", 1)[0]
    # the parameter table lists the study's box
    rows = _table_rows(report, "| parameter | low | high | distribution |")
    assert [r[0] for r in rows] == [p["name"] for p in rob["parameters"]]
    for key, nominal_stable in (("pid", summary["pid"]["bladed_model"]["stable"]),
                                ("lqg_scheduled", summary["lqg_scheduled"]["stable"])):
        c = rob[key]
        # the probability is the share of unstable samples; the interval holds it
        assert c["probability_unstable"] == c["n_unstable"] / c["n_samples"]
        lo, hi = c["interval"]
        assert lo <= c["probability_unstable"] <= hi
        assert (f"unstable in {c['n_unstable']} of {c['n_samples']} samples, "
                f"P = {c['probability_unstable']:.2f}") in section
        assert f"damping ratio {c['worst']['damping_ratio']:.2e} at {c['worst']['speed']:.0f} rad/s" in section
        # the worst case is no better than the least damping of the samples
        assert c["worst"]["damping_ratio"] <= c["least_damping_min"] + 1e-12
    # the robustness sentence appears only where the data say a stable nominal loop has
    # unstable samples
    expected = sum(1 for key, st in (("pid", summary["pid"]["bladed_model"]["stable"]),
                                     ("lqg_scheduled", summary["lqg_scheduled"]["stable"]))
                   if st and rob[key]["n_unstable"])
    assert section.count("nominal stability is not robustness") == expected
    # the quick run says that it is a small study, and how the sample's figure was taken
    assert summary["quick"] and "Quick run: a small study" in section
    assert section.count("grid speeds only") == sum(not rob[k]["converged"] for k in ("pid", "lqg_scheduled"))


def test_export_fmu_writes_validated_fmus(tmp_path):
    from fmpy.validation import validate_fmu

    out = tmp_path / "fmus"
    r = run("export-fmu", "--example", "staggered", "--out", str(out), "--json")
    assert r.returncode == 0, r.stderr
    files = json.loads(r.stdout)["files"]
    assert len(files) == 2
    for f in files:
        assert validate_fmu(f) == [], f
    r = run("export-fmu", "--example", "staggered", "--out", str(out))
    assert r.returncode == 2 and "overwrite" in r.stderr


@pytest.mark.slow      # a second whole demo run (35 s); the quick demo test above stays default
def test_demo_without_a_c_compiler_falls_back_to_pythonfmu(tmp_path, monkeypatch):
    # no compiler: the native FMUs are source-only and the co-simulation runs the pythonfmu
    # FMUs instead; the result still equals the library's sampled-data loop
    import fmu.native as native
    from fmu.demo import run_demo

    monkeypatch.setattr(native, "_find_compiler", lambda: None)
    summary = run_demo(tmp_path / "demo", progress=False, quick=True)
    assert summary["native_fmus_compiled"] is False
    assert "fmus/pump_pid_pythonfmu.fmu" in summary["fmus"]
    assert summary["cosimulation_relative_difference"] < 1e-9
    assert "No C compiler was found" in (tmp_path / "demo" / "report.md").read_text()


def test_export_fmu_without_a_controller_is_a_clear_error(tmp_path):
    out = tmp_path / "fmus"
    r = run("export-fmu", "--example", "two-disc", "--what", "controller", "--out", str(out))
    assert r.returncode == 2 and "no [controller] table" in r.stderr
    assert not out.exists()          # checked before anything is written


# --- the command line from a checkout: no installed entry points ---------------------------

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]

# run rotormodel.cli as a checkout run sees it: the packages on PYTHONPATH and no entry
# point of the group rotormodel.commands (what an uninstalled checkout has); BLOCK names a
# package made unimportable. One interpreter runs the command lines ARGVS in turn (a new
# interpreter costs 3 s of imports) and prints [exit status, stdout, stderr] of each as a
# JSON line; an exception escaping main ends the interpreter with its traceback.
_CHECKOUT = """
import contextlib, importlib.metadata as md, io, json, sys
md.entry_points = lambda **kw: []
block = {block!r}
class Block:
    def find_spec(self, name, path=None, target=None):
        if block and (name == block or name.startswith(block + ".")):
            raise ImportError(f"No module named {{name!r}}")
sys.meta_path.insert(0, Block())
from rotormodel.cli import main
for argv in {argvs!r}:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:
            code = exc.code
    print(json.dumps([code, out.getvalue(), err.getvalue()]))
"""


def checkout_runs(*argvs, block=""):
    """The results (exit status, stdout, stderr) of the command lines, in one checkout run."""
    import os

    from cli_run import CliResult

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, "-c", _CHECKOUT.format(block=block, argvs=list(argvs))],
                       capture_output=True, text=True, env=env, cwd=ROOT)
    assert p.returncode == 0 and not p.stderr, p.stderr
    runs = [CliResult(*json.loads(line)) for line in p.stdout.splitlines()]
    assert len(runs) == len(argvs), p.stdout
    return runs


def test_checkout_run_finds_every_subcommand():
    demo, top = checkout_runs(["demo", "--help"], ["--help"])
    assert demo.returncode == 0, demo.stderr
    assert demo.stdout.startswith("usage: rotormodel demo")
    for command in ("modes", "campbell", "plant", "check", "simulate", "export-fmu", "demo"):
        assert command in top.stdout, command


def test_checkout_run_without_a_package_says_so_in_one_line():
    r, modes = checkout_runs(["demo", "--help"], ["modes", "--help"], block="fmu")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    assert "'fmu'" in lines[0] and "install" in lines[0]
    # the model's own subcommands still work
    assert modes.returncode == 0 and modes.stdout.startswith("usage: rotormodel modes")


def test_fallback_command_modules_are_the_entry_points():
    # the fallback list of rotormodel.cli and pyproject.toml's entry points name the same modules
    try:
        import tomllib
    except ModuleNotFoundError:          # Python 3.10
        import tomli as tomllib
    from rotormodel.cli import COMMAND_PACKAGES

    eps = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["entry-points"][
        "rotormodel.commands"]
    assert {k: f"{mod}:register" for k, (mod, _) in COMMAND_PACKAGES.items()} == eps


def test_rotormodel_imports_no_downstream_package_at_module_level():
    code = ("import sys, rotormodel, rotormodel.cli; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('controllers', 'fmu')))")
    import os

    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "[]"


# --- the steps' helpers and the renderer on data built here (fast) --------------------------

def _one_axis_loop(c_damp):
    """m x'' + c x' = k_s x + k_i i, i = -kp x: closed form s = -c/2m +- j sqrt(k/m - (c/2m)^2)."""
    import control

    m, k_s, k_i, kp = 2.0, 1.0e5, 50.0, 4.0e3        # k = k_i kp - k_s = 1e5 N/m
    from rotormodel.signals import Signal, attach

    pairs = [Signal("amb_a", "i_x"), Signal("unbalance", "f_x"), Signal("amb_a", "x")]
    plant = attach(control.ss([[0.0, 1.0], [k_s / m, -c_damp / m]],
                              [[0.0, 0.0], [k_i / m, 1.0 / m]], [[1.0, 0.0]], [[0.0, 0.0]],
                              inputs=["amb_a_i_x", "unbalance_f_x"], outputs=["amb_a_x"],
                              name="plant"), pairs)
    ctrl = attach(control.ss([], [], [], [[-kp]], inputs=["amb_a_x"], outputs=["amb_a_i_x"],
                             name="pid"), pairs)
    k = k_i * kp - k_s
    sigma = -c_damp / (2 * m)
    return plant, ctrl, sigma, np.sqrt(k / m - sigma**2) / (2 * np.pi)


@pytest.mark.parametrize("c_damp", [-40.0, 40.0])
def test_loop_growth_is_the_rightmost_eigenvalue(c_damp):
    from fmu.demo.steps import loop_growth

    plant, ctrl, sigma, f = _one_axis_loop(c_damp)
    g = loop_growth(plant, ctrl, 123.0)
    # closed form of the 1-DOF loop: 1e-9 relative (a 2x2 eigenvalue problem)
    assert g.growth_rate == pytest.approx(sigma, rel=1e-9)
    assert g.frequency_hz == pytest.approx(f, rel=1e-9)
    assert g.speed == 123.0 and g.stable is (sigma < 0)
    if sigma > 0:
        assert g.doubling_time_s == pytest.approx(np.log(2) / sigma, rel=1e-12)
        assert g.decay_time_s is None
    else:
        assert g.doubling_time_s is None
        assert g.decay_time_s == pytest.approx(np.log(2) / -sigma, rel=1e-12)


def _results(*, rigid_passes=True, lead=-60.0, cosim_growth=0.5):
    from fmu.demo.data import (Campbell, ControllerPhase, Cosimulation, CriticalSpeed, DemoResults,
                               FmuExport, LoopGrowth, LqgCheck, PidCheck, RolloffSweep,
                               SensitivityRow, Setup, TimeRun, UnstableMode, Verdict)

    def verdict(title, passed, modes=()):
        return Verdict(title, passed, passed, 1e-3 if passed else -2e-3, 400.0, "row1 (1 ND)",
                       "A" if passed else "unstable", () if passed else ("unstable over 0-800",),
                       () if passed else (0.0, 800.0), ("m",) * 2, {"amb_a_i_x": "A" if passed else None},
                       modes)

    modes = (UnstableMode(0.0, "row2 (1 ND)", 512.25, 1.5), UnstableMode(800.0, "row1 (1 ND)", 733.0, 7.0))
    rows = (SensitivityRow(0.0, "amb_a", "x", True, 2.5, 120.0, "A", 0.3, 3.0, 35.0),)
    grow = LoopGrowth(800.0, 7.0, 733.0, False)
    decay = LoopGrowth(800.0, -3.0, 90.0, True)
    return DemoResults(
        Setup("r", "a test rotor", 10, 8, 6, 4, (0.0, 800.0), "B", True),
        Campbell(3e5, 5, 800.0, (CriticalSpeed(300.0, 47.7, "forward"),)),
        PidCheck(verdict("PID, rigid", rigid_passes), verdict("PID, bladed", False, modes), rows, rows,
                 (ControllerPhase(512.25, "amb_a", "x", lead), ControllerPhase(733.0, "amb_a", "x", lead))),
        RolloffSweep((300.0, 600.0), (0.0, 800.0), (-1e-3, 2e-4)),
        LqgCheck(verdict("LQG at rest", False), verdict("LQG scheduled", True), 6, (0.0, 800.0)),
        (TimeRun("unbalance_lqg", "LQG", "unbalance", 800.0, 0.01, 2e-5, decay, {"amb_a.x": 3.0},
                 unbalance=1e-5),
         TimeRun("unbalance_pid", "PID", "unbalance", 800.0, 0.99, 5e-5, grow, {"amb_a.x": 30.0},
                 unbalance=1e-5, doublings_shown=10.0)),
        FmuExport(("fmus/pump_plant.fmu",), True, "native", 5e-5),
        Cosimulation("native", 0.0, 10.0, 0.005, 5e-5,
                     LoopGrowth(0.0, cosim_growth, 700.0, cosim_growth <= 0), 1e-12),
        timing_s={"model": 0.1}, elapsed_s=1.0)


def test_report_writes_its_claims_from_the_data():
    from fmu.demo.report import render, summary

    text = render(_results())
    assert "They lie between 512 and 733 Hz." in text
    assert "Every one is a lag" in text and "-60 deg (amb_a x)" in text
    assert "| unbalance_pid | PID | 800 | NO | 7 | 0.099 | 0.99 |" in text
    assert "grows at 0.5 1/s" in text and "not show a settled response" in text
    s = summary(_results(), ["report.md"])
    assert s["time_responses"][1]["doubling_time_s"] == pytest.approx(np.log(2) / 7.0)
    assert s["cosimulation"]["stable"] is False
    # other data, other text: a lead is not called a lag, a stable co-simulation is not
    # called unstable, and a rigid-disc model that fails gets no story of what it missed
    text = render(_results(rigid_passes=False, lead=40.0, cosim_growth=-2.0))
    assert "Every one is a lag" not in text and "They lie between" not in text
    assert "PID on the rigid-disc model: FAIL; on the bladed model: FAIL." in text
    assert "not show a settled response" not in text
    text = render(_results(lead=40.0))
    assert "Every one is a lead" in text


def test_each_package_registers_the_subcommands_the_cli_lists():
    # COMMAND_PACKAGES says which subcommands each package adds (main() loads
    # only the package a command line needs); oracle: the subparsers each
    # package's register() actually adds to an empty parser.
    import argparse
    import importlib

    from rotormodel.cli import COMMAND_PACKAGES, add_case_arguments

    for name, (module, commands) in COMMAND_PACKAGES.items():
        sub = argparse.ArgumentParser().add_subparsers()
        importlib.import_module(module).register(sub, add_case_arguments)
        assert tuple(sub.choices) == commands, name


def test_core_commands_and_version_load_no_command_package():
    # `rotormodel modes ...` and `--version` need neither controllers (which
    # imports python-control, about two seconds) nor fmu: checked in a fresh
    # interpreter, whose sys.modules shows what the command line imported.
    code = ("import sys, rotormodel.cli as c\n"
            "try:\n    c.main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
            "print(sorted(m for m in ('controllers', 'fmu', 'control') if m in sys.modules))")
    for args in (["--version"], ["modes", "--example", "two-disc", "--n-modes", "2"]):
        r = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, cwd=ROOT)
        assert r.returncode == 0, r.stderr
        assert r.stdout.strip().splitlines()[-1] == "[]", (args, r.stdout)
    r = subprocess.run([sys.executable, "-c", code, "check", "--help"], capture_output=True, text=True, cwd=ROOT)
    assert "'controllers'" in r.stdout.strip().splitlines()[-1] and "'fmu'" not in r.stdout
