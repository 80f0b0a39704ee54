"""Plant and controller joined by signal names.

The controller's inputs are plant outputs (sensor readings) and its outputs
are plant inputs (coil currents) of the same names, so the loop closes by
name with ``control.interconnect``. The closed loop keeps as inputs the plant
inputs the controller does not drive (force inputs such as ``unbalance_f_x``)
and, optionally, a disturbance current added to each controller output and a
noise signal added to each measurement; its outputs are all plant outputs.
"""

from __future__ import annotations

import numpy as np


def close_loop(plant, controller, *, disturbances: bool = False, name: str = "closed_loop"):
    """The closed loop of ``plant`` and ``controller`` as a ``control.StateSpace``.

    Parameters
    ----------
    plant : control.StateSpace
        Continuous (or discrete) plant with named signals.
    controller : control.StateSpace
        Inputs: plant outputs [m]; outputs: plant inputs [A] (same names),
        e.g. from :func:`controllers.pid` or :func:`controllers.lq`. A
        discrete controller is joined with the plant discretized by
        zero-order hold at the controller's ``dt`` (exact at the samples for
        piecewise-constant currents) unless the plant already has that ``dt``.
    disturbances : bool
        Add closed-loop inputs ``"<current>_disturbance"`` [A] (added to the
        controller output at the plant input) and ``"<sensor>_noise"`` [m]
        (added to the measurement the controller reads). Always added when
        the controller drives every plant input (a python-control system
        needs an input).
    name : str

    Returns
    -------
    control.StateSpace
        States: plant, then controller. Inputs: the undriven plant inputs,
        then the disturbances if asked for. Outputs: the plant outputs.
    """
    import control

    plant, controller = _matched(plant, controller)
    p_in, p_out = list(plant.input_labels), list(plant.output_labels)
    c_in, c_out = list(controller.input_labels), list(controller.output_labels)
    for sig in c_in:
        if sig not in p_out:
            raise ValueError(f"close_loop: controller input {sig!r} is not a plant output; plant "
                             f"outputs are {p_out}")
    for sig in c_out:
        if sig not in p_in:
            raise ValueError(f"close_loop: controller output {sig!r} is not a plant input; plant "
                             f"inputs are {p_in}")
    pname, cname = plant.name or "plant", controller.name or "controller"
    if pname == cname:
        raise ValueError(f"close_loop: plant and controller have the same name {pname!r}")
    free = [u for u in p_in if u not in c_out]
    if not free:
        disturbances = True      # python-control systems need at least one input
    connections = []
    inplist, inputs = [f"{pname}.{u}" for u in free], list(free)
    systems = [plant, controller]
    if not disturbances:
        connections += [[f"{pname}.{u}", f"{cname}.{u}"] for u in c_out]
        connections += [[f"{cname}.{y}", f"{pname}.{y}"] for y in c_in]
    else:
        dt = plant.dt
        for u in c_out:
            sj = control.summing_junction([f"{u}_ctrl", f"{u}_disturbance"], u, name=f"sum_{u}", dt=dt)
            systems.append(sj)
            connections += [[f"sum_{u}.{u}_ctrl", f"{cname}.{u}"], [f"{pname}.{u}", f"sum_{u}.{u}"]]
            inplist.append(f"sum_{u}.{u}_disturbance")
            inputs.append(f"{u}_disturbance")
        for y in c_in:
            sj = control.summing_junction([f"{y}_meas", f"{y}_noise"], y, name=f"sum_{y}", dt=dt)
            systems.append(sj)
            connections += [[f"sum_{y}.{y}_meas", f"{pname}.{y}"], [f"{cname}.{y}", f"sum_{y}.{y}"]]
            inplist.append(f"sum_{y}.{y}_noise")
            inputs.append(f"{y}_noise")
    loop = control.interconnect(systems, connections=connections, inplist=inplist,
                                outlist=[f"{pname}.{y}" for y in p_out], inputs=inputs,
                                outputs=p_out, name=name)
    return control.ss(loop)


def closed_loop_poles(plant, controller) -> np.ndarray:
    """Poles of the closed loop [1/s] (z-plane values for a discrete controller)."""
    return close_loop(plant, controller).poles()


def _matched(plant, controller):
    """Plant and controller on the same time base (ZOH discretization of the plant)."""
    import control

    if plant.dt == controller.dt or (not plant.dt and not controller.dt):
        return plant, controller
    if not plant.dt and controller.dt not in (True, None):
        return control.c2d(plant, controller.dt, method="zoh", name=plant.name), controller
    raise ValueError(f"close_loop: plant.dt = {plant.dt!r} and controller.dt = {controller.dt!r} differ")
