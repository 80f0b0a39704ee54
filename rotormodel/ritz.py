"""The projected eigen-solver: a Ritz basis of one model (or family block), reusable across speeds.

The basis holds the lowest undamped modes (sparse shift-invert) and the
Krylov vectors that speed, damping and the speed-dependent stiffness excite
(``K^-1 G phi``, ``K^-1 C phi``, ...); the gyroscopic, damped problem is
solved densely on it (:func:`rotormodel.low_modes.low_modes`). Each requested
eigenpair is checked against the full matrices (relative residual,
``RESIDUAL_TOL``); where a residual is too large the basis is enriched with
the corrected vectors and the solve repeated.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as la
import scipy.sparse.linalg as spla

from .low_modes import DENSE_UNDAMPED_LIMIT, _effective, _undamped_dense, low_modes, undamped_modes
from .null_space import _m_orthonormal, null_part, stiffness_null_space
from .parity import plane_parity

if TYPE_CHECKING:  # annotations only
    import scipy.sparse as sp

    from .family_blocks import Block
    from .model import Model

RESIDUAL_TOL = 1e-8
"""Largest accepted relative residual of a projected mode: the smaller of
``||r|| / (||s^2 M phi|| + ||s D phi|| + ||K phi||)`` in the ``M^-1`` norm and
the same on the shift-inverted problem, ``||K~^-1 r|| / (||s^2 K~^-1 M phi||
+ ||s K~^-1 D phi|| + ||K~^-1 K phi||)`` in the M-norm (``K~ = K + tau M``
the factorized stiffness), ``r = (s^2 M + s D + K) phi``. Each is a normwise
backward error (the mode is an exact one of a model that near, in that
norm); the first has a round-off floor for low modes of a rotor with
near-massless DOFs (``K phi`` is all cancellation there), the second for
high modes (``K~^-1`` magnifies the round-off of their low-mode content)."""




R_FACTOR_AFTER = 8
"""A Ritz basis that has served this many residual checks unchanged has its
residual products factorized (:meth:`ProjectedSolver._r_factor_of`): one QR
of ``n x 6m`` (about ``32 n m^2`` flops for four nonzero products) instead
of ``n x m`` products per mode at every later check (about ``150 n m`` for
twelve modes); it pays off after ``m / 5`` checks, and a basis that has
served eight is likely to stay."""

ENRICH_RTOL = 1e-3
"""Residual corrections added to a Ritz basis: directions below this share of
the largest (M-norm, outside the basis) are left out."""



def _derived_matrices(model, K_sym) -> dict:
    """Sparse matrices every projection of a basis needs, formed once per solver.

    ``K_sym`` and ``K_skew``: the symmetric and the rest of the stiffness
    (``None`` when ``K`` is symmetric); ``K_q = K_w - M_ni``; ``T``: the
    transposes of the matrices the error estimate's left products use.
    Sparse sums and transposes cost more than the small dense products they
    feed (measured about a millisecond each per basis enlargement at 124 DOFs).
    """
    skew = (model.K - K_sym).tocsr()
    skew.eliminate_zeros()
    return {"K_sym": K_sym.tocsr(), "K_skew": skew if skew.nnz else None,
            "K_q": (model.K_w - model.M_ni).tocsr(), "T": {}}


def _undamped_by_parity(Ks, M, k: int, sigma: np.ndarray, rigid: bool):
    """:func:`undamped_modes` of the two sets of a plane parity apart, merged: ``(lam, Phi, shift, parity)``.

    ``Ks`` and ``M`` do not couple the sets, so the ``k`` lowest modes of the
    block are the lowest of both sets' modes, each exactly in its set (for an
    isotropic rotor the x and y modes of a pair are then not an arbitrary
    mixture of the two planes), from two eigen-problems of half the size
    (dense ones cut from one dense copy, as :func:`undamped_modes` would solve
    the block). ``rigid``: the block has rigid-body modes (otherwise neither
    set has). The shift is the smaller positive one of the two sets (``K~ =
    K_s + tau M`` regular where either set has rigid-body modes). ``parity``
    gives each mode's set.
    """
    n = Ks.shape[0]
    dense = not rigid and n <= DENSE_UNDAMPED_LIMIT
    if dense:
        Kd, Md = Ks.toarray(), M.toarray()
    lams, Phis, taus, signs = [], [], [], []
    for p in (1.0, -1.0):
        idx = np.flatnonzero(sigma == p)
        if idx.size == 0:            # one set only (a block of symmetric matrices)
            continue
        kp = min(k, idx.size)
        out = None
        if dense:
            try:
                lam, Ph = _undamped_dense(Kd[np.ix_(idx, idx)], Md[np.ix_(idx, idx)], max(min(kp, idx.size - 2), 1))
                out = (lam, Ph, 0.0)
            except (np.linalg.LinAlgError, ValueError):
                out = None
        if out is None:
            Kp, Mp = Ks[idx][:, idx], M[idx][:, idx]
            N = _m_orthonormal(stiffness_null_space(Kp), Mp) if rigid else np.zeros((idx.size, 0))
            out = undamped_modes(Kp, Mp, kp, N, dense_limit=DENSE_UNDAMPED_LIMIT)
        lam, Ph, tau = out
        Phi = np.zeros((n, Ph.shape[1]))
        Phi[idx] = Ph
        lams.append(lam)
        Phis.append(Phi)
        taus.append(tau)
        signs.append(np.full(lam.size, p))
    lam, Phi, sign = np.concatenate(lams), np.concatenate(Phis, axis=1), np.concatenate(signs)
    order = np.argsort(lam, kind="stable")[:k]
    positive = [t for t in taus if t > 0]
    return lam[order], Phi[:, order], (min(positive) if positive else 0.0), sign[order]


class ProjectedSolver:
    """Ritz-basis eigen-solver for one model (or one family block), reusable across speeds."""

    def __init__(self, model: Model | Block, n_modes: int) -> None:
        """The Ritz basis of ``model`` for its ``n_modes`` lowest modes (built once)."""
        from ._threads import single_threaded_blas

        with single_threaded_blas():
            self._build(model, n_modes)

    def _build(self, model, n_modes: int) -> None:
        self.model = model
        n = model.n_dofs
        self.n_modes = n_modes
        M = model.M.tocsc()
        Ks = (0.5 * (model.K + model.K.T)).tocsc()
        self._derived = _derived_matrices(model, Ks)
        self.null = _m_orthonormal(stiffness_null_space(Ks), M)
        # the plane parity (rotormodel.parity): with it every basis vector is
        # kept in one of the two sets (parity_r), so that the reduced matrices
        # keep X^T = S X S and a reduced left eigenvector is S conj(y)
        sigma = plane_parity([model.M, model.C, model.G, model.K, model.K_w, model.M_ni,
                              getattr(model, "K_c", None)], n)
        self.parity = sigma
        self.parity_r = None if self.parity is None else np.zeros(0)
        # the wanted modes and a margin; the speed-dependent terms enter through
        # Krylov vectors of the wanted modes, and the residual check adds what
        # a speed needs beyond that (each added vector serves every speed)
        k = min(n - 2, n_modes + max(4, n_modes // 2))
        if self.parity is None or np.all(self.parity == 1.0):     # one set: the block's own modes
            lam, Phi, self.shift = undamped_modes(Ks, M, k, self.null, dense_limit=DENSE_UNDAMPED_LIMIT)
            if self.parity is not None:
                self.parity_r = np.ones(Phi.shape[1])
        else:
            lam, Phi, self.shift, self.parity_r = _undamped_by_parity(Ks, M, k, self.parity,
                                                                       self.null.shape[1] > 0)
        self._lu = spla.splu((Ks + self.shift * M).tocsc())
        m_diag = M.diagonal()
        # the residual norm's weight: the inverse lumped mass (force^2 / mass);
        # none with massless DOFs, whose residual only the inverted measure sees
        self._w = 1.0 / m_diag if np.all(m_diag > 0) else None
        self._m_diag = np.maximum(m_diag, 0.0)
        blocks = [Phi]
        extra = [model.K_c] if getattr(model, "K_c", None) is not None else []
        for X in [model.G, model.C, model.K_w, model.M_ni, model.K - Ks] + extra:
            if X.nnz and abs(X).max() > 0:
                blocks.append(self._inverse(np.asarray(X @ Phi[:, :n_modes])).real)
        self.omega_top = float(np.sqrt(max(lam[-1], 0.0)))
        # the eigenvectors come first, as they are (M-orthonormal): their rows of
        # the reduced stiffness are then known exactly, K phi = lam M phi
        self.V = Phi
        self._eig = (Phi.shape[1], lam)
        self._extend(np.concatenate(blocks[1:], axis=1) if len(blocks) > 1 else np.zeros((n, 0)))
    def _extend(self, W: np.ndarray, rtol: float = 1e-6) -> int:
        """Append the M-orthonormalized part of ``W`` not yet in the basis.

        A direction whose part outside the basis is below 1e-7 of the
        largest column of ``W`` (M-norm) is round-off of a vector already in
        the basis: normalizing it would add a near-copy of a basis vector and
        make the reduced mass matrix singular, so it is dropped. Of the new
        directions, those below ``rtol`` of the largest new one are dropped
        too (they add size to every later solve for little accuracy; the
        residual check brings back what is still needed).
        """
        M = self.model.M
        W = np.asarray(W, float)
        if W.shape[1] == 0:
            if not hasattr(self, "reduced"):
                self._project()
            return 0
        scale = float(np.max(np.einsum("ij,ij->j", W, np.asarray(M @ W)), initial=0.0))
        # with a plane parity, each set's part of W is a direction of its own
        # (the same span when W holds right and left corrections, S conj of each other)
        parts = [(W, 0.0)] if self.parity is None else \
            [(W * (self.parity == p)[:, None], p) for p in (1.0, -1.0) if np.any(self.parity == p)]
        grams = []
        for Wp, p in parts:
            for _ in range(2):  # two Gram-Schmidt passes against the current basis
                if self.V.shape[1]:
                    Wp = Wp - self.V @ (self.V.T @ (M @ Wp))
            G = Wp.T @ (M @ Wp)
            G = 0.5 * (G + G.T)
            lam, Q = np.linalg.eigh(G)          # numpy's: a tenth of scipy's call overhead at this size
            grams.append((Wp, p, lam, Q))
        top = max(max(float(g[2].max()), 1e-300) for g in grams)
        added = 0
        for Wp, p, lam, Q in grams:
            keep = (lam > rtol**2 * top) & (lam > 1e-14 * scale)
            if not np.any(keep):
                continue
            Wn = Wp @ (Q[:, keep] / np.sqrt(lam[keep]))
            if self.V.shape[1]:  # a last pass: orthonormal to working accuracy
                Wn = Wn - self.V @ (self.V.T @ (M @ Wn))
                if p:        # exactly in its set (the other set's round-off of M dropped)
                    Wn = Wn * (self.parity == p)[:, None]
                Gn = Wn.T @ (M @ Wn)
                L = np.linalg.cholesky(0.5 * (Gn + Gn.T))
                Wn = Wn @ np.linalg.inv(L).T      # L near I (the passes above): its inverse is exact enough
            self.V = np.concatenate([self.V, Wn], axis=1)
            if p:
                self.parity_r = np.concatenate([self.parity_r, np.full(Wn.shape[1], p)])
            added += int(np.count_nonzero(keep))
        if added == 0:
            if not hasattr(self, "reduced"):
                self._project()
            return 0
        self._project()
        return added

    def _project(self) -> None:
        """The model's matrices on the current basis, and its products with them (:meth:`_terms`)."""
        V = self.V
        m = V.shape[1]
        # each sparse product once: it gives the reduced matrix and the residuals' product
        XV = {}
        for name in ("M", "C", "G", "K", "K_w", "M_ni", "K_c"):
            X = getattr(self.model, name, None)
            XV[name] = np.asarray(X @ V) if X is not None and X.nnz else None
        mats = {name: (np.zeros((m, m)) if P is None else V.T @ P) for name, P in XV.items()}
        M_r = 0.5 * (mats["M"] + mats["M"].T)
        # the basis is M-orthonormal (the eigen-solver's vectors, then two
        # Gram-Schmidt passes and a Cholesky one in _extend): its reduced mass
        # is I up to round-off, and taken as exactly I, so that the sweep's
        # stacks and MAC skip it (unit_mass)
        eye = np.eye(m)
        self.unit_mass = bool(np.abs(M_r - eye).max(initial=0.0) <= 1e-12)
        mats["M"] = eye if self.unit_mass else M_r
        # V^T K V loses the small entries of the lowest modes to the round-off of
        # the largest (a spread of 1e15 on a near-massless shaft): the rows and
        # columns of the eigenvectors are lam_j phi_j^T M V instead, exact up to
        # the eigen-solver's residual; the non-symmetric part of K is added as is
        k, lam = self._eig
        A = mats["K"]
        Kr = 0.5 * (A + A.T)                      # V^T K_sym V
        rows = lam[:, None] * mats["M"][:k]
        Kr[:k] = rows
        Kr[:, :k] = rows.T
        Kr = 0.5 * (Kr + Kr.T)
        if self._derived["K_skew"] is not None:
            Kr = Kr + 0.5 * (A - A.T)             # V^T K_skew V
        mats["K"] = Kr
        self.reduced = mats
        # products of the full matrices with the basis, for residuals at any
        # speed without touching the sparse matrices again
        zero = np.zeros_like(V)
        prods = {name: (zero if XV[name] is None else XV[name]) for name in ("M", "C", "G", "K", "K_c")}
        if XV["K_w"] is None and XV["M_ni"] is None:
            prods["K_q"] = zero
        else:
            prods["K_q"] = (0.0 if XV["K_w"] is None else XV["K_w"]) - (0.0 if XV["M_ni"] is None else XV["M_ni"])
        self._prods = prods
        self._inv_prods = None
        self._r_factors = {}
        self._uses = 0

    def _inverse(self, X: np.ndarray) -> np.ndarray:
        """``K~^-1 (I - M N N^T) X``: the flexible response to ``X`` (complex or real).

        The load's part that only accelerates the rigid-body motions ``N`` is
        taken out first: ``K~^-1`` would magnify it by ``1 / tau`` and bury
        the flexible part in round-off.
        """
        X = np.asarray(X)
        N = self.null
        if N.shape[1]:
            X = X - np.asarray(self.model.M @ N) @ (N.T @ X)
        Y = self._lu.solve(np.ascontiguousarray(X.real))
        if np.iscomplexobj(X):
            Y = Y + 1j * self._lu.solve(np.ascontiguousarray(X.imag))
        return Y

    def solve(self, speed: float, n_modes: int, max_enrich: int = 4, *,
              limit_threads: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Modes at ``speed`` [rad/s]: ``(s, Phi, rigid, residual)``.

        ``residual`` holds, per mode, its relative residual in the full
        matrices (``RESIDUAL_TOL`` is the target; 0 for rigid-body modes).
        """
        if not limit_threads:           # the caller holds BLAS to one thread already
            return self._solve(speed, n_modes, max_enrich)
        from ._threads import single_threaded_blas

        with single_threaded_blas():
            return self._solve(speed, n_modes, max_enrich)

    def rigid_at(self, K: np.ndarray | sp.sparray) -> np.ndarray:
        """Null space of the stiffness ``K`` at a speed, inside the one at rest."""
        return null_part(K, self.null)

    def _terms(self, prods: dict, speed: float, s: np.ndarray, Y: np.ndarray):
        """``s^2 M phi``, ``s D phi``, ``K phi`` of ``phi = V Y`` from basis products."""
        def times(X, Z):            # real X, complex Z: two real products, no complex copy of X
            return X @ Z.real + 1j * (X @ Z.imag)

        D = prods["C"] + speed * prods["G"] if speed else prods["C"]
        K = prods["K"]
        if speed:
            K = K + speed * prods["K_c"] + speed**2 * prods["K_q"]
        return times(prods["M"], Y * s**2), times(D, Y * s), times(K, Y)

    def _inverse_prods(self) -> dict:
        """``K~^-1 (I - M N N^T) X V`` of every basis product (once per basis)."""
        if self._inv_prods is None:
            self._inv_prods = {k: (self._inverse(v) if np.any(v) else v) for k, v in self._prods.items()}
        return self._inv_prods

    def _weighted_norm(self, X: np.ndarray, w: np.ndarray) -> np.ndarray:
        return np.sqrt(np.abs(w @ (np.abs(X) ** 2)))

    @staticmethod
    def _r_factor_of(prods: dict, weight: np.ndarray):
        """``R`` of the QR factorization of ``W^1/2 [M V, C V, G V, K V, K_c V, K_q V]``.

        The residual ``r = X c`` of a mode ``V y`` is the products ``X`` times
        a stack ``c`` of speed and eigenvalue multiples of ``y``, so its
        weighted norm is ``||R c||``: exact (the orthogonal factor keeps
        norms; a Gram matrix ``X^T W X`` would square them and its round-off
        would hide residuals below 1e-8) and, once factorized, free of the
        model's size. Zero products are left out. Returns ``(names, R)``.
        """
        names = [k for k in ("M", "C", "G", "K", "K_c", "K_q") if np.any(prods[k])]
        P = np.concatenate([prods[k] for k in names], axis=1) * np.sqrt(weight)[:, None]
        R = la.qr(P, mode="r", check_finite=False)[0]
        return names, R[:min(P.shape)]

    def _norms(self, which: int, speed: float, s: np.ndarray, Y: np.ndarray):
        """Weighted norms of ``r`` and of its three terms, per mode: measure 1 or 2 of :meth:`_residuals`."""
        prods, weight = (self._prods, self._w) if which == 1 else (self._inverse_prods(), self._m_diag)
        factor = self._r_factors.get(which)
        if factor is None and self._uses > R_FACTOR_AFTER:
            factor = self._r_factors[which] = self._r_factor_of(prods, weight)
        if factor is None:
            a, b, c = self._terms(prods, speed, s, Y)
            nrm = lambda X: self._weighted_norm(X, weight)   # noqa: E731
            return nrm(a + b + c), nrm(a), nrm(b), nrm(c)
        names, R = factor
        m = Y.shape[0]
        one = np.ones_like(s)
        coef = {"M": s**2, "C": s, "G": speed * s, "K": one, "K_c": speed * one, "K_q": speed**2 * one}
        term = {"M": 0, "C": 1, "G": 1, "K": 2, "K_c": 2, "K_q": 2}
        parts = [np.zeros((R.shape[0], s.size), complex) for _ in range(3)]
        for i, k in enumerate(names):
            parts[term[k]] = parts[term[k]] + R[:, i * m:(i + 1) * m] @ (Y * coef[k])
        nrm = lambda X: np.linalg.norm(X, axis=0)   # noqa: E731
        return nrm(parts[0] + parts[1] + parts[2]), nrm(parts[0]), nrm(parts[1]), nrm(parts[2])

    def _residuals(self, speed, s, Y, N, rigid):
        """Relative residual of each mode (``RESIDUAL_TOL``) and, if any is above, the corrections ``K~^-1 r``."""
        self._uses += 1
        eta = np.full(s.size, np.inf)
        if self._w is not None:
            r, a, b, c = self._norms(1, speed, s, Y)
            eta = r / np.maximum(a + b + c, 1e-300)
        eta = np.where(rigid, 0.0, eta)
        if np.any(eta > RESIDUAL_TOL):
            # the shift-inverted measure: terms of the size of the mode itself
            # however light or stiff the DOFs it leaves at rest
            r, a, b, c = self._norms(2, speed, s, Y)
            eta2 = r / np.maximum(a + b + c, 1e-300)
            if N.shape[1]:
                # the rigid-body rows apart (K~^-1 has none): s^2 a + s D_N. phi
                NM = N.T @ self._prods["M"]
                ND = N.T @ (self._prods["C"] + speed * self._prods["G"])
                MP, DP = NM @ (Y * s**2), ND @ (Y * s)
                rn = np.linalg.norm(MP + DP, axis=0)
                eta2 = np.maximum(eta2, rn / np.maximum(np.linalg.norm(MP, axis=0)
                                                        + np.linalg.norm(DP, axis=0), 1e-300))
            eta = np.where(rigid, 0.0, np.minimum(eta, eta2))
        corr = None
        if np.any(eta > RESIDUAL_TOL):
            a, b, c = self._terms(self._inverse_prods(), speed, s, Y)
            corr = a + b + c
        return eta, corr

    def _solve(self, speed: float, n_modes: int, max_enrich: int):
        model = self.model
        if self.null.shape[1]:
            _, _, K = _effective(model, speed)
            N = self.rigid_at(K)
        else:
            N = self.null
        for attempt in range(max_enrich + 1):
            r = self.reduced
            Mr = r["M"]
            Dr = r["C"] + speed * r["G"]
            Kr = r["K"] + speed * r["K_c"] + speed**2 * (r["K_w"] - r["M_ni"])
            Nr = self.V.T @ np.asarray(model.M @ N) if N.shape[1] else np.zeros((self.V.shape[1], 0))
            s_sel, Y_sel, rigid = low_modes(Mr, Dr, Kr, Nr, n_modes)
            eta, corr = self._residuals(speed, s_sel, Y_sel, N, rigid)
            bad = eta > RESIDUAL_TOL
            if not np.any(bad) or attempt == max_enrich:
                break
            # the correction K~^-1 r of each poor mode enlarges the basis (for
            # every speed after this one too)
            corr = corr[:, bad]
            added = self._extend(np.concatenate([corr.real, corr.imag], axis=1), rtol=ENRICH_RTOL)
            if added == 0:
                break
        return s_sel, self.V @ Y_sel, rigid, eta
