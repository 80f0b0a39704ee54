"""The worked examples in docs/ run as written (each file's blocks in one namespace) and print
what the page shows where it shows an output block (tests/doc_blocks.py)."""

from pathlib import Path

import pytest

from doc_blocks import run_file

DOCS = Path(__file__).resolve().parents[1] / "docs"


@pytest.mark.parametrize("name", ["controllers.md", "simulation.md",
                                  pytest.param("fmu.md", marks=pytest.mark.fmu)])
def test_docs_python_blocks_run(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run_file(DOCS / name)
