"""Bases of the reduction methods: modes, static and spin corrections, condensation.

The pieces :mod:`rotormodel.reduction` assembles per method: undamped modes
family block by family block (every mode on one DOF family), the
free-interface basis with its static and first-order spin corrections
(``"modal"``), the Craig-Bampton basis (``"craig-bampton"``) and Guyan's static
condensation (``"guyan"``). Each basis function returns the basis ``V``, a
name per column and the :class:`~rotormodel.reduced_model.ReductionRecord`
fields it sets.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .dofs import LATERAL
from .modal import family_blocks, stiffness_null_space, undamped_modes


def _io_dofs(model) -> np.ndarray:
    """The DOFs that carry an input or an output."""
    rows = set(sp.find(model.B)[0].tolist()) | set(sp.find(model.C_out)[1].tolist())
    return np.array(sorted(rows), dtype=int)





def _shift(K, M) -> float:
    d, m = K.diagonal(), M.diagonal()
    nz = d != 0
    return 1e-8 * float(np.median(np.abs(d[nz]) / m[nz])) if np.any(nz) else 1.0


def _family_masks(model) -> list[np.ndarray]:
    """DOF masks of the model's family blocks (one mask if its matrices couple the families)."""
    out = []
    for blk in family_blocks(model):
        m = np.zeros(model.n_dofs, bool)
        m[blk.index] = True
        out.append(m)
    return out


def _modes_below(K, M, cutoff_hz: float, shift: float, max_modes: int, masks=None):
    """Undamped modes of (K, M) below ``cutoff_hz``, family block by family block.

    Each block (``masks``, boolean over the rows of ``K``; the whole matrix by
    default) is solved on its own, so that every mode belongs to one family
    even inside degenerate clusters of the two; rigid-body modes (the null
    space of the block's stiffness) come out with eigenvalue exactly 0.
    ``shift`` is unused (the shifts are chosen from the stiffness).
    """
    n = K.shape[0]
    K, M = sp.csr_array(K), sp.csr_array(M)
    masks = [np.ones(n, bool)] if masks is None else masks
    lams, Phis = [], []
    for m in masks:
        idx = np.flatnonzero(m)
        if idx.size == 0:
            continue
        lam, Ph = _modes_below_block(K[idx][:, idx], M[idx][:, idx], cutoff_hz, max_modes)
        full = np.zeros((n, Ph.shape[1]))
        full[idx] = Ph
        lams.append(lam)
        Phis.append(full)
    lam = np.concatenate(lams) if lams else np.zeros(0)
    Phi = np.concatenate(Phis, axis=1) if Phis else np.zeros((n, 0))
    o = np.argsort(lam, kind="stable")
    return lam[o], Phi[:, o]


_DENSE_BLOCK = 60
"""Blocks up to this size are solved densely."""


def _modes_below_block(K, M, cutoff_hz: float, max_modes: int):
    n = K.shape[0]
    N = stiffness_null_space(K)
    if n <= _DENSE_BLOCK:
        lam, Phi = _undamped_dense(K.toarray(), M.toarray(), N)
        top_hz, k = np.inf, n
    else:
        k = min(n - 2, 24)
        while True:
            lam, Phi, _ = undamped_modes(K, M, k, N)
            top_hz = np.sqrt(max(lam[-1], 0.0)) / (2 * np.pi)
            if top_hz > cutoff_hz or k >= min(n - 2, max_modes):
                break
            k = min(n - 2, 2 * k)
    keep = np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi) <= cutoff_hz
    if top_hz <= cutoff_hz and k < n - 2:
        warnings.warn(f"reduce: stopped at {k} modes below {cutoff_hz} Hz (max_modes)", RuntimeWarning)
    return lam[keep], Phi[:, keep]


def _undamped_dense(K: np.ndarray, M: np.ndarray, N: np.ndarray):
    """All modes of a small block, the rigid-body ones (null space ``N``) exact."""
    K = 0.5 * (K + K.T)
    r = N.shape[1]
    if r:
        G = N.T @ M @ N
        w, U = la.eigh(0.5 * (G + G.T))
        N = N @ (U / np.sqrt(w))
        Q = la.null_space(N.T @ M)
        lam, Y = la.eigh(Q.T @ K @ Q, Q.T @ M @ Q)
        return np.concatenate([np.zeros(r), lam]), np.concatenate([N, Q @ Y], axis=1)
    return la.eigh(K, M)


SPEED_CORRECTION_RTOL = 1e-3
"""Without ``max_speed``: spin-correction directions whose part outside the basis
is below this share of the largest are dropped."""

SHAPE_CHANGE_TOL = 2e-3
"""With ``max_speed``: spin-correction directions that change the basis by less
than this (M-norm of the first-order shape change of a unit mode at the top
speed) are dropped. Measured on the 1,370-DOF benchmark rotor: 282 states,
eigenvalue error 2e-4 over 0-3000 rad/s."""


AXIAL_KINDS = ("z", "w0", "beta_v0")
"""``DofMap.kinds`` of the axial DOFs among the axial-torsional ones: the shaft
nodes' ``z`` and the zero-ND out-of-plane coefficients of blade rows and
discs (``w0`` and its slope ``beta_v0``); the rest of that family is
torsional or in-plane (``rz``, ``v0``, ``beta_w0``, a disc's ``u0``)."""


def _motion_groups(dofs) -> list[np.ndarray]:
    """Masks of the lateral, the axial and the torsional DOFs."""
    lat = dofs.mask(family=LATERAL)
    axial = dofs.mask(kinds=AXIAL_KINDS) & ~lat
    return [lat, axial, ~lat & ~axial]


def _compress(W: np.ndarray, M, V: np.ndarray, rtol: float, normalize: bool = True) -> np.ndarray:
    """M-orthonormal directions of ``W`` outside span(V), keeping the significant ones.

    With ``normalize`` each column of ``W`` is scaled to unit M-norm and
    directions with singular values below ``rtol`` times the largest are
    dropped; without, the columns keep their (physical) size and singular
    values below ``rtol`` itself are dropped. The part of ``W`` in span(V) is
    removed first, and the SVD is in the M inner product.
    """
    if normalize:
        W = W / np.sqrt(np.maximum(np.einsum("ij,ij->j", W, M @ W), 1e-300))
    for _ in range(2):
        W = W - V @ (V.T @ (M @ W))
    Gm = W.T @ (M @ W)
    lam, Q = la.eigh(0.5 * (Gm + Gm.T))
    sv = np.sqrt(np.maximum(lam, 0.0))
    limit = rtol * max(sv.max(initial=0.0), 1e-300) if normalize else rtol
    keep = sv > max(limit, 1e-12 * max(sv.max(initial=0.0), 1e-300))
    return W @ (Q[:, keep] / sv[keep])


def _first_mode_hz(K, M, shift) -> float:
    """Lowest undamped frequency of (K, M) [Hz]; 0 for a rotor with rigid-body modes.

    Rigid-body modes are the null space of the stiffness (no frequency
    threshold); otherwise shift-invert about zero finds the lowest mode
    whatever the spread of the spectrum above it.
    """
    if stiffness_null_space(K).shape[1]:
        return 0.0
    n = K.shape[0]
    if n <= _DENSE_BLOCK:
        lam = la.eigh(0.5 * (K + K.T).toarray() if sp.issparse(K) else K,
                      M.toarray() if sp.issparse(M) else M, eigvals_only=True)
    else:
        lam, _, _ = undamped_modes(K, M, 1, np.zeros((n, 0)))
    return float(np.sqrt(max(lam[0], 0.0)) / (2 * np.pi))


def _m_orthonormalize(V: np.ndarray, M, against: np.ndarray | None = None, tol: float = 1e-10):
    V = np.asarray(V, float)
    if against is not None and against.size:
        for _ in range(2):
            V = V - against @ (against.T @ (M @ V))
    Gm = V.T @ (M @ V)
    lam, Q = la.eigh(0.5 * (Gm + Gm.T))
    keep = lam > tol * max(lam.max(initial=0.0), 1e-300)
    return V @ (Q[:, keep] / np.sqrt(lam[keep])), keep


def _split_rigid(model, Phi, lam, shift, remove: bool):
    """Separate the rigid-body subspace into what the plant can and cannot reach.

    Returns the basis with the rigid-body columns replaced by an M-orthonormal
    basis of their controllable-or-observable part, the eigenvalues to match,
    and the removed (uncontrollable and unobservable) directions, M-orthonormal.
    """
    rigid = np.flatnonzero(lam == 0.0)          # exact: the stiffness's null space
    none = np.zeros((Phi.shape[0], 0))
    if not remove or rigid.size == 0:
        return Phi, lam, none
    bn = max(float(abs(model.B).max()) if model.B.nnz else 0.0, 1e-300)
    keep_parts, removed = [], []
    # family by family, so that no kept or removed direction mixes the families
    for mask in _family_masks(model):
        cols = rigid[np.abs(Phi[~mask][:, rigid]).max(axis=0, initial=0.0) == 0.0] if (~mask).any() \
            else rigid
        if cols.size == 0:
            continue
        R = Phi[:, cols]
        A = np.vstack([(model.B.T @ R) / bn, model.C_out @ R])
        null = la.null_space(A, rcond=1e-9) if A.size else np.eye(cols.size)
        reach = la.null_space(null.T) if 0 < null.shape[1] < cols.size else (
            np.eye(cols.size) if null.shape[1] == 0 else np.zeros((cols.size, 0)))
        keep_parts.append(R @ reach)
        removed.append(R @ null)
    if not any(r.shape[1] for r in removed):
        return Phi, lam, none
    R_keep = np.concatenate(keep_parts, axis=1)
    flex = np.setdiff1d(np.arange(lam.size), rigid)
    Phi2 = np.concatenate([R_keep, Phi[:, flex]], axis=1)
    lam2 = np.concatenate([np.zeros(R_keep.shape[1]), lam[flex]])
    return Phi2, lam2, np.concatenate(removed, axis=1)


def _describe_mode(j, lam):
    return f"mode{j} ({np.sqrt(max(lam, 0.0)) / (2 * np.pi):.1f} Hz)"


def _modal_basis(model, Ks, M, shift, cutoff_hz, max_modes, rigid_torsion, kept, factor=1.0,
                 speed_correction=True, max_speed=None):
    masks = _family_masks(model)
    lam, Phi = _modes_below(Ks, M, factor * cutoff_hz, shift, max_modes, masks)
    Phi, lam, removed = _split_rigid(model, Phi, lam, shift, rigid_torsion == "remove")
    keep = list(range(lam.size))
    kept["removed"] = [f"rigid-body motion {j} (uncontrollable and unobservable, e.g. free torsion)"
                       for j in range(removed.shape[1])]
    kept["modes_hz"] = np.sqrt(np.maximum(lam[keep], 0.0)) / (2 * np.pi)
    lu = spla.splu((Ks + shift * M).tocsc())
    W = lu.solve(model.B.toarray()) if model.B.shape[1] else np.zeros((M.shape[0], 0))
    # static vectors: one per independent input direction, family by family (the
    # stiffness is block-diagonal, so K^-1 b splits exactly into its families' parts)
    parts, part_names = [], []
    for mask in masks:
        Wf = np.where(mask[:, None], W, 0.0)
        used = np.abs(Wf).max(axis=0, initial=0.0) > 0
        if not used.any():
            continue
        Wsf, _ = _m_orthonormalize(Wf[:, used], M, against=Phi)
        in_f = [model.input_names[k] for k in np.flatnonzero(used)]
        part_names += ([f"static {n}" for n in in_f] if Wsf.shape[1] == len(in_f)
                       else [f"correction {k}" for k in range(len(part_names), len(part_names) + Wsf.shape[1])])
        parts.append(Wsf)
    Ws = np.concatenate(parts, axis=1) if parts else np.zeros((M.shape[0], 0))
    names = [_describe_mode(j, lam[j]) for j in keep] + part_names
    kept["static_corrections"] = Ws.shape[1]
    V = np.concatenate([Phi[:, keep], Ws], axis=1)
    if speed_correction:
        # first-order corrections of the basis for spin: the shape change from
        # centrifugal stiffening / spin softening and from gyroscopic coupling
        # only for the modes in the band of interest (and the static vectors):
        # the modes kept above the cutoff serve the response near it, their
        # own spin sensitivity matters little there
        in_band = np.concatenate([kept["modes_hz"] <= cutoff_hz, np.ones(Ws.shape[1], bool)])
        Vb = V[:, in_band]
        extra = []
        if max_speed is None:
            # no speed range known: every direction counts alike (unit columns)
            for X in (model.K_w - model.M_ni, model.G):
                if X.nnz and abs(X).max() > 0:
                    extra.append(lu.solve(np.asarray(X @ Vb)))
            normalize = True
        else:
            # weighted by the shape change each term causes at the top speed:
            # max_speed^2 K^-1 (K_w - M_ni) phi and max_speed omega K^-1 G phi
            # for a unit (M-norm) phi, so that the truncation drops what moves
            # the basis by less than the tolerance
            omega = np.concatenate([2 * np.pi * kept["modes_hz"], np.full(Ws.shape[1], 2 * np.pi * cutoff_hz)])
            omega = np.maximum(omega[in_band], 2 * np.pi * 1.0)
            X = model.K_w - model.M_ni
            if X.nnz and abs(X).max() > 0:
                extra.append(lu.solve(np.asarray(X @ Vb)) * max_speed**2)
            if model.G.nnz and abs(model.G).max() > 0:
                extra.append(lu.solve(np.asarray(model.G @ Vb)) * (max_speed * omega)[None, :])
            normalize = False
        if extra:
            W = np.concatenate(extra, axis=1)
            # compress group by group (lateral, axial, torsional): a truncated
            # direction mixing groups would couple motions the rotor keeps apart
            # (axial and torsional ones are exactly decoupled without stagger)
            parts = []
            for mask in _motion_groups(model.dofs):
                Wf = np.where(mask[:, None], W, 0.0)
                Wf = Wf[:, np.abs(Wf).max(axis=0) > 0]
                if Wf.shape[1]:
                    parts.append(_compress(Wf, M, V, SPEED_CORRECTION_RTOL if normalize else SHAPE_CHANGE_TOL,
                                           normalize=normalize))
            E = np.concatenate(parts, axis=1) if parts else np.zeros((M.shape[0], 0))
            names += [f"speed correction {k}" for k in range(E.shape[1])]
            kept["speed_corrections"] = E.shape[1]
            V = np.concatenate([V, E], axis=1)
    corrections = np.arange(V.shape[1]) >= len(keep)
    if removed.shape[1]:
        # the static and speed corrections, solved with the shifted stiffness, carry a
        # little of the removed rigid motion (a near-zero, uncontrollable and
        # unobservable mode in the plant otherwise): take it out of every column
        before = np.sqrt(np.einsum("ij,ij->j", V, M @ V))
        V = V - removed @ (removed.T @ (M @ V))
        after = np.sqrt(np.einsum("ij,ij->j", V, M @ V))
        # a column that was (almost) only that motion is dropped; the others keep their
        # scale, so that the reduced matrices stay as well conditioned as before
        ok = after > 1e-6 * before
        V = V[:, ok] * (before[ok] / after[ok])[None, :]
        names = [n for n, k in zip(names, ok) if k]
        corrections = corrections[ok]
    # static and spin corrections are not modes: a sampled-data loop condenses them
    kept["corrections"] = corrections
    return V, names


def _craig_bampton_basis(model, Ks, M, shift, cutoff_hz, max_modes, rigid_torsion, kept):
    n = M.shape[0]
    b = _io_dofs(model)
    if b.size == 0:
        raise ValueError("reduce(method='craig-bampton'): the model has no inputs or outputs "
                         "(add MagneticBearing, ForceInput or DisplacementOutput components)")
    i = np.setdiff1d(np.arange(n), b)
    Ks = Ks.tocsr()
    Kii = Ks[i][:, i].tocsc()
    Kib = Ks[i][:, b]
    Mii = M.tocsr()[i][:, i].tocsc()
    # a tiny mass shift keeps K_ii invertible when the interior holds a rigid-body
    # motion (free torsion); the constraint modes are then exact to ~1e-8
    lu = spla.splu((Kii + shift * Mii).tocsc())
    Psi = -lu.solve(Kib.toarray())
    masks = [m[i] for m in _family_masks(model)]
    lam, Phi_i = _modes_below(Kii, Mii, cutoff_hz, shift, max_modes, masks)
    V_static = np.zeros((n, b.size))
    V_static[b, np.arange(b.size)] = 1.0
    V_static[i, :] = Psi
    V_modes = np.zeros((n, lam.size))
    V_modes[i, :] = Phi_i
    rigid = lam == 0.0          # exact: the interior stiffness's null space
    drop = []
    if rigid_torsion == "remove" and np.any(rigid):
        # rigid interior modes with fixed boundary are rigid-body modes of the
        # whole rotor that the boundary (every input and output) does not touch
        drop = [j for j in np.flatnonzero(rigid)]
    keep = [j for j in range(lam.size) if j not in drop]
    kept["removed"] = [f"rigid-body interior mode {j} (uncontrollable and unobservable)" for j in drop]
    kept["modes_hz"] = np.sqrt(np.maximum(lam[keep], 0.0)) / (2 * np.pi)
    kept["boundary_dofs"] = tuple(model.dofs.labels[k] for k in b)
    if drop:
        Vd = V_modes[:, drop]
        Vd = Vd / np.sqrt(np.einsum("ij,ij->j", Vd, M @ Vd))
        # remove the rigid motion from the constraint modes too (M-orthogonal complement)
        V_static = V_static - Vd @ (Vd.T @ (M @ V_static))
    names = [model.dofs.labels[k] for k in b] + [f"fixed-interface {_describe_mode(j, lam[j])}" for j in keep]
    return np.concatenate([V_static, V_modes[:, keep]], axis=1), names


def _auto_masters(model):
    rotor = model.rotor
    nodes = set()
    for amb in rotor.magnetic_bearings:
        nodes |= {amb.node, amb.sensor_node}
    for f in list(rotor.force_inputs) + list(rotor.outputs):
        nodes.add(f.node)
    for d in rotor.discs:
        nodes.add(d.node)
    for r in rotor.blade_rows:
        nodes.add(r.node)
    dofs = model.dofs
    shaft = dofs.mask(component="shaft") & np.isin(dofs.nodes, sorted(nodes))
    # the displacement coefficients of blade rows and discs (not their slopes)
    coeffs = ~dofs.mask(component="shaft") & dofs.mask(kinds=("ux", "uy", "vx", "vy", "wx", "wy", "v0", "w0"))
    return [dofs.labels[i] for i in np.flatnonzero(shaft)] + [dofs.labels[i] for i in np.flatnonzero(coeffs)]


def _guyan_basis(model, Ks, M, shift, masters, kept):
    n = M.shape[0]
    if masters is None or (isinstance(masters, str) and masters == "auto"):
        masters = _auto_masters(model)
    masters = list(dict.fromkeys(masters))
    m = np.array([model.dofs.index(l) for l in masters], dtype=int)
    io = _io_dofs(model)
    missing = [model.dofs.labels[k] for k in io if k not in set(m.tolist())]
    if missing:
        raise ValueError(f"reduce(method='guyan'): masters must include every actuator and sensor "
                         f"DOF; missing {missing}")
    s = np.setdiff1d(np.arange(n), m)
    Ks = Ks.tocsr()
    lu = spla.splu((Ks[s][:, s] + shift * M.tocsr()[s][:, s]).tocsc())
    V = np.zeros((n, m.size))
    V[m, np.arange(m.size)] = 1.0
    V[s, :] = -lu.solve(Ks[s][:, m].toarray())
    kept["masters"] = tuple(masters)
    return V, list(masters)
