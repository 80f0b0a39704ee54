"""Rotating (internal) damping: the Jeffcott rotor's supercritical instability."""

import numpy as np
import pytest
from scipy.optimize import brentq

import rotormodel as rm

# A disc at mid-span of a light, pinned-pinned shaft: a Jeffcott rotor. The shaft's
# stiffness at mid-span is k = 1 / (L^3 / (48 E I) + L / (4 kappa G A)) (Timoshenko),
# and stiffness-proportional rotating damping beta K condenses exactly to c_r = beta k.
LIGHT = rm.Material(E=2.1e11, rho=7.8, nu=0.3)
L, D, M_DISC = 0.6, 0.02, 8.0
BETA, C_N = 2e-4, 15.0


def jeffcott(beta=BETA, c_n=C_N):
    shaft = [rm.ShaftElement(L / 4, D, LIGHT) for _ in range(4)]
    return rm.Rotor(
        shaft=shaft,
        discs=[rm.RigidDisc(2, M_DISC, 0.05, 0.03)],
        bearings=[rm.Bearing(2, 0.0, 0.0, cxx=c_n, cyy=c_n)],      # non-rotating damper
        constraints=[rm.Constraint(0, ("x", "y", "z", "rz")), rm.Constraint(4, ("x", "y"))],
        rotating_damping=rm.RotatingDamping(beta) if beta else None,
    )


def _k():
    e = rm.ShaftElement(L, D, LIGHT)
    return 1.0 / (L**3 / (48 * LIGHT.E * e.second_moment) + L / (4 * e.shear_coefficient * LIGHT.shear_modulus * e.area))


def forward_real_part(model, speed):
    res = model.modes(speed, n_modes=4)
    s = [ev for ev, w, fam in zip(res.eigenvalues, res.whirl, res.family) if fam == "lateral" and w == "forward"]
    return min(s, key=lambda x: abs(x)).real


def test_jeffcott_instability_threshold():
    # Closed form (e.g. Genta, Dynamics of Rotating Systems, 2005, sec. 6.4): the forward
    # whirl of a Jeffcott rotor with rotating damping c_r and non-rotating damping c_n is
    # unstable above speed = omega_n (1 + c_n / c_r). The light shaft (mass 2e-4 of the
    # disc) shifts it by ~1e-4; tolerance 1e-3.
    model = jeffcott().assemble()
    k = _k()
    wn = np.sqrt(k / M_DISC)
    c_r = BETA * k
    threshold = wn * (1 + C_N / c_r)
    assert forward_real_part(model, 0.9 * threshold) < 0
    assert forward_real_part(model, 1.1 * threshold) > 0
    found = brentq(lambda w: forward_real_part(model, w), 0.8 * threshold, 1.2 * threshold, xtol=1e-6)
    assert found == pytest.approx(threshold, rel=1e-3)
    # at rest both dampers act: zeta = (c_n + c_r) / (2 sqrt(k m))
    res = model.modes(0.0, n_modes=2)
    assert res.damping_ratio[0] == pytest.approx((C_N + c_r) / (2 * np.sqrt(k * M_DISC)), rel=1e-3)


def test_rotating_damping_alone_destabilizes_above_the_critical_speed():
    # Without non-rotating damping the threshold is the critical speed omega_n itself.
    model = jeffcott(c_n=0.0).assemble()
    wn = np.sqrt(_k() / M_DISC)
    assert forward_real_part(model, 0.95 * wn) < 0
    assert forward_real_part(model, 1.05 * wn) > 0


def test_axial_and_torsional_motion_get_no_circulatory_term():
    model = jeffcott().assemble()
    at = model.dofs.mask(family="axial-torsional")
    assert abs(model.K_c[at][:, at]).max() == 0.0
    with pytest.raises(ValueError, match=r"RotatingDamping\.stiffness_coefficient = -1\.0"):
        rm.RotatingDamping(-1.0)
    with pytest.raises(ValueError, match=r"Rotor\.rotating_damping = 0\.1: expected a RotatingDamping"):
        rm.Rotor(shaft=[rm.ShaftElement(0.1, 0.02, LIGHT)], rotating_damping=0.1)
    assert rm.RotatingDamping.from_loss_factor(2e-3, 100.0).stiffness_coefficient == pytest.approx(
        2e-3 / (2 * np.pi * 100.0), rel=1e-12)
