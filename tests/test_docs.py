"""The worked examples in docs/ run as written (each file's blocks in one namespace)."""

import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"


@pytest.mark.parametrize("name", ["controllers.md", "simulation.md",
                                  pytest.param("fmu.md", marks=pytest.mark.fmu)])
def test_docs_python_blocks_run(name, tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", (DOCS / name).read_text(), flags=re.S)
    assert blocks, name
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for code in blocks:
        exec(compile(code, str(DOCS / name), "exec"), namespace)
