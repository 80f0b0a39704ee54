"""Run the Python blocks of a Markdown file and compare what they print with the text.

A documented output is a plain fenced block (no language) that follows a
```` ```python ```` block with only blank lines between them. The printed text
must match it line by line, where

- every number is compared with a relative tolerance ``rtol`` (default 1e-3:
  the README prints four to five significant digits; runs on other BLAS
  builds differ in the tenth digit) and an absolute floor ``atol`` for values
  that are round-off (default 0: none);
- ``...`` stands for any text (used where a value is round-off or a line is
  long), and runs of spaces are one separator.
"""

from __future__ import annotations

import contextlib
import io
import re

_FENCE = re.compile(r"```(\w*)\n(.*?)```\n", flags=re.S)
_NUMBER = r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?"


def blocks(text: str) -> list[tuple[str, str | None]]:
    """``(code, documented output or None)`` for each Python block of ``text``."""
    out: list[tuple[str, str | None]] = []
    fences = list(_FENCE.finditer(text))
    for i, m in enumerate(fences):
        if m.group(1) != "python":
            continue
        expected = None
        if i + 1 < len(fences):
            nxt = fences[i + 1]
            between = text[m.end():nxt.start()]
            if nxt.group(1) == "" and between.strip() == "":
                expected = nxt.group(2)
        out.append((m.group(2), expected))
    return out


def _pattern(expected: str) -> re.Pattern:
    parts = []
    for token in re.split(rf"(\.\.\.|{_NUMBER}|\s+)", expected.strip()):
        if not token:
            continue
        if token == "...":
            parts.append(r".*?")
        elif re.fullmatch(r"\s+", token):
            parts.append(r"\s+")
        elif re.fullmatch(_NUMBER, token):
            parts.append(rf"({_NUMBER}|nan|inf)")
        else:
            parts.append(re.escape(token))
    return re.compile("".join(parts), flags=re.S)


def compare(printed: str, expected: str, *, where: str, rtol: float = 1e-3, atol: float = 0.0) -> None:
    """Raise AssertionError naming ``where`` unless ``printed`` matches ``expected``."""
    m = _pattern(expected).fullmatch(printed.strip())
    if m is None:
        raise AssertionError(f"{where}: printed text does not match the documented output\n"
                             f"--- documented\n{expected.strip()}\n--- printed\n{printed.strip()}")
    shown = [float(x) for x in re.findall(_NUMBER, re.sub(r"\.\.\.", " ", expected.strip()))]
    got = [float(x) for x in m.groups()]
    for a, b in zip(got, shown):
        if not abs(a - b) <= atol + rtol * abs(b):
            raise AssertionError(f"{where}: printed {a!r} where the text shows {b!r} "
                                 f"(rtol {rtol:g}, atol {atol:g})\n--- printed\n{printed.strip()}")


def run_file(path, namespace: dict | None = None, **tolerances) -> dict:
    """Execute every Python block of the file in one namespace, checking documented outputs."""
    from pathlib import Path

    path = Path(path)
    namespace = {} if namespace is None else namespace
    found = blocks(path.read_text())
    assert found, f"{path.name}: no python blocks"
    for k, (code, expected) in enumerate(found):
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            exec(compile(code, str(path), "exec"), namespace)
        if expected is not None:
            compare(buf.getvalue(), expected, where=f"{path.name}, python block {k + 1}", **tolerances)
    return namespace
