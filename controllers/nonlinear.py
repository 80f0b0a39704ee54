"""Nonlinear closed-loop simulation of an AMB rotor: loads and the loop.

:func:`simulate_nonlinear` closes the loop of a reduced plant with force
inputs (:meth:`rotormodel.ReducedModel.force_input_lpv`), the nonlinear
actuators and touchdown bearings of :mod:`controllers.actuators` (their
equations and their notes are there) and a discrete controller;
:func:`gravity_load` and :func:`rigid_translation` build the static loads.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import math

import numpy as np

from rotormodel.signals import Signal

from .actuators import Actuator, _bad, _pair_force, actuators_for

__all__ = ["GRAVITY", "SCENARIOS", "gravity_load", "rigid_translation", "simulate_nonlinear"]

if TYPE_CHECKING:  # annotations only
    from typing import Sequence

    from control import StateSpace

    from rotormodel.model import Model
    from rotormodel.reduced_model import ReducedModel

    from .simulation import TimeResponse

# ----------------------------------------------------------------------
# loads and the closed loop
# ----------------------------------------------------------------------

GRAVITY = 9.80665
"""Standard gravity [m/s^2]."""


def gravity_load(reduced: ReducedModel, *, g: float = GRAVITY, direction: str = "y") -> np.ndarray:
    """Weight of the rotor on the reduced coordinates [N]: ``-g V^T M r``.

    ``r`` is the rigid translation of the whole rotor along ``direction``
    (1 on the shaft's translation DOFs, the other DOFs -- blades, flexible
    discs -- following statically, ``K_oo r_o = -K_os r_s`` with the rotor's
    own stiffness ``K - K_support`` at rest), so that ``r^T M r`` is the
    rotor's mass.

    Parameters
    ----------
    reduced : rotormodel.ReducedModel
        It must keep its full model (``reduced.model``).
    g : float
        Gravitational acceleration [m/s^2], along ``-direction``.
    direction : {"x", "y", "z"}
        The axis the weight acts along (downward is its negative side).

    Returns
    -------
    numpy.ndarray
        Generalized forces on the reduced coordinates, shape
        ``(reduced.basis.shape[1],)`` [N on translations, N m on rotations].

    Raises
    ------
    ValueError
        ``reduced.model`` is None, or ``direction`` is none of the three axes.
    """
    import scipy.sparse.linalg as spla

    model = reduced.model
    if model is None:
        raise _bad("gravity_load", "reduced.model", None, "the reduced model lost its full model")
    if direction not in ("x", "y", "z"):
        raise _bad("gravity_load", "direction", direction, "expected 'x', 'y' or 'z'")
    r = rigid_translation(model, direction)
    return -g * (reduced.basis.T @ (model.M @ r))


def rigid_translation(model: Model, direction: str) -> np.ndarray:
    """Full-model DOF vector of a unit rigid translation along ``direction`` [m].

    The shaft nodes move by 1 m along ``direction``; the other DOFs (blades,
    flexible discs) follow statically, ``K_oo r_o = -K_os r_s``, with the
    rotor's own stiffness ``K - K_support``.

    Parameters
    ----------
    model : rotormodel.Model
    direction : {"x", "y", "z"}
        Axis of the translation.

    Returns
    -------
    numpy.ndarray
        One value per DOF of ``model`` (``model.n_dofs``): 1 on the shaft's
        ``direction`` DOFs [m], 0 on its other ones, the static response on
        the rest [m or rad].

    Raises
    ------
    ValueError
        For a ``direction`` other than ``"x"``, ``"y"``, ``"z"``.
    """
    import scipy.sparse.linalg as spla

    if direction not in ("x", "y", "z"):
        raise _bad("rigid_translation", "direction", direction, "expected 'x', 'y' or 'z'")
    dofs = model.dofs
    is_shaft = dofs.mask(component="shaft")
    shaft = np.flatnonzero(is_shaft)
    other = np.flatnonzero(~is_shaft)
    r = np.zeros(dofs.n_dofs)
    r[is_shaft & dofs.mask(kinds=(direction,))] = 1.0
    if other.size:
        K = (model.K - model.K_support).tocsr() if model.K_support is not None else model.K.tocsr()
        Koo = K[other][:, other].tocsc()
        Kos = K[other][:, shaft]
        r[other] = spla.spsolve(Koo, -(Kos @ r[shaft]))
    return r


SCENARIOS = ("step", "unbalance", "drop", "lift-off")


def _zoh(A, B, h):
    import scipy.linalg as la

    n, m = B.shape
    E = la.expm(np.block([[A, B], [np.zeros((m, n + m))]]) * h)
    return E[:n, :n], E[:n, n:]


def simulate_nonlinear(reduced: ReducedModel, controller: StateSpace, scenario: str = "step", *,
                       actuators: Sequence[Actuator] | None = None,
                       speed: float = 0.0, t_end: float = 0.05, dt: float = 2e-5,
                       unbalance: float = 1e-5, site: str | None = None, step_force: float = 10.0,
                       step_input: str | None = None, gravity: bool | None = None,
                       drop_time: float | None = None, extrapolate: bool = False) -> TimeResponse:
    """Closed-loop time response with the nonlinear actuators and touchdown bearings.

    The plant is ``reduced.force_input_lpv()`` (bearing forces in, without the
    linear force law); each bearing's force is that of its :class:`Actuator`
    (magnet pair, amplifier, touchdown contact). At small amplitude the
    response equals :func:`controllers.simulate`'s linear one (tested to
    1e-9 relative).

    Parameters
    ----------
    reduced : rotormodel.ReducedModel
    controller : control.StateSpace
        Continuous controller from sensor readings to current commands.
    scenario : {"step", "unbalance", "drop", "lift-off"}
        ``"step"``: a step force ``step_force`` [N] on ``step_input`` at
        ``t = 0`` (a large one drives the currents into their limit);
        ``"unbalance"``: the unbalance ``U speed^2 (cos, sin)(speed t)`` at
        ``site``; ``"drop"``: levitated under gravity (from the linear loop's
        static equilibrium), every coil switched off at ``drop_time``
        (default ``t_end / 5``), the rotor falls into the touchdown bearings
        at ``speed``; ``"lift-off"``: the rotor at rest on the touchdown
        bearings under gravity (static equilibrium of the contact springs),
        levitation on at ``t = 0``.
    actuators : sequence of Actuator, optional
        One per magnetic bearing (any order, matched by name); default
        :func:`actuators_for` ``(reduced)`` (the bearings must then carry a
        bias current or an air gap).
    speed : float
        Spin speed [rad/s], constant.
    t_end, dt : float
        Duration and step [s].
    unbalance : float
        ``U`` [kg m] for ``"unbalance"`` (also applied in ``"drop"``).
    site, step_force, step_input
        As in :func:`controllers.simulate`.
    gravity : bool, optional
        Weight along ``-y`` (:func:`gravity_load`); default on for
        ``"drop"`` and ``"lift-off"``, off otherwise.
    drop_time : float, optional
        ``"drop"``: the time the coils are switched off [s]; default
        ``t_end / 5``.
    extrapolate : bool
        Accept a speed above the reduced model's ``max_speed``.

    Returns
    -------
    controllers.simulation.TimeResponse
        ``outputs``: sensor readings and actuator-node displacements
        ``"<amb>.actuator_<axis>"`` [m]; ``currents``: the coil control
        currents [A] (after the amplifier and its limits); ``forces``: the
        disturbance forces, the bearing forces ``"<amb>.f_<axis>"`` and
        their touchdown share ``"<amb>.touchdown_f_<axis>"`` [N]; ``info``:
        ``"commands"`` (the controller's current commands [A]),
        ``"levitation"``, ``"dt"``, ``"scenario"`` settings.

    Notes
    -----
    Time stepping: the loop with the linear force law (plant, ``f = k_i i +
    k_s x``, the amplifier's linear part ``i' = (i_c - i) / tau``,
    controller) is discretized by exact zero-order hold like
    :func:`controllers.simulate`; the nonlinear remainder (true force minus
    linear force, true amplifier rate minus linear rate) is held over each
    step at its start-of-step value (exponential Euler: first order in ``dt``
    for the remainder, exact for the linear part). Convergence in ``dt`` is
    tested.
    """
    from rotormodel.speed_range import check_speed_range
    from rotormodel.state_space import control_name

    from .simulation import TimeResponse

    o = "simulate_nonlinear"
    if scenario not in SCENARIOS:
        raise _bad(o, "scenario", scenario, f"expected one of {SCENARIOS}")
    for nm, v in (("t_end", t_end), ("dt", dt)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise _bad(o, nm, v, "expected a positive duration [s]")
    if not (isinstance(speed, (int, float)) and math.isfinite(speed)):
        raise _bad(o, "speed", speed, "expected a finite speed [rad/s]")
    if controller.dt not in (0, None):
        raise _bad(o, "controller.dt", controller.dt,
                   "expected a continuous controller (a sampled one: controllers.simulate)")
    n_steps = int(round(t_end / dt))
    if n_steps < 2:
        raise _bad(o, "t_end", t_end, f"shorter than two steps of {dt} s")
    if n_steps > 2_000_000:
        raise _bad(o, "t_end", t_end, f"{n_steps} steps of {dt} s; use a larger dt or shorter t_end")
    check_speed_range(reduced, [speed], extrapolate=extrapolate, owner=o)
    if gravity is None:
        gravity = scenario in ("drop", "lift-off")
    if drop_time is None:
        drop_time = t_end / 5.0

    rotor = reduced.model.rotor
    if actuators is None:
        actuators = actuators_for(rotor)
    by_name = {a.name: a for a in actuators}
    missing = [b.name for b in rotor.magnetic_bearings if b.name not in by_name]
    if missing:
        raise _bad(o, "actuators", [a.name for a in actuators],
                   f"no actuator for the magnetic bearings {missing}")

    fam = reduced.force_input_lpv()
    ins, outs = list(fam.input_names), list(fam.output_names)
    # one entry per bearing axis, in the rotor's order: the structure is carried, not parsed
    axes = []
    for b in rotor.magnetic_bearings:
        act = by_name[b.name]
        for k, (axis, iname) in enumerate(zip(b.axes, b.input_names)):
            axes.append(dict(act=act, k=k, axis=axis, command=control_name(iname),
                             name=iname, f=ins.index(Signal(b.name, f"f_{axis}")),
                             touchdown=Signal(b.name, f"touchdown_f_{axis}"),
                             xa=outs.index(Signal(b.name, f"actuator_{axis}")),
                             va=outs.index(Signal(b.name, f"actuator_v_{axis}"))))
    n_ax = len(axes)
    c_out = [str(s) for s in controller.output_labels]
    c_in = [str(s) for s in controller.input_labels]
    sensor = {control_name(n): i for i, n in enumerate(reduced.output_names)}
    for s in c_in:
        if s not in sensor:
            raise _bad(o, "controller input", s, f"not a sensor of the plant {list(reduced.output_names)}")
    for ax in axes:
        if ax["command"] not in c_out:
            raise _bad(o, "controller", c_out, f"has no output {ax['command']!r} for the actuator")
    iy = [sensor[s] for s in c_in]
    perm = [c_out.index(ax["command"]) for ax in axes]
    free = [j for j in range(len(ins)) if j not in {ax["f"] for ax in axes}]

    # disturbances
    time = np.arange(n_steps + 1) * dt
    D = np.zeros((n_steps + 1, len(free)))
    free_names = [ins[j] for j in free]
    sites = [n[:-4] for n in free_names if n.endswith(".f_x") and n[:-4] + ".f_y" in free_names]
    if scenario in ("unbalance", "drop") and (scenario == "unbalance" or unbalance > 0) and sites:
        s = site if site is not None else sites[0]
        if s not in sites:
            raise _bad(o, "site", s, f"expected one of {sites}")
        D[:, free_names.index(s + ".f_x")] = unbalance * speed**2 * np.cos(speed * time)
        D[:, free_names.index(s + ".f_y")] = unbalance * speed**2 * np.sin(speed * time)
    elif scenario == "unbalance":
        raise _bad(o, "site", site, "the plant has no force input pair <name>.f_x/f_y")
    if scenario == "step":
        si = step_input if step_input is not None else (free_names[0] if free_names else None)
        if si not in free_names:
            raise _bad(o, "step_input", si, f"expected one of {free_names}")
        D[:, free_names.index(si)] = step_force

    A_f = fam.A(speed)
    n_p = A_f.shape[0]
    n_q = n_p // 2
    Ba = fam.B[:, [ax["f"] for ax in axes]]
    Bd = fam.B[:, free]
    Cs = fam.C[iy]
    Ca = fam.C[[ax["xa"] for ax in axes]]
    Cv = fam.C[[ax["va"] for ax in axes]]
    Ac, Bc, Cc, Dc = (np.asarray(x, float) for x in (controller.A, controller.B, controller.C,
                                                    controller.D))
    Cc, Dc = Cc[perm], Dc[perm]
    n_c = Ac.shape[0]
    Ki = np.diag([ax["act"].k_i for ax in axes])
    Ks = np.diag([ax["act"].k_s for ax in axes])
    tau = np.array([ax["act"].amplifier_time_constant for ax in axes])
    dyn = np.flatnonzero(tau > 0)
    n_a = dyn.size
    P0 = np.diag((tau == 0).astype(float))
    P1 = np.zeros((n_ax, n_a))
    P1[dyn, np.arange(n_a)] = 1.0
    R = np.zeros((n_a, n_ax))
    R[np.arange(n_a), dyn] = 1.0
    Tinv = np.diag(1.0 / tau[dyn]) if n_a else np.zeros((0, 0))
    # command c = Cc xc + Dc Cs x; current i = P0 c + P1 ia; f_lin = Ki i + Ks Ca x
    A_L = np.block([
        [A_f + Ba @ (Ki @ P0 @ Dc @ Cs + Ks @ Ca), Ba @ Ki @ P0 @ Cc, Ba @ Ki @ P1],
        [Bc @ Cs, Ac, np.zeros((n_c, n_a))],
        [Tinv @ R @ Dc @ Cs, Tinv @ R @ Cc, -Tinv]])
    n_z = A_L.shape[0]
    g_col = np.zeros((n_z, 1))
    if gravity:
        import scipy.linalg as la

        g_col[n_q:n_p, 0] = la.solve(0.5 * (reduced.M + reduced.M.T), gravity_load(reduced))
    B_all = np.hstack([np.vstack([Bd, np.zeros((n_c + n_a, len(free)))]), g_col,
                       np.vstack([Ba, np.zeros((n_c + n_a, n_ax))]),
                       np.vstack([np.zeros((n_p + n_c, n_a)), np.eye(n_a)])])
    Phi, Gam = _zoh(A_L, B_all, dt)
    Gd, Gg = Gam[:, :len(free)], Gam[:, len(free)]
    Gr = Gam[:, len(free) + 1:]

    z = np.zeros(n_z)
    if scenario == "drop":
        z = np.linalg.solve(A_L, -g_col[:, 0] - B_all[:, :len(free)] @ D[0])
    elif scenario == "lift-off":
        z[:n_p] = _resting_state(reduced, fam, A_f, axes, g_col[:n_p, 0])
    lev = np.ones(n_steps + 1)
    if scenario == "drop":
        lev[time >= drop_time] = 0.0

    # per-axis constants as arrays: one vectorized evaluation per step
    kk = np.array([ax["act"].force_constant for ax in axes])
    i0 = np.array([ax["act"].bias_current for ax in axes])
    g0 = np.array([ax["act"].air_gap for ax in axes])
    rsat = np.array([ax["act"].saturation_ratio for ax in axes])
    imax = np.array([ax["act"].max_current for ax in axes])
    slew = np.array([ax["act"].slew_rate for ax in axes])
    groups = [(by_name[b.name], np.array([j for j, ax in enumerate(axes)
                                          if ax["act"].name == b.name]))
              for b in rotor.magnetic_bearings]
    groups = [(act, js) for act, js in groups if math.isfinite(act.touchdown_clearance)]
    ideal = tau == 0
    tau_d = tau[dyn]

    def nonlinear(z, k):
        x, xc, ia = z[:n_p], z[n_p:n_p + n_c], z[n_p + n_c:]
        c = Cc @ xc + Dc @ (Cs @ x)
        xa, va = Ca @ x, Cv @ x
        if np.any(~(np.abs(xa) < g0)):
            raise RuntimeError(f"{o}: the rotor reaches the air gap at t = {time[k]:.6g} s "
                               f"(actuator displacements {xa} m); give the actuators a "
                               "touchdown clearance below the air gap")
        c_lim = np.clip(c, -imax, imax)
        i_lin = c.copy()
        i_lin[dyn] = ia
        i_true = np.where(ideal, c_lim, i_lin)
        f_td = np.zeros(n_ax)
        for act, js in groups:
            f_td[js] = act.touchdown_force(xa[js], va[js], speed)
        f_true = _pair_force(kk, i0, g0, rsat, i_true, xa, lev[k]) + f_td
        rate = np.clip((c_lim[dyn] - ia) / tau_d, -slew[dyn], slew[dyn])
        r_a = rate - (c[dyn] - ia) / tau_d
        r_f = f_true - (Ki @ i_lin + Ks @ xa)
        return np.concatenate([r_f, r_a]), c, i_true, f_true, f_td

    Z = np.empty((n_steps + 1, n_z))
    I = np.empty((n_steps + 1, n_ax))
    Cmd = np.empty((n_steps + 1, n_ax))
    F = np.empty((n_steps + 1, n_ax))
    Ftd = np.empty((n_steps + 1, n_ax))
    for k in range(n_steps + 1):
        r, Cmd[k], I[k], F[k], Ftd[k] = nonlinear(z, k)
        Z[k] = z
        if k < n_steps:
            z = Phi @ z + Gd @ D[k] + Gg + Gr @ r
            if not np.all(np.isfinite(z)):
                raise RuntimeError(f"{o}: the state became non-finite at t = {time[k + 1]:.6g} s")
    X = Z[:, :n_p]
    outputs = {reduced.output_names[i]: X @ fam.C[i] for i in range(len(reduced.output_names))}
    for ax in axes:
        outputs[outs[ax["xa"]]] = X @ fam.C[ax["xa"]]
    forces = {free_names[j]: D[:, j] for j in range(len(free)) if np.any(D[:, j])}
    for j, ax in enumerate(axes):
        b = ins[ax["f"]]
        forces[b] = F[:, j]
        forces[ax["touchdown"]] = Ftd[:, j]
    return TimeResponse(
        time=time, speed=np.full(n_steps + 1, float(speed)), outputs=outputs,
        currents={ax["name"]: I[:, j] for j, ax in enumerate(axes)}, forces=forces,
        scenario=scenario,
        info={"dt": dt, "nonlinear": True, "gravity": bool(gravity),
              "commands": {ax["name"]: Cmd[:, j] for j, ax in enumerate(axes)},
              "levitation": lev, "drop_time": drop_time if scenario == "drop" else None,
              "unbalance": unbalance if scenario in ("unbalance", "drop") else None,
              "step_force": step_force if scenario == "step" else None,
              "step_input": step_input})


def _resting_state(reduced, fam, A_f, axes, g_acc):
    """Plant state of the rotor at rest on its touchdown bearings under gravity.

    Static equilibrium with a contact spring ``k_t`` below each radial
    bearing (``y = -c`` plus the spring's compression): ``(K + sum k_t a a^T)
    q = f_g - sum k_t c a`` with ``a`` the actuator row along ``y``; the free
    directions (x, axial) are held at zero (least-squares, minimum norm).
    """
    n_q = A_f.shape[0] // 2
    Kq = -reduced.M @ A_f[n_q:, :n_q]          # K(speed) of the force-input plant
    fg = reduced.M @ g_acc[n_q:]
    K = Kq.copy()
    f = fg.copy()
    for ax in axes:
        act = ax["act"]
        a = fam.C[ax["xa"], :n_q]
        if ax["axis"] == "y" and math.isfinite(act.touchdown_clearance):
            K += act.touchdown_stiffness * np.outer(a, a)
            f -= act.touchdown_stiffness * act.touchdown_clearance * a
    q = np.linalg.lstsq(K, f, rcond=1e-12)[0]
    return np.concatenate([q, np.zeros(n_q)])
