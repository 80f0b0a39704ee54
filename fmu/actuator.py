"""Native FMI co-simulation FMU of one magnetic bearing's nonlinear actuator.

:func:`export_actuator` writes an FMU (FMI 2.0 or 3.0 co-simulation) whose
binary is compiled from the fixed C files ``fmu/c/amb_actuator.c`` (the
equations, which mirror :mod:`controllers.actuators` line by line) and
``amb_fmi2.c`` / ``amb_fmi3.c`` (the FMI plumbing of :mod:`fmu.native`'s
``lti_fmi2.c`` / ``lti_fmi3.c`` with the core renamed), plus a generated
``model_data.c`` / ``model_data.h`` holding the bearing's names, parameter
start values and value references. Sources and FMI headers travel in
``sources/``.

Variables (docs/fmu.md, "Actuator FMU"), for a bearing ``amb_a`` with axes
``a`` in ``x, y`` (or ``z``):

- inputs ``amb_a.i_<a>`` [A] (commanded current), ``amb_a.actuator_<a>``
  [m], ``amb_a.actuator_v_<a>`` [m/s] (rotor at the actuator node),
  ``speed`` [rad/s], ``amb_a.levitation`` [-];
- outputs ``amb_a.f_<a>`` [N] (magnet pair + touchdown), ``amb_a.current_<a>``
  [A], ``amb_a.touchdown_f_<a>`` [N];
- parameters (fixed, with units): :data:`PARAMETERS`.

Value references: ``0`` is ``time`` (FMI 3 only), then the inputs from ``1``
in the order above, the outputs, and the parameters, without gaps.
"""

from __future__ import annotations

import hashlib
import math
import os
import shutil
import tempfile
import uuid
import warnings
import zipfile
from pathlib import Path

from . import native as _n

__all__ = ["export_actuator", "PARAMETERS"]

_OWNER = "fmu.export_actuator"
_CORE_FILES = ("amb_actuator.c", "amb_actuator.h", "fmu_core.c", "fmu_core.h")
_INTERFACE = {"2.0": "amb_fmi2.c", "3.0": "amb_fmi3.c"}

#: FMU parameters in value-reference order: (suffix, Actuator attribute or
#: derived property, unit, description). Order matches ``AMB_P_*`` in amb_actuator.h.
PARAMETERS = (
    ("force_constant", "force_constant", "N.m2/A2", "k = mu0 N^2 A cos(alpha) / 4 of the magnet pair"),
    ("bias_current", "bias_current", "A", "bias current i0"),
    ("air_gap", "air_gap", "m", "nominal air gap g0"),
    ("saturation_ratio", "saturation_ratio", "A/m",
     "cap of coil current over gap, 2 B_sat / (mu0 N) (INF: no saturation)"),
    ("max_current", "max_current", "A", "rated control current (INF: no limit)"),
    ("amplifier_time_constant", "amplifier_time_constant", "s",
     "time constant of the amplifier's current loop (0: ideal)"),
    ("slew_rate", "slew_rate", "A/s", "largest current rate V_max / L (INF: no limit)"),
    ("touchdown_clearance", "touchdown_clearance", "m",
     "radial clearance of the touchdown bearing (INF: none)"),
    ("touchdown_stiffness", "touchdown_stiffness", "N/m", "contact stiffness"),
    ("touchdown_damping", "touchdown_damping", "N.s/m", "contact damping"),
    ("touchdown_friction", "touchdown_friction", "", "Coulomb friction coefficient"),
    ("touchdown_radius", "touchdown_radius", "m", "journal radius at the contact"),
)

_UNITS = dict(_n._UNIT_DEFINITIONS)
_UNITS.update({
    "m/s": {"m": 1, "s": -1},
    "A/s": {"A": 1, "s": -1},
    "A/m": {"A": 1, "m": -1},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "N.m2/A2": {"kg": 1, "m": 3, "s": -2, "A": -2},
})


def _xml_number(v: float) -> str:
    v = float(v)
    if math.isinf(v):
        return "INF" if v > 0 else "-INF"   # xs:double spelling
    return repr(v)


def _variables(act, fmi_version: str):
    name, axes = act.name, act.axes
    V = _n._Variable
    v, vr = [], 1
    if fmi_version == "3.0":
        v.append(V("time", 0, "independent", "continuous", unit="s", description="simulation time"))
    inputs = ([(f"{name}.i_{a}", "A", f"commanded control current, axis {a}") for a in axes]
              + [(f"{name}.actuator_{a}", "m", f"rotor displacement at the actuator, axis {a}")
                 for a in axes]
              + [(f"{name}.actuator_v_{a}", "m/s", f"rotor velocity at the actuator, axis {a}")
                 for a in axes]
              + [("speed", "rad/s", "spin speed (journal slip at the touchdown bearing)"),
                 (f"{name}.levitation", "", "1: levitation on, 0: every coil current off")])
    outputs = ([(f"{name}.f_{a}", "N", f"force on the rotor (magnet pair + touchdown), axis {a}")
                for a in axes]
               + [(f"{name}.current_{a}", "A", f"control current in the coils, axis {a}")
                  for a in axes]
               + [(f"{name}.touchdown_f_{a}", "N", f"touchdown contact force, axis {a}")
                  for a in axes])
    vr_input = vr
    for nm, unit, desc in inputs:
        start = 1.0 if nm.endswith(".levitation") else 0.0
        v.append(V(nm, vr, "input", "continuous", unit, start=start, description=desc,
                   min=0.0 if nm.endswith(".levitation") else None,
                   max=1.0 if nm.endswith(".levitation") else None))
        vr += 1
    vr_output = vr
    for nm, unit, desc in outputs:
        v.append(V(nm, vr, "output", "continuous", unit, initial="calculated", description=desc))
        vr += 1
    vr_parameter = vr
    starts = []
    for suffix, attr, unit, desc in PARAMETERS:
        value = float(getattr(act, attr))
        starts.append(value)
        v.append(V(f"{name}.{suffix}", vr, "parameter", "fixed", unit, start=value,
                   initial="exact", description=desc))
        vr += 1
    return (tuple(v), [x[0] for x in inputs], [x[0] for x in outputs], starts,
            vr_input, vr_output, vr_parameter)


def _token(act, fmi_version, identifier) -> str:
    h = hashlib.sha256()
    for part in (fmi_version, identifier, repr(act)):
        h.update(part.encode("utf-8"))
        h.update(b"\1")
    return "{" + str(uuid.UUID(bytes=h.digest()[:16])) + "}"


def _model_data(act, identifier, token, inputs, outputs, starts, vr_time, vr_input, vr_output,
                vr_parameter):
    from controllers.actuators import FRICTION_SLIP_SPEED

    header = f"""/* model_data.h - generated by rotormodel's fmu.export_actuator; do not edit. */
#ifndef MODEL_DATA_H
#define MODEL_DATA_H

#include "amb_actuator.h"

#define MODEL_IDENTIFIER_STRING {_n._c_string(identifier)}
#define MODEL_TOKEN {_n._c_string(token)}

#endif
"""

    def strings(nm, items):
        body = ",\n    ".join(_n._c_string(s) for s in items)
        return f"static const char *const {nm}[{len(items)}] = {{\n    {body}\n}};\n"

    body = (f"/* model_data.c - generated by rotormodel's fmu.export_actuator; do not edit.\n"
            f" * actuator of magnetic bearing {_n.printable(act.name)}; values written with %.17g. */\n"
            "#include <math.h>\n#include <stddef.h>\n\n#include \"model_data.h\"\n\n"
            + strings("input_names", inputs) + strings("output_names", outputs)
            + strings("parameter_names", [f"{act.name}.{p[0]}" for p in PARAMETERS])
            + _n._c_array("parameter_start", starts)
            + f"""
FMU_INTERNAL const AmbModel amb_model = {{
    MODEL_IDENTIFIER_STRING, MODEL_TOKEN,
    {len(act.axes)},                    /* axes */
    {_n._c_double(FRICTION_SLIP_SPEED)}, /* friction slip speed [m/s] (controllers.actuators) */
    input_names, output_names, parameter_names, parameter_start,
    {vr_time}, {vr_input}u, {vr_output}u, {vr_parameter}u
}};
""")
    return header, body


def _unit_lines() -> list[str]:
    out = ["  <UnitDefinitions>"]
    for name, base in _UNITS.items():
        exps = "".join(f' {k}="{e}"' for k, e in base.items())
        out.append(f"    <Unit name={_n.quoteattr(name)}><BaseUnit{exps}/></Unit>")
    out.append("  </UnitDefinitions>")
    out.append("  <LogCategories>")
    for name, desc in _n._LOG_CATEGORIES:
        out.append(f"    <Category{_n._attrs(name=name, description=desc)}/>")
    out.append("  </LogCategories>")
    return out


def _deps(act, variables):
    """Output -> the inputs it depends on (direct feedthrough), by value reference."""
    by_name = {v.name: v.vr for v in variables}
    n, axes = act.name, act.axes
    contact = ([by_name[f"{n}.actuator_{a}"] for a in axes]
               + [by_name[f"{n}.actuator_v_{a}"] for a in axes] + [by_name["speed"]])
    out = {}
    for a in axes:
        cmd = by_name[f"{n}.i_{a}"]
        out[by_name[f"{n}.f_{a}"]] = sorted(contact + [cmd, by_name[f"{n}.levitation"]])
        out[by_name[f"{n}.current_{a}"]] = [cmd]
        out[by_name[f"{n}.touchdown_f_{a}"]] = sorted(contact)
    params = [v.vr for v in variables if v.causality == "parameter"]
    return out, params


def _md(act, variables, identifier, model_name, token, sources, step_size, fmi_version) -> str:
    desc = f"rotormodel nonlinear actuator and touchdown bearing of {act.name}"
    deps, params = _deps(act, variables)
    A = _n._attrs
    if fmi_version == "2.0":
        out = ['<?xml version="1.0" encoding="UTF-8"?>',
               "<fmiModelDescription" + A(
                   fmiVersion="2.0", modelName=model_name, guid=token, description=desc,
                   generationTool="rotormodel fmu.export_actuator",
                   variableNamingConvention="structured", numberOfEventIndicators="0") + ">",
               "  <CoSimulation" + A(
                   modelIdentifier=identifier, needsExecutionTool="false",
                   canHandleVariableCommunicationStepSize="true", canInterpolateInputs="false",
                   maxOutputDerivativeOrder="0", canRunAsynchronuously="false",
                   canBeInstantiatedOnlyOncePerProcess="false",
                   canNotUseMemoryManagementFunctions="false", canGetAndSetFMUstate="true",
                   canSerializeFMUstate="true", providesDirectionalDerivative="false") + ">",
               "    <SourceFiles>"]
        out += [f"      <File name={_n.quoteattr(f)}/>" for f in sources]
        out += ["    </SourceFiles>", "  </CoSimulation>"]
    else:
        out = ['<?xml version="1.0" encoding="UTF-8"?>',
               "<fmiModelDescription" + A(
                   fmiVersion="3.0", modelName=model_name, instantiationToken=token,
                   description=desc, generationTool="rotormodel fmu.export_actuator",
                   variableNamingConvention="structured") + ">",
               "  <CoSimulation" + A(
                   modelIdentifier=identifier, needsExecutionTool="false",
                   canBeInstantiatedOnlyOncePerProcess="false", canGetAndSetFMUState="true",
                   canSerializeFMUState="true", providesDirectionalDerivatives="false",
                   providesAdjointDerivatives="false", providesPerElementDependencies="false",
                   canHandleVariableCommunicationStepSize="true", maxOutputDerivativeOrder="0",
                   providesIntermediateUpdate="false", mightReturnEarlyFromDoStep="false",
                   canReturnEarlyAfterIntermediateUpdate="false", hasEventMode="false",
                   providesEvaluateDiscreteStates="false") + "/>"]
    out += _unit_lines()
    out.append(f'  <DefaultExperiment startTime="0.0" stepSize="{_xml_number(step_size)}"/>')
    out.append("  <ModelVariables>")
    index = {}
    for i, v in enumerate(variables, start=1):
        index[v.vr] = i
        num = dict(unit=v.unit or None,
                   min=None if v.min is None else _xml_number(v.min),
                   max=None if v.max is None else _xml_number(v.max),
                   start=None if v.start is None else _xml_number(v.start))
        if fmi_version == "2.0":
            out.append("    <ScalarVariable" + A(
                name=v.name, valueReference=v.vr, description=v.description or None,
                causality=v.causality, variability=v.variability, initial=v.initial) + ">")
            out.append("      <Real" + A(**num) + "/>")
            out.append("    </ScalarVariable>")
        else:
            out.append("    <Float64" + A(
                name=v.name, valueReference=v.vr, description=v.description or None,
                causality=v.causality, variability=v.variability, initial=v.initial,
                **num) + "/>")
    out.append("  </ModelVariables>")
    out.append("  <ModelStructure>")
    if fmi_version == "2.0":
        for tag, extra in (("Outputs", []), ("InitialUnknowns", params)):
            out.append(f"    <{tag}>")
            for vr, d in deps.items():
                ds = " ".join(str(index[x]) for x in sorted(d + extra))
                out.append(f'      <Unknown index="{index[vr]}" dependencies="{ds}"/>')
            out.append(f"    </{tag}>")
    else:
        for tag, extra in (("Output", []), ("InitialUnknown", params)):
            for vr, d in deps.items():
                ds = " ".join(map(str, sorted(d + extra)))
                out.append(f'    <{tag} valueReference="{vr}" dependencies="{ds}"/>')
    out.append("  </ModelStructure>")
    out.append("</fmiModelDescription>")
    return "\n".join(out) + "\n"


def export_actuator(actuator, path, *, fmi_version: str = "2.0", step_size: float | None = None,
                    model_name: str | None = None, compile: bool = True,
                    overwrite: bool = False) -> Path:
    """Write the native (C) co-simulation FMU of one bearing's actuator.

    Parameters
    ----------
    actuator : controllers.actuators.Actuator
        Its fields are the start values of the FMU's parameters (derived
        ones: ``saturation_ratio = 2 B_sat / (mu_0 N)`` [A/m],
        ``slew_rate = V_max / L`` [A/s]).
    path : str or os.PathLike
        The ``.fmu`` file to write.
    fmi_version : {"2.0", "3.0"}
    step_size : float, optional
        ``stepSize`` of the ``DefaultExperiment`` [s]; default 2e-5 s, the
        step of :func:`controllers.simulate`.
    model_name : str, optional
        Default: the file name without ``.fmu``.
    compile : bool
        Build the binary with the system C compiler (a ``UserWarning`` and a
        sources-only FMU without one).
    overwrite : bool
        Replace an existing ``path``.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ValueError
        ``path`` exists without ``overwrite``; unknown ``fmi_version``; a
        non-positive ``step_size``; a bearing name that makes invalid FMI names.
    TypeError
        ``actuator`` is not an :class:`~controllers.actuators.Actuator`.
    RuntimeError
        The C compiler failed.
    """
    from controllers.actuators import Actuator

    path = Path(path)
    if not isinstance(actuator, Actuator):
        raise TypeError(f"{_OWNER}: actuator: expected a controllers.actuators.Actuator, got "
                        f"{type(actuator).__name__}")
    if fmi_version not in _INTERFACE:
        raise ValueError(f"{_OWNER}: fmi_version = {fmi_version!r}: expected '2.0' or '3.0'")
    if path.exists() and not overwrite:
        raise ValueError(f"{_OWNER}: {str(path)!r} already exists; pass overwrite=True to replace it")
    if path.is_dir():
        raise ValueError(f"{_OWNER}: {str(path)!r} is a directory, expected an .fmu file path")
    step_size = 2e-5 if step_size is None else step_size
    if not (isinstance(step_size, (int, float)) and math.isfinite(step_size) and step_size > 0):
        raise ValueError(f"{_OWNER}: step_size = {step_size!r}: expected a positive finite number [s]")
    stem = path.name[:-4] if path.name.lower().endswith(".fmu") else path.stem
    model_name = model_name or stem
    if not isinstance(model_name, str) or not model_name.isprintable() or not model_name.strip():
        raise ValueError(f"{_OWNER}: model_name = {model_name!r}: expected a non-empty name of "
                         "printable characters")
    identifier = _n._identifier(model_name)
    token = _token(actuator, fmi_version, identifier)
    variables, inputs, outputs, starts, vr_in, vr_out, vr_par = _variables(actuator, fmi_version)
    vr_time = "0u" if fmi_version == "3.0" else "(unsigned int)-1"
    c_files = [_INTERFACE[fmi_version], "amb_actuator.c", "fmu_core.c", "model_data.c"]

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix="rotormodel_amb_"))
    partial = None
    try:
        root = tmp / "fmu"
        src = root / "sources"
        src.mkdir(parents=True)
        for f in (_INTERFACE[fmi_version], _n._WRAPPER[fmi_version], *_CORE_FILES, *_n._HEADERS[fmi_version]):
            shutil.copyfile(_n._C_DIR / f, src / f)
        header, body = _model_data(actuator, identifier, token, inputs, outputs, starts, vr_time,
                                   vr_in, vr_out, vr_par)
        (src / "model_data.h").write_text(header, encoding="utf-8")
        (src / "model_data.c").write_text(body, encoding="utf-8")
        md = _md(actuator, variables, identifier, model_name, token, c_files, float(step_size),
                 fmi_version)
        if fmi_version == "3.0":
            (src / "buildDescription.xml").write_text(_n._build_description(identifier, c_files),
                                                       encoding="utf-8")
        (root / "modelDescription.xml").write_text(md, encoding="utf-8")
        if compile:
            compiler = _n._find_compiler()
            if compiler is None:
                warnings.warn(f"{_OWNER}: no C compiler found ($CC, cc, gcc or clang): "
                              f"{str(path)!r} has sources only", UserWarning, stacklevel=2)
            else:
                folder, suffix, flags = _n._platform(fmi_version)
                _n._compile(compiler, src, c_files,
                            root / "binaries" / folder / (identifier + suffix), flags)
        partial = _n._temporary_beside(path)
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as zf:
            for f in sorted(p for p in root.rglob("*") if p.is_file()):
                zf.write(f, f.relative_to(root).as_posix())
        os.replace(partial, path)
        partial = None
    finally:
        if partial is not None:
            _n._unlink(partial)
        shutil.rmtree(tmp, ignore_errors=True)
    return path
