"""Lateral and axial-torsional families solved as separate blocks.

Sources: Genta and Tonoli (1997), J. Sound Vib. 207(5), Tables 2-5 (the
paper's row of 20 prismatic blades on a fixed hub); closed-form
Euler-Bernoulli cantilever; the kinematics of a row on a fixed hub (a blade
mode of frequency ``f`` in the rotating frame shows its one-nodal-diameter
pair at ``f -/+ speed / 2 pi`` in the inertial frame); a dense first-order
eigen-solve of the full matrices built in the test.
"""

import dataclasses
import warnings

import numpy as np
import pytest
import scipy.linalg as la
import scipy.sparse as sp

import rotormodel as rm
from rotormodel.examples import paper_blade_row, two_disc_rotor

TWO_PI = 2 * np.pi
# Paper Tables 2 and 3, closed-form column (i2 and i3 cantilevers) [Hz]
TABLE2_CLOSED = np.array([399.93, 2506.53, 7019.06, 13754.86, 22735.87])
TABLE3_CLOSED = np.array([1599.74, 10026.12, 28076.25])
# Paper Tables 4 and 5, "present model 2" (12 elements) [Hz]
TABLE4 = {1500.0: [565.18, 2675.80, 7194.06, 13944.49, 22960.95],
          3000.0: [888.86, 3127.12, 7690.33, 14477.50, 23515.81]}
TABLE5 = {1500.0: [1649.24, 10070.33, 28122.60],
          3000.0: [1788.88, 10200.13, 28254.70]}


def _zero_nd(labels):
    """0-ND (axial-torsional) DOFs read off the labels alone: the harmonic
    coefficients ``...v0``, ``...w0``, ``...beta_v0``, ``...beta_w0`` and the
    shaft's ``z`` and ``rz``; everything else is lateral."""
    return np.array([l.endswith("0") and "." in l or l.split("_")[0] in ("z", "rz") for l in labels])


def _row_model(stagger):
    return paper_blade_row(stagger).assemble()


@pytest.mark.parametrize("stagger", [0.0, np.pi / 2], ids=["psi0", "psi90"])
def test_degenerate_clusters_at_rest_are_labelled_by_family(stagger):
    # At rest every cantilever frequency of the row appears three times: one
    # 0-ND mode (axial-torsional) and the two 1-ND modes (lateral, the x and y
    # planes). Tolerance 0.2 %: the paper's model-2 error bound (docs/validation.md).
    model = _row_model(stagger)
    res = model.modes(0.0, n_modes=30)
    at_dofs = _zero_nd(model.dofs.labels)
    for j in range(res.n_modes):
        # the shape lives on its family's DOFs only, and the label says which
        phi = res.mode_shapes[:, j]
        fam_dofs = at_dofs if res.family[j] == "axial-torsional" else ~at_dofs
        assert np.all(phi[~fam_dofs] == 0.0)
        assert res.dominant[j] == ("row1 (0 ND)" if res.family[j] == "axial-torsional"
                                   else "row1 (1 ND)")
    for f in np.concatenate([TABLE2_CLOSED, TABLE3_CLOSED]):
        near = np.abs(res.frequencies_hz / f - 1) < 2e-3
        fams = sorted(np.array(res.family)[near])
        assert fams == ["axial-torsional", "lateral", "lateral"], (f, fams)


@pytest.mark.parametrize("stagger, table, speed", [
    (np.pi / 2, TABLE4, 1500.0), (np.pi / 2, TABLE4, 3000.0),
    (0.0, TABLE5, 1500.0), (0.0, TABLE5, 3000.0)], ids=["T4-1500", "T4-3000", "T5-1500", "T5-3000"])
def test_rotating_row_tables_per_family(stagger, table, speed):
    # Axial-torsional family: the 0-ND (rotating-frame) frequencies of Tables
    # 4, 5 within 0.1 % (docs/validation.md). Lateral family: the same blade modes seen
    # from the inertial frame, f -/+ speed / 2 pi, backward below and forward
    # above, within 0.1 % of f.
    model = _row_model(stagger)
    res = model.modes(speed, n_modes=48)
    fam = np.array(res.family)
    f_at = res.frequencies_hz[fam == "axial-torsional"]
    f_lat = res.frequencies_hz[fam == "lateral"]
    whirl_lat = np.array(res.whirl, dtype=object)[fam == "lateral"]
    shift = speed / TWO_PI
    for f in table[speed]:
        assert np.abs(f_at / f - 1).min() < 1e-3, f
        for sign, whirl in ((-1, "backward"), (+1, "forward")):
            k = int(np.argmin(np.abs(f_lat - (f + sign * shift))))
            assert abs(f_lat[k] - (f + sign * shift)) < 1e-3 * f, (f, sign)
            assert whirl_lat[k] == whirl


def test_campbell_tracks_each_branch_within_its_family():
    # The paper row with the weak axis circumferential (stagger pi/2) from
    # rest to 3000 rad/s. The branches leaving 399.98 Hz at rest (one 0-ND,
    # two 1-ND) end at Table 4's 888.86 Hz (0-ND) and at 888.86 -/+ 477.46 Hz
    # (1-ND seen from the inertial frame), within 0.1 %. Tracking in one
    # family cannot hand a branch to the other one's degenerate twin.
    model = _row_model(np.pi / 2)
    speeds = np.linspace(0.0, 3000.0, 11)
    camp = model.campbell(speeds, n_modes=6)
    first = camp.frequencies_hz[0]
    start = np.flatnonzero(np.abs(first / 399.93 - 1) < 2e-3)
    assert sorted(np.array(camp.family)[start]) == ["axial-torsional", "lateral", "lateral"]
    end = {camp.family[b]: [] for b in start}
    for b in start:
        end[camp.family[b]].append(camp.frequencies_hz[-1, b])
    f = TABLE4[3000.0][0]
    np.testing.assert_allclose(end["axial-torsional"], [f], rtol=1e-3)
    shift = 3000.0 / TWO_PI
    np.testing.assert_allclose(sorted(end["lateral"]), [f - shift, f + shift], atol=1e-3 * f)
    # (the first step leaves a degenerate pair at rest for its split forward /
    # backward modes: MAC 0.5 there is the physics, not a lost branch)
    assert np.all(camp.mac[2:, start] > 0.9)


def _dense_reference(model, speed, n):
    """Lowest n (one per pair) of the full first-order problem, built here from scipy."""
    M, D, K = (X.toarray() for X in model.dynamic_matrices(speed))
    m = M.shape[0]
    A = np.block([[np.zeros((m, m)), np.eye(m)], [-la.solve(M, K), -la.solve(M, D)]])
    s = la.eigvals(A)
    s = s[s.imag > 1e-6 * np.abs(s).max()]
    return np.sort(s.imag)[:n]


def test_coupled_matrices_fall_back_to_one_block_with_one_warning():
    # A (hypothetical) element that couples x and z at a node: the split is
    # refused with one warning for the model, the modes still match the dense
    # reference (1e-9), and each is labelled by its kinetic energy.
    base = two_disc_rotor(6).assemble()
    i, j = base.dofs.index("x_3"), base.dofs.index("z_3")
    # a spring between x_3 and z_3 (positive semi-definite, rank one)
    k = 1e6
    E = sp.csr_array(([k, -k, -k, k], ([i, i, j, j], [i, j, i, j])), shape=base.K.shape)
    model = dataclasses.replace(base, K=(base.K + E).tocsr())
    with pytest.warns(RuntimeWarning, match="coupled by K") as rec:
        res = model.modes(0.0, n_modes=8)
        model.modes(500.0, n_modes=8)
    assert sum("coupled" in str(w.message) for w in rec) == 1
    assert res.n_rigid_body == 0
    np.testing.assert_allclose(res.frequencies_hz * TWO_PI, _dense_reference(model, 0.0, 8), rtol=1e-9)
    assert set(res.family) <= {"lateral", "axial-torsional"}
    lat = model.dofs.mask(family="lateral")
    e = np.abs(res.mode_shapes) ** 2 * model.M.diagonal()[:, None]
    share = e[lat].sum(axis=0) / e.sum(axis=0)
    for j in range(res.n_modes):
        if abs(share[j] - 0.5) > 0.1:       # a clear majority decides the label
            assert res.family[j] == ("lateral" if share[j] > 0.5 else "axial-torsional")


def test_decoupled_model_gives_no_warning_and_half_size_blocks():
    from rotormodel.modal import family_blocks

    model = two_disc_rotor(10).assemble()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        blocks = family_blocks(model)
        model.modes(300.0, n_modes=6)
    assert [b.family for b in blocks] == ["lateral", "axial-torsional"]
    assert sum(b.n_dofs for b in blocks) == model.n_dofs
    assert blocks[0].n_dofs == np.count_nonzero(~_zero_nd(model.dofs.labels))
    np.testing.assert_allclose(model.modes(300.0, n_modes=6).frequencies_hz * TWO_PI,
                               _dense_reference(model, 300.0, 6), rtol=1e-9)


def test_branch_assignment_is_the_optimal_one():
    # Campbell tracking assigns branches by the largest total MAC; reference:
    # scipy.optimize.linear_sum_assignment on random rectangular score matrices.
    from scipy.optimize import linear_sum_assignment

    from rotormodel.campbell import _assign

    rng = np.random.default_rng(7)
    for _ in range(200):
        score = rng.random((rng.integers(1, 9), rng.integers(1, 13)))
        r_ref, c_ref = linear_sum_assignment(-score)
        r, c = _assign(score)
        np.testing.assert_array_equal(r, r_ref)
        assert score[r, c].sum() == pytest.approx(score[r_ref, c_ref].sum(), rel=1e-12)
        assert len(set(c.tolist())) == c.size


@pytest.mark.parametrize("method", ["modal", "craig-bampton", "guyan"])
def test_reduced_coordinates_each_belong_to_one_family(method):
    # The bases are built family by family: every basis vector is zero off its
    # family's DOFs (read off the labels), coordinate_families says which, and
    # no reduced matrix couples coordinates of different families.
    row = rm.BladeRow(12, 0.05, 0.09, area=8e-6, i2=2e-12, i3=3e-11, stagger=0.4,
                      material=rm.Material(E=72e9, rho=2800.0), n_elements=4, node=4)
    rotor = rm.Rotor(shaft=[rm.ShaftElement(0.05, 0.03, rm.STEEL) for _ in range(8)],
                     blade_rows=[row],
                     magnetic_bearings=[rm.MagneticBearing("amb_a", 1, k_i=100.0, k_s=2e5),
                                        rm.MagneticBearing("amb_b", 7, k_i=100.0, k_s=2e5),
                                        rm.MagneticBearing("amb_z", 0, axes=("z",), k_i=100.0, k_s=1e5)])
    model = rotor.assemble()
    kw = {} if method == "guyan" else dict(cutoff_hz=3000.0)
    red = rm.reduce(model, method, **kw)
    at = _zero_nd(model.dofs.labels)
    fam = np.array(red.coordinate_families)
    assert fam.size == red.n_coordinates and set(fam) == {"lateral", "axial-torsional"}
    on_at = np.abs(red.basis[at]).max(axis=0) > 0
    on_lat = np.abs(red.basis[~at]).max(axis=0) > 0
    np.testing.assert_array_equal(on_at & on_lat, False)
    np.testing.assert_array_equal(fam == "axial-torsional", on_at)
    cross = np.ix_(fam == "lateral", fam == "axial-torsional")
    for X in (red.M, red.C, red.G, red.K, red.K_w, red.M_ni, red.K_amb):
        assert np.all(X[cross] == 0.0)


@pytest.mark.parametrize("canonical", [True, False])
def test_block_matrices_equal_scipys_submatrices(canonical):
    # Independent reference: scipy's fancy indexing X[idx][:, idx] of each
    # group. The direct CSR build (canonical input) and the coordinate
    # constructor (input with duplicate entries, summed) must both give it,
    # the first in canonical form.
    from rotormodel.family_blocks import _block_csr, _coo

    rng = np.random.default_rng(3)
    n = 40
    X = sp.random_array((n, n), density=0.2, rng=rng, format="csr")
    if not canonical:     # the same matrix, each row's entries twice (halves), columns unsorted
        rows = [np.r_[X.indices[a:b], X.indices[a:b]][::-1] for a, b in zip(X.indptr[:-1], X.indptr[1:])]
        vals = [np.r_[X.data[a:b], X.data[a:b]][::-1] / 2 for a, b in zip(X.indptr[:-1], X.indptr[1:])]
        X = sp.csr_array((np.concatenate(vals), np.concatenate(rows), 2 * X.indptr), shape=(n, n))
    row, col, data, is_canonical = _coo(X)
    assert is_canonical == canonical
    owner = rng.integers(0, 2, n)
    for g in (0, 1):
        idx = np.flatnonzero(owner == g)
        local = np.zeros(n, int)
        local[idx] = np.arange(idx.size)
        keep = (owner[row] == g) & (owner[col] == g)
        B = _block_csr(row, col, data, keep, local, idx.size, is_canonical)
        ref = sp.csr_array(X)[idx][:, idx].toarray()
        np.testing.assert_allclose(B.toarray(), ref, rtol=1e-15, atol=0.0)
        if canonical:
            C = B.copy()
            C.sum_duplicates()
            np.testing.assert_array_equal(C.indices, B.indices)
            np.testing.assert_array_equal(C.indptr, B.indptr)
