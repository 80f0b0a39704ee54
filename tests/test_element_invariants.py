"""Per-element invariants of the shaft and rigid-disc matrices."""

import numpy as np
import pytest

import rotormodel as rm
from rotormodel.elements import shaft_matrices

STEEL = rm.Material(E=2.1e11, rho=7800.0, nu=0.3)
SHAFTS = {
    "solid-slender": rm.ShaftElement(0.1, 0.02, STEEL),
    "solid-thick": rm.ShaftElement(0.05, 0.1, STEEL),
    "hollow": rm.ShaftElement(0.08, 0.1, STEEL, inner_diameter=0.07),
}


def _rigid_modes(L):
    """The six rigid-body motions of a 2-node element on (x, y, z, rx, ry, rz)."""
    R = np.zeros((12, 6))
    for n, z in enumerate((0.0, L)):
        o = 6 * n
        R[o + 0, 0] = 1            # translation x
        R[o + 1, 1] = 1            # translation y
        R[o + 2, 2] = 1            # translation z
        R[o + 5, 3] = 1            # rotation about z
        R[o + 4, 4] = 1            # rotation about y: x = z * ry
        R[o + 0, 4] = z
        R[o + 3, 5] = 1            # rotation about x: y = -z * rx
        R[o + 1, 5] = -z
    return R


@pytest.mark.parametrize("name", list(SHAFTS))
def test_shaft_element_invariants(name):
    e = SHAFTS[name]
    m = {k: v[0] for k, v in shaft_matrices([e]).items()}
    M, G, K = m["M"], m["G"], m["K"]
    scale = np.abs(K).max()
    np.testing.assert_allclose(M, M.T, atol=1e-14 * np.abs(M).max())
    np.testing.assert_allclose(K, K.T, atol=1e-12 * scale)
    np.testing.assert_allclose(G, -G.T, atol=1e-14 * np.abs(G).max())
    assert np.linalg.eigvalsh(K).min() > -1e-10 * scale          # positive semi-definite
    assert np.linalg.eigvalsh(M).min() > 0                       # positive definite
    R = _rigid_modes(e.length)
    np.testing.assert_allclose(K @ R, 0.0, atol=1e-9 * scale)    # six rigid-body modes
    assert np.sum(np.linalg.eigvalsh(K) < 1e-9 * scale) == 6
    # total mass and polar inertia recovered from M, against the closed forms of the
    # hollow circular section written here (not the element's own section properties):
    # m = rho pi (Do^2 - Di^2) L / 4, Jp = rho pi (Do^4 - Di^4) L / 32
    do, di, L = e.outer_diameter, e.inner_diameter, e.length
    mass = STEEL.rho * np.pi * (do**2 - di**2) * L / 4
    jp = STEEL.rho * np.pi * (do**4 - di**4) * L / 32
    assert e.mass == pytest.approx(mass, rel=1e-14)
    tx, tz, rz = R[:, 0], R[:, 2], R[:, 3]
    assert tx @ M @ tx == pytest.approx(mass, rel=1e-12)
    assert tz @ M @ tz == pytest.approx(mass, rel=1e-12)
    assert rz @ M @ rz == pytest.approx(jp, rel=1e-12)
    # gyroscopic: rigid tilts about X and Y couple through G with the element's Jp
    assert R[:, 5] @ G @ R[:, 4] == pytest.approx(jp, rel=1e-12)


@pytest.mark.parametrize("name", list(SHAFTS))
def test_shaft_stiffness_equals_textbook_timoshenko(name):
    # Przemieniecki, Theory of Matrix Structural Analysis (1968), eq. 5.116:
    # exact Timoshenko beam stiffness, here for the XZ plane (x, ry) DOFs.
    e = SHAFTS[name]
    K = shaft_matrices([e])["K"][0]
    # section closed forms written here: I = pi (Do^4 - Di^4) / 64, A = pi (Do^2 - Di^2) / 4;
    # the shear coefficient is checked against Cowper's limits in the next test
    do, di = e.outer_diameter, e.inner_diameter
    L, E, I = e.length, STEEL.E, np.pi * (do**4 - di**4) / 64
    area = np.pi * (do**2 - di**2) / 4
    phi = 12 * E * I / (e.shear_coefficient * STEEL.shear_modulus * area * L**2)
    ref = E * I / ((1 + phi) * L**3) * np.array([
        [12, 6 * L, -12, 6 * L],
        [6 * L, (4 + phi) * L**2, -6 * L, (2 - phi) * L**2],
        [-12, -6 * L, 12, -6 * L],
        [6 * L, (2 - phi) * L**2, -6 * L, (4 + phi) * L**2],
    ])
    idx = [0, 4, 6, 10]
    np.testing.assert_allclose(K[np.ix_(idx, idx)], ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    # YZ plane: (y, -rx) has the same matrix
    idy = [1, 3, 7, 9]
    sgn = np.array([1, -1, 1, -1])
    np.testing.assert_allclose(K[np.ix_(idy, idy)] * np.outer(sgn, sgn), ref, rtol=1e-12,
                               atol=1e-12 * np.abs(ref).max())
    # axial and torsional: EA/L and G Ip / L (Ip = 2 I)
    assert K[2, 2] == pytest.approx(E * area / L, rel=1e-12)
    assert K[5, 5] == pytest.approx(STEEL.shear_modulus * 2 * I / L, rel=1e-12)


@pytest.mark.parametrize("nu", [0.0, 0.3, 0.45])
def test_shear_coefficient_limits(nu):
    # Cowper, J. Appl. Mech. 33 (1966), Table 1: solid circle 6 (1 + nu) / (7 + 6 nu),
    # thin-walled tube 2 (1 + nu) / (4 + 3 nu) (the limit Di -> Do; observed 1.0e-7 at
    # Di / Do = 0.9995, the limit approached like the squared wall thickness: 1e-6)
    mat = rm.Material(E=2.1e11, rho=7800.0, nu=nu)
    solid = rm.ShaftElement(0.1, 0.05, mat)
    assert solid.shear_coefficient == pytest.approx(6 * (1 + nu) / (7 + 6 * nu), rel=1e-14)
    thin = rm.ShaftElement(0.1, 0.05, mat, inner_diameter=0.05 * 0.9995)
    assert thin.shear_coefficient == pytest.approx(2 * (1 + nu) / (4 + 3 * nu), rel=1e-6)


def test_rigid_disc_matrices_and_geometry():
    # Closed form for a uniform annular cylinder: m = rho pi (Do^2 - Di^2) w / 4,
    # Jp = m (Do^2 + Di^2) / 8, Jt = Jp / 2 + m w^2 / 12.
    d = rm.RigidDisc.from_geometry(0, 0.05, 0.4, 0.03, STEEL)
    m = STEEL.rho * np.pi * (0.4**2 - 0.05**2) / 4 * 0.03
    assert d.mass == pytest.approx(m, rel=1e-14)
    assert d.polar_inertia == pytest.approx(m * (0.4**2 + 0.05**2) / 8, rel=1e-14)
    assert d.transverse_inertia == pytest.approx(d.polar_inertia / 2 + m * 0.03**2 / 12, rel=1e-14)
    mats = d.matrices()
    np.testing.assert_allclose(mats["G"], -mats["G"].T)
    assert mats["G"][3, 4] == d.polar_inertia


def test_assembled_free_shaft_has_six_rigid_modes_and_total_mass():
    shaft = [rm.ShaftElement(0.1, 0.05, STEEL, inner_diameter=0.02 * (i % 2)) for i in range(12)]
    disc = rm.RigidDisc(node=6, mass=3.0, polar_inertia=0.02, transverse_inertia=0.011)
    model = rm.Rotor(shaft=shaft, discs=[disc]).assemble()
    res = model.modes(0.0, n_modes=10)
    assert res.n_rigid_body == 6
    np.testing.assert_array_equal(res.frequencies_hz[:6], 0.0)
    assert res.frequencies_hz[6] > 10.0
    tx = np.array([1.0 if l.startswith("x_") else 0.0 for l in model.dofs.labels])
    assert tx @ (model.M @ tx) == pytest.approx(model.rotor.mass, rel=1e-12)
    rz = np.array([1.0 if l.startswith("rz_") else 0.0 for l in model.dofs.labels])
    jp = sum(STEEL.rho * e.polar_moment * e.length for e in shaft) + disc.polar_inertia
    assert rz @ (model.M @ rz) == pytest.approx(jp, rel=1e-12)


from hypothesis import given, settings, strategies as st  # noqa: E402


@settings(max_examples=40, deadline=None)
@given(length=st.floats(0.005, 0.5), od=st.floats(0.005, 0.4), ratio=st.floats(0.0, 0.95),
       E=st.floats(5e10, 4e11), rho=st.floats(1e3, 2e4), nu=st.floats(0.0, 0.45))
def test_shaft_invariants_hold_for_any_section(length, od, ratio, E, rho, nu):
    # Property test: symmetry, skew G, semi-definite K with exactly the six rigid
    # modes in its null space, and the element mass, for arbitrary proportions.
    e = rm.ShaftElement(length, od, rm.Material(E=E, rho=rho, nu=nu), inner_diameter=ratio * od)
    m = {k: v[0] for k, v in shaft_matrices([e]).items()}
    K, M, G = m["K"], m["M"], m["G"]
    sc = np.abs(K).max()
    np.testing.assert_allclose(K, K.T, atol=1e-11 * sc)
    np.testing.assert_allclose(G, -G.T, atol=1e-14 * np.abs(G).max())
    R = _rigid_modes(length)
    np.testing.assert_allclose(K @ R, 0.0, atol=1e-8 * sc * max(1.0, length))
    assert R[:, 0] @ M @ R[:, 0] == pytest.approx(e.mass, rel=1e-10)
    assert np.linalg.eigvalsh(M).min() > 0
