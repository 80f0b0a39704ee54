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
    # (modal damping zeta_s; observed 1.1e-12, eigen-solve round-off: 5e-11 relative).
    (f, z), = _blade_zeta(0.0, 1e-3)[0]
    assert 300.0 < f < 500.0
    assert z == pytest.approx(1e-3, rel=5e-11)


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


# --- Second example: a one-nodal-diameter disc mode destabilized by the radial loops ---
# controllers.examples.radial_case: a short stiff shaft with a thin flexible disc; the radial
# chain's 800 Hz roll-off is what gain-stabilizes the shaft's 2.5 kHz bending mode on the
# rigid-disc model, and its phase lag is what destabilizes the disc's umbrella mode.

from controllers.examples import radial_case  # noqa: E402

RADIAL_SPEEDS = [0.0, 750.0, 1500.0]


def _disc_1nd(rep, below_hz=1500.0):
    out = []
    for md in rep.modes:
        idx = [k for k, l in enumerate(md.labels) if l == "disc1 (1 ND)" and md.frequencies_hz[k] < below_hz]
        k = min(idx, key=lambda k: md.damping_ratio[k])
        out.append((float(md.frequencies_hz[k]), float(md.damping_ratio[k])))
    return out


def test_rigid_disc_model_accepts_the_radial_design():
    # Without the disc's own modes the design looks good: stable over the speed range,
    # every radial axis in ISO 14839-3 zone A (sensitivity peak < 3).
    case = radial_case(1e-3, rigid_disc=True)
    rep = ct.stability(case.reduced, case.controller, RADIAL_SPEEDS, sensitivity_speeds=[0.0])
    assert rep.stable and rep.min_damping_ratio > 0
    for axis in ("amb_a.x", "amb_a.y", "amb_b.x", "amb_b.y"):
        assert rep.iso_zones[axis] == "A"


def test_radial_loops_destabilize_the_one_nodal_diameter_disc_mode():
    case = radial_case(1e-3)
    rep = ct.stability(case.reduced, case.controller, RADIAL_SPEEDS, sensitivity_speeds=[])
    assert not rep.stable
    assert all(lbl.startswith("disc1 (1 ND)") for lbl in rep.least_damped)
    (f0, z0), *rest = _disc_1nd(rep)
    # the mode is the free rotor's first 1 ND disc mode (umbrella mode, 797 Hz on the
    # free-free rotor at rest); the loop shifts it by less than 5 %
    free = case.rotor.assemble().modes(speed=0.0, n_modes=10)
    f_free = min(f for f, d in zip(free.frequencies_hz, free.dominant) if d == "disc1 (1 ND)")
    assert f0 == pytest.approx(f_free, rel=0.05)
    assert z0 < 0 and all(z < 0 for _, z in rest)
    # why: the radial feedback law -C lags the motion at that frequency (phase in (-180, 0))
    H = case.axial_controller(2j * np.pi * f0)
    phase = np.degrees(np.angle(-H[0, 0]))
    assert -180.0 < phase < 0.0
    # and the damping it takes (about 0.04) is far above any disc's structural damping:
    # still unstable with zeta_s = 0.01
    stiff = radial_case(1e-2)
    rep_s = ct.stability(stiff.reduced, stiff.controller, [0.0], sensitivity_speeds=[])
    assert not rep_s.stable and rep_s.least_damped[0].startswith("disc1 (1 ND)")


def test_without_the_rolloff_the_disc_mode_loses_less_but_bending_goes_unstable():
    # The trade-off behind the instability: removing the roll-off restores phase at the disc
    # mode (far less damping taken: -9e-4 instead of -3.7e-2) but leaves the bending mode
    # without gain stabilization, on the rigid-disc model too.
    base = radial_case(1e-3)
    with_roll = _disc_1nd(ct.stability(base.reduced, base.controller, [0.0], sensitivity_speeds=[]))[0][1]
    case = radial_case(1e-3, rolloff=False)
    rep = ct.stability(case.reduced, case.controller, [0.0], sensitivity_speeds=[])
    assert with_roll < 0 and abs(_disc_1nd(rep)[0][1]) < 0.1 * abs(with_roll)
    rigid = radial_case(1e-3, rigid_disc=True, rolloff=False)
    rep_r = ct.stability(rigid.reduced, rigid.controller, [0.0], sensitivity_speeds=[])
    assert not rep_r.stable and rep_r.least_damped[0].startswith("shaft lateral")


def test_blade_modes_are_chosen_by_carried_structure_not_label_text():
    # Each closed-loop mode carries its dominant component and family
    # (ClosedLoopModes.components, families); least_damped_blade_mode selects
    # by them. Independent check of the selection: with stagger 0 at rest the
    # 0-ND blade mode keeps its structural damping zeta_s exactly (see the
    # first test), and it is an axial-torsional mode of row1 by structure; the
    # labels are only the structure's text. A nodal diameter other than 0 or 1
    # is refused with its value.
    from rotormodel.dofs import AXIAL_TORSIONAL, LATERAL

    modes, rep, _ = _blade_zeta(0.0, 1e-3)
    md = rep.modes[0]
    assert len(md.components) == len(md.families) == len(md.labels) == md.eigenvalues.size
    for c, f, label in zip(md.components, md.families, md.labels):
        assert f in (LATERAL, AXIAL_TORSIONAL, None)
        assert (f is None) == (c == "controller")
        assert label.startswith(c)
    (freq, zeta), = modes
    k = int(np.argmin(np.abs(md.frequencies_hz - freq)))
    assert md.components[k] == "row1" and md.families[k] == AXIAL_TORSIONAL
    assert zeta == pytest.approx(1e-3, rel=5e-11)
    with pytest.raises(ValueError, match="nodal_diameter = 2"):
        least_damped_blade_mode(rep, 2)
    with pytest.raises(ValueError, match="max_frequency_hz = 1.0 Hz"):
        least_damped_blade_mode(rep, 0, max_frequency_hz=1.0)
