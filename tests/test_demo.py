"""``rotormodel demo`` end to end on its quick setting, and ``export-fmu``: subprocesses,
exit codes, files written, nothing overwritten unasked."""

import json
import subprocess
import sys

import pytest

pytestmark = pytest.mark.fmu


def run(*args):
    return subprocess.run([sys.executable, "-m", "rotormodel.cli", *args], capture_output=True,
                          text=True)


def test_demo_quick_writes_everything_and_never_overwrites(tmp_path):
    out = tmp_path / "demo"
    r = run("demo", "--out", str(out), "--quick", "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    for name in ("report.md", "summary.json", "campbell.png", "stability_pid.png",
                 "stability_pid_rigid_disc.png", "stability_map.png", "stability_lqg.png",
                 "time_responses.png", "cosimulation.png", "fmus/pump_plant.fmu",
                 "fmus/pump_pid.fmu", "fmus/pump_plant_pythonfmu.fmu"):
        assert (out / name).stat().st_size > 500, name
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
