"""Closed-loop unbalance response against the Jeffcott rotor's closed form, and its zones."""

import math

import numpy as np
import pytest

import controllers
import rotormodel as rm
from controllers.unbalance import (ISO_14839_2_ZONES, Unbalance, as_unbalances, displacement_zone,
                                   unbalance_response)

K_I, K_S = 50.0, 2e5          # N/A, N/m
KP, KD, F_D = 1.2e4, 12.0, 5000.0   # A/m, A s/m, Hz


def jeffcott(c_min=2e-4, i_max=None, f_max=None):
    """A point mass on a clamped-guided shaft (x_0, y_0 are the only free DOFs) on one AMB."""
    mat = rm.Material(E=2e11, rho=1.0)
    rotor = rm.Rotor(shaft=[rm.ShaftElement(0.2, 0.01, mat)], discs=[rm.RigidDisc(0, 2.0, 0.01, 0.005)],
                     constraints=[rm.Constraint(0, ("z", "rx", "ry", "rz")),
                                  rm.Constraint(1, ("x", "y", "z", "rx", "ry", "rz"))],
                     magnetic_bearings=[rm.MagneticBearing("amb", 0, k_i=K_I, k_s=K_S, c_min=c_min,
                                                           i_max=i_max, f_max=f_max)])
    model = rotor.assemble()
    reduced = rm.reduce(model, method="guyan", masters=["x_0", "y_0"])
    ctrl = controllers.pid(reduced.state_space(0.0), kp=KP, kd=KD, derivative_cutoff_hz=F_D)
    return model, reduced, ctrl


def closed_form(model, w, U, phase=0.0):
    """The 2-DOF closed form: m x'' + k_sh x = k_i i + k_s x + U W^2 e^{i(Wt+phase)},
    i = -(kp + kd s / (1 + s / w_d)) x, so X = U W^2 e^{i phase} / (k_sh - k_s - k_i K(iW) - m W^2)."""
    m = model.M.toarray()[0, 0]          # the FE model's mass and shaft stiffness at x_0
    k_sh = model.K.toarray()[0, 0]
    s = 1j * w
    K = -(KP + KD * s / (1 + s / (2 * np.pi * F_D)))
    return U * w**2 * np.exp(1j * phase) / (k_sh - K_S - K_I * K - m * w**2)


def test_jeffcott_amplitude_and_phase_through_the_critical_speed():
    model, reduced, ctrl = jeffcott()
    U, phase = 2e-5, 0.7
    w_n = math.sqrt((K_I * KP - K_S + model.K.toarray()[0, 0]) / model.M.toarray()[0, 0])
    speeds = np.linspace(0.0, 3 * w_n, 31)
    r = unbalance_response(reduced, ctrl, speeds, unbalance=Unbalance(0, U, phase))
    b = r.bearings["amb"]
    X = closed_form(model, b.speeds, U, phase)
    # exact steady state: round-off only (1e-7 relative; the controller realization and the
    # reduced matrices carry ~1e-9)
    np.testing.assert_allclose(r.phasors["sensor"]["amb"]["x"], X, rtol=1e-7, atol=1e-18)
    np.testing.assert_allclose(r.phasors["sensor"]["amb"]["y"], -1j * X, rtol=1e-7, atol=1e-18)
    np.testing.assert_allclose(b.sensor, np.abs(X), rtol=1e-7, atol=1e-18)
    # phase lag passes -90 degrees near the critical speed (force leads by 90 deg there)
    k = np.argmin(np.abs(b.speeds - w_n))
    lag = np.angle(X[k] / np.exp(1j * phase))
    assert -math.pi < lag < 0
    # current and bearing force from the same closed form
    s = 1j * b.speeds
    Kw = -(KP + KD * s / (1 + s / (2 * np.pi * F_D)))
    np.testing.assert_allclose(b.current, np.abs(Kw * X), rtol=1e-7, atol=1e-15)
    np.testing.assert_allclose(b.force, np.abs((K_I * Kw + K_S) * X), rtol=1e-7, atol=1e-12)


def test_run_up_peak_is_the_dense_maximum():
    model, reduced, ctrl = jeffcott()
    U = 1e-5
    # a coarse grid that misses the resonance's top: the refined peak must still find it
    r = unbalance_response(reduced, ctrl, np.linspace(0.0, 2000.0, 5), unbalance={"node": 0, "magnitude": U})
    dense = np.linspace(0.0, 2000.0, 400_001)       # brute force, 0.005 rad/s apart
    A = np.abs(closed_form(model, dense, U))
    peak, speed = r.bearings["amb"].peaks["sensor"]
    assert peak == pytest.approx(A.max(), rel=1e-8)
    assert speed == pytest.approx(dense[A.argmax()], abs=0.01)
    assert r.critical_speeds.size == 1


def test_zone_limits_and_margins():
    assert [z for z, _ in ISO_14839_2_ZONES] == ["A", "B", "C"]
    c = 1e-4
    assert displacement_zone(0.29e-4, c) == "A"
    assert displacement_zone(0.31e-4, c) == "B"
    assert displacement_zone(0.41e-4, c) == "C"
    assert displacement_zone(0.51e-4, c) == "D"
    assert displacement_zone(1e-6, None) is None
    model, reduced, ctrl = jeffcott(c_min=1e-4, i_max=0.05, f_max=1e3)
    U = 1e-5
    r = unbalance_response(reduced, ctrl, np.linspace(0.0, 2000.0, 21), unbalance={"node": 0, "magnitude": U})
    b = r.bearings["amb"]
    dense = np.linspace(0.0, 2000.0, 200_001)
    A = np.abs(closed_form(model, dense, U))
    assert b.zone == displacement_zone(A.max(), 1e-4)
    assert b.current_margin == pytest.approx(0.05 / b.peaks["current"][0])
    passed, reasons = r.verdict("A")
    assert passed == (b.zone == "A" and b.current_margin >= 1)
    assert any("i_max" in x for x in reasons) == (b.current_margin < 1)
    d = r.to_dict()
    assert d["bearings"]["amb"]["zone"] == b.zone


def test_generalized_notch_removes_the_synchronous_current():
    model, reduced, ctrl = jeffcott()
    sync = controllers.synchronous_rejection(ctrl, adaptation_hz=2.0, min_speed=50.0)
    speeds = np.linspace(100.0, 2000.0, 11)
    plain = unbalance_response(reduced, ctrl, speeds, unbalance={"node": 0, "magnitude": 1e-5}, refine=False)
    rej = unbalance_response(reduced, sync, speeds, unbalance={"node": 0, "magnitude": 1e-5}, refine=False)
    # the controller sees no synchronous signal: no current, and the rotor turns about its
    # centre of mass: x = U W^2 / (k_sh - k_s - m W^2) (the closed form with i = 0)
    m, k_sh = model.M.toarray()[0, 0], model.K.toarray()[0, 0]
    free = np.abs(1e-5 * speeds**2 / (k_sh - K_S - m * speeds**2))
    np.testing.assert_allclose(rej.bearings["amb"].sensor, free, rtol=1e-7)
    assert np.all(rej.bearings["amb"].current < 1e-9 * plain.bearings["amb"].current)


def test_bad_input():
    _, reduced, ctrl = jeffcott()
    with pytest.raises(ValueError, match="speeds"):
        unbalance_response(reduced, ctrl, [10.0, 5.0], unbalance={"node": 0, "magnitude": 1e-5})
    with pytest.raises(ValueError, match="node"):
        unbalance_response(reduced, ctrl, [10.0], unbalance={"node": 1, "magnitude": 1e-5})
    with pytest.raises(ValueError, match="magnitude"):
        as_unbalances({"node": 0, "magnitude": -1.0})
    with pytest.raises(ValueError, match="discrete"):
        unbalance_response(reduced, controllers.pid(reduced.state_space(0.0), kp=KP, kd=KD,
                                                    derivative_cutoff_hz=F_D, dt=1e-4),
                           [10.0], unbalance={"node": 0, "magnitude": 1e-5})
    with pytest.raises(ValueError, match="c_min"):
        rm.MagneticBearing("a", 0, k_i=1.0, c_min=-1.0)


JEFFCOTT_TOML = """
schema_version = 1
name = "jeffcott"

[materials.light]
E = 2e11
rho = 1.0

[[shaft]]
length = 0.2
outer_diameter = 0.01
material = "light"

[[discs]]
type = "rigid"
node = 0
mass = 2.0
polar_inertia = 0.01
transverse_inertia = 0.005

[[constraints]]
node = 0
dofs = ["z", "rx", "ry", "rz"]

[[constraints]]
node = 1
dofs = ["x", "y", "z", "rx", "ry", "rz"]

[[magnetic_bearings]]
name = "amb"
node = 0
k_i = 50.0
k_s = 2e5
c_min = {c_min}
i_max = 2.0

[speeds]
min = 0.0
max = 2000.0
n = 11

[reduction]
method = "guyan"
masters = ["x_0", "y_0"]

[controller]
type = "pid"
kp = 1.2e4
kd = 12.0
derivative_cutoff_hz = 5000.0
notches = [{{frequency_hz = 3000.0, depth_db = 10.0, width_hz = 500.0}}]

[check]
unbalance_zone = "{zone}"

[[check.unbalance]]
node = 0
mass = 1e-3
eccentricity = 1e-2
phase = 0.5
"""


@pytest.mark.parametrize("c_min, zone, status", [(2e-4, "B", 0), (2e-5, "A", 1)])
def test_cli_exit_codes(tmp_path, capsys, c_min, zone, status):
    import json

    from rotormodel.cli import main

    f = tmp_path / "j.toml"
    f.write_text(JEFFCOTT_TOML.format(c_min=c_min, zone=zone))
    assert main(["unbalance", "--rotor", str(f), "--json"]) == status
    d = json.loads(capsys.readouterr().out)
    assert d["passed"] == (status == 0) and d["zone_required"] == zone
    # the file's unbalance: U = 1e-3 kg x 1e-2 m; the peak is the closed form's (the notch at
    # 3 kHz barely touches the loop below 2000 rad/s, and is in the closed form through K)
    model, _, _ = jeffcott()
    dense = np.linspace(0.0, 2000.0, 200_001)
    from controllers.filters import Notch

    s = 1j * dense
    m, k_sh = model.M.toarray()[0, 0], model.K.toarray()[0, 0]
    K = -(KP + KD * s / (1 + s / (2 * np.pi * F_D))) * Notch(3000.0, 10.0, 500.0).transfer_function(s)
    A = np.abs(1e-5 * dense**2 / (k_sh - K_S - K_I * K - m * dense**2))
    assert d["bearings"]["amb"]["peaks"]["sensor"]["amplitude"] == pytest.approx(A.max(), rel=1e-7)
    # bad input: no unbalance and no c_min -> 2
    f.write_text(JEFFCOTT_TOML.format(c_min=c_min, zone=zone).replace("c_min = ", "#"))
    assert main(["unbalance", "--rotor", str(f)]) == 2
    f.write_text(JEFFCOTT_TOML.format(c_min=c_min, zone="E"))
    assert main(["unbalance", "--rotor", str(f)]) == 2
