"""Rotor files: a TOML description of a rotor and of the analyses run on it.

The format (``docs/file_format.md``, ``schema_version = 1``) mirrors the
public API: one table or array of tables per field of :class:`~rotormodel.Rotor`
(``[[shaft]]``, ``[[discs]]``, ``[[blade_rows]]``, ``[[bearings]]``,
``[[constraints]]``, ``[[magnetic_bearings]]``, ``[[force_inputs]]``,
``[[outputs]]``, ``[rotating_damping]``) whose keys are the field names of
the parameter dataclasses, SI units throughout. Materials are defined once
(``[materials.<name>]``) and referred to by name; ``steel``
(:data:`rotormodel.STEEL`) needs no definition. Analysis settings that are
not part of the rotor (``[speeds]``, ``[reduction]``, ``[controller]``,
``[check]``) are returned beside it as plain, validated values.

Floats are written with ``repr`` (shortest exact decimal), so that
save -> load -> save gives the same text and the same assembled matrices.

Errors name the file, the table, the entry (counted from 1) and the key::

    rotor.toml: [[blade_rows]] #2: stagger = "30deg": expected a number in radians, ...

Every value is checked once, when the file is read, against one schema
table per TOML table (kind, unit, required, allowed range: ``_Key``); the
limits :data:`MAX_DOFS` (model size, estimated before anything is built) and
:data:`MAX_SPEEDS` bound what a file may ask for. ``docs/file_format.md``
("Faults") lists the ranges.

``rotormodel`` does not depend on ``controllers``: controller settings are
checked against fixed tables of names (kept equal to the signatures of
``controllers.pid`` / ``controllers.lq`` by a test); ``controllers.settings``
checks settings given in Python through the same tables
(:func:`check_settings`) and builds the controller. The shipped files in ``rotormodel/data`` are written by
``tools/make_rotor_files.py``.
"""

from __future__ import annotations

import dataclasses
import difflib
import importlib.resources
import math
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, NamedTuple

import numpy as np

from .elements.blade_row import BladeRow, BladeSegment
from .elements.disc import Disc
from .elements.magnetic_bearing import DisplacementOutput, ForceInput, MagneticBearing
from .elements.rigid_disc import RigidDisc
from .elements.shaft import ShaftElement
from .elements.supports import Bearing, Constraint, RotatingDamping
from .materials import STEEL, Material
from .rotor import Rotor

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - pyproject installs tomli there
    import tomli as tomllib

__all__ = ["MAX_DOFS", "MAX_SPEEDS", "SCHEMA_VERSION", "RotorFile", "RotorFileError",
           "check_settings", "estimate_dofs", "example_file", "list_example_files",
           "load_rotor_file", "rotor_from_dict", "rotor_to_dict", "save_rotor_file"]

SCHEMA_VERSION = 1
"""Version of the rotor-file format this module reads and writes."""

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
    source: Path | None = None
    name: str | None = None
    description: str | None = None
    header: str | None = None
    materials: dict = field(default_factory=dict)


# ---------------------------------------------------------------------------
# limits: what a file may ask for before anything is built

MAX_DOFS = 5000
"""Largest model a rotor file may describe, in degrees of freedom (the estimate
of :func:`estimate_dofs`). Measured: a 7,000-DOF blade row takes 20 s to
assemble and its modes no longer converge; a 70,000-DOF one ran out of memory
after 44 s. The shipped rotors have 140 to 470 DOFs."""

MAX_SPEEDS = 10_000
"""Most spin speeds a file or a command may ask for (every speed is an eigen-solve
or more; 10,000 speeds of the shipped pump take hours)."""

MAX_SPEED = 1e5
"""Largest spin speed magnitude [rad/s] a file may give (about 955,000 rpm; the
fastest rotors built spin near 1e4 rad/s)."""

MAX_CUTOFF_HZ = 1e5
"""Largest reduction cutoff [Hz]: ten times beyond any AMB loop bandwidth (a
cutoff above the model's highest mode asks for every mode and fails)."""

MAX_LENGTH = 1e3
"""Largest length a file may give [m] (lengths, diameters, radii, thicknesses)."""

MAX_MODULUS = 1e13
"""Largest Young's or shear modulus [Pa] (diamond: 1.2e12 Pa)."""

MAX_DENSITY = 1e5
"""Largest density [kg/m^3] (osmium, the densest element: 22,590 kg/m^3)."""

MAX_FILE_BYTES = 10_000_000
"""Largest rotor file read [bytes] (the shipped files are under 10 kB)."""


# ---------------------------------------------------------------------------
# schema: key -> kind, unit, required and the allowed range. One table per
# TOML table; the reader checks every value against it once, when the file is
# loaded (controllers.settings.check_settings reads settings through it too).


class _Key(NamedTuple):
    kind: str
    unit: str = ""
    required: bool = False
    gt: float | None = None     # allowed range: gt < v, ge <= v, v < lt, v <= le
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    why: str = ""               # said with an out-of-range value

    @property
    def bounded(self) -> bool:
        return any(b is not None for b in (self.gt, self.ge, self.lt, self.le))


def _req(kind: str, unit: str = "", **bounds) -> _Key:
    return _Key(kind, unit, True, **bounds)


def _opt(kind: str, unit: str = "", **bounds) -> _Key:
    return _Key(kind, unit, False, **bounds)


def _range_words(key: str, spec: _Key) -> str:
    """``0 < cutoff_hz <= 100000`` or ``kp >= 0``, for the error messages and the docs."""
    lo = f"{spec.gt:g} < " if spec.gt is not None else f"{spec.ge:g} <= " if spec.ge is not None else ""
    hi = f" < {spec.lt:g}" if spec.lt is not None else f" <= {spec.le:g}" if spec.le is not None else ""
    if lo and not hi:   # one-sided: the key first
        return f"{key} {'>' if spec.gt is not None else '>='} {lo.split()[0]}"
    return f"{lo}{key}{hi}"


def _in_range(v: float, spec: _Key) -> bool:
    return not ((spec.gt is not None and not v > spec.gt) or (spec.ge is not None and not v >= spec.ge)
                or (spec.lt is not None and not v < spec.lt) or (spec.le is not None and not v <= spec.le))


_LEN = dict(le=MAX_LENGTH, why="lengths are metres")
_COUNT = dict(ge=1)
_SPEED = dict(ge=-MAX_SPEED, le=MAX_SPEED, why="spin speeds are rad/s")
_POS = dict(gt=0.0)
_NONNEG = dict(ge=0.0)
_RATIO = dict(ge=0.0, lt=1.0)

MATERIAL_KEYS = {"E": _req("float", "Pa", le=MAX_MODULUS), "rho": _req("float", "kg/m^3", le=MAX_DENSITY),
                 "nu": _opt("float"), "G": _opt("float", "Pa", le=MAX_MODULUS)}
SHAFT_KEYS = {"length": _req("float", "m", **_LEN), "outer_diameter": _req("float", "m", **_LEN),
              "inner_diameter": _opt("float", "m", **_LEN), "material": _req("material"),
              "n_elements": _opt("int", **_COUNT)}
RIGID_DISC_KEYS = {"type": _req("str"), "node": _req("node"), "mass": _req("float", "kg"),
                   "polar_inertia": _req("float", "kg m^2"),
                   "transverse_inertia": _req("float", "kg m^2")}
DISC_KEYS = {"type": _req("str"), "node": _req("node"), "inner_radius": _req("float", "m", **_LEN),
             "outer_radius": _req("float", "m", **_LEN), "thickness": _req("profile", "m", **_LEN),
             "material": _req("material"), "n_elements": _req("int", **_COUNT), "name": _opt("str")}
BLADE_ROW_KEYS = {"n_blades": _req("int"), "root_radius": _req("float", "m", **_LEN),
                  "tip_radius": _opt("float", "m", **_LEN), "area": _opt("profile", "m^2"),
                  "i2": _opt("profile", "m^4"), "i3": _opt("profile", "m^4"),
                  "stagger": _opt("profile", "rad"), "material": _opt("material"),
                  "n_elements": _opt("int", **_COUNT), "node": _opt("node"), "disc": _opt("disc"),
                  "segments": _opt("tables"), "name": _opt("str")}
SEGMENT_KEYS = {"length": _req("float", "m", **_LEN), "area": _req("profile", "m^2"),
                "i2": _req("profile", "m^4"), "i3": _req("profile", "m^4"),
                "stagger": _req("profile", "rad"), "material": _req("material"),
                "n_elements": _req("int", **_COUNT)}
BEARING_KEYS = {"node": _req("node"), "kxx": _req("float", "N/m"), "kyy": _req("float", "N/m"),
                "kzz": _opt("float", "N/m"), "kxy": _opt("float", "N/m"), "kyx": _opt("float", "N/m"),
                "cxx": _opt("float", "N s/m"), "cyy": _opt("float", "N s/m"),
                "czz": _opt("float", "N s/m")}
CONSTRAINT_KEYS = {"node": _req("node"), "dofs": _req("strings")}
MAGNETIC_BEARING_KEYS = {"name": _req("str"), "node": _req("node"), "sensor_node": _opt("node"),
                         "axes": _opt("strings"), "k_i": _req("float", "N/A"),
                         "k_s": _opt("float", "N/m"),
                         # ISO 14839-2 clearance, touchdown clearance, ratings (controllers.unbalance)
                         "c_min": _opt("float", "m", **_POS, **_LEN),
                         "touchdown_clearance": _opt("float", "m", **_POS, **_LEN),
                         "i_max": _opt("float", "A", **_POS), "f_max": _opt("float", "N", **_POS)}
FORCE_INPUT_KEYS = {"name": _req("str"), "node": _req("node"), "dofs": _opt("strings")}
OUTPUT_KEYS = {"name": _req("str"), "node": _req("node"), "dofs": _opt("strings")}
ROTATING_DAMPING_KEYS = {"stiffness_coefficient": _opt("float", "s")}

SPEEDS_KEYS = {"min": _opt("float", "rad/s", **_SPEED), "max": _opt("float", "rad/s", **_SPEED),
               "n": _opt("int", ge=1, le=MAX_SPEEDS, why="every speed is an eigen-solve or more"),
               "values": _opt("floats", "rad/s", **_SPEED)}
REDUCTION_KEYS = {"method": _opt("str"),
                  "cutoff_hz": _opt("float", "Hz", gt=0.0, le=MAX_CUTOFF_HZ,
                                    why="a cutoff above the model's modes asks for all of them"),
                  "masters": _opt("masters"),
                  "reference_speed": _opt("float", "rad/s", **_SPEED), "rigid_torsion": _opt("str"),
                  "mode_range_factor": _opt("float", ge=1.0, le=10.0), "speed_correction": _opt("bool"),
                  "tol": _opt("float", gt=0.0, le=1.0),
                  "modal_damping": _opt("float", **_RATIO, why="a damping ratio"),
                  "loss_factor": _opt("float", ge=0.0, lt=2.0,
                                      why="a loss factor: each mode's damping ratio is half of it"),
                  "max_speed": _opt("float", "rad/s", gt=0.0, le=MAX_SPEED),
                  "max_modes": _opt("int", ge=1, le=MAX_DOFS)}
CHECK_KEYS = {"zone": _opt("str"), "min_damping_ratio": _opt("float", **_RATIO, why="a damping ratio"),
              # ISO 14839-2 zone the unbalance response may reach, and the unbalance
              # ([[check.unbalance]]) of `rotormodel unbalance` (controllers.unbalance)
              "unbalance_zone": _opt("str"), "unbalance": _opt("tables")}
#: Keys of a [[check.unbalance]] entry: magnitude [kg m], or mass [kg] and eccentricity [m].
UNBALANCE_KEYS = {"node": _req("node"), "magnitude": _opt("float", "kg m", ge=0.0),
                  "mass": _opt("float", "kg", ge=0.0), "eccentricity": _opt("float", "m", ge=0.0, **_LEN),
                  "phase": _opt("float", "rad")}
PID_KEYS = {"type": _req("str"), "kp": _opt("gain", "A/m", **_NONNEG),
            "ki": _opt("gain", "A/(m s)", **_NONNEG), "kd": _opt("gain", "A s/m", **_NONNEG),
            "derivative_cutoff_hz": _opt("float", "Hz", **_POS),
            "amplifier_bandwidth_hz": _opt("float", "Hz", **_POS),
            "sensor_cutoff_hz": _opt("float", "Hz", **_POS),
            "rolloff_hz": _opt("float", "Hz", **_POS), "rolloff_damping": _opt("float", **_POS),
            "delay": _opt("float", "s", **_POS, why="leave delay out for none"),
            "pade_order": _opt("int", ge=1, le=20), "dt": _opt("float", "s", **_POS),
            "delay_samples": _opt("int", ge=0, le=1000), "discretization": _opt("str"),
            "axes": _opt("strings"), "name": _opt("str"),
            # tuning targets of controllers.tune_pid, instead of kp and kd
            "stiffness": _opt("gain", "N/m", **_POS), "damping_ratio": _opt("gain", **_POS),
            "mass": _opt("mass", "kg", **_POS),
            # speed of the plant the controller is designed on (controllers.settings.design)
            "design_speed": _opt("float", "rad/s", **_SPEED),
            # one PID per group of axes ([[controller.loops]], each with its own axes);
            # the keys of [controller] are the defaults of every loop
            "loops": _opt("tables"),
            # notch filters in every loop ([[controller.notches]]: frequency_hz, depth_db,
            # width_hz; controllers.filters.Notch checks them)
            "notches": _opt("tables")}
#: Keys of a [[controller.loops]] entry.
LOOP_KEYS = {k: v for k, v in PID_KEYS.items() if k not in ("type", "loops", "design_speed", "name")}
TUNE_TARGETS = ("stiffness", "damping_ratio", "mass")
LQ_KEYS = {"type": _req("str"), "Q": _opt("matrix"), "R": _opt("matrix", "1/A^2"),
           "state_weight": _opt("float", "1/m^2", **_POS),
           "control_weight": _opt("float", "1/A^2", **_POS), "integral_action": _opt("bool"),
           "integral_weight": _opt("float", "1/(m^2 s^2)", **_POS),
           "process_noise": _opt("float", "A^2 s", **_POS),
           "measurement_noise": _opt("float", "m^2 s", **_POS),
           "dt": _opt("float", "s", **_POS), "discretization": _opt("str"), "name": _opt("str"),
           "design_speed": _opt("float", "rad/s", **_SPEED)}

ROTOR_GROUPS = ("shaft", "discs", "blade_rows", "bearings", "constraints", "magnetic_bearings",
                "force_inputs", "outputs")
TOP_KEYS = ("schema_version", "name", "description", "materials", *ROTOR_GROUPS,
            "rotating_damping", "speeds", "reduction", "controller", "check")

_DISC_TYPES = {"rigid": RigidDisc, "flexible": Disc}
_SIMPLE_GROUPS = {"bearings": (Bearing, BEARING_KEYS), "constraints": (Constraint, CONSTRAINT_KEYS),
                  "magnetic_bearings": (MagneticBearing, MAGNETIC_BEARING_KEYS),
                  "force_inputs": (ForceInput, FORCE_INPUT_KEYS),
                  "outputs": (DisplacementOutput, OUTPUT_KEYS)}


# ---------------------------------------------------------------------------
# reading


def _show(value: Any) -> str:
    """A value as it looks in TOML (strings in double quotes)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_show(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_show(v)}" for k, v in value.items()) + " }"
    return repr(value)


def _unit_words(unit: str) -> str:
    if not unit:
        return ""
    return " in radians" if unit == "rad" else f" in {unit}"


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _suggest(key: str, allowed) -> str:
    close = difflib.get_close_matches(key, list(allowed), n=1, cutoff=0.6)
    return f'; did you mean "{close[0]}"?' if close else ""


class _Reader:
    """State while reading one document: where errors point, materials, nodes, discs."""

    def __init__(self, source: str, doc: Mapping):
        self.source = source
        self.doc = doc
        self.materials: dict[str, Material] = {}
        self.used_materials: dict[str, Material] = {}
        self.n_nodes: int | None = None
        self.discs: list = []
        self.magnetic_bearings: tuple = ()

    # -- errors -------------------------------------------------------------

    def error(self, where: str | None, message: str) -> RotorFileError:
        loc = f"{self.source}: {where}: " if where else f"{self.source}: "
        return RotorFileError(loc + message)

    def key_error(self, where: str | None, key: str, value: Any, message: str) -> RotorFileError:
        return self.error(where, f"{key} = {_show(value)}: {message}")

    # -- one table ----------------------------------------------------------

    def table(self, where: str, table: Any, keys: Mapping[str, _Key], *, required=True) -> dict:
        """Check the keys of ``table`` against ``keys``; return converted values in schema order."""
        if not isinstance(table, dict):
            raise self.error(None, f"{where} = {_show(table)}: expected a table")
        for key in table:
            if key not in keys:
                raise self.error(where, f'unknown key "{key}"{_suggest(key, keys)} (allowed: '
                                 f"{', '.join(keys)})")
        out = {}
        for key, spec in keys.items():
            if key not in table:
                if spec.required and required:
                    raise self.error(where, f'missing required key "{key}"'
                                     + (f" [{spec.unit}]" if spec.unit else ""))
                continue
            out[key] = self.value(where, key, table[key], spec)
        return out

    def number(self, where: str, key: str, v: Any, spec: _Key, shown: str | None = None) -> float:
        """A finite float inside the range of ``spec`` (``shown``: the key as the message names it)."""
        shown = shown or key
        x = float(v)
        if not math.isfinite(x):
            raise self.key_error(where, shown, v, f"expected a finite number{_unit_words(spec.unit)} "
                                 "(not nan or inf)")
        if not _in_range(x, spec):
            why = f"; {spec.why}" if spec.why else ""
            raise self.key_error(where, shown, v, f"expected {_range_words(key, spec)}"
                                 + (f" [{spec.unit}]" if spec.unit else "") + why)
        return x

    def value(self, where: str, key: str, v: Any, spec: _Key) -> Any:
        kind, unit = spec.kind, spec.unit
        if kind == "any":   # a parameter of the signature the fixed table does not type
            return v
        if kind == "float":
            if not _is_number(v):
                raise self.key_error(where, key, v, f"expected a number{_unit_words(unit)}")
            return self.number(where, key, v, spec)
        if kind in ("int", "node"):
            if not _is_int(v):
                what = "an integer shaft node index" if kind == "node" else "an integer"
                raise self.key_error(where, key, v, f"expected {what}")
            if kind == "node" and self.n_nodes is not None and not 0 <= v < self.n_nodes:
                raise self.key_error(where, key, v, f"the shaft has nodes 0..{self.n_nodes - 1}")
            if kind == "int" and not _in_range(v, spec):
                why = f"; {spec.why}" if spec.why else ""
                raise self.key_error(where, key, v, f"expected an integer {_range_words(key, spec)}"
                                     + why)
            return v
        if kind == "str":
            if not isinstance(v, str):
                raise self.key_error(where, key, v, "expected a string")
            return v
        if kind == "bool":
            if not isinstance(v, bool):
                raise self.key_error(where, key, v, "expected true or false")
            return v
        if kind == "profile":
            if _is_number(v):
                return self.number(where, key, v, spec)
            if isinstance(v, list) and len(v) == 2 and all(_is_number(x) for x in v):
                return tuple(self.number(where, key, x, spec, shown=f"{key}[{i}]")
                             for i, x in enumerate(v))
            raise self.key_error(where, key, v, f"expected a number{_unit_words(unit)}, or a "
                                 "[root, tip] array of two")
        if kind == "floats":
            if not isinstance(v, list) or not all(_is_number(x) for x in v):
                raise self.key_error(where, key, v, f"expected an array of numbers{_unit_words(unit)}")
            if len(v) > MAX_SPEEDS:
                raise self.error(where, f"{key}: {len(v)} values, more than the limit of "
                                 f"{MAX_SPEEDS:,} (rotormodel.rotorfile.MAX_SPEEDS)")
            return [self.number(where, key, x, spec, shown=f"{key}[{i}]") for i, x in enumerate(v)]
        if kind == "strings":
            if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
                raise self.key_error(where, key, v, 'expected an array of strings, e.g. ["x", "y"]')
            return tuple(v)
        if kind == "masters":
            if v == "auto":
                return v
            if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
                raise self.key_error(where, key, v, 'expected "auto" or an array of DOF labels ("x_3")')
            return list(v)
        if kind == "material":
            if not isinstance(v, str):
                raise self.key_error(where, key, v, "expected the name of a material (a string)")
            known = {**BUILTIN_MATERIALS, **self.materials}
            if v not in known:
                raise self.key_error(where, key, v, f'no material "{v}" in [materials] (defined: '
                                     f"{', '.join(known)}){_suggest(v, known)}")
            self.used_materials.setdefault(v, known[v])
            return known[v]
        if kind == "disc":
            return self.disc_ref(where, key, v)
        if kind == "tables":
            if not isinstance(v, list) or not all(isinstance(x, dict) for x in v) or not v:
                raise self.key_error(where, key, v, f"expected an array of tables [[...{key}]]")
            return v
        if kind == "mass" and v == "auto":
            return v
        if kind in ("gain", "mass"):
            if _is_number(v):
                return self.number(where, key, v, spec)
            if isinstance(v, dict) and all(_is_number(x) for x in v.values()):
                for k in v:
                    self.amb_key(where, f"{key}.{k}", k)
                return {k: self.number(where, key, x, spec, shown=f"{key}.{k}") for k, x in v.items()}
            raise self.key_error(where, key, v, f"expected a number{_unit_words(unit)}, or a table "
                                 'of numbers per bearing or axis ("amb_a" or "amb_a.x")')
        if kind == "matrix":
            if not (isinstance(v, list) and v and all(isinstance(r, list) and len(r) == len(v[0])
                                                       and all(_is_number(x) for x in r) for r in v)):
                raise self.key_error(where, key, v, "expected a matrix: an array of equally long "
                                     "arrays of numbers")
            if not all(math.isfinite(x) for r in v for x in r):
                raise self.error(where, f"{key}: expected finite numbers (not nan or inf)")
            return [[float(x) for x in r] for r in v]
        raise AssertionError(kind)  # pragma: no cover

    def disc_ref(self, where: str, key: str, v: Any):
        """A Disc of ``[[discs]]`` by 0-based index or by name."""
        names = []
        k = 0
        for d in self.discs:
            if isinstance(d, Disc):
                k += 1
                names.append(d.name or f"disc{k}")
            else:
                names.append(None)
        if _is_int(v):
            if not 0 <= v < len(self.discs):
                have = f"indices 0..{len(self.discs) - 1}" if self.discs else "no [[discs]]"
                raise self.key_error(where, key, v, f"the file has {have}")
            d = self.discs[v]
            if not isinstance(d, Disc):
                raise self.key_error(where, key, v, f'[[discs]] #{v + 1} is type = "rigid"; blades '
                                     'sit on a type = "flexible" disc, or on a rigid hub (node =)')
            return d
        if isinstance(v, str):
            if v not in names:
                known = [n for n in names if n]
                raise self.key_error(where, key, v, f"no flexible disc of that name (names: "
                                     f"{', '.join(known) or 'none'}){_suggest(v, known)}")
            return self.discs[names.index(v)]
        raise self.key_error(where, key, v, "expected the 0-based index of a [[discs]] entry "
                             "or the name of a flexible disc")

    def amb_key(self, where: str, key: str, name: str) -> None:
        """``name`` must be a magnetic bearing ("amb_a") or one of its axes ("amb_a.x")."""
        allowed = []
        for m in self.magnetic_bearings:
            allowed += [m.name] + [f"{m.name}.{a}" for a in m.axes] + [f"{m.name}_{a}" for a in m.axes]
        if self.magnetic_bearings is None:   # settings checked without their rotor
            return
        if not self.magnetic_bearings:
            raise self.error(where, f"{key}: the rotor has no [[magnetic_bearings]]")
        if name not in allowed:
            shown = [m.name for m in self.magnetic_bearings] + [
                f"{m.name}.{a}" for m in self.magnetic_bearings for a in m.axes]
            raise self.error(where, f'{key}: "{name}" is no magnetic bearing or axis (have: '
                             f"{', '.join(shown)}){_suggest(name, allowed)}")

    def make(self, where: str, cls, kwargs: dict):
        """``cls(**kwargs)`` with the dataclass's own errors pointed at the entry."""
        try:
            return cls(**kwargs)
        except ValueError as e:
            raise self.error(where, str(e)) from e

    def array(self, key: str) -> list:
        v = self.doc.get(key, [])
        if not isinstance(v, list) or not all(isinstance(x, dict) for x in v):
            raise self.error(None, f"{key} = {_show(v)}: expected an array of tables [[{key}]]")
        return v


def rotor_from_dict(doc: Mapping, source: str | Path = "<dict>") -> RotorFile:
    """Build a :class:`RotorFile` from a parsed rotor-file document.

    Parameters
    ----------
    doc : mapping
        The document as ``tomllib`` returns it.
    source : str or Path
        Name used in error messages (the file name).

    Raises
    ------
    RotorFileError
        Naming the file, table, entry and key at fault.
    """
    src = str(source)
    r = _Reader(src, doc)
    if not isinstance(doc, Mapping):
        raise r.error(None, f"expected a table of tables, got {type(doc).__name__}")
    for key in doc:
        if key not in TOP_KEYS:
            raise r.error(None, f'unknown top-level key or table "{key}"{_suggest(key, TOP_KEYS)} '
                          f"(allowed: {', '.join(TOP_KEYS)})")
    if "schema_version" not in doc:
        raise r.error(None, f"schema_version is missing: put schema_version = {SCHEMA_VERSION} "
                      "at the top of the file")
    v = doc["schema_version"]
    if not _is_int(v) or v != SCHEMA_VERSION:
        raise r.key_error(None, "schema_version", v, f"this version of rotormodel reads "
                          f"schema_version = {SCHEMA_VERSION}")
    top = r.table("the top level", {k: doc[k] for k in ("name", "description") if k in doc},
                  {"name": _opt("str"), "description": _opt("str")})

    mats = doc.get("materials", {})
    if not isinstance(mats, dict):
        raise r.error(None, f"materials = {_show(mats)}: expected tables [materials.<name>]")
    for mname, mt in mats.items():
        where = f"[materials.{mname}]"
        kw = r.table(where, mt, MATERIAL_KEYS)
        r.materials[mname] = r.make(where, Material, kw)

    if "shaft" not in doc:
        raise r.error(None, 'missing required key "shaft": give at least one [[shaft]] section')
    shaft = []
    for i, t in enumerate(r.array("shaft"), 1):
        where = f"[[shaft]] #{i}"
        kw = r.table(where, t, SHAFT_KEYS)
        n = kw.pop("n_elements", 1)
        # a section of n equal elements: each is exactly length / n
        kw["length"] = kw["length"] / n
        el = r.make(where, ShaftElement, kw)
        shaft += [el] * n
    if not shaft:
        raise r.error(None, "shaft = []: give at least one [[shaft]] section")
    r.n_nodes = len(shaft) + 1

    for i, t in enumerate(r.array("discs"), 1):
        where = f"[[discs]] #{i}"
        if not isinstance(t, dict) or "type" not in t:
            raise r.error(where, 'missing required key "type" ("rigid" or "flexible")')
        typ = t["type"]
        if typ not in _DISC_TYPES:
            raise r.key_error(where, "type", typ, 'expected "rigid" (RigidDisc) or "flexible" '
                              f"(Disc){_suggest(str(typ), _DISC_TYPES)}")
        kw = r.table(where, t, RIGID_DISC_KEYS if typ == "rigid" else DISC_KEYS)
        kw.pop("type")
        r.discs.append(r.make(where, _DISC_TYPES[typ], kw))

    rows = []
    for i, t in enumerate(r.array("blade_rows"), 1):
        where = f"[[blade_rows]] #{i}"
        kw = r.table(where, t, BLADE_ROW_KEYS)
        if "segments" in kw:
            segs = []
            for j, st in enumerate(kw["segments"], 1):
                sw = f"{where}: [[blade_rows.segments]] #{j}"
                segs.append(r.make(sw, BladeSegment, r.table(sw, st, SEGMENT_KEYS)))
            kw["segments"] = segs
        else:
            for key in ("tip_radius", "area", "i2", "i3", "material", "n_elements"):
                if key not in kw:
                    raise r.error(where, f'missing required key "{key}" (or describe the blade by '
                                  "[[blade_rows.segments]])")
        if "node" not in kw and "disc" not in kw:
            raise r.error(where, 'missing required key "node" (shaft node of a rigid hub) or '
                          '"disc" (the flexible disc that carries the row)')
        rows.append(r.make(where, BladeRow, kw))

    _check_size(r, len(shaft) + 1, r.discs, rows)
    groups = {}
    for group, (cls, keys) in _SIMPLE_GROUPS.items():
        items = []
        for i, t in enumerate(r.array(group), 1):
            where = f"[[{group}]] #{i}"
            items.append(r.make(where, cls, r.table(where, t, keys)))
        groups[group] = items
    rd = None
    if "rotating_damping" in doc:
        rd = r.make("[rotating_damping]", RotatingDamping,
                    r.table("[rotating_damping]", doc["rotating_damping"], ROTATING_DAMPING_KEYS))
    _check_constrained_signals(r, groups)
    try:
        rotor = Rotor(shaft=shaft, discs=r.discs, blade_rows=rows, rotating_damping=rd, **groups)
    except ValueError as e:
        raise r.error(None, str(e)) from e
    r.magnetic_bearings = rotor.magnetic_bearings

    speeds = _read_speeds(r, doc["speeds"]) if "speeds" in doc else None
    reduction = _read_reduction(r, doc["reduction"]) if "reduction" in doc else {}
    controller = _read_controller(r, doc["controller"]) if "controller" in doc else {}
    check = _read_check(r, doc["check"]) if "check" in doc else {}
    # the file's materials in its order, then the built-in ones it uses
    materials = {**r.materials, **{k: v for k, v in r.used_materials.items() if k not in r.materials}}
    return RotorFile(rotor=rotor, speeds=speeds, reduction=reduction, controller=controller,
                     check=check, source=None if src == "<dict>" else Path(src),
                     name=top.get("name"), description=top.get("description"), materials=materials)


def _dof_counts(n_nodes: int, discs, rows) -> list[tuple[str, int]]:
    """(part, DOFs) of a model before its constraints remove any: 6 per shaft node,
    and per flexible disc / blade row its harmonic DOFs per radial node (12 / 14)."""
    from .elements import blade_row as _br
    from .elements import disc as _disc

    parts = [("the shaft", 6 * n_nodes)]
    parts += [(f"[[discs]] #{i} (n_elements = {d.n_elements})",
               _disc.N_NODE_DOFS * d.n_radial_nodes)
              for i, d in enumerate(discs, 1) if isinstance(d, Disc)]
    parts += [(f"[[blade_rows]] #{i} ({row.n_radial_nodes - 1} elements per blade)",
               _br.N_NODE_DOFS * row.n_radial_nodes) for i, row in enumerate(rows, 1)]
    return parts


def estimate_dofs(rotor: Rotor) -> int:
    """Number of DOFs of the rotor's model, from its parts alone (no assembly).

    ``6`` per shaft node, ``12`` per radial node of each flexible disc and
    ``14`` per radial node of each blade row, before constraints and the
    clamped bores and roots are removed: an upper bound of ``Model.n_dofs``
    (the shipped pump: 574 estimated, 470 assembled).

    Parameters
    ----------
    rotor : Rotor

    Returns
    -------
    int
    """
    return sum(n for _, n in _dof_counts(len(rotor.shaft) + 1, rotor.discs, rotor.blade_rows))


def _check_size(r: _Reader, n_nodes: int, discs, rows) -> None:
    parts = _dof_counts(n_nodes, discs, rows)
    total = sum(n for _, n in parts)
    if total > MAX_DOFS:
        big = max(parts, key=lambda p: p[1])
        raise r.error(None, f"the model would have about {total:,} DOFs ({big[0]}: {big[1]:,}), "
                      f"more than the limit of {MAX_DOFS:,} (rotormodel.rotorfile.MAX_DOFS); "
                      "use fewer elements")


def _check_constrained_signals(r: _Reader, groups: dict) -> None:
    """No actuator, sensor, force input or output on a DOF a constraint removes
    (the model could not be assembled; said here with both entries named)."""
    held = {}
    for j, c in enumerate(groups["constraints"], 1):
        for d in c.dofs:
            held.setdefault((c.node, d), j)
    for group, items in (("magnetic_bearings", groups["magnetic_bearings"]),
                         ("force_inputs", groups["force_inputs"]), ("outputs", groups["outputs"])):
        for i, item in enumerate(items, 1):
            if group == "magnetic_bearings":
                uses = [("node", item.node, a) for a in item.axes] + \
                       [("sensor_node", item.sensor_node, a) for a in item.axes]
            else:
                uses = [("node", item.node, d) for d in item.dofs]
            for key, node, dof in uses:
                if (node, dof) in held:
                    raise r.error(f"[[{group}]] #{i} ({item.name})",
                                  f"{key} = {node}: acts on {dof}_{node}, which [[constraints]] "
                                  f"#{held[(node, dof)]} removes; remove the constraint or move "
                                  "the component")


def _read_speeds(r: _Reader, t) -> np.ndarray:
    where = "[speeds]"
    kw = r.table(where, t, SPEEDS_KEYS)
    if "values" in kw:
        if set(kw) != {"values"}:
            raise r.error(where, "give either values = [...] or min, max and n, not both")
        if not kw["values"]:
            raise r.key_error(where, "values", [], "expected at least one speed [rad/s]")
        s = np.array(kw["values"], float)
    else:
        for key in ("min", "max", "n"):
            if key not in kw:
                raise r.error(where, f'missing required key "{key}" (speeds are '
                              "linspace(min, max, n) [rad/s]; or give values = [...])")
        if kw["max"] < kw["min"]:
            raise r.key_error(where, "max", kw["max"], f"must not be below min = {kw['min']!r} [rad/s]")
        s = np.linspace(kw["min"], kw["max"], kw["n"])
    if not np.all(np.isfinite(s)):
        raise r.error(where, "speeds must be finite")
    return s


def _read_reduction(r: _Reader, t) -> dict:
    where = "[reduction]"
    kw = r.table(where, t, REDUCTION_KEYS)
    allowed = {"method": ("modal", "craig-bampton", "guyan"), "rigid_torsion": ("remove", "keep")}
    for key, options in allowed.items():
        if key in kw and kw[key] not in options:
            raise r.key_error(where, key, kw[key], "expected one of "
                              + ", ".join(_show(o) for o in options) + _suggest(kw[key], options))
    return kw


def _read_check(r: _Reader, t) -> dict:
    where = "[check]"
    kw = r.table(where, t, CHECK_KEYS)
    if "zone" in kw and kw["zone"] not in ISO_ZONES:
        raise r.key_error(where, "zone", kw["zone"], 'expected an ISO 14839-3 zone: "A", "B", "C" '
                          'or "D" (the worst zone the sensitivity peaks may reach)')
    if "unbalance_zone" in kw and kw["unbalance_zone"] not in ISO_ZONES:
        raise r.key_error(where, "unbalance_zone", kw["unbalance_zone"], 'expected an ISO 14839-2 '
                          'zone: "A", "B", "C" or "D" (the worst zone the unbalance response may reach)')
    if "unbalance" in kw:
        items = []
        for j, ut in enumerate(kw["unbalance"], 1):
            uw = f"[[check.unbalance]] #{j}"
            u = r.table(uw, ut, UNBALANCE_KEYS)
            if ("magnitude" in u) == ("mass" in u or "eccentricity" in u) or \
                    ("magnitude" not in u and not ("mass" in u and "eccentricity" in u)):
                raise r.error(uw, "give magnitude [kg m], or mass [kg] and eccentricity [m]")
            items.append(u)
        kw["unbalance"] = items
    return kw


def _controller_keys(typ: str) -> dict:
    # A fixed table, not the signature of controllers.pid / lq: rotormodel never
    # imports controllers. tests/test_rotorfile.py keeps the two in step.
    return PID_KEYS if typ == "pid" else LQ_KEYS


def _read_controller(r: _Reader, t) -> dict:
    where = "[controller]"
    if not isinstance(t, dict):
        raise r.error(None, f"controller = {_show(t)}: expected a table [controller]")
    if "type" not in t:
        raise r.error(where, 'missing required key "type" ("pid" or "lq")')
    typ = t["type"]
    if typ not in ("pid", "lq"):
        raise r.key_error(where, "type", typ, 'expected "pid" (controllers.pid) or "lq" '
                          f"(controllers.lq){_suggest(str(typ), ('pid', 'lq'))}")
    keys = _controller_keys(typ)
    kw = r.table(where, t, keys)
    if kw.get("discretization", "tustin") not in ("tustin", "zoh"):
        raise r.key_error(where, "discretization", kw["discretization"], 'expected "tustin" or "zoh"')
    for a in kw.get("axes", ()):
        r.amb_key(where, "axes", a)
    if typ == "pid" and "loops" in kw:
        loops, seen = [], {}
        for j, lt in enumerate(kw["loops"], 1):
            lw = f"[[controller.loops]] #{j}"
            loop = r.table(lw, lt, LOOP_KEYS)
            if "axes" not in loop:
                raise r.error(lw, 'missing required key "axes" (the bearings or axes of this loop, '
                              'e.g. ["amb_z"])')
            for a in loop["axes"]:
                r.amb_key(lw, "axes", a)
                if a in seen:
                    raise r.key_error(lw, "axes", loop["axes"], f"{a!r} is already in "
                                      f"[[controller.loops]] #{seen[a]}")
                seen[a] = j
            _check_pid_keys(r, lw, {**{k: v for k, v in kw.items() if k != "loops"}, **loop})
            loops.append({k: loop[k] for k in LOOP_KEYS if k in loop})
        kw["loops"] = loops
    elif typ == "pid":
        _check_pid_keys(r, where, kw)
    return kw


def _check_pid_keys(r: _Reader, where: str, kw: dict) -> None:
    """Gains or tuning targets (not both), and the derivative filter, of one PID."""
    targets = [k for k in TUNE_TARGETS if k in kw]
    gains = [k for k in ("kp", "kd") if k in kw]
    if targets and gains:
        raise r.error(where, f"{', '.join(gains)} and {', '.join(targets)}: give the gains kp "
                      "and kd (controllers.pid) or the tuning targets stiffness, damping_ratio "
                      "and mass (controllers.tune_pid), not both")
    need = ("stiffness", "damping_ratio") if targets else ("kp", "kd")
    need += ("derivative_cutoff_hz",)
    for key in need:
        if key not in kw:
            raise r.error(where, f'missing required key "{key}" (give kp, kd or the tuning '
                          "targets stiffness, damping_ratio (and mass, default \"auto\"); "
                          "and derivative_cutoff_hz)")


_SETTINGS_READERS = {"speeds": lambda r, t: _read_speeds(r, t),
                     "reduction": lambda r, t: _read_reduction(r, t),
                     "controller": lambda r, t: _read_controller(r, t),
                     "check": lambda r, t: _read_check(r, t)}


def check_settings(table: str, settings: Mapping, *, magnetic_bearings=None,
                   source: str = "settings"):
    """Check analysis settings given in Python against the rotor-file schema.

    The same keys, types and ranges, and the same messages, as a
    ``[speeds]``, ``[reduction]``, ``[controller]`` or ``[check]`` table of
    a file (``controllers.settings.design`` checks its settings through this).

    Parameters
    ----------
    table : {"speeds", "reduction", "controller", "check"}
    settings : mapping
        Plain values; tuples, numpy arrays and numpy scalars are accepted.
    magnetic_bearings : sequence of MagneticBearing, optional
        The rotor's, to check bearing and axis names; None skips that check.
    source : str
        What the messages name first.

    Returns
    -------
    dict or ndarray
        The settings as the reader returns them (speeds: an array [rad/s]).

    Raises
    ------
    RotorFileError
        A ``ValueError`` naming the table and the key.
    """
    if table not in _SETTINGS_READERS:
        raise ValueError(f"check_settings: table = {table!r}: expected one of "
                         f"{', '.join(_SETTINGS_READERS)}")
    if not isinstance(settings, Mapping):
        raise RotorFileError(f"{source}: [{table}] = {settings!r}: expected a table of settings")
    plain = _plain_settings(settings)
    r = _Reader(source, {table: plain})
    r.magnetic_bearings = None if magnetic_bearings is None else tuple(magnetic_bearings)
    return _SETTINGS_READERS[table](r, plain)


def load_rotor_file(path: str | Path) -> RotorFile:
    """Read a rotor file.

    Parameters
    ----------
    path : str or Path
        A TOML rotor file (``docs/file_format.md``).

    Returns
    -------
    RotorFile
        The rotor, the analysis settings, and the file's header comment.

    Raises
    ------
    RotorFileError
        (a ``ValueError``) for a TOML syntax error (with its line), a wrong or
        missing ``schema_version``, unknown or missing keys, wrong types,
        unknown materials or types, nodes outside the shaft, and invalid
        parameters; the message names the file, the table, the entry
        (counted from 1) and the key.
    """
    path = Path(path)
    text = _read_text(path)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"line (\d+)", str(e))
        line = f", line {m.group(1)}" if m else ""
        raise RotorFileError(f"{path}{line}: TOML syntax error: {e}") from e
    rf = rotor_from_dict(doc, source=path)
    return dataclasses.replace(rf, source=path, header=_read_header(text))


def _read_text(path: Path) -> str:
    """The text of a rotor file, refused with a located message if it is no readable
    UTF-8 text file of at most :data:`MAX_FILE_BYTES` (a folder, ``/dev/zero``,
    a binary file)."""
    import stat

    try:
        st = path.stat()
    except FileNotFoundError:
        raise RotorFileError(f"{path}: no such rotor file") from None
    except OSError as e:
        raise RotorFileError(f"{path}: cannot read the rotor file ({e.strerror})") from None
    if stat.S_ISDIR(st.st_mode):
        raise RotorFileError(f"{path}: is a folder, not a rotor file")
    if not stat.S_ISREG(st.st_mode):
        raise RotorFileError(f"{path}: not a regular file (a device or a pipe); give a TOML rotor file")
    if st.st_size > MAX_FILE_BYTES:
        raise RotorFileError(f"{path}: {st.st_size:,} bytes, more than the {MAX_FILE_BYTES:,} a "
                             "rotor file may have (rotormodel.rotorfile.MAX_FILE_BYTES)")
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise RotorFileError(f"{path}: cannot read the rotor file ({e.strerror})") from None
    if len(data) > MAX_FILE_BYTES:  # grew while being read
        raise RotorFileError(f"{path}: more than the {MAX_FILE_BYTES:,} bytes a rotor file may have")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        col = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise RotorFileError(f"{path}: not UTF-8 text: byte 0x{data[e.start]:02x} at "
                             f"offset {e.start} (line {line}, column {col}); rotor files are UTF-8 "
                             "TOML") from None


def _read_header(text: str) -> str | None:
    """The ``#`` comment lines at the very top of a file, without the ``# ``."""
    lines = []
    for line in text.splitlines():
        if not line.startswith("#"):
            break
        body = line[1:]
        lines.append(body[1:] if body.startswith(" ") else body)
    return "\n".join(lines) if lines else None


# ---------------------------------------------------------------------------
# writing


def _material_namer(materials: Mapping[str, Material] | None):
    """``name_of(material)`` with the given names first, then steel, aluminium, material1..."""
    from .examples import ALUMINIUM

    table: dict[str, Material] = dict(materials or {})

    def name_of(m: Material) -> str:
        for n, g in table.items():
            if g is m:
                return n
        for n, g in table.items():
            if g == m:
                return n
        default = "steel" if m == STEEL else "aluminium" if m == ALUMINIUM else None
        if default is None or default in table:
            k = 1
            while f"material{k}" in table:
                k += 1
            default = f"material{k}"
        table[default] = m
        return default

    return name_of, table


def _section_length(length: float, k: int) -> float | None:
    """A section length ``T`` with ``T / k == length`` exactly, the shortest in decimal."""
    base = length * k
    cands, up, down = [base], base, base
    for _ in range(8):
        up, down = math.nextafter(up, math.inf), math.nextafter(down, -math.inf)
        cands += [up, down]
    ok = [t for t in cands if t / k == length]
    return min(ok, key=lambda t: (len(repr(t)), abs(t - base))) if ok else None


def _profile_out(v):
    return list(v) if isinstance(v, tuple) else v


def _material_dict(m: Material) -> dict:
    d = {"E": m.E, "rho": m.rho, "nu": m.nu}
    if m.G is not None:
        d["G"] = m.G
    return d


def rotor_to_dict(rotor: Rotor | RotorFile, *, speeds=None, reduction=None, controller=None,
                  check=None, name=None, description=None, materials=None) -> dict:
    """The rotor-file document of a rotor (and of analysis settings), as plain data.

    Parameters
    ----------
    rotor : Rotor or RotorFile
        With a RotorFile, its settings, name, description and material
        names are the defaults of the arguments below.
    speeds : array_like, optional
        Spin speeds [rad/s]; written as ``min, max, n`` when they are exactly
        ``numpy.linspace(min, max, n)``, else as ``values``.
    reduction, controller, check : dict, optional
        ``[reduction]``, ``[controller]`` and ``[check]`` settings.
    name, description : str, optional
    materials : dict of str to Material, optional
        Names for the rotor's materials (others get ``steel``,
        ``aluminium`` or ``material1``, ...).

    Returns
    -------
    dict
        Loadable by :func:`rotor_from_dict`; every float exact.
    """
    if isinstance(rotor, RotorFile):
        rf = rotor
        rotor = rf.rotor
        speeds = rf.speeds if speeds is None else speeds
        reduction = rf.reduction if reduction is None else reduction
        controller = rf.controller if controller is None else controller
        check = rf.check if check is None else check
        name = rf.name if name is None else name
        description = rf.description if description is None else description
        materials = rf.materials if materials is None else materials
    if not isinstance(rotor, Rotor):
        raise TypeError(f"rotor = {rotor!r}: expected a rotormodel.Rotor or a RotorFile")
    name_of, table = _material_namer(materials)
    doc: dict[str, Any] = {"schema_version": SCHEMA_VERSION}
    if name is not None:
        doc["name"] = name
    if description is not None:
        doc["description"] = description

    shaft = []
    els = list(rotor.shaft)
    i = 0
    while i < len(els):
        e = els[i]
        j = i + 1
        while j < len(els) and els[j] == e and name_of(els[j].material) == name_of(e.material):
            j += 1
        k = j - i
        total = _section_length(e.length, k)
        if total is None:       # no exact section length: write the elements one by one
            k, total = 1, e.length
        shaft.append({"length": total, "outer_diameter": e.outer_diameter,
                      "inner_diameter": e.inner_diameter, "material": name_of(e.material),
                      "n_elements": k})
        i += k

    discs = []
    for d in rotor.discs:
        if isinstance(d, RigidDisc):
            discs.append({"type": "rigid", "node": d.node, "mass": d.mass,
                          "polar_inertia": d.polar_inertia, "transverse_inertia": d.transverse_inertia})
        else:
            dd = {"type": "flexible", "node": d.node, "inner_radius": d.inner_radius,
                  "outer_radius": d.outer_radius, "thickness": _profile_out(d.thickness),
                  "material": name_of(d.material), "n_elements": d.n_elements}
            if d.name is not None:
                dd["name"] = d.name
            discs.append(dd)

    rows = []
    for row in rotor.blade_rows:
        rd: dict[str, Any] = {"n_blades": row.n_blades, "root_radius": row.root_radius}
        if row.segments is None:
            rd.update(tip_radius=row.tip_radius, area=_profile_out(row.area), i2=_profile_out(row.i2),
                      i3=_profile_out(row.i3), stagger=_profile_out(row.stagger),
                      material=name_of(row.material), n_elements=row.n_elements)
        if row.disc is None:
            rd["node"] = row.node
        else:
            rd["disc"] = next(k for k, d in enumerate(rotor.discs) if d is row.disc)
        if row.name is not None:
            rd["name"] = row.name
        if row.segments is not None:
            rd["segments"] = [{"length": s.length, "area": _profile_out(s.area),
                               "i2": _profile_out(s.i2), "i3": _profile_out(s.i3),
                               "stagger": _profile_out(s.stagger), "material": name_of(s.material),
                               "n_elements": s.n_elements} for s in row.segments]
        rows.append(rd)

    def plain(obj) -> dict:
        return {f.name: list(v) if isinstance(v, tuple) else v
                for f in dataclasses.fields(obj) if (v := getattr(obj, f.name)) is not None}

    used = {name_of(m) for m in _rotor_materials(rotor)}
    doc["materials"] = {n: _material_dict(m) for n, m in table.items()
                        if n in used or n in (materials or {})}
    doc["shaft"] = shaft
    for key, items in (("discs", discs), ("blade_rows", rows)):
        if items:
            doc[key] = items
    for group in _SIMPLE_GROUPS:
        items = getattr(rotor, group)
        if items:
            doc[group] = [plain(x) for x in items]
    if rotor.rotating_damping is not None:
        doc["rotating_damping"] = plain(rotor.rotating_damping)
    if speeds is not None:
        s = np.asarray(speeds, float).ravel()
        if s.size and np.array_equal(np.linspace(s[0], s[-1], s.size), s):
            doc["speeds"] = {"min": float(s[0]), "max": float(s[-1]), "n": int(s.size)}
        else:
            doc["speeds"] = {"values": [float(x) for x in s]}
    for key, value in (("reduction", reduction), ("controller", controller), ("check", check)):
        if value:
            doc[key] = _plain_settings(_in_schema_order(key, value))
    return doc


def _in_schema_order(table: str, settings: Mapping) -> dict:
    """Settings in the key order of the schema (the order the reader returns), so
    that a save of settings given in any order equals a save of them read back."""
    keys = {"reduction": REDUCTION_KEYS, "check": CHECK_KEYS,
            "controller": LQ_KEYS if settings.get("type") == "lq" else PID_KEYS}[table]
    order = {k: i for i, k in enumerate(keys)}
    out = dict(sorted(settings.items(), key=lambda kv: order.get(kv[0], len(order))))
    if table == "controller" and out.get("loops"):
        out["loops"] = [{k: loop[k] for k in LOOP_KEYS if k in loop} for loop in out["loops"]]
    return out


def _rotor_materials(rotor: Rotor):
    for e in rotor.shaft:
        yield e.material
    for d in rotor.discs:
        if isinstance(d, Disc):
            yield d.material
    for row in rotor.blade_rows:
        for s in row.blade_segments:
            yield s.material


def _plain_settings(d: Mapping) -> dict:
    """Settings as TOML values: tuples to lists, numpy scalars to Python ones."""
    def conv(v):
        if isinstance(v, Mapping):
            return {str(k): conv(x) for k, x in v.items()}
        if isinstance(v, (tuple, list, np.ndarray)):
            return [conv(x) for x in v]
        if isinstance(v, np.generic):
            return v.item()
        return v
    return {k: conv(v) for k, v in d.items() if v is not None}


def _toml_value(v) -> str:
    import tomli_w

    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, float) and not math.isfinite(v):
        raise ValueError(f"{v!r}: rotor files hold finite numbers only")
    return tomli_w.dumps({"v": v})[len("v = "):].rstrip("\n")


def _toml_key(k: str) -> str:
    import tomli_w

    return tomli_w.dumps({k: 0}).rsplit(" = ", 1)[0]


def _is_aot(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, Mapping) for x in v)


def _dumps(doc: Mapping, header: str | None = None) -> str:
    """TOML text of a document: values formatted by tomli_w, laid out as tables.

    tomli_w alone would inline short arrays of tables (``shaft = [{...}]``)
    and spread ``[root, tip]`` pairs over four lines; a rotor file reads
    better as one ``[[shaft]]`` table per section and one line per key.
    """
    chunks: list[str] = []

    def table(path: str, t: Mapping, aot: bool) -> None:
        lits = [(k, v) for k, v in t.items() if not isinstance(v, Mapping) and not _is_aot(v)]
        subs = [(k, v) for k, v in t.items() if isinstance(v, Mapping) or _is_aot(v)]
        lines = []
        if path and (aot or lits or not subs):
            lines.append(f"[[{path}]]" if aot else f"[{path}]")
        lines += [f"{_toml_key(k)} = {_toml_value(v)}" for k, v in lits]
        if lines:
            chunks.append("\n".join(lines) + "\n")
        for k, v in subs:
            p = f"{path}.{_toml_key(k)}" if path else _toml_key(k)
            if isinstance(v, Mapping):
                table(p, v, False)
            else:
                for item in v:
                    table(p, item, True)

    table("", doc, False)
    text = "\n".join(chunks)
    if header:
        text = "".join(f"# {ln}".rstrip() + "\n" for ln in header.splitlines()) + "\n" + text
    return text


def save_rotor_file(rotor_file_or_rotor: Rotor | RotorFile, path: str | Path, *,
                    overwrite: bool = False, speeds=None, reduction=None, controller=None,
                    check=None, name=None, description=None, header: str | None = None,
                    materials=None) -> Path:
    """Write a rotor file.

    Parameters
    ----------
    rotor_file_or_rotor : Rotor or RotorFile
        With a RotorFile, its settings, name, description, header and
        material names are kept unless given here.
    path : str or Path
        File to write (TOML).
    overwrite : bool
        Replace an existing file; without it an existing ``path`` is an error.
    speeds : array_like, optional
        Spin speeds of the analyses [rad/s].
    reduction : dict, optional
        Keyword arguments of :func:`rotormodel.reduce` (``method``,
        ``cutoff_hz`` [Hz], ``max_speed`` [rad/s], ``modal_damping`` [-], ...).
    controller : dict, optional
        ``{"type": "pid", ...}`` or ``{"type": "lq", ...}`` (see
        ``controllers.settings.design``).
    check : dict, optional
        ``{"zone": "B"}``: the ISO 14839-3 zone the closed loop must meet.
    name, description : str, optional
    header : str, optional
        Written as ``#`` comment lines at the top (what the rotor is, where
        its numbers come from).
    materials : dict of str to Material, optional
        Names for the rotor's materials.

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ValueError
        If ``path`` exists and ``overwrite`` is False, or if the settings are
        invalid (the document is read back before it is written).
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise ValueError(f"{path}: the file exists; pass overwrite=True to replace it")
    if header is None and isinstance(rotor_file_or_rotor, RotorFile):
        header = rotor_file_or_rotor.header
    doc = rotor_to_dict(rotor_file_or_rotor, speeds=speeds, reduction=reduction,
                        controller=controller, check=check, name=name, description=description,
                        materials=materials)
    text = _dumps(doc, header)
    # read back what is about to be written: the layout is right and the
    # settings are valid, or nothing is written
    back = tomllib.loads(text)
    if back != _plain_settings(doc):
        raise AssertionError("rotor file layout does not read back as written")  # pragma: no cover
    rotor_from_dict(back, source=path)
    path.write_text(text, encoding="utf-8")
    return path


# ---------------------------------------------------------------------------
# shipped example files


def list_example_files() -> list[str]:
    """Names of the shipped rotor files (``example_file(name)``), sorted."""
    data = importlib.resources.files("rotormodel") / "data"
    return sorted(p.name[:-5] for p in data.iterdir() if p.name.endswith(".toml"))


def example_file(name: str) -> Path:
    """Path of a shipped rotor file, e.g. ``example_file("two_disc_rotor")``.

    ``name`` may carry the ``.toml`` suffix and use ``-`` for ``_``.
    """
    stem = name[:-5] if name.endswith(".toml") else name
    stem = stem.replace("-", "_")
    names = list_example_files()
    if stem not in names:
        raise ValueError(f"example_file: {name!r}: expected one of {names}{_suggest(stem, names)}")
    return Path(str(importlib.resources.files("rotormodel") / "data" / f"{stem}.toml"))
