"""Blade rows inside an assembled rotor: integration checks against the element,
the complex form, the dense solve and rigid-body inertia."""

import numpy as np
import pytest

import rotormodel as rm
from rotormodel.elements.blade_row import BladeRow, blade_row_frequencies_hub_fixed

AL = rm.Material(E=72e9, rho=2800.0, nu=0.3)
STEEL = rm.Material(E=211e9, rho=7810.0, nu=0.3)
I2, I3 = 16 / 3 * 1e-12, 256 / 3 * 1e-12   # paper's example 2 (rectangle 1 x 4 mm... as given)


def _row(stagger=0.0, n_el=6, node=3, name=None, n_blades=20):
    return BladeRow(n_blades, 0.066, 0.130, area=16e-6, i2=I2, i3=I3, stagger=stagger, material=AL,
                    n_elements=n_el, node=node, name=name)


def _rotor(rows, constraints=(), bearings=None):
    shaft = [rm.ShaftElement(0.05, 0.05, STEEL) for _ in range(6)]
    if bearings is None:
        bearings = [rm.Bearing(0, 2e7, 2e7, kzz=5e7, cxx=200, cyy=200), rm.Bearing(6, 2e7, 2e7)]
    return rm.Rotor(shaft=shaft, discs=[rm.RigidDisc.from_geometry(3, 0.05, 0.132, 0.02, STEEL)],
                    blade_rows=rows, bearings=bearings, constraints=list(constraints))


def test_hub_held_rotor_reproduces_element_frequencies():
    # Integration: with every shaft DOF constrained the rotor's modes are the row's
    # hub-fixed blade modes, computed by the element module on its own (1e-9).
    row = _row(stagger=0.3)
    cons = [rm.Constraint(n, ("x", "y", "z", "rx", "ry", "rz")) for n in range(7)]
    model = _rotor([row], cons, bearings=[]).assemble()
    for speed in (0.0, 2000.0):
        res = model.modes(speed, n_modes=12)
        ref = np.sort(blade_row_frequencies_hub_fixed(row, speed))[:12]
        np.testing.assert_allclose(np.sort(res.frequencies_hz), ref, rtol=1e-9)
        assert all(d.startswith("row1") for d in res.dominant)
    # independent reference at rest: each blade is a clamped Euler-Bernoulli cantilever
    # bending in its two principal planes (prismatic, uniform stagger: the planes decouple),
    # f_k = (beta_k L)^2 / (2 pi L^2) sqrt(E I / (rho A)), each once per nodal diameter
    # family (0 and the x, y pair of 1: three times). Observed 6.5e-6 on both fundamentals
    # and 2.5e-4 on the second weak-plane mode (the 6-element mesh's discretization error).
    f = np.sort(model.modes(0.0, n_modes=9).frequencies_hz)
    length = 0.130 - 0.066
    beta_l = np.array([1.8751040687, 4.6940911330])
    weak, strong = ((beta_l**2 / (2 * np.pi * length**2) * np.sqrt(72e9 * i / (2800.0 * 16e-6)))
                    for i in (I2, I3))
    np.testing.assert_allclose(f[:3], weak[0], rtol=2e-5)
    np.testing.assert_allclose(f[3:6], strong[0], rtol=2e-5)
    np.testing.assert_allclose(f[6:9], weak[1], rtol=5e-4)


def test_rigid_body_mass_and_inertia_of_the_row_are_in_M():
    # The row's mass N m_blade and polar inertia N int rho A r^2 dr are recovered from
    # the assembled M along the rigid hub motions (translation x, rotation rz).
    row = _row()
    model = _rotor([row]).assemble()
    tx = np.array([1.0 if l.startswith("x_") else 0.0 for l in model.dofs.labels])
    assert tx @ (model.M @ tx) == pytest.approx(model.rotor.mass, rel=1e-12)
    rz = np.array([1.0 if l.startswith("rz_") else 0.0 for l in model.dofs.labels])
    jp_shaft = sum(STEEL.rho * e.polar_moment * e.length for e in model.rotor.shaft)
    jp = jp_shaft + model.rotor.discs[0].polar_inertia + row.polar_inertia
    assert rz @ (model.M @ rz) == pytest.approx(jp, rel=1e-12)
    # closed form for the prismatic row: Jp = N rho A (r_t^3 - r_r^3) / 3
    assert row.polar_inertia == pytest.approx(20 * 2800 * 16e-6 * (0.130**3 - 0.066**3) / 3, rel=1e-12)


def test_free_bladed_rotor_has_exactly_six_rigid_body_modes():
    model = _rotor([_row(stagger=0.5)], bearings=[]).assemble()
    res = model.modes(0.0, n_modes=10)
    assert res.n_rigid_body == 6
    assert res.frequencies_hz[6] > 50.0


@pytest.mark.parametrize("speed", [0.0, 1500.0, 3000.0])
def test_bladed_rotor_real_and_complex_forms_agree(speed):
    # Internal (docs/validation.md): complex coordinates of shaft and blade harmonics give the
    # real form's spectrum to 1e-9 relative; this also checks the blade DOF pairs.
    import scipy.linalg as la
    from scipy.optimize import linear_sum_assignment

    model = _rotor([_row(stagger=0.4, n_el=4)]).assemble()
    cf = rm.complex_form(model)
    lat = np.flatnonzero(model.dofs.mask(family="lateral"))
    M, D, K = (X.toarray()[np.ix_(lat, lat)] for X in model.dynamic_matrices(speed))
    n = lat.size
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-la.solve(M, K), -la.solve(M, D)]])
    real = la.eigvals(A)
    sc = cf.eigenvalues(speed)
    both = np.concatenate([sc, np.conj(sc)])
    d = np.abs(real[:, None] - both[None, :])
    r, c = linear_sum_assignment(d)
    assert (d[r, c] / np.abs(real[r])).max() < 1e-9


@pytest.mark.parametrize("speed", [0.0, 2500.0])
def test_bladed_rotor_projected_equals_dense(speed):
    model = _rotor([_row(stagger=0.6), _row(stagger=-0.2, node=5, n_blades=13)]).assemble()
    import scipy.linalg as la

    d = model.modes(speed, 16, method="dense")
    p = model.modes(speed, 16, method="projected")
    # observed 1.0e-10 relative; 1e-8 leaves 100x for eigen-solver and BLAS differences
    np.testing.assert_allclose(p.eigenvalues, d.eigenvalues, rtol=1e-8)
    assert p.dominant == d.dominant
    # independent reference for both: every flexible eigenvalue is one of the first-order
    # form of the assembled M, D, K, mass-normalised by a Cholesky factor and solved densely
    # here (observed 1.1e-11 at rest, 5.1e-12 at 2500 rad/s; 5e-10 leaves ~50x)
    M, D, K = (X.toarray() for X in model.dynamic_matrices(speed))
    L = la.cholesky(M, lower=True)
    Kt, Dt = (la.solve_triangular(L, la.solve_triangular(L, X.T, lower=True).T, lower=True)
              for X in (K, D))
    n = M.shape[0]
    s = la.eigvals(np.block([[np.zeros((n, n)), np.eye(n)], [-Kt, -Dt]]))
    for res in (p, d):
        got = np.asarray(res.eigenvalues)[~res.is_rigid_body]
        assert got.size >= 14
        err = np.abs(got[:, None] - s[None, :]).min(axis=1) / np.abs(got)
        assert err.max() < 5e-10, err.max()


def test_stagger_alone_couples_axial_and_torsional_motion():
    # Paper sec. 4.3: the zero-nodal-diameter equations couple axial and torsional
    # motion only through I_vw = (I3 - I2) sin psi cos psi. With psi = 0 every
    # axial-torsional mode is purely axial (z, w0) or purely torsional (rz, v0).
    def axial_share(stagger):
        model = _rotor([_row(stagger=stagger)]).assemble()
        res = model.modes(1000.0, n_modes=20)
        ax = np.array([l.startswith("z_") or l.endswith(".w0") or l.endswith(".beta_v0")
                       for l in model.dofs.labels])
        out = []
        for j in range(res.n_modes):
            if res.family[j] != "axial-torsional" or res.is_rigid_body[j]:
                continue
            phi = res.mode_shapes[:, j]
            e = np.real(np.conj(phi) * (model.M @ phi))
            out.append(e[ax].sum() / e.sum())
        return np.array(out)

    s0 = axial_share(0.0)
    assert np.all(np.minimum(s0, 1 - s0) < 1e-10)
    s1 = axial_share(0.5)
    assert np.max(np.minimum(s1, 1 - s1)) > 1e-3


def test_row_names_and_labels():
    model = _rotor([_row(name="stage1"), _row(node=5)]).assemble()
    assert "stage1.r2.w0" in model.dofs and "row2.r1.beta_v0" in model.dofs
    assert "stage1.r0.w0" not in model.dofs          # root clamped to the hub
    assert "stage1.r0.w0" in model.all_dofs
    with pytest.raises(ValueError, match="not unique"):
        _rotor([_row(name="a"), _row(name="a", node=5)])
    with pytest.raises(ValueError, match=r"blade_rows\[0\] \(BladeRow\)\.node = 9: outside the shaft"):
        _rotor([_row(node=9)])
