"""Rigid disc on isotropic bearings: gyroscopic closed form; real vs complex form."""

import numpy as np
import pytest
import scipy.linalg as la

import rotormodel as rm

# A short steel shaft carries the disc on soft bearings: bearing / shaft bending
# stiffness ~ 1e-4, so the rotor is rigid to ~1e-4 in frequency. The closed form
# includes the shaft's own mass and inertia as a rigid body.
STEEL = rm.Material(E=2.1e11, rho=7800.0, nu=0.3)
DISC_M, DISC_JT, DISC_JP, A, K_BRG, KZ, D_SHAFT = 10.0, 1.0, 1.8, 0.2, 2e4, 1e4, 0.1
_S = rm.ShaftElement(2 * A, D_SHAFT, STEEL)
M_DISC = DISC_M + _S.mass
JT = DISC_JT + _S.mass * (2 * A) ** 2 / 12 + STEEL.rho * _S.second_moment * 2 * A
JP = DISC_JP + STEEL.rho * _S.polar_moment * 2 * A
RTOL_RIGID = 2e-4  # shaft flexibility, see above


def rigid_rotor(n_half=2):
    shaft = [rm.ShaftElement(A / n_half, D_SHAFT, STEEL) for _ in range(2 * n_half)]
    return rm.Rotor(
        shaft=shaft,
        discs=[rm.RigidDisc(n_half, DISC_M, DISC_JP, DISC_JT)],
        bearings=[rm.Bearing(0, K_BRG, K_BRG, kzz=KZ), rm.Bearing(2 * n_half, K_BRG, K_BRG, kzz=KZ)],
        constraints=[rm.Constraint(0, ("rz",))],
    )


def closed_form(speed):
    """Translational sqrt(2k/m); conical roots of Jt w^2 -/+ Jp W w - 2 k a^2 = 0; axial sqrt(2kz/m)."""
    trans = np.sqrt(2 * K_BRG / M_DISC)
    root = np.sqrt((JP * speed) ** 2 + 8 * K_BRG * A**2 * JT)
    fwd = (JP * speed + root) / (2 * JT)
    bwd = (-JP * speed + root) / (2 * JT)
    axial = np.sqrt(2 * KZ / M_DISC)
    return trans, fwd, bwd, axial


@pytest.mark.parametrize("method", ["dense", "projected"])
@pytest.mark.parametrize("speed", [0.0, 20.0, 60.0, 150.0])
def test_forward_backward_against_closed_form(speed, method):
    # Closed form of the rigid gyroscopic rotor (Genta, Dynamics of Rotating Systems,
    # 2005, sec. 4.4); tolerance 0.1 % (docs/validation.md); the model is within its
    # shaft-flexibility error RTOL_RIGID.
    model = rigid_rotor().assemble()
    res = model.modes(speed, n_modes=6, method=method)
    trans, fwd, bwd, axial = closed_form(speed)
    f = res.frequencies_hz * 2 * np.pi
    lat = [(w, wh) for w, wh, fam in zip(f, res.whirl, res.family) if fam == "lateral"]
    got = sorted(w for w, _ in lat)
    expect = sorted([trans, trans, fwd, bwd])
    np.testing.assert_allclose(got, expect, rtol=1e-3)
    np.testing.assert_allclose(got, expect, rtol=RTOL_RIGID)
    ax = [w for w, fam, rb in zip(f, res.family, res.is_rigid_body) if fam != "lateral" and not rb]
    np.testing.assert_allclose(ax[0], axial, rtol=RTOL_RIGID)
    if speed > 0:
        # the conical branch above the rest value whirls forward, the lower backward
        conical = [(w, wh) for w, wh in lat if abs(w - trans) > 1e-3 * trans]
        hi = max(conical)
        lo = min(conical)
        assert hi[1] == "forward" and lo[1] == "backward"
        assert hi[0] == pytest.approx(fwd, rel=RTOL_RIGID)


def test_campbell_tracks_crossing_branches_and_critical_speeds():
    # The forward conical branch rises through the (speed-independent) translational
    # pair at low speed. Tracking by eigenvector continuity must keep each branch on
    # its own closed-form curve; sorting by frequency would swap them.
    model = rigid_rotor().assemble()
    speeds = np.linspace(0.0, 120.0, 61)
    camp = model.campbell(speeds, n_modes=5)
    tr, fw, bw, ax = closed_form(speeds)
    branches = camp.frequencies_hz * 2 * np.pi
    i_ax = camp.family.index("axial-torsional")
    np.testing.assert_allclose(branches[:, i_ax], ax, rtol=RTOL_RIGID)
    final = branches[-1]
    i_fwd = int(np.argmin(np.abs(final - fw[-1])))
    i_bwd = int(np.argmin(np.abs(final - bw[-1])))
    np.testing.assert_allclose(branches[:, i_fwd], fw, rtol=RTOL_RIGID)
    np.testing.assert_allclose(branches[:, i_bwd], bw, rtol=RTOL_RIGID)
    others = [b for b in range(5) if b not in (i_fwd, i_bwd, i_ax)]
    assert len(others) == 2
    for b in others:
        np.testing.assert_allclose(branches[:, b], tr, rtol=RTOL_RIGID)
    assert camp.whirl[i_fwd] == "forward" and camp.whirl[i_bwd] == "backward"
    # (at rest the pair is planar, MAC 0.5 with either circular branch at the next speed)
    assert np.all(camp.mac[2:, i_fwd] > 0.99)
    # synchronous critical speeds: translational at sqrt(2k/m); backward conical at
    # W^2 (Jt + Jp) = 2 k a^2; the forward conical never crosses (Jp > Jt).
    crit = camp.critical_speeds()
    crit = [c for c in crit if c.branch != i_ax]
    trans_c = [c.speed for c in crit if c.branch in others]
    bwd_c = [c.speed for c in crit if c.branch == i_bwd]
    assert not [c for c in crit if c.branch == i_fwd]
    np.testing.assert_allclose(trans_c, np.sqrt(2 * K_BRG / M_DISC), rtol=1e-3)
    np.testing.assert_allclose(bwd_c, np.sqrt(2 * K_BRG * A**2 / (JT + JP)), rtol=2e-3)


def _flexible_isotropic():
    steel = rm.Material(E=2.1e11, rho=7800.0)
    shaft = [rm.ShaftElement(0.06, 0.04 + 0.01 * (i % 3), steel) for i in range(14)]
    return rm.Rotor(
        shaft=shaft,
        discs=[rm.RigidDisc.from_geometry(4, 0.05, 0.25, 0.03, steel),
               rm.RigidDisc.from_geometry(10, 0.05, 0.18, 0.05, steel)],
        # isotropic supports: equal direct terms, skew cross-coupling kxy = -kyx
        bearings=[rm.Bearing(0, 5e6, 5e6, kxy=4e5, kyx=-4e5, cxx=300, cyy=300, kzz=1e6),
                  rm.Bearing(14, 3e6, 3e6, cxx=100, cyy=100)],
    )


@pytest.mark.parametrize("speed", [0.0, 800.0, 2500.0])
def test_real_and_complex_forms_give_identical_eigenvalues(speed):
    # Internal consistency (docs/validation.md): the paper's complex coordinates X + iY,
    # Phi_y - i Phi_x and the real x/y form have the same spectrum, 1e-9 relative.
    model = _flexible_isotropic().assemble()
    cf = rm.complex_form(model)
    lat = np.flatnonzero(model.dofs.mask(family="lateral"))
    M, D, K = (X.toarray()[np.ix_(lat, lat)] for X in model.dynamic_matrices(speed))
    n = lat.size
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-la.solve(M, K), -la.solve(M, D)]])
    real = np.sort_complex(la.eigvals(A))
    sc = cf.eigenvalues(speed)
    both = np.sort_complex(np.concatenate([sc, np.conj(sc)]))
    assert real.size == both.size == 2 * n
    # pair each real-form eigenvalue with its nearest complex-form one
    d = np.abs(real[:, None] - both[None, :])
    r, c = __import__("scipy.optimize", fromlist=["linear_sum_assignment"]).linear_sum_assignment(d)
    rel = d[r, c] / np.abs(real[r])
    assert rel.max() < 1e-9


def test_complex_form_rejects_anisotropic_rotor():
    steel = rm.Material(E=2.1e11, rho=7800.0)
    rotor = rm.Rotor(shaft=[rm.ShaftElement(0.1, 0.05, steel)] * 4,
                     bearings=[rm.Bearing(0, 1e6, 2e6), rm.Bearing(4, 1e6, 1e6)])
    with pytest.raises(ValueError, match="not isotropic"):
        rm.complex_form(rotor.assemble())
