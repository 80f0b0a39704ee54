"""The plane parity of a family block: the signature that turns its matrices into their transposes.

On supports without symmetric cross-coupling the lateral DOFs of a rotor
fall into two sets, those of the x-z plane (``x``, ``ry``) and those of the
y-z plane (``y``, ``rx``): the symmetric parts of all its matrices (mass,
stiffness, damping, spin softening) couple DOFs of one set only, and their
skew parts (gyroscopic, circulatory: an internal damping, a bearing's
``kxy = -kyx``) couple the two sets only. With ``S = diag(sigma)``,
``sigma = +1`` on one set and ``-1`` on the other, every matrix satisfies
``X^T = S X S``, and so does ``Q(s) = s^2 M + s D + K`` at every speed::

    z^H Q(s) = 0   <=>   Q(s)^T conj(z) = S Q(s) S conj(z) = 0   <=>   z = S conj(y)

for the right eigenvector ``y``: the left eigenvectors cost nothing. A block
with symmetric matrices only (an axial-torsional block) has ``sigma = +1``
throughout (``z = conj(y)``). The sets are found from the matrices' patterns
(no DOF labels): the signed graph whose edges are the couplings (``+`` for a
symmetric part, ``-`` for a skew one) must be balanced, which is a 2-colouring
of its double cover. A bearing with symmetric cross-coupling (``kxy =
kyx``), or anything else that breaks the rule, leaves no parity (``None``),
and the callers solve the left vectors as before.
"""

from __future__ import annotations

from typing import Iterable

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

PARITY_RTOL = 1e-13
"""Entries of a matrix's symmetric or skew part below this share of its
largest entry are round-off of the assembly (a stiffness summed in two orders
is symmetric to about 1e-16 relative), not a coupling."""


def _couplings(mats, n: int):
    """Keys ``i * n + j`` (``i < j``) of the pairs that the matrices' symmetric and skew parts couple.

    From the entries themselves, all matrices in one pass (each scaled by its
    largest entry, so that one round-off share applies): ``X_ij + X_ji`` and
    ``X_ij - X_ji`` per matrix and pair, their round-off dropped.
    """
    rows, cols, vals, tags = [], [], [], []
    for t, X in enumerate(mats):
        if not isinstance(X, sp.csr_array):
            X = sp.csr_array(X)
        if not X.has_canonical_format:
            X = X.copy()
            X.sum_duplicates()
        top = float(np.abs(X.data).max(initial=0.0))
        if top == 0.0:
            continue
        rows.append(np.repeat(np.arange(n), np.diff(X.indptr)))
        cols.append(X.indices)
        vals.append(X.data / top)
        tags.append(np.full(X.nnz, t, np.int64))
    if not rows:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    i, j, v, t = (np.concatenate(a) for a in (rows, cols, vals, tags))
    off = i != j
    i, j, v, t = i[off], j[off], v[off], t[off]
    lo, hi = np.minimum(i, j).astype(np.int64), np.maximum(i, j).astype(np.int64)
    keys, inv = np.unique((t * n + lo) * n + hi, return_inverse=True)
    sym = np.bincount(inv, weights=v, minlength=keys.size)
    skew = np.bincount(inv, weights=np.where(i < j, v, -v), minlength=keys.size)
    pair = keys % (n * n)
    tol = 2.0 * PARITY_RTOL
    return np.unique(pair[np.abs(sym) > tol]), np.unique(pair[np.abs(skew) > tol])


def plane_parity(mats: Iterable, n: int) -> np.ndarray | None:
    """The signature ``sigma`` (``+1`` or ``-1`` per DOF) with ``X^T = S X S`` for every matrix, or ``None``.

    Parameters
    ----------
    mats : iterable of sparse arrays or None
        The block's matrices (``None`` or empty ones are skipped).
    n : int
        Number of DOFs of the block.

    Returns
    -------
    numpy.ndarray or None
        ``sigma`` of shape ``(n,)``; in each set of DOFs that no matrix couples
        to the rest, the DOF listed first has ``+1``. ``None`` where no
        signature exists.
    """
    same, flip = _couplings([X for X in mats if X is not None and X.nnz], n)
    if np.intersect1d(same, flip, assume_unique=True).size:     # one pair coupled both ways
        return None
    # double cover: node i+ is i, node i- is n + i; a symmetric coupling joins
    # i+ with j+ (and i- with j-), a skew one i+ with j- (and i- with j+)
    rs, cs = same // n, same % n
    rf, cf = flip // n, flip % n
    rows = np.concatenate([rs, rs + n, rf, rf + n])
    cols = np.concatenate([cs, cs + n, cf + n, cf])
    cover = sp.csr_array((np.ones(rows.size), (rows, cols)), shape=(2 * n, 2 * n))
    _, label = connected_components(cover, directed=False)
    plus, minus = label[:n], label[n:]
    if np.any(plus == minus):            # an odd cycle of skew couplings
        return None
    # a part of the block (DOFs coupled among themselves) is two components of
    # the cover, its + and its - nodes; its first DOF has +1, and so has every
    # DOF whose + node is in that DOF's component
    part = np.minimum(plus, minus)
    first = np.full(2 * n, n)
    np.minimum.at(first, part, np.arange(n))
    return np.where(plus == plus[first[part]], 1.0, -1.0)
