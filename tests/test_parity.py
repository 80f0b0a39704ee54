"""The plane parity of a family block (rotormodel.parity) and the free left eigenvectors it gives."""

import numpy as np
import pytest
import scipy.linalg as la
import scipy.sparse as sp

import rotormodel as rm
from rotormodel import modal
from rotormodel.parity import plane_parity

STEEL = rm.Material(E=2.1e11, rho=7850.0, nu=0.3)


def _rotor(kxy=0.0, kyx=0.0, iso=False, n_el=16):
    shaft = [rm.ShaftElement(0.8 / n_el, 0.05, STEEL) for _ in range(n_el)]
    discs = [rm.RigidDisc.from_geometry(n_el // 2, 0.05, 0.35, 0.06, STEEL)]
    kyy = 3e7 if iso else 5e7
    return rm.Rotor(shaft=shaft, discs=discs,
                    bearings=[rm.Bearing(0, 3e7, kyy, kzz=4e7, kxy=kxy, kyx=kyx, cxx=800.0, cyy=800.0, czz=50.0),
                              rm.Bearing(n_el, 3e7, kyy, cxx=800.0, cyy=800.0)],
                    constraints=[rm.Constraint(0, ("rz",))])


def _blocks(rotor):
    return {blk.family: blk for blk in modal.family_blocks(rotor.assemble())}


def _mats(blk):
    return [blk.M, blk.C, blk.G, blk.K, blk.K_w, blk.M_ni, blk.K_c]


def test_lateral_parity_is_the_two_planes_and_turns_every_matrix_into_its_transpose():
    # Independent reference: the planes from the DOF labels (x and ry move in
    # the x-z plane, y and rx in the y-z plane), which plane_parity never
    # reads; and X^T = S X S checked with scipy on every matrix.
    blk = _blocks(_rotor(kxy=4e6, kyx=-4e6))["lateral"]
    sigma = plane_parity(_mats(blk), blk.n_dofs)
    assert sigma is not None
    kind = np.array([lab.split("_")[0] for lab in blk.dofs.labels])
    xz = np.isin(kind, ("x", "ry"))
    assert set(kind) == {"x", "y", "rx", "ry"}
    assert np.all(sigma[xz] == sigma[0]) and np.all(sigma[~xz] == -sigma[0])
    S = sp.diags_array(sigma)
    for X in _mats(blk):
        if X is not None and X.nnz:
            assert abs(X.T - S @ X @ S).max() <= 1e-12 * abs(X).max()


def test_axial_torsional_parity_is_even_and_symmetric_cross_coupling_has_none():
    # An axial-torsional block has symmetric matrices only: sigma = +1. A
    # bearing with kxy = kyx couples the planes symmetrically: no signature
    # exists (checked by brute force over every sign pattern of a small block
    # below: none satisfies X^T = S X S).
    blocks = _blocks(_rotor(kxy=4e6, kyx=4e6))
    ax = blocks["axial-torsional"]
    assert np.all(plane_parity(_mats(ax), ax.n_dofs) == 1.0)
    assert plane_parity(_mats(blocks["lateral"]), blocks["lateral"].n_dofs) is None
    # brute force on a 4-DOF pencil: a symmetric coupling (1, 2) and a skew one (0, 1), (0, 2)
    K = sp.csr_array(np.array([[4.0, 0, 0, 0], [0, 4, 1, 0], [0, 1, 4, 0], [0, 0, 0, 4]]))
    G = sp.csr_array(np.array([[0.0, 1, 1, 0], [-1, 0, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 0]]))
    found = [s for s in np.array(np.meshgrid(*[[1.0, -1.0]] * 4)).T.reshape(-1, 4)
             if all(abs(X.T - sp.diags_array(s) @ X @ sp.diags_array(s)).max() == 0 for X in (K, G))]
    assert found and plane_parity([K, G], 4) is not None      # (1, 2) same sign, 0 opposite: exists
    G2 = sp.csr_array(np.array([[0.0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]))
    K2 = sp.csr_array(np.array([[4.0, 1, 0, 0], [1, 4, 0, 0], [0, 0, 4, 0], [0, 0, 0, 4]]))
    found = [s for s in np.array(np.meshgrid(*[[1.0, -1.0]] * 4)).T.reshape(-1, 4)
             if all(abs(X.T - sp.diags_array(s) @ X @ sp.diags_array(s)).max() == 0 for X in (K2, G2))]
    assert not found and plane_parity([K2, G2], 4) is None     # (0, 1) coupled both ways


@pytest.mark.parametrize("speed", [0.0, 1500.0])
def test_left_eigenvectors_are_s_conj_of_the_right_ones_on_the_full_model(speed):
    # Independent reference: scipy's eig of the full lateral block's companion
    # matrix gives right eigenvectors y; z = S conj(y) must be a left one,
    # z^H Q(s) = 0 to round-off (relative to |Q| |y|), with cross-coupled
    # (skew) bearings and gyroscopic terms.
    blk = _blocks(_rotor(kxy=4e6, kyx=-4e6))["lateral"]
    sigma = plane_parity(_mats(blk), blk.n_dofs)
    M, D = blk.M.toarray(), (blk.C + speed * blk.G).toarray()
    K = (blk.K + speed**2 * (blk.K_w - blk.M_ni)).toarray()
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-la.solve(M, K), -la.solve(M, D)]])
    lam, vec = la.eig(A)
    low = np.argsort(np.abs(lam))[:12]
    for j in low:
        s, y = lam[j], vec[:n, j]
        Q = s**2 * M + s * D + K
        z = sigma * np.conj(y)
        scale = (abs(s)**2 * np.abs(M).max() + abs(s) * np.abs(D).max() + np.abs(K).max()) * np.linalg.norm(y)
        assert np.linalg.norm(np.conj(z) @ Q) <= 1e-9 * scale
        assert np.linalg.norm(Q @ y) <= 1e-9 * scale


def test_ritz_basis_keeps_each_vector_in_one_plane_and_the_sweep_is_unchanged(monkeypatch):
    # With the parity every basis vector is exactly zero on the other set
    # (also the x and y modes of an isotropic rotor at rest, which a solve of
    # the whole block mixes), and the sweep with the free left vectors gives
    # the same eigenvalues as the sweep that solves them (parity switched off)
    # to 1e-9 relative, and both are within 1e-8 of the dense solve (method="dense").
    from rotormodel import ritz

    speeds = np.linspace(0.0, 3000.0, 21)
    model = _rotor(iso=True).assemble()
    blk = modal.family_blocks(model)[0]
    solver = modal.ProjectedSolver(blk, 8)
    sigma = solver.parity
    assert sigma is not None and solver.parity_r.size == solver.V.shape[1]
    for j, p in enumerate(solver.parity_r):
        assert np.all(solver.V[sigma != p, j] == 0.0)
    with_parity = _rotor(iso=True).assemble().campbell(speeds, n_modes=8, progress=False)
    monkeypatch.setattr(ritz, "plane_parity", lambda mats, n: None)
    without = _rotor(iso=True).assemble().campbell(speeds, n_modes=8, progress=False)
    dense = _rotor(iso=True).assemble().campbell(speeds, n_modes=8, method="dense", progress=False)
    # the branches of a degenerate pair at rest may be numbered either way
    # (the pair's forward and backward whirl are any two of its directions):
    # compared per speed as sets, in ascending frequency
    assert sorted(with_parity.family) == sorted(without.family) == sorted(dense.family)

    def rows(camp):
        S = camp.eigenvalues
        return np.take_along_axis(S, np.argsort(S.imag + 1e-6 * S.real, axis=1), axis=1)

    a, b, c = rows(with_parity), rows(without), rows(dense)
    assert np.nanmax(np.abs(a - b) / np.abs(c)) < 1e-9
    assert np.nanmax(np.abs(a - c) / np.abs(c)) < 1e-8


def test_window_estimates_with_free_left_vectors_equal_the_single_speed_ones():
    # The window's estimates use z = S conj(y) and c_R^T (S~ B) c_R; the
    # single-speed estimate (checked against scipy's full-space residuals in
    # tests/test_campbell_sweep.py) forms the left stack explicitly. Both on
    # the same candidates must agree to round-off (1e-8 relative, or 1e-16
    # absolute for estimates at round-off), on a rotor with cross-coupled
    # (skew) bearings and a deliberately poor basis, so that the estimates are large.
    from rotormodel.sweep_blocks import _ProjectedSweep

    blk = _blocks(_rotor(kxy=4e6, kyx=-4e6))["lateral"]
    sweep = _ProjectedSweep(modal.ProjectedSolver(blk, 4), 6)
    assert sweep.solver.parity_r is not None
    speeds = np.linspace(500.0, 3000.0, 6)
    win = sweep._batch(0, speeds, speeds.size)
    assert win is not None
    checked = 0
    for i, w in enumerate(speeds):
        s, Y = win["s"][i], win["Y"][i]
        if win["cluster"][i]:
            continue
        est, _ = sweep.estimate(float(w), s, Y, np.zeros(s.size, bool), s)
        np.testing.assert_allclose(win["est"][i], est, rtol=1e-8, atol=1e-16)
        checked += int(np.sum(est > 1e-12))
    assert checked >= 10


def test_refined_speeds_equal_the_eigen_solve_of_every_speed(monkeypatch):
    # With a parity, geev solves every REFINE_STRIDE-th speed of a window and
    # the speeds between are refined from their solved neighbours (one
    # Rayleigh-quotient step each). Independent reference: the same window with
    # geev at every speed (REFINE_STRIDE = 1), candidate by candidate:
    # eigenvalues to 1e-12 relative, vectors to a MAC of 1 - 1e-9; and the
    # whole sweep against the dense solve (method="dense") to 1e-8.
    from rotormodel import sweep_blocks
    from rotormodel.sweep_blocks import _ProjectedSweep

    blk = _blocks(_rotor(kxy=4e6, kyx=-4e6, n_el=24))["lateral"]
    speeds = np.linspace(600.0, 1200.0, 12)
    refined = []
    orig = _ProjectedSweep._refine

    def counted(self, rows, *args):
        bad = orig(self, rows, *args)
        refined.append(rows.size - bad.size)
        return bad

    monkeypatch.setattr(_ProjectedSweep, "_refine", counted)
    sweep = _ProjectedSweep(modal.ProjectedSolver(blk, 8), 10)
    win = sweep._batch(0, speeds, speeds.size)
    assert sum(refined) >= 4
    monkeypatch.setattr(sweep_blocks, "REFINE_STRIDE", 1)
    ref = _ProjectedSweep(sweep.solver, 10)._batch(0, speeds, speeds.size)
    for i in range(speeds.size):
        for j in range(win["s"].shape[1]):
            k = np.argmin(np.abs(ref["s"][i] - win["s"][i, j]))
            assert abs(ref["s"][i, k] - win["s"][i, j]) <= 1e-12 * abs(ref["s"][i, k])
            mac = abs(np.vdot(ref["Y"][i][:, k], win["Y"][i][:, j])) ** 2
            assert mac > 1.0 - 1e-9
    model = _rotor(kxy=4e6, kyx=-4e6, n_el=24).assemble()
    sw = np.linspace(0.0, 3000.0, 31)
    camp = model.campbell(sw, n_modes=8, progress=False)
    dense = _rotor(kxy=4e6, kyx=-4e6, n_el=24).assemble().campbell(sw, n_modes=8, method="dense", progress=False)
    for k in range(sw.size):
        x = np.sort_complex(camp.eigenvalues[k])
        y = np.sort_complex(dense.eigenvalues[k])
        assert np.max(np.abs(x - y) / np.abs(y)) < 1e-8
