"""The paper's warning (Genta and Tonoli 1997): axial AMB control, blade stagger and
the axial-torsional blade mode. Everything below comes from the model's physics; the
controller is tuned for the rigid rotor and not touched afterwards."""

import numpy as np
import pytest

import controllers as ct
from controllers.examples import least_damped_blade_mode, warning_case


def _blade_zeta(stagger, zeta_s, speeds=(0.0,)):
    case = warning_case(stagger, zeta_s)
    rep = ct.stability(case.reduced, case.controller, list(speeds), sensitivity_speeds=[])
    return least_damped_blade_mode(rep, 0), rep, case


def test_without_stagger_the_axial_loop_leaves_the_torsional_blade_mode_alone():
    # psi = 0: axial and torsional motion are exactly decoupled (I_vw = 0), so the
    # zero-nodal-diameter blade mode keeps exactly its structural damping at rest
    # (modal damping zeta_s, 1e-6 relative).
    (f, z), = _blade_zeta(0.0, 1e-3)[0]
    assert 300.0 < f < 500.0
    assert z == pytest.approx(1e-3, rel=1e-6)


def test_stagger_takes_damping_like_sin_squared_and_destabilizes_below_a_threshold():
    # The axial chain's phase is negative at the blade mode (feedback lags the motion):
    # it takes damping from the mode, the more the larger its axial share ~ sin^2(psi).
    zs = 1e-3
    psis = np.array([0.3, 0.6, 0.9])
    taken = np.array([zs - _blade_zeta(p, zs)[0][0][1] for p in psis])
    assert np.all(taken > 0)
    ratio = taken / taken[0]
    np.testing.assert_allclose(ratio, np.sin(psis) ** 2 / np.sin(psis[0]) ** 2, rtol=0.15)
    # the phase of the feedback law -C at that frequency is negative
    modes, rep, case = _blade_zeta(0.9, zs)
    f = modes[0][0]
    C = case.axial_controller
    phase = np.degrees(np.angle(-np.squeeze(C(2j * np.pi * f))))
    assert -180.0 < phase < 0.0
    # structural damping below what the loop takes: unstable; above: stable
    (_, z_low), = _blade_zeta(0.9, 0.5 * taken[-1])[0]
    (_, z_high), = _blade_zeta(0.9, 2.0 * taken[-1])[0]
    assert z_low < 0 < z_high


def test_rigid_disc_model_of_the_same_rotor_is_stable_with_the_same_controller():
    # The rigid-disc model has no blade modes, so the rigid-rotor design looks safe,
    # while the bladed model with psi = 0.9 and zeta_s = 1e-4 (low end of blade damping)
    # has an unstable blade mode.
    rigid = warning_case(0.9, 1e-4, rigid_disc=True)
    rep_r = ct.stability(rigid.reduced, rigid.controller, [0.0, 3000.0], sensitivity_speeds=[])
    assert rep_r.stable and rep_r.min_damping_ratio > 0
    bladed = warning_case(0.9, 1e-4)
    rep_b = ct.stability(bladed.reduced, bladed.controller, [0.0], sensitivity_speeds=[])
    assert not rep_b.stable
    assert "row1 (0 ND)" in rep_b.least_damped[0]
    # and psi = 0 with the same low damping stays stable
    flat = warning_case(0.0, 1e-4)
    assert ct.stability(flat.reduced, flat.controller, [0.0], sensitivity_speeds=[]).stable


def test_stability_map_against_structural_damping_and_speed(tmp_path):
    # The map must put the stability boundary between the structural damping the axial
    # loop takes (~1.6e-4 at psi = 0.9, rest) and twice that, at rest.
    from controllers.examples import warning_case as wc

    def make(zeta_s):
        c = wc(0.9, zeta_s)
        return c.reduced, c.controller

    mp = ct.stability_map(make, [0.8e-4, 4e-4], [0.0, 1500.0], parameter="structural damping ratio")
    assert mp.min_damping.shape == (2, 2)
    assert mp.min_damping[0, 0] < 0 < mp.min_damping[1, 0]
    assert "row1 (0 ND)" in mp.least_damped[0][0]
    ax = mp.plot()
    ax.figure.savefig(tmp_path / "map.png")
    assert (tmp_path / "map.png").stat().st_size > 1000
