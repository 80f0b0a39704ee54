"""Rotor files: a TOML description of a rotor and of the analyses run on it.

The format (``docs/file_format.md``, ``schema_version = 1``) mirrors the
public API: one table or array of tables per field of :class:`~rotormodel.Rotor`
(``[[shaft]]``, ``[[discs]]``, ``[[blade_rows]]``, ``[[bearings]]``,
``[[constraints]]``, ``[[magnetic_bearings]]``, ``[[force_inputs]]``,
``[[outputs]]``, ``[rotating_damping]``) whose keys are the fields of the
parameter dataclasses, SI units throughout. Materials are defined once
(``[materials.<name>]``) and referred to by name; ``steel``
(:data:`rotormodel.STEEL`) needs no definition. Analysis settings that are
not part of the rotor (``[speeds]``, ``[reduction]``, ``[controller]``,
``[check]``) are returned beside it as plain, validated values.

The schema is the dataclasses: each field declares its kind, unit and
allowed range in its metadata (:func:`rotormodel.schema.spec`), and
:func:`rotormodel.schema.derive` turns the fields into the keys of the table
that the reader checks and the writer writes. Every value is checked once,
when the file is read; the limits :data:`MAX_DOFS` (model size, estimated
before anything is built) and :data:`MAX_SPEEDS` bound what a file may ask
for. Errors name the file, the table, the entry (counted from 1) and the
key::

    rotor.toml: [[blade_rows]] #2: stagger = "30deg": expected a number in radians, ...

``rotormodel`` does not depend on ``controllers``: the ``[controller]``
table is registered by ``controllers.settings`` when that package is
imported (:func:`register_settings_table`), and found through the
``rotormodel.commands`` entry points when a file holds one
(:mod:`rotormodel.rotorfile.tables`).

Floats are written with ``repr`` (shortest exact decimal), so that
save -> load -> save gives the same text and the same assembled matrices.
The shipped files in ``rotormodel/data`` are written by
``tools/make_rotor_files.py``.

Modules: :mod:`~.document` (:class:`RotorFile`), :mod:`~.checker` (one
table against its keys), :mod:`~.tables` (the tables and their keys),
:mod:`~.reader`, :mod:`~.writer`, :mod:`~.layout` (TOML text) and
:mod:`~.shipped` (the example files).
"""

from __future__ import annotations

# the limits and constants, importable from here as before
from ..schema import (MAX_CUTOFF_HZ, MAX_DENSITY, MAX_DOFS, MAX_FILE_BYTES,  # noqa: F401
                      MAX_LENGTH, MAX_MODULUS, MAX_SPEED, MAX_SPEEDS)
from .checker import TableReader, show, suggest  # noqa: F401
from .document import (BUILTIN_MATERIALS, ISO_ZONES, SCHEMA_VERSION, RotorFile,  # noqa: F401
                       RotorFileError)
from .reader import check_settings, estimate_dofs, load_rotor_file, rotor_from_dict
from .shipped import example_file, list_example_files
from .tables import (ROTOR_GROUPS,  # noqa: F401
                     SETTINGS_TABLES, TOP_KEYS, SettingsTable, register_settings_table,
                     schema_tables, settings_table)
from .writer import rotor_to_dict, save_rotor_file

__all__ = ["MAX_DOFS", "MAX_SPEEDS", "SCHEMA_VERSION", "RotorFile", "RotorFileError",
           "SettingsTable", "TableReader", "check_settings", "estimate_dofs", "example_file",
           "list_example_files", "load_rotor_file", "register_settings_table", "rotor_from_dict",
           "rotor_to_dict", "save_rotor_file", "schema_tables", "settings_table"]

