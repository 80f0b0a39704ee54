"""What a rotor file reads into: :class:`RotorFile`, and the error it raises."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..materials import STEEL
from ..rotor import Rotor

SCHEMA_VERSION = 1
"""Version of the rotor-file format this package reads and writes."""

BUILTIN_MATERIALS = {"steel": STEEL}
"""Materials a file may refer to without defining them."""

ISO_ZONES = ("A", "B", "C", "D")
"""ISO 14839-3 sensitivity zones, best first."""


class RotorFileError(ValueError):
    """A rotor file (or document) that cannot be read; the message says where."""


@dataclass(frozen=True, eq=False)
class RotorFile:
    """A rotor with the analysis settings of its file.

    Attributes
    ----------
    rotor : Rotor
    speeds : ndarray or None
        Spin speeds of the analyses [rad/s] (``[speeds]``).
    reduction : dict
        Keyword arguments of :func:`rotormodel.reduce` (``[reduction]``).
    controller : dict
        ``{"type": "pid" | "lq", ...}``: keyword arguments of
        ``controllers.pid`` (or tuning targets of ``controllers.tune_pid``)
        or of ``controllers.lq`` (``[controller]``); built by ``controllers.settings.design``.
    check : dict
        Acceptance criteria, e.g. ``{"zone": "B"}`` (ISO 14839-3).
    uncertainty : dict
        Uncertain parameters of ``controllers.robust`` (``[uncertainty]``,
        registered by ``controllers``).
    source : Path or None
        The file read (None for a document built in memory).
    name, description : str or None
    header : str or None
        The comment lines at the top of the file, without their ``#``.
    materials : dict of str to Material
        The materials by the names the file uses (kept so that saving
        again writes the same names).
    """

    rotor: Rotor
    speeds: np.ndarray | None = None
    reduction: dict = field(default_factory=dict)
    controller: dict = field(default_factory=dict)
    check: dict = field(default_factory=dict)
    uncertainty: dict = field(default_factory=dict)
    source: Path | None = None
    name: str | None = None
    description: str | None = None
    header: str | None = None
    materials: dict = field(default_factory=dict)
