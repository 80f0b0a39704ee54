"""Input checks shared by the parameter dataclasses.

Every check raises ``ValueError`` naming the parameter, the offending value
and what is allowed, so that a bad rotor description fails where it is made
rather than as a NaN deep inside an eigen-solver.
"""

from __future__ import annotations

import math
from typing import Any


def finite(owner: str, name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as a float, or raise if it is not a finite number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(
            f"{owner}.{name} = {value!r}: expected a finite number{_unit(unit)}"
        ) from None
    if not math.isfinite(v):
        raise ValueError(f"{owner}.{name} = {value!r}: must be finite (not NaN or inf){_unit(unit)}")
    return v


def positive(owner: str, name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as a float, or raise if it is not finite and > 0."""
    v = finite(owner, name, value, unit)
    if v <= 0.0:
        raise ValueError(f"{owner}.{name} = {value!r}: must be > 0{_unit(unit)}")
    return v


def non_negative(owner: str, name: str, value: Any, unit: str = "") -> float:
    """Return ``value`` as a float, or raise if it is not finite and >= 0."""
    v = finite(owner, name, value, unit)
    if v < 0.0:
        raise ValueError(f"{owner}.{name} = {value!r}: must be >= 0{_unit(unit)}")
    return v


def node_index(owner: str, value: Any, n_nodes: int | None = None) -> int:
    """Return a shaft node index, or raise if it is not an int in range."""
    if isinstance(value, bool) or not isinstance(value, (int,)) and not (
        hasattr(value, "__index__")
    ):
        raise ValueError(f"{owner}.node = {value!r}: expected an integer shaft node index")
    v = int(value)
    if v < 0 or (n_nodes is not None and v >= n_nodes):
        allowed = f"0..{n_nodes - 1}" if n_nodes is not None else ">= 0"
        raise ValueError(f"{owner}.node = {value!r}: outside the shaft, allowed {allowed}")
    return v


def _unit(unit: str) -> str:
    return f" [{unit}]" if unit else ""
