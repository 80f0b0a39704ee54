"""The Campbell sweep, family block by family block, with certified projected branches.

Branches never leave their family block (no matrix couples the families), so
each block is swept on its own: at the first speed the ``n_modes`` lowest
modes over all blocks become the branches, and each block then tracks its own
branches among its own candidates (modal assurance criterion, MAC).

A block above ``SWEEP_DENSE_LIMIT`` DOFs is swept on a Ritz basis ``V``
(:class:`rotormodel.modal.ProjectedSolver`: lowest undamped modes and the
Krylov vectors that spin, damping and speed-dependent stiffness excite). Its
matrices are affine in the speed, and so are their projections: a speed costs
the reduced matrices ``V^T M V``, ``V^T (C + w G) V``, ``V^T (K + w K_c +
w^2 (K_w - M_ni)) V`` (sums of small dense matrices, no sparse matrix is
rebuilt) and one dense eigen-solve of ``2 m`` states. ``V`` is M-orthonormal,
so the MAC of two modes is the one of their reduced coordinates (``M = I``
there) and tracking costs nothing of the model's size.

Accuracy certificate
--------------------
Only the tracked branches are certified, by an estimate of their eigenvalue
error rather than by their residual. For ``Q(s) = s^2 M + s D + K`` a Ritz
triple ``(s~, x~ = V y, u~ = V z)`` (right and left reduced eigenvectors, so
that ``V^T r = V^T l = 0`` for the residuals ``r = Q(s~) x~`` and
``l = Q(s~)^H u~``) and the exact eigentriple ``(s, x, u)`` nearest to it::

    u^H r = u^H (Q(s~) - Q(s)) x~ = (s~ - s) u^H Q'(s~) x~ + O((s~ - s)^2)

and, writing ``u = u~ + e`` (``u~^H r = 0``: the Galerkin condition),
``s~ - s ~ e^H r / (u~^H Q'(s~) x~)``. The error ``e`` of the left vector
solves ``Q(s)^H e = -l`` on the complement of the basis; that complement is
made of motions far stiffer than the tracked modes (the basis holds every
mode below them), where ``Q(s) = K (I + s K^-1 D + s^2 K^-1 M)`` is ``K`` up
to ``(|s| / omega_c)^2``. Hence the estimate of the relative error::

    est = |l^H K~^-1 r| / (|s~| |z^H (2 s~ M_r + D_r) y|),     K~ = K_s + tau M

(``K~`` the factorized stiffness of the solver, its rigid-body part deflated;
``D_r``, ``M_r`` reduced). It is second order in the residuals (a product of
the right and the left one, each weighted by ``K~^-1/2``), and it is an
estimate, not a bound: its own error is of relative order
``(|s| / omega_c)^2``. Against the dense solve of the benchmark rotor
(``benchmarks/bench_core.py``) it equals the true error to about 1 %
(``tests/test_campbell_sweep.py`` checks it, and that the accepted
eigenvalues are within ``10 EIG_RTOL``). A branch whose estimate is above
``EIG_RTOL`` enlarges the basis with its corrections ``K~^-1 r`` and
``K~^-1 l`` and the speed is solved again; the estimate is never relaxed.

The residual itself is no good certificate here: the normwise residual of a
Ritz pair of a low mode can be 1e-7 while its eigenvalue is right to 1e-14,
or 1e-8 while it is 1e-8 off (its weighting does not follow the
``K^-1/2``-weighted errors that decide the eigenvalue).

Where the block has a plane parity (:mod:`rotormodel.parity`: every
matrix satisfies ``X^T = S X S``, the x-z plane against the y-z plane) the
basis keeps each vector in one plane, the reduced matrices keep the rule,
and the reduced left vector is ``z = S_r conj(y)`` with no solve; the left
correction is then ``S conj`` of the right one, which the basis already
takes in split by plane.

Every per-basis quantity is a dense matrix of the basis size: the products
``P = [M V, C V, G V, K V, K_c V, K_q V]`` (``K_q = K_w - M_ni``), their
transposed counterparts ``P_L`` and ``B = P_L^T K~^-1 P``, so that
``l^H K~^-1 r = c_L^H B c_R`` with ``c`` the stacks of speed and eigenvalue
multiples of ``y`` and ``z``: nothing of the model's size per speed.
"""

from __future__ import annotations

import warnings
from typing import TYPE_CHECKING, Callable, Iterable

import numpy as np

from .dofs import LATERAL
from .modal import (
    DENSE_LIMIT,
    SWEEP_DENSE_LIMIT,
    ProjectedSolver,
    _merge_order,
    _modal_figures,
    _refuse_absurd,
    _whirl,
    family_blocks,
)
from .reduced_eigen import (  # noqa: F401  (the sweep's pieces, importable from here as before)
    CLUSTER_RTOL,
    _left_vectors,
    _null_vectors,
    _qr_stack,
    _qr_stacks,
    _select,
    _select_rows,
    reduced_low_modes,
)
from .sweep_blocks import (  # noqa: F401
    FIRST_WINDOW,
    SWEEP_ENRICH_RTOL,
    WINDOW,
    _Certificate,
    _dense_candidates,
    _DenseSweep,
    _independent_parts,
    _ProjectedSweep,
)

if TYPE_CHECKING:  # annotations only
    from .model import Model

LOST_MAC = 0.2
"""Below this modal assurance criterion a branch is considered lost (NaN)."""

EIG_RTOL = 1e-9
"""Largest accepted estimated relative eigenvalue error of a tracked projected
branch (the estimate of the module notes; a factor 10 below the 1e-8 the
sweep promises, for the estimate's own error)."""

MAX_ENRICH = 6
"""Basis enlargements per speed before a branch is reported with a warning."""


def _sweeper(model, b: int, blk, n_modes: int, n_comp: int, method: str):
    k = min(n_comp, blk.n_dofs)
    # a block without speed terms is solved once: densely up to the size where
    # the dense solve of a single speed is cheaper than building a basis
    limit = DENSE_LIMIT if blk.speed_independent else SWEEP_DENSE_LIMIT
    dense = method == "dense" or (method == "auto" and blk.n_dofs <= limit) or blk.n_dofs < 4
    if dense:
        return _DenseSweep(blk, k, fixed=blk.speed_independent)
    # the basis: the lowest 1.5 n_modes undamped modes and the Krylov vectors of
    # the lowest n_modes; the certificate enlarges it where a branch needs more
    key = ("projected", b, n_modes)
    if key not in model._cache:
        model._cache[key] = ProjectedSolver(blk, n_modes)
    solver = model._cache[key]
    return _ProjectedSweep(solver, k, fixed=blk.speed_independent, rtol=EIG_RTOL, slot=b)


def sweep_by_blocks(model: Model, speeds: np.ndarray, n_modes: int, n_comp: int, method: str,
                    it: Iterable[int], match: Callable, align: Callable, mac_of: Callable) -> tuple | None:
    """Frequencies, damping, eigenvalues, MAC and whirl of ``n_modes`` tracked branches.

    Returns ``None`` when the model is one coupled block (the caller's general
    path labels its modes by kinetic energy). ``it`` iterates the speed
    indices (a progress bar), ``match`` is the assignment, ``align`` rotates
    degenerate clusters, ``mac_of`` the MAC matrix.

    Parameters
    ----------
    model : Model
        The assembled model.
    speeds : numpy.ndarray
        Spin speeds [rad/s], ascending.
    n_modes : int
        Number of branches tracked.
    n_comp : int
        Number of candidate modes solved per block and speed (a margin above
        ``n_modes`` so branches crossing in from above are seen).
    method : {"auto", "dense", "projected"}
        Solver per block, as for :func:`rotormodel.modal.solve_modes`.
    it : iterable of int
        The speed indices, in order (possibly a progress bar).
    match : callable
        Assignment of branches to candidates from a score matrix:
        ``match(score) -> (rows, cols)``.
    align : callable
        Rotation of degenerate clusters onto the previous speed's shapes:
        ``align(prev, s, Phi, M) -> Phi``.
    mac_of : callable
        The MAC matrix of two sets of shapes: ``mac_of(A, B, M)``.

    Returns
    -------
    tuple or None
        ``(S, F, Z, mac, whirl_per_speed, family)``: eigenvalues [rad/s],
        frequencies [Hz] and damping ratios, each ``(n_speeds, n_branches)``,
        the MAC of each branch with its previous speed, the whirl per speed
        and the family per branch; ``None`` for a single coupled block.

    Raises
    ------
    ValueError
        If the eigen-solvers return non-finite modes on the model, or break
        down on absurd data (the message names the most extreme parameter).
    """
    blocks = family_blocks(model)
    if any(blk.family is None for blk in blocks):
        return None
    n_s = speeds.size
    with _refuse_absurd(model):
        sweeps = [_sweeper(model, b, blk, n_modes, n_comp, method) for b, blk in enumerate(blocks)]
        first = [sw.candidates(float(speeds[0])) for sw in sweeps]
    s_all = np.concatenate([f[0] for f in first])
    rigid_all = np.concatenate([f[2] for f in first])
    owner = np.concatenate([np.full(f[0].size, b) for b, f in enumerate(first)])
    local = np.concatenate([np.arange(f[0].size) for f in first])
    order = _merge_order(s_all, rigid_all, n_modes)
    n_b = order.size
    S = np.full((n_s, n_b), np.nan, complex)
    rigid_out = np.zeros((n_s, n_b), bool)
    mac = np.ones((n_s, n_b))
    shapes = {}          # block -> list over speeds of the assigned coordinates
    rows_of = {b: order[owner[order] == b] for b in range(len(blocks))}
    branch_pos = {b: np.flatnonzero(owner[order] == b) for b in range(len(blocks))}
    worst = 0.0
    prev = {}
    assign_of = {}
    last = {}
    for k in it:
        speed = float(speeds[k])
        if k == 1:       # the branches are chosen: each block needs candidates for its own
            for b, sw in enumerate(sweeps):
                if isinstance(sw, _ProjectedSweep):
                    sw.track(branch_pos[b].size)
        for b, sw in enumerate(sweeps):
            pos = branch_pos[b]
            if pos.size == 0 or (k and sw.fixed):     # a fixed block's rows are copied after the loop
                continue
            for attempt in range(MAX_ENRICH + 1):
                # the sweepers check their candidates for finite values where they solve them
                if k and isinstance(sw, _ProjectedSweep) and sw.ready(k):
                    s, Y, rigid = sw.candidates_at(k, speeds)      # solved with its window
                else:
                    with _refuse_absurd(model):
                        if k == 0 and attempt == 0:
                            s, Y, rigid = first[b]
                        elif k and isinstance(sw, _ProjectedSweep):
                            s, Y, rigid = sw.candidates_at(k, speeds)
                        else:
                            s, Y, rigid = sw.candidates(speed)
                if k == 0:
                    assign = local[rows_of[b]]
                    mk = np.ones(pos.size)
                else:
                    P = sw.pad(prev[b])
                    Yal = align(P, s, Y, sw.metric)
                    Mac = mac_of(P, Yal, sw.metric)
                    r_, c_ = match(Mac)
                    assign = np.zeros(pos.size, int)
                    mk = np.zeros(pos.size)
                    assign[r_] = c_
                    mk[r_] = Mac[r_, c_]
                    Y = Yal
                if not isinstance(sw, _ProjectedSweep):
                    break
                if k:
                    est, work = sw.estimate_at(k, speeds, s, Y, rigid, assign)
                else:
                    est, work = sw.estimate(speed, s[assign], Y[:, assign], rigid[assign], s)
                est = np.where(mk < LOST_MAC, 0.0, est)       # lost branches are not reported
                bad = est > EIG_RTOL
                if not np.any(bad) or attempt == MAX_ENRICH:
                    worst = max(worst, float(est.max(initial=0.0)))
                    if k:
                        sw.note(k, float(est.max(initial=0.0)))
                    break
                if work is None:          # estimated in the batch: the corrections from its vectors
                    work = sw.work_at(k, speed, assign)
                with _refuse_absurd(model):
                    if sw.enrich(work, bad) == 0:
                        worst = max(worst, float(est.max(initial=0.0)))
                        break
            lost = mk < LOST_MAC
            mac[k, pos] = mk
            S[k, pos] = np.where(lost, np.nan, s[assign])
            rigid_out[k, pos] = rigid[assign]
            assign_of[b] = assign
            if isinstance(sw, _ProjectedSweep):
                sw.hint = assign[~lost]
            last[b] = (s, Y, rigid)
            new = Y[:, assign]
            if k == 0:
                prev[b] = new
            else:
                prev[b] = np.where(lost[None, :], sw.pad(prev[b]), new)
            shapes.setdefault(b, []).append(new)
    for b, sw in enumerate(sweeps):
        pos = branch_pos[b]
        if pos.size and sw.fixed:   # the same modes at every speed: the branches stay where they are
            S[1:, pos] = S[0, pos]
            rigid_out[1:, pos] = rigid_out[0, pos]
            shapes[b] = shapes[b] * n_s
    if worst > EIG_RTOL:
        warnings.warn(f"campbell over {speeds[0]:g}..{speeds[-1]:g} rad/s: the projected branches reached "
                      f"an estimated relative eigenvalue error of {worst:.1e} (target {EIG_RTOL:g}) "
                      "after enriching their basis (method='dense' solves exactly on small models)",
                      RuntimeWarning, stacklevel=4)
    # whirl of every assigned mode, all speeds at once
    whirl = np.empty((n_s, n_b), object)
    for b, sw in enumerate(sweeps):
        pos = branch_pos[b]
        blk = blocks[b]
        if pos.size == 0 or blk.family != LATERAL:
            whirl[:, pos] = None          # only lateral modes whirl
            continue
        Ys = np.concatenate([sw.pad(y) for y in shapes[b]], axis=1)
        rows = np.arange(blk.n_dofs)
        Phi = sw.shapes_rows(rows, Ys)
        s_flat = np.where(rigid_out[:, pos], 0.0, np.nan_to_num(S[:, pos])).ravel()
        fam = (blk.family,) * s_flat.size
        # one call for every speed: the speed only decides that nothing whirls at rest
        w = np.empty(s_flat.size, object)
        w[:] = _whirl(Phi, s_flat, fam, blk.dofs, 1.0, rigid_out[:, pos].ravel())
        w = w.reshape(n_s, pos.size)
        w[speeds == 0.0] = None
        whirl[:, pos] = w
    S = np.where(rigid_out, 0.0, S)
    s_fig, F, Z, _ = _modal_figures(np.nan_to_num(S), rigid_out)
    lost = np.isnan(S)
    S = np.where(lost, np.nan, s_fig)
    F = np.where(lost, np.nan, F)
    Z = np.where(lost, np.nan, Z)
    family = tuple(blocks[int(owner[o])].family for o in order)
    return S, F, Z, mac, tuple(tuple(w) for w in whirl), family
