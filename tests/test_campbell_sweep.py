"""The Campbell sweep's certified projected branches against dense solves built here."""

import numpy as np
import pytest
import scipy.linalg as la

import rotormodel as rm

STEEL = rm.Material(E=2.1e11, rho=7800.0)


def _rotor(n_el=40, *, iso=False, cross=False, free=False):
    shaft = [rm.ShaftElement(1.2 / n_el, 0.06 if i % 7 else 0.08, STEEL) for i in range(n_el)]
    discs = [rm.RigidDisc.from_geometry(n_el // 4, 0.06, 0.4, 0.05, STEEL),
             rm.RigidDisc.from_geometry(3 * n_el // 4, 0.06, 0.3, 0.08, STEEL)]
    if free:
        return rm.Rotor(shaft=shaft, discs=discs)
    kyy = 2e7 if iso else 4e7
    cyy = 2e3 if iso else 1e3
    kxy = 2e6 if cross else 0.0
    return rm.Rotor(shaft=shaft, discs=discs,
                    bearings=[rm.Bearing(1, 2e7, kyy, kzz=5e7, kxy=kxy, kyx=-kxy, cxx=2e3, cyy=cyy, czz=100),
                              rm.Bearing(n_el - 1, 3e7, 3e7, cxx=2e3, cyy=2e3)],
                    constraints=[rm.Constraint(0, ("rz",))])


def _dense_eigenvalues(model, speed):
    """All eigenvalues of the full model at ``speed``, with scipy alone.

    Companion matrix of ``mu = 1/s``: ``[[0, I], [-K^-1 M, -K^-1 D]]`` (LAPACK
    geev, balanced); its largest ``mu`` are the low modes to full relative
    accuracy (the method of ``benchmarks/bench_core.py``). ``K`` must be regular.
    """
    n = model.n_dofs
    K = model.K.toarray() + speed**2 * (model.K_w - model.M_ni).toarray()
    D = model.C.toarray() + speed * model.G.toarray()
    X = la.solve(K, np.hstack([model.M.toarray(), D]))
    T = np.block([[np.zeros((n, n)), np.eye(n)], [-X[:, :n], -X[:, n:]]])
    mu = la.eigvals(T)
    return 1.0 / mu[np.abs(mu) > 0.0]


def _worst_error(camp, model, ks):
    worst = 0.0
    for k in ks:
        ref = _dense_eigenvalues(model, float(camp.speeds[k]))
        got = camp.eigenvalues[k]
        got = got[np.isfinite(got)]
        err = [np.min(np.abs(ref - s)) / abs(s) for s in got]
        worst = max(worst, max(err))
    return worst


@pytest.mark.parametrize("case", ["anisotropic", "cross-coupled", "isotropic"])
def test_sweep_eigenvalues_equal_the_dense_solve(case):
    # Independent reference: the dense companion solve of the full model built
    # here with scipy. The sweep certifies its projected branches at an
    # estimated relative error of EIG_RTOL = 1e-9 and promises 1e-8: that is the
    # tolerance. The isotropic case has repeated eigenvalues at rest (x and y).
    model = _rotor(iso=case == "isotropic", cross=case == "cross-coupled").assemble()
    speeds = np.linspace(0.0, 4000.0, 21)
    camp = model.campbell(speeds, n_modes=8)
    assert _worst_error(camp, model, [0, 7, 20]) < 1e-8
    # at rest the branches are the 8 lowest dense modes (by frequency)
    ref = _dense_eigenvalues(model, 0.0)
    ref = ref[ref.imag >= 0]
    lowest = np.sort(ref[np.argsort(np.abs(ref))][:8].imag) / (2 * np.pi)
    np.testing.assert_allclose(np.sort(camp.frequencies_hz[0]), lowest, rtol=1e-8)
    # tracking: no branch lost. From rest to the first speed the MAC of an
    # isotropic rotor's plane mode with a circular whirl is 1/2 (|<x, x + i y>|^2
    # / (|x|^2 |x + i y|^2)); veering pairs of the anisotropic rotor go to 0.6
    assert not np.isnan(camp.frequencies_hz).any()
    assert np.min(camp.mac[1:]) > 0.4


def test_error_estimate_follows_the_true_error():
    # The certificate (rotormodel.campbell_sweep module notes) estimates the
    # relative eigenvalue error of a Ritz triple as |l^H K~^-1 r| /
    # (|s| |z^H Q_r'(s) y|). On a deliberately poor basis (no enrichment) it
    # must follow the true error against the dense solve built here: within a
    # factor 2 wherever the error is above round-off (1e-12); the derivation
    # gives a relative error of order (|s| / omega_c)^2 of the estimate.
    from rotormodel import modal
    from rotormodel.campbell_sweep import _ProjectedSweep

    model = _rotor().assemble()
    blk = modal.family_blocks(model)[0]
    sweep = _ProjectedSweep(modal.ProjectedSolver(blk, 6), 8)
    checked = 0
    for speed in (0.0, 2000.0, 4000.0):
        s, Y, rigid = sweep.candidates(speed)
        est, _ = sweep.estimate(speed, s, Y, rigid, s)
        ref = _dense_eigenvalues(model, speed)
        err = np.array([np.min(np.abs(ref - x)) / abs(x) for x in s])
        for e, t in zip(est, err):
            if t > 1e-12:
                assert 0.5 * t < e < 2.0 * t
                checked += 1
    assert checked >= 10          # the poor basis leaves errors to estimate


def test_estimate_uses_full_space_residuals():
    # The estimate's numerator c_L^H B c_R, from the per-basis matrix B, against
    # the same quantity built from the full residual vectors with scipy:
    # r = Q(s) V y, l = Q(s)^H V z, l^H (K_s + tau M)^-1 r.
    import scipy.sparse.linalg as spla

    from rotormodel import modal
    from rotormodel.campbell_sweep import _ProjectedSweep, _left_vectors

    model = _rotor(n_el=24, cross=True).assemble()
    blk = modal.family_blocks(model)[0]
    sweep = _ProjectedSweep(modal.ProjectedSolver(blk, 6), 8)
    w = 3000.0
    s, Y, rigid = sweep.candidates(w)
    est, (cert, cr, cl) = sweep.estimate(w, s, Y, rigid, s)
    r_ = sweep.solver.reduced
    Dr = r_["C"] + w * r_["G"]
    Kr = r_["K"] + w**2 * (r_["K_w"] - r_["M_ni"])
    Z = _left_vectors(r_["M"], Dr, Kr, s, Y, s)
    V = sweep.solver.V
    M, D = blk.M.toarray(), (blk.C + w * blk.G).toarray()
    K = (blk.K + w**2 * (blk.K_w - blk.M_ni)).toarray()
    Ks = 0.5 * (blk.K + blk.K.T)
    lu = spla.splu((Ks + sweep.solver.shift * blk.M).tocsc())
    for j in range(s.size):
        x, u = V @ Y[:, j], V @ Z[:, j]
        r = (s[j]**2 * M + s[j] * D + K) @ x
        l = (s[j]**2 * M + s[j] * D + K).conj().T @ u
        num = abs(np.conj(l) @ (lu.solve(r.real) + 1j * lu.solve(r.imag)))
        den = abs(s[j]) * abs(np.conj(u) @ ((2 * s[j] * M + D) @ x))
        # both are the same bilinear form; the full-space one loses the
        # round-off of r and l (differences of terms ~1e8 larger): 1e-6 relative
        # of the estimate or 1e-15 absolute
        assert est[j] == pytest.approx(num / den, rel=1e-6, abs=1e-15)


def test_free_rotor_sweep_keeps_rigid_body_branches():
    # A free-free rotor: the rigid-body modes are deflated exactly (low_modes
    # path of the projected block); the flexible branches against the dense
    # solve of a supported copy are not available (K singular), so the
    # reference is the pencil solved by QZ (scipy.linalg.eig), good to ~1e-7.
    model = _rotor(free=True).assemble()
    speeds = np.linspace(0.0, 2000.0, 9)
    camp = model.campbell(speeds, n_modes=10)
    n = model.n_dofs
    w = 2000.0
    M, D = model.M.toarray(), (model.C + w * model.G).toarray()
    K = (model.K + w**2 * (model.K_w - model.M_ni)).toarray()
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -D]])
    B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
    ref = la.eigvals(A, B)
    ref = ref[np.isfinite(ref)]
    got = camp.eigenvalues[-1]
    flex = np.isfinite(got) & (np.abs(got) > 1.0)
    assert np.count_nonzero(flex) >= 3
    for x in got[flex]:
        assert np.min(np.abs(ref - x)) / abs(x) < 1e-6
    # zero-frequency branches stay zero
    assert np.any(np.all(camp.frequencies_hz == 0.0, axis=0))


def test_unreachable_target_enriches_then_warns(monkeypatch):
    # The fast path never returns less accurate branches silently: with a
    # target no basis can reach it enlarges the basis (beyond the one the
    # default target needs) and then says what it reached.
    from rotormodel import campbell_sweep

    speeds = np.linspace(0.0, 3000.0, 4)
    model = _rotor(n_el=24).assemble()
    model.campbell(speeds, n_modes=6)
    size_default = max(v.V.shape[1] for k, v in model._cache.items() if k[0] == "projected")
    monkeypatch.setattr(campbell_sweep, "EIG_RTOL", 1e-30)
    model = _rotor(n_el=24).assemble()
    with pytest.warns(RuntimeWarning, match="estimated relative eigenvalue error"):
        model.campbell(speeds, n_modes=6)
    size = max(v.V.shape[1] for k, v in model._cache.items() if k[0] == "projected")
    assert size > size_default


def _torsion_free_rotor():
    # the rotor of benchmarks/bench_core.py free in torsion: its highest lateral
    # branch (a forward whirl, 426 to 779 Hz over the sweep) passes a backward
    # mode of its block near 1000 rad/s, so the candidate it is assigned to
    # changes in mid-sweep
    steel = rm.Material(E=211e9, rho=7810.0, nu=0.3)
    n = 30
    shaft = [rm.ShaftElement(1.0 / n, 0.06 if i < n // 2 else 0.05, steel) for i in range(n)]
    discs = [rm.RigidDisc.from_geometry(n // 3, 0.06, 0.35, 0.04, steel),
             rm.RigidDisc.from_geometry(2 * n // 3, 0.05, 0.25, 0.05, steel)]
    bearings = [rm.Bearing(0, 5e7, 7e7, kzz=1e8, cxx=500.0, cyy=500.0, czz=200.0),
                rm.Bearing(n, 5e7, 7e7, cxx=500.0, cyy=500.0)]
    return rm.Rotor(shaft=shaft, discs=discs, bearings=bearings)


def test_branch_passing_a_mode_of_its_block_stays_certified(monkeypatch):
    # Independent reference: the dense companion solve of the full model built
    # here. The model has a rigid-body torsion (K singular), so the reference
    # is shifted: with s = p + sigma (sigma = -1 rad/s, real, below every mode)
    # the matrix K + sigma D + sigma^2 M is regular and the largest 1/p of its
    # companion matrix are the low modes. The windows estimate the candidates
    # the previous speed assigned; where the forward branch passes the backward
    # mode the assignment changes, and the candidate it now has is estimated
    # for the rest of its window (counted here: a window completed from a
    # speed after its first, or a speed estimated on its own): every branch
    # must still be within the promised 1e-8 of the dense solve after the pass.
    from rotormodel import campbell_sweep

    passed = []
    estimate = campbell_sweep._ProjectedSweep.estimate
    estimates = campbell_sweep._ProjectedSweep._estimates

    def counted(self, speed, *args):
        passed.append(speed)
        return estimate(self, speed, *args)

    def completed(self, win, i0, cols):
        if i0 > 0:
            passed.append(float(win["ws"][i0]))
        return estimates(self, win, i0, cols)

    monkeypatch.setattr(campbell_sweep._ProjectedSweep, "estimate", counted)
    monkeypatch.setattr(campbell_sweep._ProjectedSweep, "_estimates", completed)
    model = _torsion_free_rotor().assemble()
    speeds = np.linspace(0.0, 3000.0, 51)
    camp = model.campbell(speeds, n_modes=9)
    top = camp.frequencies_hz[:, np.nanargmax(camp.frequencies_hz[-1])]
    assert top[0] == pytest.approx(426.4, abs=0.5) and top[-1] == pytest.approx(778.7, abs=0.5)
    assert any(0.0 < w < 3000.0 for w in passed)        # the pass was estimated
    n = model.n_dofs
    for k in (20, 35, 50):
        w = float(speeds[k])
        K = (model.K + w**2 * (model.K_w - model.M_ni)).toarray()
        D = (model.C + w * model.G).toarray()
        M = model.M.toarray()
        sigma = -1.0
        Ks = K + sigma * D + sigma**2 * M
        Ds = D + 2 * sigma * M
        X = la.solve(Ks, np.hstack([M, Ds]))
        T = np.block([[np.zeros((n, n)), np.eye(n)], [-X[:, :n], -X[:, n:]]])
        mu = la.eigvals(T)
        ref = 1.0 / mu[np.abs(mu) > 0.0] + sigma
        got = camp.eigenvalues[k][np.abs(camp.eigenvalues[k]) > 1.0]
        assert got.size == 8
        for x in got:
            assert np.min(np.abs(ref - x)) / abs(x) < 1e-8


def test_certificate_of_a_grown_basis_keeps_its_old_responses():
    # The certificate of an enlarged basis keeps the responses K~^-1 P of the
    # previous basis's columns and solves only the new ones; the transposed
    # products of a symmetric (skew) matrix are its own (negated). Independent
    # reference: the products and responses built here from the full matrices
    # with scipy (X V, X^T V and a fresh splu of K_s + tau M). The rotor has
    # cross-coupled bearings, so K is not symmetric and takes the general path.
    # The reduced mass is taken as exactly I: V must be M-orthonormal to 1e-12.
    import scipy.sparse.linalg as spla

    from rotormodel import modal
    from rotormodel.sweep_blocks import _Certificate, _ProjectedSweep

    model = _rotor(n_el=24, cross=True).assemble()
    blk = modal.family_blocks(model)[0]
    sweep = _ProjectedSweep(modal.ProjectedSolver(blk, 6), 8)
    sv = sweep.solver
    w = 3000.0
    s, Y, rigid = sweep.candidates(w)
    est, work = sweep.estimate(w, s, Y, rigid, s)
    old = sweep._cert
    assert sweep.enrich(work, np.ones(s.size, bool)) > 0
    grown = _Certificate(sv, old)
    V = sv.V
    m = V.shape[1]
    assert grown.size == m > old.size
    assert sv.unit_mass and np.array_equal(sv.reduced["M"], np.eye(m))
    assert np.abs(V.T @ (blk.M @ V) - np.eye(m)).max() < 1e-12
    lu = spla.splu((0.5 * (blk.K + blk.K.T) + sv.shift * blk.M).tocsc())
    mats = {"M": blk.M, "C": blk.C, "G": blk.G, "K": blk.K, "K_c": blk.K_c, "K_q": blk.K_w - blk.M_ni}
    assert set(grown.names) >= {"M", "C", "G", "K"}
    for i, k in enumerate(grown.names):
        cols = slice(i * m, (i + 1) * m)
        P = mats[k] @ V
        PL = mats[k].T @ V
        ref, ref_l = lu.solve(P), lu.solve(PL)
        scale = np.abs(ref).max()
        assert np.abs(grown.inv_P[:, cols] - ref).max() <= 1e-10 * scale, k
        assert np.abs(grown.inv_PL()[:, cols] - ref_l).max() <= 1e-10 * np.abs(ref_l).max(), k
        assert np.abs(grown._PL[:, cols] - PL).max() <= 1e-12 * np.abs(PL).max(), k
    fresh = _Certificate(sv)
    np.testing.assert_allclose(grown.B, fresh.B, rtol=0, atol=1e-12 * np.abs(fresh.B).max())


def test_sweeps_in_threads_and_in_sequence_agree_to_the_bit():
    # The windows' stacks live in per-thread buffers kept between sweeps: a
    # second sweep in the same thread and two sweeps in two threads at once must
    # give exactly the first sweep's numbers (no state carried between them).
    import threading

    speeds = np.linspace(0.0, 3000.0, 31)

    def sweep(out, i, factory):
        out[i] = factory().assemble().campbell(speeds, n_modes=9, progress=False).eigenvalues

    first = {}
    sweep(first, 0, _torsion_free_rotor)
    sweep(first, 1, _rotor)
    again = {}
    sweep(again, 0, _torsion_free_rotor)
    threads = [threading.Thread(target=sweep, args=(again, 1 + i, f))
               for i, f in enumerate((_torsion_free_rotor, _rotor))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    np.testing.assert_array_equal(again[0], first[0])
    np.testing.assert_array_equal(again[1], first[0])
    np.testing.assert_array_equal(again[2], first[1])


def test_window_forecast_discards_fewer_speeds_and_changes_no_verdict(monkeypatch):
    # A window ends where the last two accepted estimates forecast the basis to
    # fail (`_ProjectedSweep._room`). Counted here: the speeds the windows
    # solve, with the forecast and with it switched off (every window its full
    # width), on the torsion-free benchmark rotor. Measured when written: 53
    # against 60 for the 50 speeds after rest. Both sweeps are certified
    # (EIG_RTOL = 1e-9 each) and promise 1e-8 against the dense solve
    # (`test_branch_passing_a_mode_of_its_block_stays_certified` checks that
    # for this rotor): they must agree to 2e-8 relative, branch for branch.
    from rotormodel import sweep_blocks

    speeds = np.linspace(0.0, 3000.0, 51)
    batch = sweep_blocks._ProjectedSweep._batch
    solved = []

    def counted(self, k0, sp, width):
        solved.append(min(width, sp.size - k0))
        return batch(self, k0, sp, width)

    monkeypatch.setattr(sweep_blocks._ProjectedSweep, "_batch", counted)
    with_forecast = _torsion_free_rotor().assemble().campbell(speeds, n_modes=9, progress=False)
    n_forecast, solved[:] = sum(solved), []
    monkeypatch.setattr(sweep_blocks._ProjectedSweep, "_room", lambda self, k: sweep_blocks.WINDOW)
    without = _torsion_free_rotor().assemble().campbell(speeds, n_modes=9, progress=False)
    n_full = sum(solved)
    assert speeds.size - 1 <= n_forecast < n_full
    a, b = with_forecast.eigenvalues, without.eigenvalues
    assert np.array_equal(np.isnan(a), np.isnan(b))
    ok = np.isfinite(a) & (np.abs(b) > 0)
    assert np.all(np.abs(a[ok] - b[ok]) <= 2e-8 * np.abs(b[ok]))
    np.testing.assert_array_equal(with_forecast.family, without.family)
