"""Robust stability under uncertainty (controllers.robust, rotormodel.parametric).

References are independent of the code under test: fresh finite-element
assemblies and full reductions of the perturbed rotor (controllers.examples.warning_case,
rotormodel.reduce), controllers.stability on them, python-control's interconnection
and disk_margins, and the closed form of the Wilson interval.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as la

import controllers
from controllers.examples import staggered_rotor, warning_case
from controllers.robust import Evaluator, Parameter, disk_margin, robust, wilson_interval
from rotormodel.parametric import apply_to_rotor, parametric

REDUCTION = dict(cutoff_hz=2500.0, modal_damping=1e-3)     # as warning_case reduces
STAGGER = Parameter("row1", "stagger", 0.0, 0.9)
DAMPING = Parameter("rotor", "modal_damping", 1e-4, 1e-3, "log-uniform")
SPEEDS = [0.0, 1500.0, 3000.0]


@pytest.fixture(scope="module")
def paper():
    """The paper's stagger case: parametric model over stagger x damping, and its controller."""
    pm = parametric(staggered_rotor(0.0), [STAGGER, DAMPING], reduction=REDUCTION, max_speed=3000.0)
    ctrl = warning_case(0.45, 1e-3).controller
    return pm, ctrl


def test_wilson_interval_closed_form():
    # 0 failures of n: the upper end is z^2 / (n + z^2) (Wilson 1927), z = 1.959964 at 95 %
    z = 1.959963984540054
    lo, hi = wilson_interval(0, 10, 0.95)
    assert lo == 0.0 and hi == pytest.approx(z**2 / (10 + z**2), rel=1e-12)
    # symmetric case p = 1/2: centre 1/2, half-width z sqrt(1/(4n) + z^2/(4n^2)) / (1 + z^2/n)
    lo, hi = wilson_interval(50, 100, 0.95)
    half = z * math.sqrt(0.25 / 100 + z**2 / (4 * 100**2)) / (1 + z**2 / 100)
    assert (lo, hi) == pytest.approx((0.5 - half, 0.5 + half), rel=1e-12)


def test_disk_margin_against_python_control():
    import control

    # a stable third-order loop; python-control 0.10.2's disk_margins is the reference
    L = control.tf([2.0], [1.0, 3.0, 3.0, 1.0])
    w = np.geomspace(1e-3, 1e3, 20001)
    dm, dgm, dpm = control.disk_margins(L, w, skew=0.0)
    resp = L(1j * w)
    alpha, gm, pm = disk_margin(resp)
    assert alpha == pytest.approx(dm, rel=1e-9)
    assert 20 * np.log10(gm) == pytest.approx(dgm, rel=1e-9)      # python-control: dB
    assert pm == pytest.approx(dpm, rel=1e-9)


def test_parametric_matrices_equal_fresh_assembly():
    """Every term of the affine model against the assembly of the perturbed rotor, on the same basis."""
    rotor = staggered_rotor(0.0)
    ps = [STAGGER, Parameter("row1", "E", 0.97, 1.03), Parameter("row1", "rho", 0.97, 1.03),
          Parameter("shaft", "E", 0.97, 1.03), Parameter("amb_z", "k_s", 0.8, 1.2),
          Parameter("amb_a", "k_i", 0.9, 1.1)]
    pm = parametric(rotor, ps, reduction=dict(cutoff_hz=2500.0), max_speed=3000.0)
    W = pm.base.basis
    for x in ([0.0, 1.03, 0.97, 0.97, 1.2, 0.9], [0.9, 0.97, 1.03, 1.03, 0.8, 1.1]):
        model = apply_to_rotor(rotor, ps, x).assemble()
        got = pm.matrices(x)
        for k in ("M", "K", "G", "K_w", "M_ni", "K_amb"):
            ref = W.T @ (getattr(model, k) @ W)
            # round-off of sums of sparse products: 1e-10 of the largest entry
            assert np.abs(got[k] - ref).max() <= 1e-10 * np.abs(ref).max(), k
        refB = W.T @ model.B.toarray()
        assert np.abs(got["B"] - refB).max() <= 1e-12 * np.abs(refB).max()
    assert pm.affine_residual["row1.stagger"] < 1e-12


def test_closed_loop_equals_python_control_interconnection(paper):
    pm, ctrl = paper
    ev = Evaluator(pm, ctrl, SPEEDS)
    x = np.array([0.7, 2e-4])
    A, _ = ev.closed_loop(x, 2000.0)
    ref = controllers.close_loop(pm.reduced(x).state_space(2000.0), ctrl)   # control.interconnect
    s = np.sort_complex(la.eigvals(A))
    r = np.sort_complex(la.eigvals(np.asarray(ref.A, float)))
    assert s.size == r.size
    assert np.abs(s - r).max() <= 1e-8 * np.abs(r).max()


def _full_least_damping(stagger, zeta, ctrl, speeds):
    """Brute force: full assembly and reduction of the perturbed rotor, controllers.stability."""
    import rotormodel as rm

    reduced = rm.reduce(staggered_rotor(stagger).assemble(), cutoff_hz=2500.0, modal_damping=zeta)
    return controllers.stability(reduced, ctrl, speeds, sensitivity_speeds=[]).min_damping_ratio


def _dense_least_damping(stagger, zeta, ctrl, speeds):
    """Brute force over speed too: the full reduction's closed loop on a dense speed grid."""
    import rotormodel as rm

    reduced = rm.reduce(staggered_rotor(stagger).assemble(), cutoff_hz=2500.0, modal_damping=zeta)
    rep = controllers.stability(reduced, ctrl, speeds, sensitivity_speeds=[], refine=False)
    return rep.min_damping_per_speed


def _grid_check(pm, ctrl, staggers, zetas, speeds, n_dense):
    ev = Evaluator(pm, ctrl, speeds)
    dense = np.linspace(speeds[0], speeds[-1], n_dense)
    h = dense[1] - dense[0]
    for psi in staggers:
        for z in zetas:
            d = _dense_least_damping(psi, z, ctrl, dense)
            got, at = ev.sample([psi, z])
            k = int(np.argmin(d))
            # the converged least damping is at most the dense grid's (plus the parametric
            # model's error, 1e-7 here: measured 1e-8) and within the grid's own sampling
            # error of it: the damping's change over half a step around the minimum
            slack = np.abs(np.diff(d)).max() if d.size > 1 else 0.0
            assert got <= d[k] + 1e-7, (psi, z, got, d[k])
            assert got >= d[k] - slack, (psi, z, got, d[k], slack)
            assert abs(at - dense[k]) <= 2 * h
            assert (got < 0) == (d.min() < 0)


def test_least_damping_matches_full_reductions_coarse(paper):
    pm, ctrl = paper
    _grid_check(pm, ctrl, [0.9], [1e-4], [0.0, 3000.0], 61)


@pytest.mark.slow
def test_least_damping_matches_full_reductions_dense(paper):
    pm, ctrl = paper
    _grid_check(pm, ctrl, np.linspace(0.0, 0.9, 4), np.geomspace(1e-4, 1e-3, 3), SPEEDS, 301)


def _study(pm, ctrl, n, speeds, **kw):
    return robust(None, ctrl, speeds, [STAGGER, DAMPING], reduction=REDUCTION, samples=n,
                  parametric_model=pm, margins=False, **kw)


def test_probability_and_worst_case_against_brute_force(paper):
    _brute_force(*paper, 2, 2)


@pytest.mark.slow
def test_probability_and_worst_case_against_brute_force_dense(paper):
    _brute_force(*paper, 6, 4)


def _brute_force(pm, ctrl, n_stagger, n_zeta):
    """Probability and worst case of the study against a grid of full reductions."""
    speeds = [0.0, 3000.0]
    rep = _study(pm, ctrl, 8, speeds, worst_starts=1)
    # brute force: full reductions on a grid (stagger uniform, damping log-uniform)
    staggers = np.linspace(0.0, 0.9, n_stagger)
    zetas = np.geomspace(1e-4, 1e-3, n_zeta)
    grid = np.array([[_full_least_damping(p, z, ctrl, speeds) for z in zetas] for p in staggers])
    # the worst case found is at least as bad as every grid point (within the model's error)
    assert rep.worst.damping_ratio <= grid.min() + 1e-6
    # and it is real: the full re-reduction there agrees to 1e-3 (the required accuracy)
    assert rep.worst.model_error <= 1e-3
    assert abs(_full_least_damping(rep.worst.values["row1.stagger"], rep.worst.values["rotor.modal_damping"],
                                   ctrl, [rep.worst.speed]) - rep.worst.damping_ratio) <= 1e-3
    # probability: the grid's share of unstable points (a different sample of the same box)
    # lies within the study's Wilson interval widened by the grid's own resolution
    p_grid = float(np.mean(grid < 0))
    lo, hi = rep.interval
    assert lo - 1 / grid.size <= p_grid <= hi + 1 / grid.size


@pytest.mark.slow
def test_search_beats_ten_times_the_samples(paper):
    pm, ctrl = paper
    speeds = [0.0, 1500.0, 3000.0]
    found = _study(pm, ctrl, 16, speeds, worst_starts=2)
    many = _study(pm, ctrl, 160, speeds, worst_starts=0, seed=1)
    assert found.worst.damping_ratio <= many.least_damping.min() + 1e-9


def test_search_beats_ten_times_the_samples_fast(paper):
    pm, ctrl = paper
    speeds = [0.0, 3000.0]
    found = _study(pm, ctrl, 2, speeds, worst_starts=1, check_model=False)
    many = _study(pm, ctrl, 20, speeds, worst_starts=0, seed=1)
    assert found.worst.damping_ratio <= many.least_damping.min() + 1e-9


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="low < high"):
        Parameter("row1", "E", 1.03, 0.97)
    with pytest.raises(ValueError, match="field"):
        Parameter("row1", "youngs", 0.97, 1.03)
    with pytest.raises(ValueError, match="log-uniform"):
        Parameter("rotor", "modal_damping", 0.0, 1e-3, "log-uniform")
    with pytest.raises(ValueError, match="no component 'row9'"):
        parametric(staggered_rotor(0.0), [Parameter("row9", "E", 0.97, 1.03)], reduction=REDUCTION)


def test_dask_local_cluster_equals_serial(paper):
    """A real dask.distributed LocalCluster (2 workers) gives the serial result bit for bit."""
    distributed = pytest.importorskip("dask.distributed")
    pm, ctrl = paper
    speeds = [0.0, 3000.0]
    serial = _study(pm, ctrl, 8, speeds, worst_starts=1, check_model=False, chunk=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        remote = _study(pm, ctrl, 8, speeds, worst_starts=1, check_model=False, chunk=2, client=client)
    assert np.array_equal(serial.samples, remote.samples)
    assert np.array_equal(serial.least_damping, remote.least_damping)
    assert np.array_equal(serial.worst_speed, remote.worst_speed)
    assert serial.worst.damping_ratio == remote.worst.damping_ratio
    assert serial.worst.values == remote.worst.values


@pytest.mark.parametrize("speed", [0.0, 2000.0])
def test_point_poles_equal_the_python_control_loop(paper, speed):
    """A sample's loop, formed once over speed and solved block by block (at rest with the
    blocks of its own pattern), has the poles of python-control's interconnection, and
    exactly those of the dense loop matrix split by its pattern."""
    from controllers.robust import block_eigvals

    pm, ctrl = paper
    ev = Evaluator(pm, ctrl, SPEEDS)
    x = np.array([0.3, 5e-4])
    red = pm.reduced(x)
    got = ev.point(x, speed, red).poles
    ev.point(x, 1500.0, red)                  # another speed of the same sample in between
    again = ev.point(x, speed, red).poles
    assert np.array_equal(got, again)
    A, _ = ev.closed_loop(x, speed, red)
    lam = block_eigvals(A)
    assert np.array_equal(got, lam[lam.imag >= -1e-12 * np.abs(lam)])
    # independent: python-control's interconnection of the plant at that speed, all modes
    ref = la.eigvals(np.asarray(controllers.close_loop(red.state_space(speed), ctrl).A, float))
    r = np.sort_complex(ref[ref.imag > 1e-6 * np.abs(ref)])
    g = np.sort_complex(got[got.imag > 1e-6 * np.abs(got)])
    assert g.size == r.size
    assert np.abs(g - r).max() <= 1e-8 * np.abs(r).max()


def test_delay_parameter_reproduces_the_designed_delay(paper):
    """A controller.delay parameter at the design's delay gives the loop of the design itself."""
    from controllers.examples import WARNING_PID
    from controllers.robust import _controller_of

    pm0, _ = paper
    rotor = staggered_rotor(0.0)
    delay = Parameter("controller", "delay", 1e-4, 2e-4)
    pm = parametric(rotor, [STAGGER, DAMPING, delay], reduction=REDUCTION, max_speed=3000.0)
    x = np.array([0.6, 3e-4, 1.5e-4])                 # WARNING_PID's axial loop: 150 us
    red = pm.reduced(x)
    law, delays = _controller_of(dict(WARNING_PID), red, rotor, pm.parameters, False)
    assert set(delays) == {"amb_z_i_z"}                 # only the axial loop has a delay
    ev = Evaluator(pm, law, SPEEDS, delays=delays)
    A, _ = ev.closed_loop(x, 1000.0)
    # the reference: the controller designed with its delay (controllers.design), joined by
    # python-control's interconnection
    ref = controllers.close_loop(red.state_space(1000.0), controllers.design(red, WARNING_PID, rotor=rotor))
    s = np.sort_complex(la.eigvals(A))
    r = np.sort_complex(la.eigvals(np.asarray(ref.A, float)))
    assert s.size == r.size
    assert np.abs(s - r).max() <= 1e-7 * np.abs(r).max()


def test_parametric_matrices_are_exactly_block_diagonal_over_the_families(paper):
    """The enrichment is built family by family: no reduced matrix couples the families."""
    pm, ctrl = paper
    fam = np.array(pm.base.coordinate_families)
    assert fam.size == pm.base.basis.shape[1] and set(fam) == {"lateral", "axial-torsional"}
    lat = fam == "lateral"
    # the basis vectors are zero off their family's DOFs, exactly
    dof_lat = pm.base.model.dofs.mask(family="lateral")
    assert not np.any(pm.base.basis[np.ix_(~dof_lat, lat)]) and not np.any(pm.base.basis[np.ix_(dof_lat, ~lat)])
    got = pm.matrices([0.8, 3e-4])
    for k in ("M", "C", "G", "K", "K_w", "M_ni", "K_amb", "K_c"):
        assert not np.any(got[k][np.ix_(lat, ~lat)]) and not np.any(got[k][np.ix_(~lat, lat)]), k
    # so the closed loop of the decentralized controller splits into the two families' loops
    from rotormodel.parametric import coupled_blocks

    A, _ = Evaluator(pm, ctrl, SPEEDS).closed_loop(np.array([0.8, 3e-4]), 2000.0)
    assert len(coupled_blocks(A)) >= 2


def test_damping_by_blocks_equals_one_eigen_solve_over_all(paper):
    """The material damping built family by family equals the operator of one eigen-solve."""
    pm, _ = paper
    x = np.array([0.8, 3e-4])
    got = pm.matrices(x)
    undamped = pm.matrices(np.array([0.8, 0.0]))        # same matrices, zeta = 0
    # reference: C_r = M Psi diag(2 zeta omega) Psi^T M with the free rotor's flexible modes
    # at rest of all coordinates at once (rotormodel.reduce's formula), R_r = M^-1 V^T M R V
    M, K = undamped["M"], undamped["K"]
    Ks = K - pm.base.basis.T @ (pm.base.model.K_support @ pm.base.basis) \
        if getattr(pm.base.model, "K_support", None) is not None else K
    Ks = 0.5 * (Ks + Ks.T)
    lam, Psi = la.eigh(Ks, M)
    flex = lam > 1e-9 * np.abs(lam).max()
    MP = M @ Psi[:, flex]
    Cr = (MP * (2 * 3e-4 * np.sqrt(lam[flex]))[None, :]) @ MP.T
    dC = got["C"] - undamped["C"]
    # round-off of two eigen-solves of the same pencil: 1e-9 of the operator's largest entry
    assert np.abs(dC - Cr).max() <= 1e-9 * np.abs(Cr).max()


def test_sobol_option_runs_saltellis_design(paper):
    """robust(sobol=True): the rows are Saltelli's design and the indices come from them."""
    from scipy.stats import sobol_indices

    pm, ctrl = paper
    # the grid speeds only (no refinement or converged minimum): the design is what is tested
    rep = _study(pm, ctrl, 35, [0.0, 3000.0], worst_starts=0, check_model=False, sobol=True,
                 refine=False, converge=False, curve_points=0)
    n = rep.sobol.n
    assert n == 8 and rep.samples.shape == (8 * 4, 2) and rep.n_probability == 16
    A, B = rep.samples[:n], rep.samples[n:2 * n]
    assert np.array_equal(rep.samples[2 * n:3 * n, 1], A[:, 1])       # AB_1: A with B's stagger
    assert np.array_equal(rep.samples[2 * n:3 * n, 0], B[:, 0])
    # the indices are scipy's Saltelli estimators on the least damping in that layout
    y = rep.least_damping
    ref = sobol_indices(func={"f_A": y[None, :n], "f_B": y[None, n:2 * n],
                              "f_AB": y[2 * n:].reshape(2, 1, n)}, n=n)
    assert [rep.sobol.total_order[k] for k in ("row1.stagger", "rotor.modal_damping")] == \
        pytest.approx(list(ref.total_order), rel=1e-12)
    # the probability counts A and B only
    assert rep.probability == np.mean(y[:2 * n] < 0)
    d = rep.to_dict()
    assert set(d["sobol"]["total_order"]) == {"row1.stagger", "rotor.modal_damping"}
    assert "Sobol' indices" in rep.summary()
    assert rep.deciding_parameter == max(rep.sobol.total_order, key=rep.sobol.total_order.get)
    import matplotlib

    matplotlib.use("Agg")
    axes = rep.plot()
    assert len(axes) == 4
    import matplotlib.pyplot as plt

    plt.close(axes[0].figure)
