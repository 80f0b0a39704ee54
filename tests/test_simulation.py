"""Closed-loop time responses (controllers.simulate) against python-control's own
closed loop (control.interconnect through controllers.close_loop) and its frequency
response: an independent assembly of the same loop."""

import numpy as np
import pytest

import controllers as ct
import rotormodel as rm
from controllers.settings import auto_masses, design
from rotormodel.state_space import control_name


@pytest.fixture(scope="module")
def loop():
    # a small AMB rotor with an unbalance site: shaft on two radial AMBs and a thrust AMB
    steel = rm.STEEL
    n = 8
    rotor = rm.Rotor(shaft=[rm.ShaftElement(0.05, 0.04, steel) for _ in range(n)],
                     discs=[rm.RigidDisc.from_geometry(5, 0.04, 0.15, 0.02, steel)],
                     magnetic_bearings=[rm.MagneticBearing("amb_a", 1, k_i=100.0, k_s=2e5),
                                        rm.MagneticBearing("amb_b", 7, k_i=100.0, k_s=2e5),
                                        rm.MagneticBearing("amb_z", 0, axes=("z",), k_i=100.0,
                                                           k_s=1e5)],
                     force_inputs=[rm.ForceInput("unbalance", 5, ("x", "y"))])
    reduced = rm.reduce(rotor.assemble(), cutoff_hz=3000.0, max_speed=2000.0, modal_damping=1e-3)
    ctrl = design(reduced, {"type": "pid", "stiffness": 5e5, "damping_ratio": 0.5,
                            "derivative_cutoff_hz": 2000.0}, rotor=rotor)
    return rotor, reduced, ctrl


def test_auto_masses_lever_rule(loop):
    # statics of a rigid beam on two supports: each carries m (distance of the CG to the
    # other support) / span; independent: centre of mass from the model's mass matrix
    rotor, _, _ = loop
    masses = auto_masses(rotor)
    z = rotor.node_positions
    model = rotor.assemble()
    # mass-weighted axial positions: unit x translation of every node gives the total mass,
    # x translation weighted by z gives the first moment (rigid-body vectors of the model)
    lbl = list(model.dofs.labels)
    t = np.array([1.0 if l.startswith("x_") else 0.0 for l in lbl])
    zt = np.array([z[int(l.split("_")[1])] if l.startswith("x_") else 0.0 for l in lbl])
    ry = np.array([1.0 if l.startswith("ry_") else 0.0 for l in lbl])
    # rigid tilt about y at z = 0 moves node k by x = z_k * theta (x = +z ry with this sign
    # convention, or -z: take the one that is a rigid-body motion of K)
    K = model.K.toarray()
    v = zt + ry if np.linalg.norm(K @ (zt + ry)) < np.linalg.norm(K @ (zt - ry)) else zt - ry
    M = model.M.toarray()
    m_total, first = t @ M @ t, t @ M @ v
    z_cg = first / m_total
    za, zb = z[1], z[7]
    assert m_total == pytest.approx(rotor.mass, rel=1e-9)
    assert masses["amb_a"] == pytest.approx(m_total * (zb - z_cg) / (zb - za), rel=1e-9)
    assert masses["amb_b"] == pytest.approx(m_total * (z_cg - za) / (zb - za), rel=1e-9)
    assert masses["amb_z"] == pytest.approx(m_total, rel=1e-9)


def _closed(reduced, ctrl, speed):
    plant = reduced.state_space(speed)
    return ct.close_loop(plant, ctrl)  # free plant inputs (forces) stay inputs


def test_step_response_matches_python_control(loop):
    rotor, reduced, ctrl = loop
    dt, t_end = 2e-5, 0.05
    res = ct.simulate(reduced, ctrl, "step", speed=500.0, t_end=t_end, dt=dt, step_force=20.0,
                      step_input="unbalance.f_x")
    cl = _closed(reduced, ctrl, 500.0)
    import control

    cld = control.c2d(cl, dt, method="zoh")
    u = np.zeros((cl.ninputs, res.time.size))
    u[list(cl.input_labels).index("unbalance_f_x")] = 20.0
    ref = control.forced_response(cld, T=res.time, U=u)
    scale = np.max(np.abs(ref.outputs))    # relative to the largest response
    for k, name in enumerate(cl.output_labels):
        # the result takes python-control's labels as well as the project's names;
        # observed 2.6e-14 of the largest response (two ZOH discretizations of one loop)
        np.testing.assert_allclose(res.outputs[name], ref.outputs[k], rtol=0, atol=1e-12 * scale)
    # and the final value is the closed loop's static gain (python-control dcgain)
    g = cl.dcgain()[list(cl.output_labels).index("amb_a_x"), list(cl.input_labels).index("unbalance_f_x")]
    assert res.outputs["amb_a.x"][-1] == pytest.approx(20.0 * g, rel=1e-3)


def test_unbalance_amplitude_is_the_closed_loop_frequency_response(loop):
    # steady state of the rotating force U W^2 e^{i W t}: |y| = U W^2 |G(jW)| for an
    # isotropic rotor (G from python-control's frequency response of the closed loop)
    rotor, reduced, ctrl = loop
    W, U = 800.0, 1e-5
    res = ct.simulate(reduced, ctrl, "unbalance", speed=W, t_end=0.25, dt=1e-5, unbalance=U)
    cl = _closed(reduced, ctrl, W)
    H = cl(1j * W)
    io, ix, iy = (list(cl.output_labels).index("amb_b_x"), list(cl.input_labels).index("unbalance_f_x"),
                  list(cl.input_labels).index("unbalance_f_y"))
    # x response to (cos, sin) forcing: Re[(H_xx - i H_xy) e^{iWt}] U W^2
    amp = abs(H[io, ix] - 1j * H[io, iy]) * U * W**2
    tail = res.time > 0.15
    # holding the force over each step scales its fundamental by sinc(W dt / 2) = 1 - 2.7e-6,
    # the largest sample misses the crest by at most (W dt / 2)^2 / 2 = 8e-6 (and the start
    # transient has decayed): observed 2.2e-6, bound 5e-5
    assert np.max(np.abs(res.outputs["amb_b.x"][tail])) == pytest.approx(amp, rel=5e-5)


def test_discrete_controller_is_the_sampled_data_loop(loop):
    import control

    rotor, reduced, _ = loop
    dt = 5e-5
    ctrl = design(reduced, {"type": "pid", "stiffness": 5e5, "damping_ratio": 0.5,
                            "derivative_cutoff_hz": 2000.0, "dt": dt}, rotor=rotor)
    res = ct.simulate(reduced, ctrl, "step", speed=0.0, t_end=0.02, step_force=5.0,
                      step_input="unbalance.f_y")
    assert res.info["dt"] == dt
    cl = ct.close_loop(reduced.state_space(0.0), ctrl)    # discrete: plant by ZOH at dt
    u = np.zeros((cl.ninputs, res.time.size))
    u[list(cl.input_labels).index("unbalance_f_y")] = 5.0
    ref = control.forced_response(cl, T=res.time, U=u)
    k = list(cl.output_labels).index("amb_a_y")
    # observed 6e-15 of the largest reading
    np.testing.assert_allclose(res.outputs["amb_a.y"], ref.outputs[k], rtol=0,
                               atol=3e-13 * np.max(np.abs(ref.outputs[k])))


def test_run_up_passes_through_and_plots(loop):
    rotor, reduced, ctrl = loop
    res = ct.simulate(reduced, ctrl, "run-up", speeds=(0.0, 1500.0), t_end=0.2, dt=2e-5)
    assert res.speed[0] == 0.0 and res.speed[-1] == pytest.approx(1500.0)
    # the unbalance force grows like W^2: its last value is U W_end^2 in magnitude
    f = np.hypot(res.forces["unbalance.f_x"], res.forces["unbalance.f_y"])
    assert f[-1] == pytest.approx(1e-5 * 1500.0**2, rel=1e-9)
    # responses at the end are close to the steady unbalance response at that speed (the
    # sweep is slow against the closed loop's rigid-body modes): within 20 %
    steady = ct.simulate(reduced, ctrl, "unbalance", speed=1500.0, t_end=0.1, dt=2e-5)
    a_run = np.max(np.abs(res.outputs["amb_a.x"][-200:]))
    a_ss = np.max(np.abs(steady.outputs["amb_a.x"][-2000:]))
    assert a_run == pytest.approx(a_ss, rel=0.2)
    axes = res.plot()
    assert len(axes) == 2


def test_response_is_a_python_control_time_response(loop):
    import control

    _, reduced, ctrl = loop
    dt, n = 2e-5, 100
    res = ct.simulate(reduced, ctrl, "step", speed=500.0, t_end=n * dt, dt=dt, step_force=20.0,
                      step_input="unbalance.f_x")
    assert isinstance(res, control.TimeResponseData)
    plant = reduced.state_space(500.0)
    lpv = reduced.lpv()
    # the plant's signals, labelled as the plant labels them, the project's names carried beside
    assert res.output_labels == list(plant.output_labels)
    assert res.input_labels == list(plant.input_labels)
    assert res.output_names == tuple(lpv.output_names)
    assert res.input_names == tuple(lpv.input_names)
    assert [control_name(n) for n in res.current_names] == list(ctrl.output_labels)
    assert res.y.shape == (plant.noutputs, n + 1) and res.u.shape == (plant.ninputs, n + 1)
    for name, label in zip(res.output_names, res.output_labels):
        np.testing.assert_array_equal(res.outputs[name], res.outputs[label])
        np.testing.assert_array_equal(res.outputs[name], dict(res.outputs.items())[name])
    # the step force is the input row of its site; the other force inputs stay zero
    np.testing.assert_array_equal(res.inputs["unbalance.f_x"], 20.0)
    np.testing.assert_array_equal(res.inputs["unbalance_f_y"], 0.0)
    assert list(res.forces) == ["unbalance.f_x"]
    for name, i in res.currents.items():
        np.testing.assert_array_equal(res.inputs[name], i)
    # python-control's legacy unpacking and its plot of every input and output
    t, y = res
    np.testing.assert_array_equal(t, res.time)
    np.testing.assert_array_equal(y, res.y)
    # (inputs overlaid on the output axes: a row per signal index, every signal a line)
    cplt = control.time_response_plot(res, plot_inputs="overlay")
    assert cplt.axes.shape[0] == max(plant.noutputs, plant.ninputs)
    assert sum(len(ax.lines) for ax in cplt.axes.flat) >= plant.noutputs + plant.ninputs
    import matplotlib.pyplot as plt

    plt.close(cplt.figure)
    assert res.peak("currents").keys() == res.currents.keys()
    with pytest.raises(ValueError, match="kind = 'states'"):
        res.peak("states")


def test_to_pandas_has_every_signal_and_the_speed(loop):
    import pandas as pd     # the test extra installs it
    _, reduced, ctrl = loop
    res = ct.simulate(reduced, ctrl, "run-up", speeds=(0.0, 1000.0), t_end=2e-3, dt=2e-5)
    df = res.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == ["time", "speed"] + res.input_labels + res.output_labels
    np.testing.assert_array_equal(df["speed"], res.speed)
    for name, label in zip(res.output_names, res.output_labels):
        np.testing.assert_array_equal(df[label], res.outputs[name])


def test_project_names_that_spell_alike_keep_their_own_rows():
    # "a.b_c" and "a_b.c" are both "a_b_c" in python-control: the second label gets a suffix
    # and each name still finds its own row (the mapping is carried, not parsed)
    from controllers.simulation import SignalResponse

    y = np.arange(8.0).reshape(2, 4)
    r = SignalResponse(np.arange(4.0), y, ["a.b_c", "a_b.c"], np.ones((1, 4)), ["u.f"])
    assert r.output_labels == ["a_b_c", "a_b_c__2"] and r.input_labels == ["u_f"]
    np.testing.assert_array_equal(r.outputs["a.b_c"], y[0])
    np.testing.assert_array_equal(r.outputs["a_b.c"], y[1])
    np.testing.assert_array_equal(r.outputs["a_b_c__2"], y[1])
    assert r.label("a_b.c") == "a_b_c__2"
    with pytest.raises(ValueError, match="no signal 'nope'"):
        r.label("nope")


def test_time_response_from_signals_by_name():
    # the keyword form other simulators build (signals by name, currents and forces apart):
    # the same python-control response, every force reported, zero or not
    t = np.linspace(0.0, 1e-3, 5)
    res = ct.TimeResponse(time=t, speed=np.full(5, 10.0), outputs={"amb_a.x": t, "amb_a.y": -t},
                          currents={"amb_a.i_x": 2 * t}, forces={"f.f_x": 0 * t, "f.f_y": 1 + t},
                          scenario="step", info={"dt": 2.5e-4})
    assert res.output_labels == ["amb_a_x", "amb_a_y"]
    assert res.input_labels == ["amb_a_i_x", "f_f_x", "f_f_y"]
    assert list(res.forces) == ["f.f_x", "f.f_y"] and list(res.currents) == ["amb_a.i_x"]
    np.testing.assert_array_equal(res.outputs["amb_a.y"], -t)
    np.testing.assert_array_equal(res.inputs["f_f_y"], 1 + t)
    assert res.peak("currents") == {"amb_a.i_x": 2e-3}
    with pytest.raises(ValueError, match="not both"):
        ct.TimeResponse(t, t, {"a.x": t}, inputs=np.zeros((1, 5)), input_names=["u"],
                        currents={"u": t}, scenario="step")


@pytest.mark.parametrize("kwargs, match", [
    (dict(scenario="spin"), "scenario = 'spin'"),
    (dict(scenario="unbalance", speed=float("nan")), "speed = nan"),
    (dict(scenario="unbalance", speed=100.0, t_end=-1.0), "t_end = -1.0"),
    (dict(scenario="unbalance", speed=100.0, site="nowhere"), "site = 'nowhere'"),
    (dict(scenario="run-up", speeds=(0.0,)), "speeds = "),
    (dict(scenario="step", speed=0.0, step_input="amb_a.i_x"), "step_input = 'amb_a.i_x'"),
    (dict(scenario="unbalance", speed=100.0, dt=0.0), "dt = 0.0"),
])
def test_bad_input(loop, kwargs, match):
    _, reduced, ctrl = loop
    with pytest.raises(ValueError, match=match):
        ct.simulate(reduced, ctrl, **kwargs)
