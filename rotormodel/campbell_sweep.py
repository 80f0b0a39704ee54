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

Every per-basis quantity is a dense matrix of the basis size: the products
``P = [M V, C V, G V, K V, K_c V, K_q V]`` (``K_q = K_w - M_ni``), their
transposed counterparts ``P_L`` and ``B = P_L^T K~^-1 P``, so that
``l^H K~^-1 r = c_L^H B c_R`` with ``c`` the stacks of speed and eigenvalue
multiples of ``y`` and ``z``: nothing of the model's size per speed.
"""

from __future__ import annotations

import functools
import threading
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
    low_modes,
    stiffness_null_space,
)

if TYPE_CHECKING:  # annotations only
    from .model import Model

LOST_MAC = 0.2
"""Below this modal assurance criterion a branch is considered lost (NaN)."""

EIG_RTOL = 1e-9
"""Largest accepted estimated relative eigenvalue error of a tracked projected
branch (the estimate of the module notes; a factor 10 below the 1e-8 the
sweep promises, for the estimate's own error)."""

WINDOW = 12
"""Most speeds whose reduced problems are solved in one stacked call. A basis
enlargement discards the rest of its window, so windows start short after
one (``FIRST_WINDOW``) and double while the basis holds: on the torsion-free
benchmark rotor the enlargements come at 4 of the first 26 speeds, and fixed
windows of 12 solved 84 speeds for 50."""

FIRST_WINDOW = 2
"""Speeds of the first window after the basis has grown (and of the sweep's first)."""

MAX_ENRICH = 6
"""Basis enlargements per speed before a branch is reported with a warning."""

SWEEP_ENRICH_RTOL = 1e-1
"""Corrections added to the basis of a sweep: directions below this share of
the largest new one (M-norm, outside the basis) are left out. Each speed is
certified on its own, so a direction left out comes back where it matters.
On the benchmark rotor 1e-2 against 1e-3 gave 28 against 29 vectors and a
fifth less time; 1e-1 keeps the 28 there and gives the torsion-free rotor 32
vectors where 1e-2 gave 34 (38 against 32 at 300 elements), with the same
number of enlargements."""

_NAMES = ("M", "C", "G", "K", "K_c", "K_q")


def _coefficients(s: np.ndarray, speed: float, names) -> list:
    """Multiples of a reduced vector that make ``Q(s) V y = P c`` (``s`` per mode)."""
    one = np.ones_like(s)
    c = {"M": s**2, "C": s, "G": speed * s, "K": one, "K_c": speed * one, "K_q": speed**2 * one}
    return [c[k] for k in names]


class _Certificate:
    """Per-basis matrices of the error estimate (module notes), rebuilt when the basis grows."""

    def __init__(self, solver: ProjectedSolver):
        blk = solver.model
        V = solver.V
        self.size = V.shape[1]
        derived = solver._derived
        mats = {"M": blk.M, "C": blk.C, "G": blk.G, "K": blk.K, "K_c": blk.K_c, "K_q": derived["K_q"]}
        if "names" not in derived:
            derived["names"] = [k for k in _NAMES if mats[k] is not None and mats[k].nnz
                                and abs(mats[k]).max() > 0]
        self.names = derived["names"]
        trans = derived["T"]
        for k in self.names:
            if k not in trans:
                trans[k] = mats[k].T.tocsr()
        P = np.concatenate([np.asarray(mats[k] @ V) for k in self.names], axis=1)
        PL = np.concatenate([np.asarray(trans[k] @ V) for k in self.names], axis=1)
        self._solver = solver
        self.inv_P = solver._inverse(P)
        self._PL = PL
        self._inv_PL = None
        self.B = PL.T @ self.inv_P

    def inv_PL(self) -> np.ndarray:
        if self._inv_PL is None:
            self._inv_PL = self._solver._inverse(self._PL)
        return self._inv_PL

    def stacks(self, s, speed, Y, Z):
        cr = np.concatenate([c * Y for c in _coefficients(s, speed, self.names)], axis=0)
        cl = np.concatenate([c * Z for c in _coefficients(np.conj(s), speed, self.names)], axis=0)
        return cr, cl


@functools.lru_cache(maxsize=64)
def _start(seed: int, k: int, m: int) -> np.ndarray:
    """The fixed random starts of :func:`_null_vectors` (read-only, kept: a window's shapes repeat)."""
    b = np.random.default_rng(seed).standard_normal((k, m, 1)) + 0j
    b.setflags(write=False)
    return b


def _null_vectors(A: np.ndarray, seed: int = 7, adjoint: bool = False) -> np.ndarray:
    """A null vector of each (numerically singular) ``A[i]``, by one step of inverse iteration.

    ``adjoint``: of each ``A[i]^H`` instead (left null vectors), solved as the
    conjugate of ``A[i]^T z = b`` on the transposed view: the same pivots and
    the same bits as solving with a conjugated copy, without that copy.

    ``A`` has shape ``(k, m, m)``, each ``A[i] = Q_r(s_i)`` at an eigenvalue
    ``s_i`` known to working precision. One solve with a random right-hand
    side multiplies the null direction by the inverse of the smallest singular
    value (round-off, ~1e-16 of the matrix) and any other by at most the
    inverse of the next (the gap): one step leaves the other directions at
    their ratio, round-off for any gap above 1e-8. Each matrix gets its own
    start, so that two equal matrices (a repeated eigenvalue) give two
    independent vectors of their common null space. An exactly singular
    matrix (a zero pivot, which LAPACK refuses) is shifted by 1e-14 of its
    largest entry and solved again. Returns ``(m, k)``.
    """
    k, m, _ = A.shape
    b = _start(seed, k, m)                  # real: its own conjugate
    At = A.transpose(0, 2, 1) if adjoint else A
    try:
        z = np.linalg.solve(At, b)
    except np.linalg.LinAlgError:
        At = At + (1e-14 * np.abs(At).max(axis=(1, 2)))[:, None, None] * np.eye(m)
        z = np.linalg.solve(At, b)
    if adjoint:
        z = np.conj(z)
    z = z / np.linalg.norm(z, axis=1, keepdims=True)
    return z[..., 0].T


def _qr_stack(Mr, Dr, Kr, s: np.ndarray) -> np.ndarray:
    """``Q_r(s_i) = s_i^2 M_r + s_i D_r + K_r`` stacked, shape ``(k, m, m)``."""
    s3 = s[:, None, None]
    return s3**2 * Mr + s3 * Dr + Kr


def _real_times(B: np.ndarray, C: np.ndarray) -> np.ndarray:
    """``B @ C[i]`` for a real matrix ``B`` and a complex stack ``C`` (``(W, n, k)``).

    As two real products of ``B`` with all the stack's columns at once: one
    large real GEMM each instead of ``W`` complex ones on a complex copy of ``B``.
    """
    W, n, k = C.shape
    C2 = C.transpose(1, 0, 2).reshape(n, W * k)
    out = B @ C2.real + 1j * (B @ C2.imag)
    return out.reshape(B.shape[0], W, k).transpose(1, 0, 2)


def _qr_stacks(Mr, Ds, Ks, sh: np.ndarray, out: np.ndarray | None = None,
               scratch: np.ndarray | None = None) -> np.ndarray:
    """``Q_r(s_ij) = s_ij^2 M_r + s_ij D_i + K_i`` for a window, shape ``(W, k, m, m)``.

    ``D``, ``K`` stacked per speed (``(W, m, m)``, real), ``sh`` the ``k``
    eigenvalues of each speed. Written as real and imaginary parts into one
    array: numpy's complex-times-real broadcasting over these stacks costs
    several times more (measured 4.6 against 1.0 ms for a window of 12 speeds,
    12 modes, 28 coordinates), for the same bits. ``out`` (complex) and
    ``scratch`` (real), of that shape, are reused if given.
    """
    W, k = sh.shape
    m = Mr.shape[0]
    A = np.empty((W, k, m, m), complex) if out is None else out
    tmp = np.empty((W, k, m, m)) if scratch is None else scratch
    s2 = sh**2
    Ar, Ai = A.real, A.imag
    np.multiply(s2.real[..., None, None], Mr, out=Ar)
    np.multiply(sh.real[..., None, None], Ds[:, None], out=tmp)
    Ar += tmp
    Ar += Ks[:, None]
    np.multiply(s2.imag[..., None, None], Mr, out=Ai)
    np.multiply(sh.imag[..., None, None], Ds[:, None], out=tmp)
    Ai += tmp
    return A


class _Workspace:
    """Flat arrays a sweep's windows reuse, by name, for stacks of any shape.

    A window's stacks are a megabyte or more each. Fresh ones come from new
    pages on the virtual machines measured (glibc returns freed large blocks
    to the system), and a first touch costs 5 microseconds a page or more: a
    sweep of the benchmark rotor took 1900 page faults and about a third more
    time before its stacks were kept. Each name holds one flat buffer that
    grows to the largest stack asked for and is viewed in the shape wanted,
    so a growing basis or window does not allocate again. Only one window
    uses them at a time (the arrays a window returns are its own).
    """

    def __init__(self) -> None:
        self._flat: dict = {}

    def get(self, name: str, shape: tuple, dtype=float) -> np.ndarray:
        """An uninitialized C-contiguous array of ``shape``, a view of the buffer ``name``."""
        dtype = np.dtype(dtype)
        need = int(np.prod(shape))
        flat = self._flat.get(name)
        if flat is None or flat.dtype != dtype or flat.size < need:
            flat = self._flat[name] = np.empty(need + need // 2, dtype)
        return flat[:need].reshape(shape)


CLUSTER_RTOL = 1e-7
"""Eigenvalues this close (relative) are one degenerate cluster, as in the
tracking's alignment of clusters (``rotormodel.campbell._align_clusters``)."""


def _left_vectors(Mr, Dr, Kr, s: np.ndarray, Y: np.ndarray, s_all: np.ndarray) -> np.ndarray:
    """Reduced left eigenvectors ``z`` (``z^H Q_r(s) = 0``) matched to the right ones ``Y``.

    For a simple eigenvalue the left null vector of ``Q_r(s)`` (inverse
    iteration). For one of a cluster of ``p`` (``s_all``, the candidates; an
    isotropic rotor at rest has its x and y modes twice each), the left
    eigenspace is ``p``-dimensional and a random vector of it could be nearly
    orthogonal to ``Q_r'(s) y``, which would inflate the estimate's
    denominator: there ``z`` is the projection of ``Q_r'(s) y`` onto that
    space, the left vector that pairs with ``y`` (biorthogonal to the other
    right vectors of the cluster).
    """
    A = np.conj(_qr_stack(Mr, Dr, Kr, s)).transpose(0, 2, 1)
    W = 2 * s * (Mr @ Y) + Dr @ Y                      # Q_r'(s) y
    p = np.count_nonzero(np.abs(s_all[None, :] - s[:, None]) <= CLUSTER_RTOL * np.abs(s)[:, None], axis=1)
    p = np.maximum(p, 1)
    Z = np.empty_like(W)
    m = Mr.shape[0]
    for q in np.unique(p):
        j = np.flatnonzero(p == q)
        Aj = A[j] + (1e-14 * np.abs(A[j]).max(axis=(1, 2)))[:, None, None] * np.eye(m)
        U = np.linalg.solve(Aj, np.random.default_rng(11).standard_normal((j.size, m, q)) + 0j)
        if q == 1:
            Z[:, j] = (U / np.linalg.norm(U, axis=1, keepdims=True))[..., 0].T
        else:
            U = np.linalg.qr(U)[0]                      # orthonormal basis of the left space
            w = W[:, j].T[..., None]
            Z[:, j] = (U @ (np.conj(U).transpose(0, 2, 1) @ w))[..., 0].T
    return Z


def reduced_low_modes(Mr: np.ndarray, Dr: np.ndarray, Kr: np.ndarray,
                      n_modes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lowest eigenpairs of the reduced ``(s^2 M_r + s D_r + K_r) y = 0``, no rigid-body mode.

    The eigenvalues are those of the companion matrix of ``mu = 1 / s``,
    ``[[0, I], [-K_r^-1 M_r, -K_r^-1 D_r]]`` (LAPACK ``geev`` without
    eigenvectors, balanced), whose largest ``mu`` are the lowest modes to full
    relative accuracy; the eigenvectors of the ``n_modes`` kept, by inverse
    iteration on ``Q_r(s)`` (``m x m``, not ``2m``): about half the cost of
    the eigenvectors of the whole companion matrix. Selection and order are
    those of :func:`rotormodel.modal.low_modes` (smallest ``|s|``, reported
    by ascending damped frequency).

    Parameters
    ----------
    Mr, Dr, Kr : numpy.ndarray
        Reduced mass [kg], damping (with the gyroscopic term) [N s/m] and
        stiffness [N/m] matrices, square of the basis size (generalized
        coordinates: units as the basis scales them).
    n_modes : int
        Number of modes kept.

    Returns
    -------
    s : numpy.ndarray
        The ``n_modes`` lowest eigenvalues [rad/s, complex].
    Y : numpy.ndarray
        Their right eigenvectors in the reduced coordinates, one per column.
    rigid : numpy.ndarray
        Rigid-body flags (all ``False``: ``K_r`` is nonsingular).

    Raises
    ------
    numpy.linalg.LinAlgError
        For a singular ``K_r``.
    """
    m = Mr.shape[0]
    # units where K_r is of order one (s = omega0 s^): no overflow for any SI data
    omega0 = np.sqrt(max(float(np.abs(Kr).max(initial=0.0)), 1e-300) / max(float(np.abs(Mr).max()), 1e-300))
    X = np.linalg.solve(Kr / omega0**2, np.concatenate([Mr, Dr / omega0], axis=1))
    T = np.zeros((2 * m, 2 * m))
    T[:m, m:] = np.eye(m)
    T[m:] = -X
    s = _select(np.linalg.eigvals(T), n_modes) * omega0
    Y = _null_vectors(_qr_stack(Mr, Dr / omega0, Kr / omega0**2, s / omega0))
    return s, Y, np.zeros(s.size, bool)


def _select(mu: np.ndarray, n_modes: int) -> np.ndarray:
    """The ``n_modes`` lowest ``s = 1 / mu`` in the order of :func:`rotormodel.modal.low_modes`."""
    mu = mu[np.abs(mu) > 1e-13 * np.abs(mu).max(initial=0.0)]
    s = 1.0 / mu
    imag_tol = 1e-9 * np.abs(s)
    idx = np.concatenate([np.flatnonzero(s.imag > imag_tol), np.flatnonzero(np.abs(s.imag) <= imag_tol)])
    idx = idx[np.argsort(np.abs(s[idx]), kind="stable")[:n_modes]]
    freq = np.where(np.abs(s[idx].imag) <= imag_tol[idx], 0.0, s[idx].imag)
    return s[idx[np.lexsort((np.abs(s[idx]), freq))]]


def _select_rows(mu: np.ndarray, n_modes: int) -> np.ndarray | None:
    """:func:`_select` of each row of ``mu`` (``(W, p)``), in one pass; ``None`` if a row has too few.

    The same choice and order: smallest ``|s|`` first, an oscillating mode
    before a real one of the same ``|s|``, then position; the chosen ones by
    ascending damped frequency, then ``|s|``.
    """
    a = np.abs(mu)
    valid = a > 1e-13 * a.max(axis=1, keepdims=True, initial=0.0)
    s = 1.0 / np.where(valid, mu, 1.0)
    mag = np.abs(s)
    imag_tol = 1e-9 * mag
    osc = valid & (s.imag > imag_tol)
    real = valid & (np.abs(s.imag) <= imag_tol)
    take = osc | real
    if np.any(np.count_nonzero(take, axis=1) < n_modes):
        return None
    pos = np.broadcast_to(np.arange(mu.shape[1]), mu.shape)
    order = np.lexsort((pos, real, np.where(take, mag, np.inf)), axis=-1)[:, :n_modes]
    sel = np.take_along_axis(s, order, axis=1)
    smag = np.take_along_axis(mag, order, axis=1)
    freq = np.where(np.abs(sel.imag) <= 1e-9 * smag, 0.0, sel.imag)
    return np.take_along_axis(sel, np.lexsort((smag, freq), axis=-1), axis=1)


_THREAD = threading.local()


def _workspace() -> _Workspace:
    """This thread's :class:`_Workspace`, kept between sweeps (a few megabytes)."""
    w = getattr(_THREAD, "workspace", None)
    if w is None:
        w = _THREAD.workspace = _Workspace()
    return w


class _ProjectedSweep:
    """One family block swept on its Ritz basis, with the tracked branches certified."""

    def __init__(self, solver: ProjectedSolver, n_comp: int, fixed: bool = False):
        self.solver = solver
        self.n_comp = n_comp      # candidates at the first speed, where the branches are chosen
        self.n_cand = n_comp      # candidates at the later speeds (:meth:`track`)
        self.hint = None          # candidates the last speed assigned: the batch estimates those
        self.fixed = fixed        # speed-independent: certified at the first speed, then kept
        self._cert = None
        self._win = None
        self._width = FIRST_WINDOW // 2
        self._work = _workspace()

    def track(self, n_branches: int) -> None:
        """After the first speed: the block holds ``n_branches`` branches.

        Its later candidates are those and the margin of the whole sweep's
        rule (``n + max(4, n // 2)``), applied to the block: a branch crosses
        only modes of its own block. The batch estimates the candidates in
        ``hint``, those the previous speed assigned (the same ones but where
        a branch crosses another mode; such a speed is estimated on its own).
        """
        self.n_cand = min(self.n_comp, n_branches + max(4, n_branches // 2))

    @property
    def M(self) -> np.ndarray:
        return self.solver.reduced["M"]

    def candidates(self, speed: float):
        sv = self.solver
        r = sv.reduced
        Dr = r["C"] + speed * r["G"]
        Kr = r["K"] + speed * r["K_c"] + speed**2 * (r["K_w"] - r["M_ni"])
        if sv.null.shape[1]:
            N = sv.rigid_at(sv.model.dynamic_matrices(speed)[2])
            Nr = sv.V.T @ np.asarray(sv.model.M @ N)
        else:
            Nr = np.zeros((sv.V.shape[1], 0))
        if Nr.shape[1] == 0:
            try:
                return reduced_low_modes(r["M"], Dr, Kr, self.n_cand)
            except np.linalg.LinAlgError:     # a zero-frequency mode at this speed
                pass
        return low_modes(r["M"], Dr, Kr, Nr, self.n_cand)

    def candidates_at(self, k: int, speeds: np.ndarray):
        """The candidates at ``speeds[k]``, from a batch over the next speeds (``WINDOW``)."""
        win = self._win
        if win is None or win["size"] != self.solver.V.shape[1] or not win["k0"] <= k < win["k1"]:
            grown = win is not None and win["size"] != self.solver.V.shape[1]
            self._width = FIRST_WINDOW if grown else min(2 * self._width, WINDOW)
            win = self._win = self._batch(k, speeds)
        if win is None:
            return self.candidates(float(speeds[k]))
        i = k - win["k0"]
        return win["s"][i], win["Y"][i], np.zeros(win["s"][i].size, bool)

    def estimate_at(self, k: int, speeds: np.ndarray, s, Y, rigid, assign):
        """:meth:`estimate` of the assigned modes, from the batch where it holds them."""
        win = self._win
        if (win is not None and win["size"] == self.solver.V.shape[1] and win["k0"] <= k < win["k1"]
                and not win["cluster"][k - win["k0"]] and not np.any(np.isnan(win["est"][k - win["k0"]][assign]))):
            return win["est"][k - win["k0"]][assign], None
        return self.estimate(float(speeds[k]), s[assign], Y[:, assign], rigid[assign], s)

    def _batch(self, k0: int, speeds: np.ndarray):
        """Candidates and their error estimates at the window's speeds from ``k0``, stacked.

        The per-speed work of :func:`reduced_low_modes` and :meth:`estimate`
        as stacked LAPACK calls (one ``geev``, one ``gesv`` per kind of
        vector): the reduced matrices are affine in the speed, so the stacks
        are sums of a few small matrices. ``None`` where the batch does not
        apply (rigid-body modes, a singular reduced stiffness): the caller
        solves speed by speed. The estimates hold for candidates outside
        degenerate clusters; a speed with a cluster is flagged and estimated
        after the tracking has aligned its vectors.
        """
        sv = self.solver
        if sv.null.shape[1]:
            return None
        ws = np.asarray(speeds[k0:k0 + self._width], float)
        W, nc = ws.size, self.n_cand
        cols = np.arange(nc) if self.hint is None else np.unique(self.hint[self.hint < nc])
        nl = cols.size
        r = sv.reduced
        m = sv.V.shape[1]
        w3 = ws[:, None, None]
        Mr = r["M"]
        Dr = r["C"] + w3 * r["G"]
        Kr = r["K"] + w3 * r["K_c"] + w3**2 * (r["K_w"] - r["M_ni"])
        om = np.sqrt(np.maximum(np.abs(Kr).max(axis=(1, 2)), 1e-300) / max(float(np.abs(Mr).max()), 1e-300))
        Ks, Ds = Kr / om[:, None, None] ** 2, Dr / om[:, None, None]
        wk = self._work
        rhs = wk.get("rhs", (W, m, 2 * m))
        rhs[:, :, :m] = Mr
        rhs[:, :, m:] = Ds
        try:
            X = np.linalg.solve(Ks, rhs)
        except np.linalg.LinAlgError:
            return None
        T = wk.get("T", (W, 2 * m, 2 * m))
        T[:, :m, :m] = 0.0
        T[:, :m, m:] = np.eye(m)
        np.negative(X, out=T[:, m:])
        sh = _select_rows(np.linalg.eigvals(T), nc)       # scaled eigenvalues s / om
        if sh is None:
            return None
        s = sh * om[:, None]
        A4 = _qr_stacks(Mr, Ds, Ks, sh, out=wk.get("A", (W, nc, m, m), complex),
                        scratch=wk.get("A_tmp", (W, nc, m, m)))
        Y = _null_vectors(A4.reshape(W * nc, m, m)).T.reshape(W, nc, m).transpose(0, 2, 1)
        Al = np.take(A4, cols, axis=1, out=wk.get("A_left", (W, nl, m, m), complex), mode="clip")
        Zl = _null_vectors(Al.reshape(W * nl, m, m), seed=11, adjoint=True).T.reshape(W, nl, m).transpose(0, 2, 1)
        Yl, sl = Y[:, :, cols], s[:, cols]
        if self._cert is None or self._cert.size != m:
            self._cert = _Certificate(sv)
        cert = self._cert
        cr = np.concatenate([c[:, None, :] * Yl for c in _coefficients(sl, ws[:, None], cert.names)], axis=1)
        cl = np.concatenate([c[:, None, :] * Zl for c in _coefficients(np.conj(sl), ws[:, None], cert.names)],
                            axis=1)
        num = np.abs(np.sum(np.conj(cl) * _real_times(cert.B, cr), axis=1))
        den = np.abs(sl) * np.abs(np.sum(np.conj(Zl) * (2 * sl[:, None, :] * (Mr @ Yl) + Dr @ Yl), axis=1))
        est = np.full((W, nc), np.nan)      # NaN: not estimated in the batch
        est[:, cols] = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.inf)
        Z = np.zeros_like(Y)
        Z[:, :, cols] = Zl
        close = np.abs(s[:, :, None] - s[:, None, :]) <= CLUSTER_RTOL * np.abs(s)[:, :, None]
        cluster = np.count_nonzero(close, axis=(1, 2)) > nc
        return {"k0": k0, "k1": k0 + W, "size": m, "s": s, "Y": Y, "Z": Z, "est": est, "cluster": cluster}

    def work_at(self, k: int, speed: float, assign: np.ndarray):
        """What :meth:`enrich` needs for the assigned modes at ``speeds[k]``, from the batch's vectors.

        For a speed whose estimates came from the batch (:meth:`estimate_at`
        returned them): its right and left vectors are those the estimates were
        built from, so no left vector is solved again.
        """
        win = self._win
        i = k - win["k0"]
        cert = self._cert
        s, Y, Z = win["s"][i][assign], win["Y"][i][:, assign], win["Z"][i][:, assign]
        return (cert, *cert.stacks(s, speed, Y, Z))

    def estimate(self, speed: float, s, Y, rigid, s_all):
        """Estimated relative eigenvalue error of each mode (module notes), and what enrichment needs."""
        sv = self.solver
        if self._cert is None or self._cert.size != sv.V.shape[1]:
            self._cert = _Certificate(sv)
        cert = self._cert
        r = sv.reduced
        Dr = r["C"] + speed * r["G"]
        Kr = r["K"] + speed * r["K_c"] + speed**2 * (r["K_w"] - r["M_ni"])
        Z = _left_vectors(r["M"], Dr, Kr, s, Y, s_all)
        cr, cl = cert.stacks(s, speed, Y, Z)
        num = np.abs(np.sum(np.conj(cl) * (cert.B @ cr), axis=0))
        den = np.abs(s) * np.abs(np.sum(np.conj(Z) * (2 * s * (r["M"] @ Y) + Dr @ Y), axis=0))
        # a zero denominator (no pairing of left and right vectors) certifies nothing
        est = np.where(rigid, 0.0, np.where(den > 0, num / np.where(den > 0, den, 1.0), np.inf))
        return est, (cert, cr, cl)

    def enrich(self, work, bad: np.ndarray) -> int:
        cert, cr, cl = work
        corr = np.concatenate([cert.inv_P @ cr[:, bad], cert.inv_PL() @ cl[:, bad]], axis=1)
        return self.solver._extend(np.concatenate([corr.real, corr.imag], axis=1), rtol=SWEEP_ENRICH_RTOL)

    def pad(self, Y: np.ndarray) -> np.ndarray:
        """Reduced coordinates on an earlier (smaller) basis, on the current one."""
        m = self.solver.V.shape[1]
        return Y if Y.shape[0] == m else np.concatenate([Y, np.zeros((m - Y.shape[0], Y.shape[1]))])

    def shapes_rows(self, rows: np.ndarray, Y: np.ndarray) -> np.ndarray:
        V = self.solver.V[rows]
        Y = self.pad(Y)
        return V @ Y.real + 1j * (V @ Y.imag)


def _independent_parts(block) -> list:
    """Index sets of the block's DOFs that no matrix couples, at any speed (connected components).

    The union of every matrix's pattern (mass, damping, gyroscopic,
    stiffnesses) is taken, so the parts hold at every speed.
    """
    from scipy.sparse.csgraph import connected_components

    pattern = None
    for name in ("M", "C", "G", "K", "K_w", "M_ni", "K_c"):
        X = getattr(block, name, None)
        if X is not None and X.nnz:
            X = abs(X)
            pattern = X if pattern is None else pattern + X
    if pattern is None:
        return [np.arange(block.n_dofs)]
    n_parts, label = connected_components(pattern, directed=False)
    return [np.flatnonzero(label == c) for c in range(n_parts)]


def _dense_candidates(block, speed: float, n_modes: int, parts: list | None = None):
    """Dense solve of a small block at ``speed``: ``(s, Phi, rigid)``.

    A block whose matrices fall apart into independent ``parts``
    (:func:`_independent_parts`: the axial and the torsional DOFs of a rotor
    without blades or discs that couple them) is solved part by part and the
    lowest ``n_modes`` of all parts kept, in the order of
    :func:`rotormodel.modal.low_modes`: the same modes, from eigen-problems of
    half the size (measured 3.9 against 9.3 ms for the 61-DOF axial-torsional
    block of the benchmark rotor). Each part as :func:`_dense_part`.
    """
    M, D, K = (X.toarray() for X in block.dynamic_matrices(speed))
    if parts is None or len(parts) == 1:
        return _dense_part(M, D, K, n_modes)
    n = M.shape[0]
    s_all, Phi_all, rigid_all = [], [], []
    for idx in parts:
        sub = np.ix_(idx, idx)
        s, Y, rigid = _dense_part(M[sub], D[sub], K[sub], min(n_modes, idx.size))
        Phi = np.zeros((n, s.size), complex)
        Phi[idx] = Y
        s_all.append(s)
        Phi_all.append(Phi)
        rigid_all.append(rigid)
    s, Phi, rigid = np.concatenate(s_all), np.concatenate(Phi_all, axis=1), np.concatenate(rigid_all)
    order = _merge_order(s, rigid, n_modes)
    return s[order], Phi[:, order], rigid[order]


def _dense_part(M: np.ndarray, D: np.ndarray, K: np.ndarray, n_modes: int):
    """Dense solve of ``(s^2 M + s D + K) phi = 0`` for its lowest modes: ``(s, Phi, rigid)``.

    Without rigid-body modes, by :func:`reduced_low_modes` (eigenvalues of the
    companion matrix, vectors by inverse iteration: measured 8.5 against 10.7
    ms with the companion's eigenvectors for the 61-DOF axial-torsional block
    of the benchmark rotor); with them, or for a singular stiffness, by
    :func:`rotormodel.modal.low_modes`, which deflates them exactly (vectors
    by inverse iteration too).
    """
    N = stiffness_null_space(K)
    if N.shape[1] == 0:
        try:
            return reduced_low_modes(M, D, K, n_modes)
        except np.linalg.LinAlgError:
            pass
    return low_modes(M, D, K, N, n_modes, vectors="inverse")


class _DenseSweep:
    """A small block (or ``method='dense'``), solved densely at every speed."""

    def __init__(self, block, n_comp: int, fixed: bool):
        self.block = block
        self.n_comp = n_comp
        self.M = block.M
        self.fixed = fixed        # speed-independent: the same modes at every speed
        self._memo = None
        self._parts = None

    def candidates(self, speed: float):
        if self.fixed and self._memo is not None:
            return self._memo
        if self._parts is None:
            self._parts = _independent_parts(self.block)
        out = _dense_candidates(self.block, speed, self.n_comp, self._parts)
        if self.fixed:
            self._memo = out
        return out

    def pad(self, Y):
        return Y

    def shapes_rows(self, rows, Y):
        return Y[rows]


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
    return _ProjectedSweep(solver, k, fixed=blk.speed_independent)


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
            if pos.size == 0:
                continue
            for attempt in range(MAX_ENRICH + 1):
                if k == 0 or not sw.fixed:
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
                elif sw.fixed:
                    # the same modes at every speed: the branches stay where they are
                    s, Y, rigid = last[b]
                    assign, mk = assign_of[b], np.ones(pos.size)
                    break
                else:
                    P = sw.pad(prev[b])
                    Yal = align(P, s, Y, sw.M)
                    Mac = mac_of(P, Yal, sw.M)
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
                    break
                if work is None:          # estimated in the batch: the corrections from its vectors
                    work = sw.work_at(k, speed, assign)
                with _refuse_absurd(model):
                    if sw.enrich(work, bad) == 0:
                        worst = max(worst, float(est.max(initial=0.0)))
                        break
            if not (np.all(np.isfinite(s)) and np.all(np.isfinite(Y))):
                raise ValueError("campbell: the eigen-solvers return non-finite modes on this model; "
                                 "allowed: physical SI values")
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
