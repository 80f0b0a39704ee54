"""Pieces shared by the harmonic elements (blade rows and discs)."""

from __future__ import annotations

import numpy as np


def rotating_frame_operators(S, S_th, cq, sq, rq, n_hub: int):
    """Velocity operators of a material point of a harmonic element (rotating frame).

    For a point at radius ``r`` and rigid angle ``th`` whose deviation
    ``s = (u, v, w) = S q`` (blade frame), exact to second order in the DOFs
    ``q`` (hub ``x, y, z, rx, ry, rz`` first, ``n_hub`` of them), its velocity
    in the point's rotating frame is ``V = V0 + V1 + V2`` with
    ``V0 = speed r e_v``, ``V1 = A q' + speed B q`` and
    ``V0 . V2 = speed r q'^T D q``. ``T2 = 1/2 |V1|^2 + V0 . V2`` per unit mass
    then gives ``M = <A^T A>``, ``speed G = speed (<A^T B + r D> - transpose)``
    and ``speed^2 M_ni = speed^2 <B^T B>`` (``<>``: mass-weighted integral).

    Parameters
    ----------
    S, S_th : ndarray
        ``(3, ..., n_dofs)``: the deviation per DOF and its derivative with
        respect to ``th`` (the transport of the harmonic pattern).
    cq, sq, rq : ndarray
        ``cos th``, ``sin th`` and ``r`` broadcast to the point grid ``...``.

    Returns
    -------
    A, B : ndarray ``(..., 3, n_dofs)``
    D : ndarray ``(..., n_hub, n_dofs)``
        Only hub rates appear in ``V0 . V2``, so only the hub rows are returned.
    """
    shp = cq.shape
    n_dofs = S.shape[-1]
    A = np.zeros(shp + (3, n_dofs))
    A[..., :, n_hub:] = np.moveaxis(S, 0, -2)[..., n_hub:]
    A[..., 0, 0], A[..., 1, 0] = cq, -sq               # Rz(th)^T (x', 0, 0)
    A[..., 0, 1], A[..., 1, 1] = sq, cq                # Rz(th)^T (0, y', 0)
    A[..., 2, 2] = 1.0                                 # z'
    A[..., 2, 3] = rq * sq                             # r e_u x Omega1: rx' tilts w
    A[..., 2, 4] = -rq * cq                            # ry'
    A[..., 1, 5] = rq                                  # rz' moves v
    # B q = e3 x s + ds/dth (transport by the spin of the deflection and of
    # the harmonic pattern)
    B = np.zeros_like(A)
    B[..., 0, :] = -S[1] + S_th[0]
    B[..., 1, :] = S[0] + S_th[1]
    B[..., 2, :] = S_th[2]
    B[..., :n_hub] = 0.0
    D = np.zeros(shp + (n_hub, n_dofs))
    D[..., 2, 3], D[..., 2, 4] = cq, sq                # z' (rx cos + ry sin)
    D[..., 0, 5], D[..., 1, 5] = -cq, -sq              # -rz (x' cos + y' sin)
    D[..., 3, 4] = rq                                  # r rx' ry  (polar inertia)
    D[..., 3, :] += -cq[..., None] * S[2]              # -(rx' cos + ry' sin) w
    D[..., 4, :] += -sq[..., None] * S[2]
    D[..., 5, :] += S[0]                               # rz' u
    return A, B, D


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
    import scipy.linalg as la   # here: building a Rotor does not load scipy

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
