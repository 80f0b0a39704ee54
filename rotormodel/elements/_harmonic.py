"""Pieces shared by the harmonic elements (blade rows and discs)."""

from __future__ import annotations

import numpy as np
import scipy.linalg as la


def scatter_elements(el: dict, n_hub: int, n_node: int, lateral: np.ndarray) -> dict:
    """Sum radial-element matrices into the matrices of the whole row or disc.

    Parameters
    ----------
    el : dict
        Name -> array ``(n_el, n_hub + 2 n_node, n_hub + 2 n_node)`` on the DOFs
        (hub, inner node, outer node) of each radial element.
    n_hub, n_node : int
        Hub DOFs and DOFs per radial node.
    lateral : ndarray of bool
        Per local DOF of the result: one nodal diameter (lateral) or not.

    Returns
    -------
    dict
        Name -> dense ``(n_hub + n_node (n_el + 1))`` square matrix: hub DOFs,
        then radial node 0, 1, ... The blocks between the zero and one nodal
        diameter DOFs vanish analytically (the angle averages leave ~1e-17
        relative rounding there) and are set to exact zeros; ``M``, ``K``,
        ``K_w``, ``M_ni`` are made exactly symmetric and ``G`` skew.
    """
    ne = next(iter(el.values())).shape[0]
    n = n_hub + n_node * (ne + 1)
    dof = np.empty((ne, n_hub + 2 * n_node), dtype=int)
    dof[:, :n_hub] = np.arange(n_hub)
    dof[:, n_hub:] = n_hub + n_node * np.arange(ne)[:, None] + np.arange(2 * n_node)[None, :]
    shape = (ne, dof.shape[1], dof.shape[1])
    rows = np.broadcast_to(dof[:, :, None], shape).ravel()
    cols = np.broadcast_to(dof[:, None, :], shape).ravel()
    out = {}
    for k, X in el.items():
        Y = np.zeros((n, n))
        np.add.at(Y, (rows, cols), X.ravel())
        Y[np.ix_(lateral, ~lateral)] = 0.0
        Y[np.ix_(~lateral, lateral)] = 0.0
        out[k] = Y
    for k in ("M", "K", "K_w", "M_ni"):
        if k in out:
            out[k] = 0.5 * (out[k] + out[k].T)
    if "G" in out:
        out["G"] = 0.5 * (out["G"] - out["G"].T)
    return out


def gyroscopic_frequencies(M, D, K, n_modes=None):
    """Frequencies [Hz] of ``M q'' + D q' + K q = 0`` (``D`` skew), ascending.

    With ``K = Lk Lk^T`` positive definite, ``q = Lk^-T p`` and ``s = 1 / mu``
    give ``mu^2 p + mu Dt p + Mt p = 0`` (``Mt = Lk^-1 M Lk^-T``, ``Dt`` skew);
    in the eigenvectors of ``Mt = V S^2 V^T`` its first-order form
    ``[[0, S], [-S, -V^T Dt V]]`` is real skew-symmetric, so ``mu = i nu`` with
    ``nu`` the eigenvalues of a Hermitian matrix: the low frequencies (large
    ``|mu|``) come out to full relative accuracy even when the element
    stiffnesses span twenty decades (the blade-row pendulum, a very stiff disc
    carrying soft blades). Otherwise (an unstable or
    neutral ``K``) a general dense eigen-solve of the pencil is used.
    """
    n = M.shape[0]
    skew = np.abs(D + D.T).max(initial=0.0) <= 1e-13 * max(np.abs(D).max(initial=0.0), 1e-300)
    try:
        Lk = np.linalg.cholesky(K)
    except np.linalg.LinAlgError:
        Lk = None
    if Lk is not None and skew:
        X = la.solve_triangular(Lk, M, lower=True)
        Mt = la.solve_triangular(Lk, X.T, lower=True)           # Lk^-1 M Lk^-T
        X = la.solve_triangular(Lk, D, lower=True)
        Dt = la.solve_triangular(Lk, X.T, lower=True).T         # Lk^-1 D Lk^-T
        sig2, V = np.linalg.eigh(0.5 * (Mt + Mt.T))
        S = np.diag(np.sqrt(np.maximum(sig2, 0.0)))
        Dh = V.T @ Dt @ V
        A = np.block([[np.zeros((n, n)), S], [-S, -0.5 * (Dh - Dh.T)]])
        nu = np.linalg.eigvalsh(-1j * A)                        # mu = i nu, s = -i / nu
        f = -1.0 / nu[nu < 0]
    else:
        Z, I = np.zeros((n, n)), np.eye(n)
        s = la.eigvals(np.block([[Z, I], [-K, -D]]), np.block([[I, Z], [Z, M]]))
        s = s[np.isfinite(s)]
        f = s.imag[s.imag > 0]
    f = np.sort(f) / (2 * np.pi)
    return f if n_modes is None else f[:n_modes]
