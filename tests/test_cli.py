"""The command line as a subprocess: exit codes, JSON output, files written."""

import json
import subprocess
import sys



def run(*args):
    return subprocess.run([sys.executable, "-m", "rotormodel.cli", *args], capture_output=True, text=True)


def test_modes_json():
    r = run("modes", "--speed", "1000", "--n-modes", "6", "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert len(data["modes"]) == 6
    f = [m["frequency_hz"] for m in data["modes"]]
    assert f == sorted(f) and f[0] > 0


def test_campbell_writes_png_and_refuses_to_overwrite(tmp_path):
    out = tmp_path / "c.png"
    r = run("campbell", "--n-speeds", "11", "--n-modes", "4", "--out", str(out), "--json")
    assert r.returncode == 0, r.stderr
    assert out.stat().st_size > 1000
    assert "critical_speeds" in json.loads(r.stdout)
    r = run("campbell", "--n-speeds", "11", "--out", str(out))
    assert r.returncode == 2 and "exists" in r.stderr


def test_demo_writes_report_and_never_overwrites(tmp_path):
    out = tmp_path / "demo"
    r = run("demo", "--out", str(out), "--json")
    assert r.returncode == 0, r.stderr
    summary = json.loads(r.stdout)
    for name in ("report.md", "campbell.png", "mode_shapes.png", "summary.json"):
        assert (out / name).exists()
    assert summary["critical_speeds"]
    report = (out / "report.md").read_text()
    before = report
    r = run("demo", "--out", str(out))
    assert r.returncode == 2 and "--force" in r.stderr
    assert (out / "report.md").read_text() == before


def test_bad_argument_is_a_clear_error():
    r = run("modes", "--n-modes", "0")
    assert r.returncode == 2
    assert "n_modes = 0" in r.stderr
