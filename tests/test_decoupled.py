"""Translation / tilt control: the decentralized PD for a symmetric rotor, cross-feedback."""

import numpy as np
import pytest

import controllers
import rotormodel as rm
from controllers.decoupled import centre_of_mass, decoupled, polar_inertia


def symmetric_rotor(n=8):
    steel = rm.Material(E=211e9, rho=7810.0)
    shaft = [rm.ShaftElement(0.4 / n, 0.04, steel) for _ in range(n)]
    disc = rm.RigidDisc(n // 2, 4.0, 0.05, 0.03)
    ambs = [rm.MagneticBearing("amb_a", 1, k_i=60.0, k_s=1.5e5),
            rm.MagneticBearing("amb_b", n - 1, k_i=60.0, k_s=1.5e5)]
    return rm.Rotor(shaft=shaft, discs=[disc], magnetic_bearings=ambs)


def H(sys, f):
    s = 2j * np.pi * f
    return sys.D + sys.C @ np.linalg.solve(s * np.eye(sys.nstates) - sys.A, sys.B)


def test_reduces_to_the_decentralized_pd_for_a_symmetric_rotor():
    rotor = symmetric_rotor()
    plant = rotor.assemble().state_space(0.0)
    kp, kd, fd = 8e3, 6.0, 2000.0
    z = rotor.node_positions
    l = z[7] - centre_of_mass(rotor)            # half the bearing span (collocated sensors)
    assert centre_of_mass(rotor) == pytest.approx(0.2, abs=1e-12)
    k_i = 60.0
    ctrl = decoupled(plant, rotor, stiffness=(2 * k_i * kp, 2 * l * l * k_i * kp),
                     damping=(2 * k_i * kd, 2 * l * l * k_i * kd), derivative_cutoff_hz=fd,
                     cross_feedback=0.0).at(1500.0)
    pid = controllers.pid(plant, kp=kp, kd=kd, derivative_cutoff_hz=fd)
    order = [list(pid.input_labels).index(x) for x in ctrl.input_labels]
    out = [list(pid.output_labels).index(x) for x in ctrl.output_labels]
    for f in (0.0, 30.0, 300.0, 3000.0):
        # the decentralized PD written out: -(kp + kd s/(1 + s/w_d)) on each axis
        s = 2j * np.pi * f
        ref = -(kp + kd * s / (1 + s / (2 * np.pi * fd))) * np.eye(4)
        np.testing.assert_allclose(H(ctrl, f), ref, rtol=1e-10, atol=1e-9 * kp)
        np.testing.assert_allclose(H(ctrl, f), H(pid, f)[np.ix_(out, order)], rtol=1e-10, atol=1e-9 * kp)


def test_cross_feedback_is_the_speed_times_kc_on_the_tilt_velocities():
    rotor = symmetric_rotor()
    plant = rotor.assemble().state_space(0.0)
    kc = polar_inertia(rotor)
    # polar inertia: shaft m (D^2)/8 plus the disc's
    shaft = sum(e.mass for e in rotor.shaft) * 0.04**2 / 8
    assert kc == pytest.approx(shaft + 0.05, rel=1e-12)
    base = decoupled(plant, rotor, stiffness=(1e6, 1e4), damping=(500.0, 5.0), derivative_cutoff_hz=1e3,
                     cross_feedback=0.0)
    cross = decoupled(plant, rotor, stiffness=(1e6, 1e4), damping=(500.0, 5.0), derivative_cutoff_hz=1e3)
    W, f = 2000.0, 70.0
    dH = H(cross.at(W), f) - H(base.at(W), f)
    s = 2j * np.pi * f
    D = s / (1 + s / (2 * np.pi * 1e3))
    # expected: currents from the moments M_ax = kc W D a_y, M_ay = -kc W D a_x, where the
    # slopes come from the sensors: a = (y_b - y_a) / (z_b - z_a), and the moment M gives
    # the bearing forces -+M / (z_b - z_a) (symmetric: centre between the bearings)
    z = rotor.node_positions
    span = z[7] - z[1]
    slope = np.array([-1.0, 1.0]) / span          # a from (a, b) readings of one plane
    moment = np.array([-1.0, 1.0]) / span / 60.0  # currents (a, b) per unit moment
    ref = np.zeros((4, 4), complex)
    ref[0:2, 2:4] = np.outer(moment, slope) * kc * W * D        # x currents from y slope
    ref[2:4, 0:2] = -np.outer(moment, slope) * kc * W * D       # y currents from x slope
    np.testing.assert_allclose(dH, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())


def test_bad_input():
    rotor = symmetric_rotor()
    plant = rotor.assemble().state_space(0.0)
    with pytest.raises(ValueError, match="stiffness"):
        decoupled(plant, rotor, stiffness=(1.0,), damping=(1.0, 1.0), derivative_cutoff_hz=1e3)
    with pytest.raises(ValueError, match="bearings"):
        decoupled(plant, rotor, stiffness=(1.0, 1.0), damping=(1.0, 1.0), derivative_cutoff_hz=1e3,
                  bearings=("amb_a",))
    with pytest.raises(ValueError, match="cross_feedback"):
        decoupled(plant, rotor, stiffness=(1.0, 1.0), damping=(1.0, 1.0), derivative_cutoff_hz=1e3,
                  cross_feedback="yes")
