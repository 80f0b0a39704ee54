"""Native FMI co-simulation FMUs of linear systems: C code, no Python at run time.

:func:`export_native` writes an FMU (FMI 2.0 or 3.0 co-simulation) whose
binary is compiled from fixed, hand-written C files shipped in ``fmu/c``
(``lti_core.c`` for the numerics, ``lti_fmi2.c`` / ``lti_fmi3.c`` for the
interfaces) plus one generated file pair, ``model_data.c`` / ``model_data.h``,
that holds the matrices, sizes, names and value references of the system.
The sources and the FMI headers travel in the FMU's ``sources/`` folder, so
``fmpy compile`` (or any FMI build tool) can rebuild the binary on another
platform.

Variables, units, parameters and stepping are those of
:mod:`fmu._system` (shared with the pythonfmu export): inputs and outputs by
their dotted names, the ``speed`` input [rad/s] of an LPV model, the
parameters ``x0[1]`` .. ``x0[n]`` (initial state) and, per unbalance site,
``<site>.unbalance`` [kg.m] and ``<site>.unbalance_phase`` [rad]. A continuous
system is stepped by the exact zero-order hold ``x+ = Phi x + Gamma u`` over
each communication step, ``(Phi, Gamma)`` from the matrix exponential of
``[[A h, B h], [0, 0]]`` (Pade 13 with scaling and squaring, computed in C);
a discrete one by whole samples ``x[k+1] = A x[k] + B u[k]``.

Faults (docs/fmu.md, "Faults"): a refused value, step size, time or FMU
state gives fmi2Error / fmi3Error with a logged message and changes nothing;
a step whose states or outputs come out non-finite is undone and puts the
instance in an error state that only a reset or a restored state leaves; a
discrete step may run at most :data:`fmu._system.MAX_SAMPLES` samples.

Value references: ``0`` is ``time`` (declared in FMI 3 only, where the
standard requires an independent variable), then the inputs from ``1``, the
speed input, the outputs, ``x0[1..n]`` and the unbalance parameters (site by
site: unbalance, phase), in that order and without gaps.
"""

from __future__ import annotations

import hashlib
import os
import platform
import re
import shutil
import subprocess
import tempfile
import uuid
import warnings
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ._system import (MAX_SAMPLES, SPEED, STEP_RTOL, ExportData, default_step_size,
                      export_data, printable)

__all__ = ["export_native"]

_OWNER = "fmu.export_native"
_C_DIR = Path(__file__).with_name("c")
_CORE_FILES = ("lti_core.c", "lti_core.h", "fmu_core.c", "fmu_core.h")
_INTERFACE = {"2.0": "lti_fmi2.c", "3.0": "lti_fmi3.c"}
_WRAPPER = {"2.0": "fmu_fmi2.c", "3.0": "fmu_fmi3.c"}
_HEADERS = {"2.0": ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h"),
            "3.0": ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")}

#: FMI units of the project's signals and parameters, as SI base-unit exponents.
_UNIT_DEFINITIONS = {
    "A": {"A": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "kg.m": {"kg": 1, "m": 1},
    "s": {"s": 1},
}

_LOG_CATEGORIES = (
    ("logStatusError", "errors: rejected values, step sizes, calls in the wrong state"),
    ("logStatusWarning", "warnings"),
    ("logAll", "everything else"),
)


@dataclass(frozen=True)
class _Variable:
    name: str
    vr: int
    causality: str
    variability: str
    unit: str = ""
    start: float | None = None
    initial: str | None = None
    description: str = ""
    min: float | None = None
    max: float | None = None


@dataclass(frozen=True)
class _Layout:
    """The FMU's variables and value-reference blocks (see the module docstring)."""

    variables: tuple
    vr_time: int
    vr_input: int
    vr_speed: int
    vr_output: int
    vr_x0: int
    vr_unbalance: int


def _layout(data: ExportData, fmi_version: str) -> _Layout:
    n, m, p = data.n_states, len(data.input_names), len(data.output_names)
    vr_input = 1
    vr_speed = vr_input + m
    vr_output = vr_speed + (1 if data.lpv else 0)
    vr_x0 = vr_output + p
    vr_unbalance = vr_x0 + n
    v = []
    if fmi_version == "3.0":
        v.append(_Variable("time", 0, "independent", "continuous", unit="s",
                           description="simulation time"))
    for i, (name, unit) in enumerate(zip(data.input_names, data.input_units)):
        v.append(_Variable(name, vr_input + i, "input", "continuous", unit, start=0.0))
    if data.lpv:
        limited = np.isfinite(data.max_speed)
        v.append(_Variable(SPEED, vr_speed, "input", "continuous", "rad/s", start=data.speed,
                           description=(f"spin speed, |speed| <= {data.max_speed:g} rad/s"
                                        if limited else "spin speed (no limit)"),
                           min=-data.max_speed if limited else None,
                           max=data.max_speed if limited else None))
    for i, (name, unit) in enumerate(zip(data.output_names, data.output_units)):
        v.append(_Variable(name, vr_output + i, "output", "continuous", unit,
                           initial="calculated"))
    for i in range(n):
        label = data.state_names[i] if i < len(data.state_names) else str(i)
        v.append(_Variable(f"x0[{i + 1}]", vr_x0 + i, "parameter", "fixed", start=0.0,
                           initial="exact", description=f"initial value of state {label}"))
    for k, (site, _ix, _iy) in enumerate(data.unbalance):
        v.append(_Variable(f"{site}.unbalance", vr_unbalance + 2 * k, "parameter", "fixed",
                           "kg.m", start=0.0, initial="exact",
                           description=f"unbalance (mass times eccentricity) at {site}"))
        v.append(_Variable(f"{site}.unbalance_phase", vr_unbalance + 2 * k + 1, "parameter",
                           "fixed", "rad", start=0.0, initial="exact",
                           description=f"angle of the unbalance at {site} at time 0"))
    return _Layout(tuple(v), 0 if fmi_version == "3.0" else -1, vr_input, vr_speed, vr_output,
                   vr_x0, vr_unbalance)


def _dependencies(data: ExportData, lay: _Layout) -> tuple[list[list[int]], list[list[int]]]:
    """Value references each output depends on: during stepping and at initialization.

    ``y = C x + D (u + f_unbalance)``: during stepping only the inputs with
    ``D != 0`` act directly (and the speed, through a fed-through unbalance
    force); at initialization also the initial state ``x0`` (columns with
    ``C != 0``) and the unbalance parameters.
    """
    step, init = [], []
    for i in range(len(data.output_names)):
        direct = {lay.vr_input + j for j in np.flatnonzero(data.D[i])}
        params = {lay.vr_x0 + j for j in np.flatnonzero(data.C[i])}
        for k, (_site, ix, iy) in enumerate(data.unbalance):
            if data.D[i, ix] != 0.0 or data.D[i, iy] != 0.0:
                params |= {lay.vr_unbalance + 2 * k, lay.vr_unbalance + 2 * k + 1}
                if data.lpv:
                    direct.add(lay.vr_speed)
        step.append(sorted(direct))
        init.append(sorted(direct | params))
    return step, init


def _identifier(name: str) -> str:
    """A C identifier (the modelIdentifier and the shared library's name)."""
    ident = re.sub(r"[^A-Za-z0-9_]", "_", name)
    if not ident or ident[0].isdigit():
        ident = "fmu_" + ident
    return ident


def _token(data: ExportData, fmi_version: str, identifier: str) -> str:
    """GUID / instantiation token: a hash of everything the binary depends on."""
    h = hashlib.sha256()
    for part in (fmi_version, identifier, data.description, repr(data.dt), repr(data.speed),
                 repr(data.max_speed), repr(data.lpv), repr(data.unbalance),
                 "\0".join(data.input_names), "\0".join(data.output_names),
                 "\0".join(data.input_units), "\0".join(data.output_units)):
        h.update(part.encode("utf-8"))
        h.update(b"\1")
    for arr in (data.A0, data.A1, data.A2, data.B, data.C, data.D):
        a = np.ascontiguousarray(arr, dtype="<f8")
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())
    return "{" + str(uuid.UUID(bytes=h.digest()[:16])) + "}"


# --------------------------------------------------------------------------
# generated C
# --------------------------------------------------------------------------

def _c_string(s: str) -> str:
    """A C string literal of ``s`` (UTF-8) that no content can break out of.

    Only printable ASCII other than ``\\``, ``"`` and ``?`` stands for itself;
    every other byte is an octal escape (a newline cannot end the literal, and
    ``?`` is escaped so that no trigraph such as ``??/`` forms under -std=c99).
    """
    out = []
    for b in s.encode("utf-8"):
        ch = chr(b)
        if ch in '\\"?':
            out.append("\\" + ch)
        elif 0x20 <= b < 0x7F:
            out.append(ch)
        else:
            out.append(f"\\{b:03o}")
    return '"' + "".join(out) + '"'


def _c_double(v: float) -> str:
    v = float(v)
    if np.isinf(v):
        return "HUGE_VAL" if v > 0 else "(-HUGE_VAL)"
    # %.17g round-trips every double exactly through the C parser
    return format(v, ".17g")


def _c_array(name: str, values, ctype: str = "double", per_line: int = 4) -> str:
    values = list(values)
    fmt = _c_double if ctype == "double" else str
    lines = [", ".join(fmt(x) for x in values[i:i + per_line])
             for i in range(0, len(values), per_line)]
    body = ",\n    ".join(lines)
    return f"static const {ctype} {name}[{len(values)}] = {{\n    {body}\n}};\n"


def _model_data(data: ExportData, lay: _Layout, identifier: str, token: str) -> tuple[str, str]:
    """Text of ``model_data.h`` and ``model_data.c``."""
    header = f"""/* model_data.h - generated by rotormodel's fmu.export_native; do not edit. */
#ifndef MODEL_DATA_H
#define MODEL_DATA_H

#include "lti_core.h"

#define MODEL_IDENTIFIER_STRING {_c_string(identifier)}
#define MODEL_TOKEN {_c_string(token)}

#endif
"""
    n, m, p = data.n_states, len(data.input_names), len(data.output_names)
    parts = [f"/* model_data.c - generated by rotormodel's fmu.export_native; do not edit.\n"
             f" * {printable(data.description)}\n"
             f" * Matrices are row-major, every value written with %.17g (exact). */\n"
             "#include <math.h>\n#include <stddef.h>\n\n#include \"model_data.h\"\n\n"]

    def matrix(name, arr):
        arr = np.asarray(arr, dtype=float)
        if arr.size == 0:
            return "NULL"
        parts.append(_c_array(name, arr.ravel(order="C")))
        return name

    def strings(name, items):
        if not items:
            return "NULL"
        body = ",\n    ".join(_c_string(s) for s in items)
        parts.append(f"static const char *const {name}[{len(items)}] = {{\n    {body}\n}};\n")
        return name

    a0 = matrix("A0", data.A0)
    a1 = matrix("A1", data.A1) if data.lpv else "NULL"
    a2 = matrix("A2", data.A2) if data.lpv else "NULL"
    b = matrix("B", data.B)
    c = matrix("C", data.C)
    d = matrix("D", data.D) if np.any(data.D != 0.0) else "NULL"
    inputs = strings("input_names", data.input_names)
    outputs = strings("output_names", data.output_names)
    sites = strings("unbalance_names", [s[0] for s in data.unbalance])
    if data.unbalance:
        parts.append(_c_array("unbalance_ix", [s[1] for s in data.unbalance], "int", 16))
        parts.append(_c_array("unbalance_iy", [s[2] for s in data.unbalance], "int", 16))
        ix, iy = "unbalance_ix", "unbalance_iy"
    else:
        ix = iy = "NULL"
    vr_time = "0u" if lay.vr_time >= 0 else "(unsigned int)-1"
    parts.append(f"""
FMU_INTERNAL const LtiModel lti_model = {{
    MODEL_IDENTIFIER_STRING, MODEL_TOKEN,
    {n}, {m}, {p},                      /* states, inputs, outputs */
    {_c_double(data.dt)},               /* dt [s] */
    {int(data.lpv)},                    /* lpv */
    {_c_double(data.speed)},            /* speed [rad/s] */
    {_c_double(data.max_speed)},        /* max_speed [rad/s] */
    {_c_double(STEP_RTOL)},             /* step_rtol (fmu._system.STEP_RTOL) */
    {_c_double(MAX_SAMPLES)},           /* max_samples per doStep (fmu._system.MAX_SAMPLES) */
    {len(data.unbalance)}, {ix}, {iy}, {sites},
    {inputs}, {outputs},
    {a0}, {a1}, {a2}, {b}, {c}, {d},
    {vr_time}, {lay.vr_input}u, {lay.vr_speed}u, {lay.vr_output}u, {lay.vr_x0}u, {lay.vr_unbalance}u
}};
""")
    return header, "".join(parts)


# --------------------------------------------------------------------------
# XML
# --------------------------------------------------------------------------

def _xml_number(v: float) -> str:
    return repr(float(v))


def _attrs(**kw) -> str:
    return "".join(f" {k}={quoteattr(str(v))}" for k, v in kw.items() if v is not None)


def _unit_definitions() -> list[str]:
    out = ["  <UnitDefinitions>"]
    for name, base in _UNIT_DEFINITIONS.items():
        exps = "".join(f' {k}="{e}"' for k, e in base.items())
        out.append(f"    <Unit name={quoteattr(name)}><BaseUnit{exps}/></Unit>")
    out.append("  </UnitDefinitions>")
    out.append("  <LogCategories>")
    for name, desc in _LOG_CATEGORIES:
        out.append(f"    <Category{_attrs(name=name, description=desc)}/>")
    out.append("  </LogCategories>")
    return out


def _default_experiment(step_size: float) -> str:
    return f'  <DefaultExperiment startTime="0.0" stepSize="{_xml_number(step_size)}"/>'


def _model_description_2(data, lay, identifier, model_name, token, sources, step_size) -> str:
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           "<fmiModelDescription" + _attrs(
               fmiVersion="2.0", modelName=model_name, guid=token, description=data.description,
               generationTool="rotormodel fmu.export_native", variableNamingConvention="structured",
               numberOfEventIndicators="0") + ">",
           "  <CoSimulation" + _attrs(
               modelIdentifier=identifier, needsExecutionTool="false",
               canHandleVariableCommunicationStepSize="true", canInterpolateInputs="false",
               maxOutputDerivativeOrder="0", canRunAsynchronuously="false",
               canBeInstantiatedOnlyOncePerProcess="false",
               canNotUseMemoryManagementFunctions="false", canGetAndSetFMUstate="true",
               canSerializeFMUstate="true", providesDirectionalDerivative="false") + ">",
           "    <SourceFiles>"]
    out += [f"      <File name={quoteattr(f)}/>" for f in sources]
    out += ["    </SourceFiles>", "  </CoSimulation>"]
    out += _unit_definitions()
    out.append(_default_experiment(step_size))
    out.append("  <ModelVariables>")
    index = {}
    for i, v in enumerate(lay.variables, start=1):
        index[v.vr] = i
        out.append("    <ScalarVariable" + _attrs(
            name=v.name, valueReference=v.vr, description=v.description or None,
            causality=v.causality, variability=v.variability, initial=v.initial) + ">")
        out.append("      <Real" + _attrs(
            unit=v.unit or None,
            min=None if v.min is None else _xml_number(v.min),
            max=None if v.max is None else _xml_number(v.max),
            start=None if v.start is None else _xml_number(v.start)) + "/>")
        out.append("    </ScalarVariable>")
    out.append("  </ModelVariables>")
    step, init = _dependencies(data, lay)
    outputs = [lay.vr_output + i for i in range(len(data.output_names))]
    out.append("  <ModelStructure>")
    out.append("    <Outputs>")
    for vr, deps in zip(outputs, step):
        out.append(f'      <Unknown index="{index[vr]}" '
                   f'dependencies="{" ".join(str(index[d]) for d in deps)}"/>')
    out.append("    </Outputs>")
    out.append("    <InitialUnknowns>")
    for vr, deps in zip(outputs, init):
        out.append(f'      <Unknown index="{index[vr]}" '
                   f'dependencies="{" ".join(str(index[d]) for d in deps)}"/>')
    out.append("    </InitialUnknowns>")
    out.append("  </ModelStructure>")
    out.append("</fmiModelDescription>")
    return "\n".join(out) + "\n"


def _model_description_3(data, lay, identifier, model_name, token, step_size) -> str:
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           "<fmiModelDescription" + _attrs(
               fmiVersion="3.0", modelName=model_name, instantiationToken=token,
               description=data.description, generationTool="rotormodel fmu.export_native",
               variableNamingConvention="structured") + ">",
           "  <CoSimulation" + _attrs(
               modelIdentifier=identifier, needsExecutionTool="false",
               canBeInstantiatedOnlyOncePerProcess="false", canGetAndSetFMUState="true",
               canSerializeFMUState="true", providesDirectionalDerivatives="false",
               providesAdjointDerivatives="false", providesPerElementDependencies="false",
               canHandleVariableCommunicationStepSize="true", maxOutputDerivativeOrder="0",
               providesIntermediateUpdate="false", mightReturnEarlyFromDoStep="false",
               canReturnEarlyAfterIntermediateUpdate="false", hasEventMode="false",
               providesEvaluateDiscreteStates="false") + "/>"]
    out += _unit_definitions()
    out.append(_default_experiment(step_size))
    out.append("  <ModelVariables>")
    for v in lay.variables:
        out.append("    <Float64" + _attrs(
            name=v.name, valueReference=v.vr, description=v.description or None,
            causality=v.causality, variability=v.variability, initial=v.initial,
            unit=v.unit or None,
            min=None if v.min is None else _xml_number(v.min),
            max=None if v.max is None else _xml_number(v.max),
            start=None if v.start is None else _xml_number(v.start)) + "/>")
    out.append("  </ModelVariables>")
    step, init = _dependencies(data, lay)
    outputs = [lay.vr_output + i for i in range(len(data.output_names))]
    out.append("  <ModelStructure>")
    for vr, deps in zip(outputs, step):
        out.append(f'    <Output valueReference="{vr}" dependencies="{" ".join(map(str, deps))}"/>')
    for vr, deps in zip(outputs, init):
        out.append(f'    <InitialUnknown valueReference="{vr}" '
                   f'dependencies="{" ".join(map(str, deps))}"/>')
    out.append("  </ModelStructure>")
    out.append("</fmiModelDescription>")
    return "\n".join(out) + "\n"


def _build_description(identifier: str, sources) -> str:
    files = "\n".join(f"      <SourceFile name={quoteattr(f)}/>" for f in sources)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier={quoteattr(identifier)}>
    <SourceFileSet language="C99">
{files}
    </SourceFileSet>
    <Library name="m" external="true" description="the C math library (cos, sin, log2; -lm)"/>
  </BuildConfiguration>
</fmiBuildDescription>
"""


# --------------------------------------------------------------------------
# compiling
# --------------------------------------------------------------------------

def _platform(fmi_version: str) -> tuple[str, str, list[str]]:
    """(binaries/ folder, library suffix, compiler flags) of this machine."""
    system = platform.system().lower()
    machine = platform.machine().lower()
    arch = {"amd64": "x86_64", "x86_64": "x86_64", "arm64": "aarch64", "aarch64": "aarch64",
            "i386": "x86", "i686": "x86", "x86": "x86"}.get(machine, machine)
    bits = "64" if arch in ("x86_64", "aarch64") else "32"
    if system == "darwin":
        folder = "darwin" + bits if fmi_version == "2.0" else f"{arch}-darwin"
        return folder, ".dylib", ["-dynamiclib"]
    if system == "windows":
        folder = "win" + bits if fmi_version == "2.0" else f"{arch}-windows"
        return folder, ".dll", ["-shared"]
    folder = "linux" + bits if fmi_version == "2.0" else f"{arch}-linux"
    return folder, ".so", ["-shared", "-fPIC"]


def _find_compiler() -> str | None:
    for cand in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if cand and shutil.which(cand):
            return shutil.which(cand)
    return None


def _compile(compiler: str, sources_dir: Path, c_files, out: Path, flags) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    # -O3 (vectorizes the column-wise step) without -ffast-math and, with -std=c99,
    # without FMA contraction: IEEE arithmetic in source order, so a rebuild
    # from sources/ and a restored FMU state step bit for bit the same
    cmd = [compiler, "-O3", "-std=c99", *flags, "-I", str(sources_dir),
           *(str(sources_dir / f) for f in c_files), "-o", str(out), "-lm"]
    # the compiler's own temporary files go to the export's build folder, which is
    # removed however the export ends (an interrupt kills the compiler before it
    # can delete files it put in the system's temporary directory)
    scratch = sources_dir.parent.parent / "cc_tmp"     # beside the FMU tree, not in it
    scratch.mkdir(exist_ok=True)
    env = dict(os.environ, TMPDIR=str(scratch), TMP=str(scratch), TEMP=str(scratch))
    res = subprocess.run(cmd, capture_output=True, text=True, env=env)
    shutil.rmtree(scratch, ignore_errors=True)
    if res.returncode != 0:
        raise RuntimeError(f"{_OWNER}: compiling the FMU binary failed:\n  {' '.join(cmd)}\n"
                           f"{res.stderr.strip()}")


# --------------------------------------------------------------------------
# the export
# --------------------------------------------------------------------------

def export_native(system, path, *, fmi_version: str = "2.0", speed: float | None = None,
                  max_speed: float | None = None, extrapolate_speed: bool = False,
                  step_size: float | None = None, model_name: str | None = None,
                  compile: bool = True, overwrite: bool = False,
                  force_inputs: bool = False) -> Path:
    """Write a native (C) co-simulation FMU of a linear system.

    Parameters
    ----------
    system : control.StateSpace or rotormodel.reduction.ReducedModel
        A continuous plant at one speed, a continuous or discrete controller
        (discrete: ``system.dt`` is its sample time [s]), or a reduced rotor
        model, whose FMU then takes the spin speed as the input ``speed``
        [rad/s] (``A(speed) = A0 + speed A1 + speed^2 A2``).
    path : str or os.PathLike
        The ``.fmu`` file to write.
    fmi_version : {"2.0", "3.0"}
        FMI version of the FMU.
    speed : float, optional
        For a plant ``StateSpace``: the speed it was built at [rad/s], which
        drives the unbalance force (default 0). For a reduced model: the start
        value of the ``speed`` input [rad/s] (default 0).
    max_speed : float, optional
        Largest ``|speed|`` input accepted [rad/s]; default: the ``max_speed``
        the reduced model was built for (``reduced.kept["max_speed"]``), else
        no limit. The range is written into modelDescription.xml (``min``,
        ``max`` of ``speed``) and checked at run time: a speed outside it is
        refused with fmi2Error / fmi3Error and a message naming both numbers.
    extrapolate_speed : bool
        Allow speeds beyond the reduced model's ``max_speed`` (no limit, or
        ``max_speed`` if given; a ``max_speed`` above the model's is an error
        without it).
    step_size : float, optional
        ``stepSize`` of the ``DefaultExperiment`` [s]; default the sample time
        of a discrete system, else :func:`fmu._system.default_step_size`.
    model_name : str, optional
        ``modelName`` of the FMU; its C-identifier form is the
        ``modelIdentifier`` and the library's name. Default: the file name
        without ``.fmu``.
    compile : bool
        Build ``binaries/<platform>/<modelIdentifier>`` with the system C
        compiler (``$CC``, ``cc``, ``gcc`` or ``clang``). Without a compiler
        the FMU has sources only and a ``UserWarning`` says so.
    overwrite : bool
        Replace an existing ``path``; by default an existing file is an error.
    force_inputs : bool
        Reduced model only: export the plant with the bearing forces
        ``"<amb>.f_<axis>"`` [N] as inputs in place of the currents, without
        the bearings' ``-k_s``, and with the actuator-node outputs
        ``"<amb>.actuator_<axis>"`` [m], ``"<amb>.actuator_v_<axis>"`` [m/s]
        (:meth:`rotormodel.reduction.ReducedModel.force_input_lpv`): the
        plant for the actuator FMUs of :func:`fmu.export_actuator`.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        ``path`` exists and ``overwrite`` is false; an unknown
        ``fmi_version``; a system :func:`fmu._system.export_data` refuses
        (non-finite matrices, duplicate names, no states).
    TypeError
        ``system`` is not a ``control.StateSpace`` or reduced model.
    RuntimeError
        The C compiler failed.

    Notes
    -----
    Stepping is the exact zero-order hold of the inputs held over each
    communication step of size ``h`` [s]: ``x <- Phi x + Gamma u`` with
    ``Phi = expm(A h)``, ``Gamma = int_0^h expm(A s) ds B`` (Van Loan, IEEE
    Trans. Automat. Control 23, 1978; exponential by Higham, SIAM J. Matrix
    Anal. Appl. 26, 2005, Pade 13), recomputed only when ``h`` changes by
    more than :data:`fmu._system.STEP_RTOL` relative or the speed changes.
    Outputs are ``y = C x + D u`` with the present inputs.

    The file appears at ``path`` complete or not at all: the FMU is zipped into
    a temporary file beside ``path`` and renamed over it; the build folder and
    that temporary file are removed however the export ends.
    """
    path = Path(path)
    if fmi_version not in _INTERFACE:
        raise ValueError(f"{_OWNER}: fmi_version = {fmi_version!r}: expected '2.0' or '3.0'")
    if path.exists() and not overwrite:
        raise ValueError(f"{_OWNER}: {str(path)!r} already exists; pass overwrite=True to "
                         f"replace it")
    if path.is_dir():
        raise ValueError(f"{_OWNER}: {str(path)!r} is a directory, expected an .fmu file path")
    data = export_data(system, speed=speed, max_speed=max_speed,
                       extrapolate_speed=extrapolate_speed, owner=_OWNER,
                       force_inputs=force_inputs)
    if step_size is None:
        step_size = default_step_size(data)
    elif not (np.isfinite(float(step_size)) and float(step_size) > 0.0):
        raise ValueError(f"{_OWNER}: step_size = {step_size!r}: expected a positive finite number [s]")
    step_size = float(step_size)

    stem = path.name[:-4] if path.name.lower().endswith(".fmu") else path.stem
    model_name = model_name or stem
    if not isinstance(model_name, str) or not model_name.isprintable() or not model_name.strip():
        raise ValueError(f"{_OWNER}: model_name = {model_name!r}: expected a non-empty name of "
                         "printable characters")
    identifier = _identifier(model_name)
    token = _token(data, fmi_version, identifier)
    lay = _layout(data, fmi_version)
    c_files = [_INTERFACE[fmi_version], "lti_core.c", "fmu_core.c", "model_data.c"]

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="rotormodel_fmu_"))
    partial = None
    try:
        root = tmp / "fmu"
        src = root / "sources"
        src.mkdir(parents=True)
        for f in (_INTERFACE[fmi_version], _WRAPPER[fmi_version], *_CORE_FILES, *_HEADERS[fmi_version]):
            shutil.copyfile(_C_DIR / f, src / f)
        header, body = _model_data(data, lay, identifier, token)
        (src / "model_data.h").write_text(header, encoding="utf-8")
        (src / "model_data.c").write_text(body, encoding="utf-8")
        if fmi_version == "2.0":
            md = _model_description_2(data, lay, identifier, model_name, token, c_files, step_size)
        else:
            md = _model_description_3(data, lay, identifier, model_name, token, step_size)
            (src / "buildDescription.xml").write_text(_build_description(identifier, c_files),
                                                       encoding="utf-8")
        (root / "modelDescription.xml").write_text(md, encoding="utf-8")

        if compile:
            compiler = _find_compiler()
            if compiler is None:
                warnings.warn(f"{_OWNER}: no C compiler found ($CC, cc, gcc or clang): "
                              f"{str(path)!r} has sources only (no binaries/); build it with "
                              f"'fmpy compile' where a compiler exists", UserWarning,
                              stacklevel=2)
            else:
                folder, suffix, flags = _platform(fmi_version)
                _compile(compiler, src, c_files, root / "binaries" / folder / (identifier + suffix),
                         flags)

        # zip into a temporary file on the target's filesystem, then rename: an
        # interrupted export leaves no half-written FMU at path
        partial = _temporary_beside(path)
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
            for f in sorted(p for p in root.rglob("*") if p.is_file()):
                zf.write(f, f.relative_to(root).as_posix())
        os.replace(partial, path)
        partial = None
    finally:
        if partial is not None:
            _unlink(partial)
        shutil.rmtree(tmp, ignore_errors=True)
    return path


def _temporary_beside(path: Path) -> Path:
    """A new, closed, empty file in ``path``'s folder (same filesystem: the rename is atomic)."""
    with tempfile.NamedTemporaryFile(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp",
                                     delete=False) as f:
        return Path(f.name)


def _unlink(p: Path) -> None:
    try:
        os.unlink(p)
    except FileNotFoundError:
        pass
