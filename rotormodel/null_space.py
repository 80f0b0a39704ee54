"""Rigid-body motions: the null space of a stiffness matrix, from the stiffness alone.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

def _start_vector(n: int) -> np.ndarray:
    """A fixed ARPACK start vector: the same model gives the same results every run."""
    return np.random.default_rng(12345).standard_normal(n)




NULL_RTOL = 1e-12
"""A direction is in the null space of a stiffness matrix when its Rayleigh
quotient in the Jacobi-scaled stiffness ``D^-1/2 K D^-1/2`` (``D = diag K``,
unit diagonal, largest eigenvalue a few units) is below this share of the
scaled matrix's Gershgorin bound. Rigid-body motions sit at round-off
(~1e-15); the softest flexible direction of a free beam of ``N`` elements is
near ``8 / N^4`` (1e-9 for 300 elements), so the threshold separates them for
any mass distribution: it never looks at the mass."""

DENSE_NULL_LIMIT = 600
"""Null spaces of stiffness matrices up to this size are found densely."""


def _jacobi_scaling(K) -> np.ndarray:
    d = np.abs(np.asarray(K.diagonal(), float))
    top = float(d.max(initial=0.0))
    # a DOF without any stiffness (zero row of a semi-definite K) is free: a unit
    # scale keeps its zero row and so its null direction
    return 1.0 / np.sqrt(np.where(d > 0, d, top if top > 0 else 1.0))


def stiffness_null_space(K: np.ndarray | sp.sparray) -> np.ndarray:
    """Null directions of a stiffness matrix (its symmetric part), from the stiffness alone.

    Parameters
    ----------
    K : sparse or dense (n, n)
        Stiffness [N/m]; the rigid-body motions are its null space.

    Returns
    -------
    ndarray, shape (n, r)
        A basis of the null space (``r = 0`` for a model held by its supports).
    """
    n = K.shape[0]
    if n == 0:
        return np.zeros((0, 0))
    if n <= DENSE_NULL_LIMIT and sp.issparse(K):
        K = K.toarray()          # solved densely: dense arithmetic from here (sparse sums cost more)
    sym = 0.5 * (K + K.T)
    if n > DENSE_NULL_LIMIT and not sp.issparse(sym):
        sym = sp.csr_array(sym)
    sc = _jacobi_scaling(sym)
    if sp.issparse(sym):
        S = sp.csr_array(sp.diags_array(sc) @ sym @ sp.diags_array(sc))
    else:
        S = sc[:, None] * np.asarray(sym) * sc[None, :]
    bound = max(float(np.max(np.asarray(abs(S).sum(axis=1)).ravel())), 1e-300)
    tol = NULL_RTOL * bound
    if n <= DENSE_NULL_LIMIT:
        Sd = S.toarray() if sp.issparse(S) else S
        Sd = 0.5 * (Sd + Sd.T)
        # a Cholesky factorization of S - tol I that succeeds proves every
        # eigenvalue above tol (to its backward error, n eps |S|, far below
        # tol): no null direction, for a ninth of the eigen-solve's cost
        # (0.28 against 2.6 ms at 124 DOFs)
        try:
            la.cholesky(Sd - tol * np.eye(n), lower=True, check_finite=False)
            return np.zeros((n, 0))
        except la.LinAlgError:
            pass
        lam, U = la.eigh(Sd)
        null = np.abs(lam) <= tol
        return sc[:, None] * U[:, null]
    k = min(n - 2, 12)
    while True:
        lam, U = spla.eigsh(S.tocsc(), k=k, sigma=-1e-8 * bound, which="LM", v0=_start_vector(n))
        null = np.abs(lam) <= tol
        if not null.all() or k >= n - 2:
            return sc[:, None] * U[:, null]
        k = min(n - 2, 2 * k)


def null_part(K: np.ndarray | sp.sparray, N: np.ndarray) -> np.ndarray:
    """The part of span(``N``) that ``K`` still maps to (numerical) zero.

    ``N`` is the null space at another speed; the test is the one of
    :func:`stiffness_null_space`, applied to the columns of ``N``.

    Parameters
    ----------
    K : ndarray or scipy.sparse array, shape (n, n)
        Stiffness at this speed [N/m, N m/rad].
    N : ndarray, shape (n, r)
        Candidate null-space vectors.

    Returns
    -------
    ndarray, shape (n, q)
        A basis of the part of span(``N``) in the null space of ``K``
        (``q <= r``; orthonormal in the Jacobi-scaled coordinates of ``K``;
        ``N`` itself when ``r = 0``).
    """
    if N.shape[1] == 0:
        return N
    sym = 0.5 * (K + K.T)
    sc = _jacobi_scaling(sym)
    S_abs = abs(sym)
    bound = max(float(np.max(sc * np.asarray(S_abs @ sc).ravel())), 1e-300)
    Qn, _ = np.linalg.qr(N / sc[:, None])            # orthonormal in the scaled space
    Z = sc[:, None] * np.asarray(sym @ (sc[:, None] * Qn))
    _, sv, Vh = la.svd(Z, full_matrices=False)
    null = sv <= NULL_RTOL * bound
    return (sc[:, None] * Qn) @ Vh[null].T


def _m_orthonormal(N: np.ndarray, M) -> np.ndarray:
    if N.shape[1] == 0:
        return N
    G = N.T @ np.asarray(M @ N)
    w, U = la.eigh(0.5 * (G + G.T))
    return N @ (U / np.sqrt(w))
