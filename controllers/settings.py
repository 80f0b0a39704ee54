"""Controllers from plain settings (the ``[controller]`` table of a rotor file).

A settings dict names the controller ``type`` (``"pid"`` or ``"lq"``) and the
keyword arguments of :func:`controllers.pid` or :func:`controllers.lq`. A PID
may give its gains (``kp``, ``kd``, ``ki``: a number, or a table per bearing
or axis) or, instead, the targets of :func:`controllers.tune_pid`
(``stiffness`` [N/m], ``damping_ratio`` [-], and ``mass`` [kg]: a number, a
table per bearing, or ``"auto"``, the default). ``design_speed`` [rad/s] is
the speed of the plant the controller is designed on (default 0).

A PID may also hold ``loops``: a list of settings, each with its own
``axes`` (bearings or axes), for loops that differ (an axial chain with a
roll-off beside plain radial loops); the other keys are their defaults. The
loops are designed one by one and joined into one controller block.

``mass = "auto"`` splits the rotor's mass between two radial bearings by the
lever rule about the centre of mass (each bearing carries the share of the
weight it would carry statically), and gives a thrust bearing the whole mass.
"""

from __future__ import annotations

import inspect

import numpy as np

from .lq import lq
from .pid import pid, tune_pid

_TUNING = ("stiffness", "damping_ratio", "mass")
_COMMON = ("type", "design_speed")
_LOOPS = ("loops",)


def allowed_keys(kind: str) -> tuple[str, ...]:
    """Keys a ``[controller]`` table of ``type = kind`` may hold."""
    if kind == "pid":
        params = [p for p in inspect.signature(pid).parameters if p not in ("plant", "name", "ambs")]
        return tuple(_COMMON) + tuple(params) + _TUNING + _LOOPS
    if kind == "lq":
        params = [p for p in inspect.signature(lq).parameters if p not in ("plant", "name", "Q", "R")]
        return tuple(_COMMON) + tuple(params)
    raise ValueError(f"controller type = {kind!r}: expected 'pid' or 'lq'")


def check_settings(settings: dict, owner: str = "controller settings", *,
                   magnetic_bearings=None) -> dict:
    """Settings checked against the rotor-file schema; the values as the file reader returns them.

    One schema for a ``[controller]`` table read from a file and for settings
    given in Python (:func:`rotormodel.rotorfile.check_settings`): the same
    keys, types, ranges and messages. ``magnetic_bearings`` (the rotor's)
    also checks the bearing and axis names of per-bearing tables and ``axes``.

    Raises
    ------
    ValueError
        (a ``rotormodel.rotorfile.RotorFileError``) naming ``owner``, the table and the key.
    """
    from rotormodel.rotorfile import check_settings as schema_check

    return dict(schema_check("controller", settings, magnetic_bearings=magnetic_bearings,
                             source=owner))


def _restrict(table: dict, axes) -> dict:
    """The entries of a per-bearing / per-axis table that belong to ``axes``."""
    axes = [axes] if isinstance(axes, str) else list(axes)
    bearings = {a.split(".")[0] for a in axes}
    return {k: v for k, v in table.items() if k in axes or k.split(".")[0] in bearings}


def join(controllers, *, name: str = "amb_controller"):
    """Controllers of disjoint axes as one block (block diagonal, signals by name)."""
    import control

    ins = [str(x) for c in controllers for x in c.input_labels]
    outs = [str(x) for c in controllers for x in c.output_labels]
    for pool, what in ((ins, "input"), (outs, "output")):
        dup = sorted({x for x in pool if pool.count(x) > 1})
        if dup:
            raise ValueError(f"join: {what}s {dup} appear in more than one controller")
    dts = {c.dt for c in controllers}
    if len(dts) > 1:
        raise ValueError(f"join: the controllers have different sample times {sorted(map(str, dts))}")
    both = control.append(*controllers)
    out = control.ss(both.A, both.B, both.C, both.D, controllers[0].dt, inputs=ins, outputs=outs,
                     name=name)
    if out.dt:
        # a sampled controller's analog ends travel with its law (controllers.loop)
        from .loop import AnalogEnds

        out.analog = AnalogEnds.joined(AnalogEnds.of(c) for c in controllers)
    return out


def auto_masses(rotor, bearing_names=None) -> dict:
    """Mass per AMB [kg] for :func:`tune_pid`: lever rule for two radial bearings.

    Parameters
    ----------
    rotor : rotormodel.Rotor
    """
    z = rotor.node_positions
    parts = [(e.mass, 0.5 * (z[i] + z[i + 1])) for i, e in enumerate(rotor.shaft)]
    parts += [(d.mass, z[d.node]) for d in rotor.discs]
    parts += [(r.mass, z[r.node if r.disc is None else r.disc.node]) for r in rotor.blade_rows]
    m = sum(p[0] for p in parts)
    z_cg = sum(p[0] * p[1] for p in parts) / m
    ambs = [b for b in rotor.magnetic_bearings if bearing_names is None or b.name in bearing_names]
    radial = [b for b in ambs if set(b.axes) & {"x", "y"}]
    out = {b.name: m for b in ambs if not set(b.axes) & {"x", "y"}}
    if len(radial) == 1:
        out[radial[0].name] = m
    elif len(radial) == 2:
        a, b = radial
        za, zb = z[a.node], z[b.node]
        if za == zb:
            raise ValueError(f"mass = 'auto': bearings {a.name!r} and {b.name!r} sit at the same "
                             "node; give the mass per bearing")
        out[a.name] = m * (zb - z_cg) / (zb - za)
        out[b.name] = m * (z_cg - za) / (zb - za)
        for name in (a.name, b.name):
            if out[name] <= 0:
                raise ValueError(f"mass = 'auto': the centre of mass ({z_cg:.4g} m) lies outside "
                                 f"the bearing span; give the mass per bearing")
    elif radial:
        raise ValueError(f"mass = 'auto' handles one or two radial bearings, not {len(radial)}; "
                         "give the mass per bearing")
    return out


def design(reduced, settings: dict, *, rotor=None, name: str = "amb_controller"):
    """The controller the settings describe, designed on ``reduced`` at ``design_speed``.

    Parameters
    ----------
    reduced : rotormodel.ReducedModel
        The plant (its ``state_space(design_speed)`` is the design plant).
    settings : dict
        See the module docstring.
    rotor : rotormodel.Rotor, optional
        Needed for ``mass = "auto"`` (default: ``reduced.model``'s rotor if known).

    Returns
    -------
    control.StateSpace
    """
    ambs = rotor.magnetic_bearings if rotor is not None else None
    s = check_settings(settings, magnetic_bearings=ambs)
    if s.get("loops"):
        loops = s.pop("loops")
        parts = [design(reduced, {**s, **loop}, rotor=rotor, name=f"{name}_{k}")
                 for k, loop in enumerate(loops, 1)]
        return join(parts, name=name)
    s.pop("loops", None)
    kind = s.pop("type")
    speed = float(s.pop("design_speed", 0.0))
    if not np.isfinite(speed):
        raise ValueError(f"controller: design_speed = {speed!r}: expected a finite speed [rad/s]")
    plant = reduced.state_space(speed)
    if kind == "lq":
        return lq(plant, name=name, **s)
    if s.get("axes"):
        # per-bearing tables of a loop's settings may name bearings of other loops
        for key in ("kp", "kd", "ki", "stiffness", "damping_ratio", "mass"):
            if isinstance(s.get(key), dict):
                s[key] = _restrict(s[key], s["axes"])
    if "stiffness" in s:
        mass = s.pop("mass", "auto")
        stiffness = s.pop("stiffness")
        zeta = s.pop("damping_ratio")
        if isinstance(mass, str):
            if mass != "auto":
                raise ValueError(f"controller: mass = {mass!r}: expected a number [kg], a table "
                                 "per bearing, or 'auto'")
            if rotor is None:
                raise ValueError("controller: mass = 'auto' needs the rotor (pass rotor=)")
            mass = auto_masses(rotor)
            if s.get("axes"):
                mass = _restrict(mass, s["axes"])
        gains = tune_pid(reduced, mass=mass, stiffness=stiffness, damping_ratio=zeta,
                         ki=s.pop("ki", 0.0), axes=s.get("axes"))
        s.update(kp=gains.kp, kd=gains.kd, ki=gains.ki)
    return pid(plant, name=name, **s)
