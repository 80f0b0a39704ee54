"""The README's Python examples run as written (they share one namespace, in order) and
print what the README shows (documented output blocks; numbers to 1e-3 relative, see
tests/doc_blocks.py)."""

from pathlib import Path

from doc_blocks import blocks, compare, run_file

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_blocks_run_and_print_what_the_readme_shows(tmp_path, monkeypatch):
    assert sum(exp is not None for _, exp in blocks(README.read_text())) >= 6
    monkeypatch.chdir(tmp_path)       # the examples write campbell.png
    namespace = run_file(README)
    assert (tmp_path / "campbell.png").exists()
    assert namespace["plant"].nstates > 0


def test_documented_output_comparison_can_fail():
    # the comparison itself: a number off by more than the tolerance, or other text, fails
    compare("mode 1 at 44.0165 Hz", "mode 1 at 44.0165 Hz", where="t")
    compare("error 2.8e-11 then 1.0e-03", "error ... then 1.0e-03", where="t")
    for printed in ("mode 1 at 44.1 Hz", "mode 1 at 44.0165 kHz", "mode 2 at 44.0165 Hz"):
        try:
            compare(printed, "mode 1 at 44.0165 Hz", where="t")
        except AssertionError:
            continue
        raise AssertionError(f"{printed!r} passed")
