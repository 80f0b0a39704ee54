"""Notch filters and the generalized notch against their transfer functions."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import controllers
from controllers.filters import Notch, generalized_notch, notch


def gain(sys, f_hz):
    """|G| of a SISO system at f_hz, continuous or discrete (evaluated here from A, B, C, D)."""
    z = np.exp(2j * np.pi * f_hz * sys.dt) if sys.dt else 2j * np.pi * f_hz
    A, B, C, D = (np.asarray(x) for x in (sys.A, sys.B, sys.C, sys.D))
    return abs((D + C @ np.linalg.solve(z * np.eye(A.shape[0]) - A, B))[0, 0])


@pytest.mark.parametrize("f0, depth, width", [(500.0, 20.0, 50.0), (80.0, 6.0, 30.0), (2000.0, 40.0, 400.0)])
def test_notch_depth_and_width(f0, depth, width):
    n = notch(f0, depth, width)
    # depth: the gain at the centre is 10^(-depth/20) (round-off)
    assert gain(n, f0) == pytest.approx(10 ** (-depth / 20), rel=1e-9)
    # width: the two -3 dB frequencies, found by root finding on |N|, are width_hz apart
    g = lambda f: gain(n, f) - 2 ** -0.5
    lo, hi = brentq(g, 1e-3 * f0, f0, xtol=1e-12), brentq(g, f0, 1e3 * f0, xtol=1e-12)
    assert hi - lo == pytest.approx(width, rel=1e-8)
    # unit gain far away
    assert gain(n, 1e-3 * f0) == pytest.approx(1.0, abs=1e-5)
    assert gain(n, 1e3 * f0) == pytest.approx(1.0, abs=1e-4)


def test_infinite_notch_and_discrete_prewarp():
    n = notch(300.0, math.inf, 40.0)
    assert gain(n, 300.0) < 1e-12
    d = notch(1500.0, 25.0, 100.0, dt=1e-4)       # 1.5 kHz at a 10 kHz rate: warping matters
    assert d.dt == 1e-4
    # the pre-warped Tustin image keeps the centre frequency and depth exactly
    assert gain(d, 1500.0) == pytest.approx(10 ** (-25 / 20), rel=1e-8)
    f = np.linspace(1000.0, 2000.0, 20001)
    assert f[np.argmin([gain(d, x) for x in f])] == pytest.approx(1500.0, abs=0.06)


def test_notch_bad_input():
    with pytest.raises(ValueError, match="depth_db"):
        Notch(100.0, 2.0, 10.0)
    with pytest.raises(ValueError, match="width_hz"):
        Notch(100.0, 20.0, 0.0)
    with pytest.raises(ValueError, match="Nyquist"):
        notch(6000.0, 20.0, 10.0, dt=1e-4)


def _plant():
    import rotormodel as rm

    mat = rm.Material(E=2e11, rho=1.0)
    rotor = rm.Rotor(shaft=[rm.ShaftElement(0.2, 0.01, mat)], discs=[rm.RigidDisc(0, 2.0, 0.01, 0.005)],
                     constraints=[rm.Constraint(0, ("z", "rx", "ry", "rz")),
                                  rm.Constraint(1, ("x", "y", "z", "rx", "ry", "rz"))],
                     magnetic_bearings=[rm.MagneticBearing("amb", 0, k_i=50.0, k_s=2e5)])
    red = rm.reduce(rotor.assemble(), method="guyan", masters=["x_0", "y_0"])
    return red.state_space(0.0)


@pytest.mark.parametrize("dt", [None, 1e-4])
def test_pid_with_notches_is_the_pid_times_the_cascade(dt):
    P = _plant()
    kw = dict(kp=1e4, kd=10.0, derivative_cutoff_hz=3000.0, dt=dt)
    spec = [{"frequency_hz": 400.0, "depth_db": 20.0, "width_hz": 60.0}, (900.0, 10.0, 100.0)]
    base = controllers.pid(P, **kw)
    withn = controllers.pid(P, notches=spec, **kw)
    only_x = controllers.pid(P, notches={"amb.x": spec}, **kw)
    for f in (50.0, 400.0, 650.0, 900.0, 2000.0):
        z = np.exp(2j * np.pi * f * dt) if dt else 2j * np.pi * f
        H = lambda s: (s.D + s.C @ np.linalg.solve(z * np.eye(s.nstates) - s.A, s.B))
        N = np.prod([Notch(**spec[0]).system(dt), Notch(*spec[1]).system(dt)])
        n = (N.D + N.C @ np.linalg.solve(z * np.eye(N.nstates) - N.A, N.B))[0, 0]
        np.testing.assert_allclose(H(withn), H(base) * n, rtol=1e-8)
        np.testing.assert_allclose(H(only_x)[1, 1], H(base)[1, 1], rtol=1e-10)   # y has none
        np.testing.assert_allclose(H(only_x)[0, 0], H(base)[0, 0] * n, rtol=1e-8)


@pytest.mark.parametrize("phase", [0.0, 0.8, -1.2])
def test_generalized_notch_zero_at_the_spin_frequency_at_every_speed(phase):
    sigs = ["amb_a_x", "amb_a_y"]
    for speed in (50.0, 700.0, 3000.0, 9000.0):
        g = generalized_notch(sigs, speed, adaptation_hz=5.0, phase=phase)
        A, B, C, D = (np.asarray(x) for x in (g.A, g.B, g.C, g.D))
        H = lambda w: D + C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B)
        # e/y = (s^2 + W^2) / (s^2 + eps cos(phi) s + W^2 - eps W sin(phi)) (Herzog et al. 1996)
        eps = 2 * np.pi * 5.0
        for w in (0.3 * speed, speed, 1.7 * speed):
            s = 1j * w
            ref = (s * s + speed**2) / (s * s + eps * math.cos(phase) * s + speed**2 - eps * speed * math.sin(phase))
            np.testing.assert_allclose(H(w), ref * np.eye(2), atol=1e-9)
        assert np.abs(H(speed)).max() < 1e-9
        gd = generalized_notch(sigs, speed, adaptation_hz=5.0, phase=phase, dt=2e-4) \
            if speed * 2e-4 < 2.5 else None
        if gd is not None:
            z = np.exp(1j * speed * 2e-4)
            Hd = gd.D + gd.C @ np.linalg.solve(z * np.eye(gd.nstates) - gd.A, gd.B)
            assert np.abs(Hd).max() < 1e-8


def test_synchronous_rejection_is_checked_by_stability():
    import rotormodel as rm

    mat = rm.Material(E=2e11, rho=1.0)
    rotor = rm.Rotor(shaft=[rm.ShaftElement(0.2, 0.01, mat)], discs=[rm.RigidDisc(0, 2.0, 0.01, 0.005)],
                     constraints=[rm.Constraint(0, ("z", "rx", "ry", "rz")),
                                  rm.Constraint(1, ("x", "y", "z", "rx", "ry", "rz"))],
                     magnetic_bearings=[rm.MagneticBearing("amb", 0, k_i=50.0, k_s=2e5)])
    red = rm.reduce(rotor.assemble(), method="guyan", masters=["x_0", "y_0"])
    ctrl = controllers.pid(red.state_space(0.0), kp=1.2e4, kd=12.0, derivative_cutoff_hz=5000.0)
    sync = controllers.synchronous_rejection(ctrl, adaptation_hz=2.0, min_speed=50.0)
    speeds = np.linspace(100.0, 2000.0, 20)
    rep = controllers.stability(red, sync, speeds, refine=False)
    # independent: at each speed the closed loop's poles are those of the characteristic
    # polynomial (m s^2 + k_sh - k_s) - k_i K(s) N(s) with K the PD, N the notch, built here
    m, k_sh = red.M[0, 0], red.K[0, 0]
    wd, eps = 2 * np.pi * 5000.0, 2 * np.pi * 2.0
    for w, modes in zip(speeds, rep.modes):
        # K(s) = -(kp + kd s wd/(s+wd)) ; N(s) = (s^2+W^2)/(s^2+eps s+W^2)
        plant = np.polymul([m, 0.0, k_sh - 2e5], [1.0, wd])
        law = np.polyadd(np.polymul([1.2e4], [1.0, wd]), [12.0 * wd, 0.0])       # kp(s+wd)+kd wd s
        num = np.polymul(plant, [1.0, eps, w * w])
        char = np.polyadd(num, 50.0 * np.polymul(law, [1.0, 0.0, w * w]))
        roots = np.roots(char)
        roots = roots[roots.imag >= 0]
        zeta_ref = np.min(-roots.real / np.abs(roots))
        # same poles (x and y each give them): least damping to root-finding accuracy
        assert modes.damping_ratio.min() == pytest.approx(zeta_ref, rel=1e-6, abs=1e-9)


@pytest.mark.fmu
def test_new_blocks_export_as_native_fmus(tmp_path):
    # the notched PID, the generalized notch at one speed and the tilt controller at one speed,
    # discrete, exported as native FMUs: the FMU's outputs are python-control's forced response
    import control
    from fmpy.validation import validate_fmu

    import fmu
    import rotormodel as rm
    from controllers.decoupled import decoupled
    from test_fmu_native import HAVE_CC, Runner, _assert_close, _currents

    if not HAVE_CC:
        pytest.skip("no C compiler")
    rotor = rm.Rotor(shaft=[rm.ShaftElement(0.05, 0.04, rm.STEEL) for _ in range(8)],
                     discs=[rm.RigidDisc.from_geometry(5, 0.04, 0.15, 0.02, rm.STEEL)],
                     magnetic_bearings=[rm.MagneticBearing("amb_a", 1, k_i=100.0, k_s=2e5),
                                        rm.MagneticBearing("amb_b", 7, k_i=100.0, k_s=2e5)])
    P = rotor.assemble().state_space(0.0)
    dt = 1e-4
    notched = controllers.pid(P, kp=1e4, kd=8.0, derivative_cutoff_hz=2000.0, dt=dt,
                              notches=[(700.0, 20.0, 150.0)], name="notched")
    sync = controllers.synchronous_rejection(notched, adaptation_hz=2.0).at(1500.0)
    tilt = decoupled(P, rotor, stiffness=(2e6, 2e4), damping=(2e3, 20.0), derivative_cutoff_hz=2000.0,
                     dt=dt).at(1500.0)
    for k, sys in enumerate((notched, sync, tilt)):
        path = tmp_path / f"c{k}.fmu"
        fmu.export_native(sys, path)
        assert validate_fmu(str(path)) == []
        n = 60
        E = _currents(n, sys.ninputs, seed=k, amplitude=1e-5)
        r = Runner(str(path)).init()
        Y = r.run(E, dt)
        r.free()
        ref = control.forced_response(sys, np.arange(n) * dt, E.T).outputs.T
        _assert_close(Y, ref)


def test_notch_at_the_pump_blade_mode_stabilizes_it():
    # the pump's PID leaves the row1 one-ND blade mode (~650 Hz) unstable at 3500 rad/s; the
    # notch of controllers.examples.PUMP_NOTCH in the radial loops damps it. Independent of
    # the stability check: the closed loop's eigenvalues computed here from A, B, C, D.
    import scipy.linalg as la

    from controllers.examples import PUMP_NOTCH
    from rotormodel.cases import load_case, reduce_case

    case = load_case(example="turbomolecular-pump")
    red = reduce_case(case)
    plain = controllers.design(red, case.controller, rotor=case.rotor)
    notched = controllers.design(red, dict(case.controller, loops=[
        {"axes": ["amb_a", "amb_b"], "notches": [PUMP_NOTCH]}, {"axes": ["amb_z"]}]), rotor=case.rotor)
    P = red.state_space(3500.0)

    def least_damping(c):
        iu = [list(P.input_labels).index(x) for x in c.output_labels]
        iy = [list(P.output_labels).index(x) for x in c.input_labels]
        Bu, Cy = P.B[:, iu], P.C[iy]
        A = np.block([[P.A + Bu @ c.D @ Cy, Bu @ c.C], [c.B @ Cy, c.A]])
        s = la.eigvals(A)
        s = s[(np.abs(s) / (2 * np.pi) < 3000.0) & (s.imag >= 0)]
        return np.min(-s.real / np.abs(s))

    assert least_damping(plain) < -1e-3          # -2.7e-3 (docs/controllers.md)
    assert least_damping(notched) > 0


@pytest.mark.slow
def test_pump_notch_experiment_passes_with_the_notch():
    from controllers.examples import pump_notch_experiment

    e = pump_notch_experiment(plot=False)
    assert not e.passed_without and e.passed_with
    assert e.with_notch.min_damping_ratio > 0 > e.without.min_damping_ratio
