"""Lowest eigenpairs: damped (dense, shift-invert about zero) and undamped (sparse shift-invert).

Both deflate the rigid-body motions (the stiffness's null space,
:mod:`rotormodel.null_space`) exactly, so that the lowest modes are resolved
to working precision however far the highest lie.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .null_space import _m_orthonormal, _start_vector
from .reduced_eigen import _null_vectors, _qr_stack

def _effective(model, speed: float) -> tuple[sp.csr_array, sp.csr_array, sp.csr_array]:
    return model.dynamic_matrices(speed)


ZERO_CLUSTER_RTOL = 1e-6
"""Shift-inverted eigenvalues ``theta`` with ``|1 + sigma theta|`` below this are
the zero eigenvalues left after deflating the null space (``|s| < 1e-6 |sigma|``)."""


def low_modes(M: np.ndarray, D: np.ndarray, K: np.ndarray, N: np.ndarray,
              n_modes: int, *, vectors: str = "eig") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lowest eigenpairs of ``(s^2 M + s D + K) phi = 0`` by shift-invert about zero.

    The rigid-body motions ``N`` (the null space of ``K``) are deflated
    exactly: in coordinates ``q = N a + Q b`` with ``Q`` the M-orthogonal
    complement of ``N``, ``K`` lives on ``b`` alone, and for ``s != 0`` the
    rows of ``a`` divide by ``s``::

        s a                 = -D_NN a - D_NQ b
        s b                 = v
        s (M_QQ v + D_QN a) = -K_QQ b - D_QQ v

    a pencil ``s E w = F w`` whose eigenvalues are the flexible ones plus one
    zero per null direction of ``D_NN`` (the second member of the rigid-body
    Jordan chains: translations, and at rest every rigid-body motion).
    It is solved by shift-invert, ``theta = 1 / (s - sigma)`` of
    ``(F - sigma E)^-1 E``, so that the lowest modes are the largest
    ``theta`` and are resolved to working precision however far the highest
    modes lie (a near-massless shaft: modes 1e7 above the rigid-rotor ones);
    massless DOFs (singular ``M``) give ``theta = 0`` and drop out.
    ``sigma = 0`` without rigid-body modes; otherwise a small negative real
    shift below the lowest flexible frequency (``1e-2`` of an estimate that
    is a lower bound for the undamped problem), so that the zero eigenvalues
    left map to ``theta = -1 / sigma`` and are counted there.

    Parameters
    ----------
    M, D, K : ndarray (n, n)
        Mass, damping (with gyroscopic) and stiffness at one speed.
    N : ndarray (n, r)
        Null space of ``K`` (rigid-body motions), possibly empty.
    n_modes : int
        Modes wanted (one per conjugate pair).
    vectors : {"eig", "inverse"}
        How the flexible modes' vectors are found: from the eigen-solve of
        the first-order matrix (``"eig"``), or, for a few modes of a larger
        problem, by one step of inverse iteration on ``s^2 M + s D + K`` at
        each eigenvalue, which is then solved without vectors (``"inverse"``:
        about a fifth less for 13 modes of a 61-DOF block, measured 8.5
        against 10.7 ms).

    Returns
    -------
    s : ndarray of complex
        Eigenvalues, rigid-body (exact zeros) first, then ascending damped
        frequency.
    V : ndarray (n, n_modes)
        Eigenvectors.
    rigid : ndarray of bool

    Raises
    ------
    ValueError
        For a ``vectors`` other than ``"eig"`` or ``"inverse"``.
    """
    # solve in units where M and K are of order one: s = omega0 s^ with
    # omega0^2 = |K| / |M|, so that no product below overflows for any SI data
    alpha = float(np.abs(M).max(initial=0.0)) or 1.0
    beta = float(np.abs(K).max(initial=0.0)) or alpha
    omega0 = np.sqrt(beta) / np.sqrt(alpha)
    M, D, K = M / alpha, D / (np.sqrt(alpha) * np.sqrt(beta)), K / beta
    if vectors not in ("eig", "inverse"):
        raise ValueError(f"vectors = {vectors!r}: expected 'eig' or 'inverse'")
    s_out, V_out, rigid = _low_modes_scaled(M, D, K, N, n_modes, vectors == "inverse")
    return s_out * omega0, V_out, rigid


def _low_modes_scaled(M, D, K, N, n_modes, inverse: bool = False):
    n = M.shape[0]
    N = _m_orthonormal(N, M)
    r = N.shape[1]
    if r:
        Q = la.null_space(N.T @ M)
        Mq, Kq = Q.T @ M @ Q, Q.T @ K @ Q
        DQ = D @ Q
        Dqq, Dnq = Q.T @ DQ, N.T @ DQ
        Dqn, Dnn = Q.T @ (D @ N), N.T @ (D @ N)
    else:                           # no rigid-body modes: the coordinates as they are
        Q, Mq, Kq, Dqq = None, M, K, D
        Dnq, Dqn, Dnn = np.zeros((0, n)), np.zeros((n, 0)), np.zeros((0, 0))
    m = n - r
    sigma = 0.0
    if r:
        try:
            X = la.solve(Kq, Mq, check_finite=False)
            sigma = -1e-2 / np.sqrt(max(np.linalg.norm(X), 1e-300))
        except (la.LinAlgError, ValueError):
            sigma = -1e-6
    # T = (F - sigma E)^-1 E by block elimination: v = y_b + sigma b, and
    # [[D_NN + sigma I, D_NQ], [sigma D_QN, P_Q]] [a; b] = -[y_a; D_QN y_a +
    # (sigma M_QQ + D_QQ) y_b + M_QQ y_v], P_Q = K_QQ + sigma D_QQ + sigma^2 M_QQ:
    # one n x n factorization of the physical matrices, no badly scaled
    # first-order matrix
    H = np.block([[Dnn + sigma * np.eye(r), Dnq], [sigma * Dqn, Kq + sigma * Dqq + sigma**2 * Mq]])
    R = -np.block([[np.eye(r), np.zeros((r, 2 * m))],
                   [Dqn, sigma * Mq + Dqq, Mq]])
    X = la.lu_solve(la.lu_factor(H, check_finite=False), R, check_finite=False)
    T = np.concatenate([X, np.concatenate([np.zeros((m, r)), np.eye(m), np.zeros((m, m))], axis=1)
                        + sigma * X[r:]], axis=0)
    if inverse:
        theta, W = la.eigvals(T, overwrite_a=True, check_finite=False), None
    else:
        theta, W = la.eig(T, overwrite_a=True, check_finite=False)
    big = np.abs(theta).max(initial=0.0)
    finite_ = np.abs(theta) > 1e-13 * big
    zero = finite_ & (np.abs(1.0 + sigma * theta) <= ZERO_CLUSTER_RTOL) if r else np.zeros(theta.size, bool)
    n_zero = int(np.count_nonzero(zero))
    n_rigid = min(r, (r + n_zero + 1) // 2, n_modes)
    keep = finite_ & ~zero
    s = sigma + 1.0 / theta[keep]
    if W is not None:
        Phi = N @ W[:r, keep] + Q @ W[r:r + m, keep] if r else W[:m, keep]
    # rigid-body modes: the null directions on which the damping and gyroscopic
    # terms act least (those keep their double zero; the others, a spinning free
    # rotor's tilts, give one zero-frequency precession and the nutation)
    if n_rigid:
        _, _, Vh = la.svd(Dnn)
        rigid_vecs = (N @ Vh[::-1].T)[:, :n_rigid].astype(complex)
    else:
        rigid_vecs = np.zeros((n, 0), complex)
    imag_tol = 1e-9 * np.abs(s)
    osc = s.imag > imag_tol
    real = np.abs(s.imag) <= imag_tol
    idx = np.concatenate([np.flatnonzero(osc), np.flatnonzero(real)])
    n_take = max(0, n_modes - n_rigid)
    # the lowest modes are those of smallest natural frequency |s| (so that
    # heavily overdamped modes far away do not crowd out oscillating ones);
    # they are then reported in ascending damped frequency
    idx = idx[np.argsort(np.abs(s[idx]), kind="stable")[:n_take]]
    freq = np.where(np.abs(s[idx].imag) <= imag_tol[idx], 0.0, s[idx].imag)
    idx = idx[np.lexsort((np.abs(s[idx]), freq))]
    s_out = np.concatenate([np.zeros(n_rigid, complex), s[idx]])
    V_out = np.concatenate([rigid_vecs, Phi[:, idx] if W is not None else _null_vectors(_qr_stack(M, D, K, s[idx]))],
                           axis=1)
    rigid = np.zeros(s_out.size, bool)
    rigid[:n_rigid] = True
    return s_out, V_out, rigid


def undamped_low_modes(M: np.ndarray, K: np.ndarray, N: np.ndarray,
                       n_modes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """:func:`low_modes` of an undamped symmetric part (``D = 0``), by one dense ``eigh``.

    Without damping or gyroscopic terms the modes are ``s = i omega`` of the
    symmetric pencil ``(K, M)``: on the M-orthogonal complement ``Q`` of the
    rigid-body motions ``N``, ``eigh(Q^T M Q, Q^T K Q)`` (``theta = 1 /
    omega^2``, the lowest modes the largest ``theta``, as in shift-invert)
    costs a fraction of the companion solve of twice the size (measured 0.55
    against 2.2 ms for the 31 torsional DOFs of a free rotor). The result is
    that of :func:`low_modes`: rigid-body modes (exact zeros, the columns of
    ``N``) first, then ascending frequency, vectors of unit 2-norm.

    Returns ``None`` where the dense solve is not to be trusted, for the
    caller's general path: where :func:`_undamped_dense` refuses (a
    stiffness not positive definite on ``Q``, a mass singular on the wanted
    modes, a residual above 1e-10).

    Parameters
    ----------
    M, K : ndarray (n, n)
        Symmetric mass [kg, kg m^2] and stiffness [N/m, N m/rad].
    N : ndarray (n, r)
        Null space of ``K`` (rigid-body motions), possibly empty.
    n_modes : int
        Modes wanted, rigid-body ones included.

    Returns
    -------
    tuple or None
        ``(s, V, rigid)`` as :func:`low_modes`: eigenvalues [rad/s, complex,
        ``i omega``], unit 2-norm vectors by column and rigid-body flags; or
        ``None`` (above).
    """
    alpha = float(np.abs(M).max(initial=0.0)) or 1.0
    beta = float(np.abs(K).max(initial=0.0)) or alpha
    Ms, Ks = M / alpha, K / beta
    n = M.shape[0]
    Nm = _m_orthonormal(N, Ms)
    r = Nm.shape[1]
    Q = la.null_space(Nm.T @ Ms) if r else None
    Mq, Kq = (Q.T @ Ms @ Q, Q.T @ Ks @ Q) if r else (Ms, Ks)
    m = n - r
    k = min(max(n_modes - r, 0), m)
    n_rigid = min(r, n_modes)
    if k:
        try:
            lam, U = _undamped_dense(Kq, Mq, k)
        except (la.LinAlgError, ValueError):
            return None
        Phi = Q @ U if r else U
        s = 1j * np.sqrt(lam * (beta / alpha))
    else:
        Phi, s = np.zeros((n, 0)), np.zeros(0, complex)
    V = np.concatenate([Nm[:, :n_rigid], Phi], axis=1)
    V = (V / np.linalg.norm(V, axis=0)).astype(complex)
    rigid = np.zeros(n_rigid + s.size, bool)
    rigid[:n_rigid] = True
    return np.concatenate([np.zeros(n_rigid, complex), s]), V, rigid


def undamped_modes(K: np.ndarray | sp.sparray, M: np.ndarray | sp.sparray, k: int, N: np.ndarray, *,
                   dense_limit: int = 0) -> tuple[np.ndarray, np.ndarray, float]:
    """The ``k`` lowest modes of ``(K, M)`` by sparse shift-invert, rigid-body ones exact.

    The null space ``N`` of ``K`` gives the rigid-body modes (eigenvalue 0,
    M-orthonormal). Without it the shift is zero (``K^-1 M``); with it a
    small negative shift ``-1e-3`` of the lowest flexible eigenvalue, found
    by a first solve at a rough shift, keeps ``K - sigma M`` regular while
    resolving the flexible modes to working precision.

    ``dense_limit``: a model without rigid-body modes and at most this many
    DOFs is solved by one dense ``eigh`` instead (:func:`_undamped_dense`).

    Parameters
    ----------
    K : ndarray or scipy.sparse array, shape (n, n)
        Symmetric stiffness [N/m, N m/rad].
    M : ndarray or scipy.sparse array, shape (n, n)
        Symmetric positive definite mass [kg, kg m^2].
    k : int
        Number of modes, rigid-body ones included.
    N : ndarray, shape (n, r)
        The null space of ``K`` (``r`` rigid-body modes; ``r = 0`` when ``K``
        is regular), as :func:`stiffness_null_space` gives it.
    dense_limit : int
        Largest DOF count solved densely when ``r = 0``; 0 never.

    Returns
    -------
    lam : ndarray
        Eigenvalues ``omega^2`` [rad^2/s^2], ascending, rigid-body ones 0.
    Phi : ndarray (n, k)
        M-orthonormal modes.
    shift : float
        The ``tau >= 0`` of the factorized ``K + tau M``.
    """
    # ARPACK in units where M and K are of order one (its norms under- or
    # overflow for absurd but finite data): lam = lam^ |K| / |M|
    alpha = float(abs(M).max()) if M.nnz else 1.0
    beta = float(abs(K).max()) if K.nnz else alpha
    lam, Phi, tau = _undamped_scaled(sp.csc_array(K / beta), sp.csc_array(M / alpha), k, N, dense_limit)
    return lam * (beta / alpha), Phi / np.sqrt(alpha), tau * (beta / alpha)


DENSE_UNDAMPED_LIMIT = 400
"""The Ritz solver's supported blocks (no rigid-body mode) up to this size have
their undamped modes from one dense ``eigh`` (a few milliseconds at 124 DOFs,
against about 20 for ARPACK's shift-invert iterations): ``dense_limit`` of
:func:`undamped_modes`, whose default (0) keeps shift-invert for the other
callers (model reduction)."""


def _undamped_dense(K, M, k: int):
    """``(lam, Phi)`` of the ``k`` lowest modes of a positive definite ``K`` by dense ``eigh(M, K)``.

    ``K``, ``M`` sparse or dense. ``theta = 1 / lam`` of ``M phi = theta K phi``: the lowest modes are the
    largest ``theta`` (massless DOFs give ``theta = 0`` and drop out), as in
    shift-invert; LAPACK's ``U^T K U = I`` gives ``U^T M U = diag(theta)``.
    Raises ``numpy.linalg.LinAlgError`` if ``K`` is not positive definite.
    """
    n = K.shape[0]
    Md, Kd = (X.toarray() if sp.issparse(X) else np.asarray(X) for X in (M, K))
    theta, U = la.eigh(Md, Kd, subset_by_index=[n - k, n - 1], check_finite=False)
    theta, U = theta[::-1], U[:, ::-1]
    if not np.all(theta > 0):
        raise np.linalg.LinAlgError("singular mass on the lowest modes")
    lam, Phi = 1.0 / theta, U / np.sqrt(theta)
    # LAPACK's backward error is relative to the largest entries of L^-1 M L^-T:
    # with a mass spread of 1e10 (a near-massless shaft) the low modes lose their
    # accuracy there, where shift-invert keeps it; the residual decides
    KP, MP = np.asarray(K @ Phi), np.asarray(M @ Phi) * lam
    res = np.linalg.norm(KP - MP, axis=0) / np.maximum(np.linalg.norm(KP, axis=0) + np.linalg.norm(MP, axis=0),
                                                       1e-300)
    if not np.all(res <= 1e-10):
        raise np.linalg.LinAlgError(f"dense undamped modes with a residual of {res.max():.1e}")
    return lam, Phi


def _undamped_scaled(K, M, k: int, N: np.ndarray, dense_limit: int = 0):
    n = K.shape[0]
    N = _m_orthonormal(N, M)
    r = N.shape[1]
    k = max(min(k, n - 2), 1)
    tau = 0.0
    if not r and n <= dense_limit:
        try:
            lam, Phi = _undamped_dense(K, M, k)
            return lam, Phi, tau
        except (np.linalg.LinAlgError, ValueError):
            pass                 # not positive definite after all: shift-invert below
    if r:
        d, mm = K.diagonal(), M.diagonal()
        nz = (d != 0) & (mm != 0)
        tau0 = 1e-8 * float(np.median(np.abs(d[nz]) / mm[nz])) if np.any(nz) else 1.0
        kk = min(n - 2, r + 2)
        lam0 = np.sort(spla.eigsh(K, k=kk, M=M, sigma=-tau0, which="LM", return_eigenvectors=False,
                                  v0=_start_vector(n)))
        flex = lam0[r:] if lam0.size > r else lam0[-1:]
        tau = 1e-3 * max(float(flex[0]), 1e-300) if flex.size and flex[0] > 0 else tau0
    kk = min(n - 2, k + r) if r else k
    lam, Phi = spla.eigsh(K, k=kk, M=M, sigma=-tau, which="LM", v0=_start_vector(n))
    o = np.argsort(lam)
    lam, Phi = lam[o], Phi[:, o]
    if r:
        # the r lowest are the rigid-body modes (|lam| ~ round-off, the others
        # above 1e3 tau): replace them by the exact null space
        lam, Phi = lam[r:], Phi[:, r:]
        for _ in range(2):
            Phi = Phi - N @ (N.T @ (M @ Phi))
        # column by column (a Gram rotation would mix modes of distinct lam)
        Phi = Phi / np.sqrt(np.einsum("ij,ij->j", Phi, np.asarray(M @ Phi)))
        lam = np.concatenate([np.zeros(r), lam])
        Phi = np.concatenate([N, Phi], axis=1)
    return lam[:max(k, r)], Phi[:, :max(k, r)], tau
