"""Small dense eigen-problems of a projected model: companion eigenvalues, null vectors, stacks.

The reduced problems of a Campbell sweep (:mod:`rotormodel.campbell_sweep`)
are small (tens of coordinates) and many (one per speed and candidate), so
they are solved as stacks in single LAPACK calls; these are the pieces, and
the buffers those stacks live in.
"""

from __future__ import annotations

import functools
import threading

import numpy as np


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


def _qr_stacks(Mr, Ds, Ks, sh: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``Q_r(s_ij) = (s_ij M_r + D_i) s_ij + K_i`` for a window, shape ``(W, k, m, m)``.

    ``D``, ``K`` stacked per speed (``(W, m, m)``, real), ``sh`` the ``k``
    eigenvalues of each speed, ``Mr`` ``None`` for the identity; ``out`` (complex, of that shape) is reused if
    given. Horner's form in place, each matrix seen as a row of ``m^2``
    entries: numpy's broadcasting of a complex factor over ``(m, m)`` blocks
    with temporaries cost several times more (measured at 12 speeds, 10
    modes, 32 coordinates: 0.62 ms against 1.49 ms for the real and
    imaginary parts written apart, and 4.6 ms at first).
    """
    W, k = sh.shape
    m = Ks.shape[1]
    A = np.empty((W, k, m, m), complex) if out is None else out
    A2 = A.reshape(W, k, m * m)
    s3 = sh[..., None]
    if Mr is None:          # the identity: s (s I + D) + K = s D + K, s^2 added on the diagonal
        np.multiply(s3, Ds.reshape(W, 1, m * m), out=A2)
        np.add(A2, Ks.reshape(W, 1, m * m), out=A2)
        A2[:, :, ::m + 1] += s3 * s3
        return A
    np.multiply(s3, Mr.reshape(1, 1, m * m), out=A2)
    np.add(A2, Ds.reshape(W, 1, m * m), out=A2)
    np.multiply(A2, s3, out=A2)
    np.add(A2, Ks.reshape(W, 1, m * m), out=A2)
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


def _left_vectors(Mr, Dr, Kr, s: np.ndarray, Y: np.ndarray, s_all: np.ndarray,
                  parity: np.ndarray | None = None) -> np.ndarray:
    """Reduced left eigenvectors ``z`` (``z^H Q_r(s) = 0``) matched to the right ones ``Y``.

    For a simple eigenvalue the left null vector of ``Q_r(s)`` (inverse
    iteration). For one of a cluster of ``p`` (``s_all``, the candidates; an
    isotropic rotor at rest has its x and y modes twice each), the left
    eigenspace is ``p``-dimensional and a random vector of it could be nearly
    orthogonal to ``Q_r'(s) y``, which would inflate the estimate's
    denominator: there ``z`` is the projection of ``Q_r'(s) y`` onto that
    space, the left vector that pairs with ``y`` (biorthogonal to the other
    right vectors of the cluster). ``parity``: the signature ``S_r`` of a
    plane parity (:mod:`rotormodel.parity`), where a simple eigenvalue's left
    vector is ``S_r conj(y)`` without a solve (a cluster's is still
    projected: ``y^T S_r Q_r'(s) y`` vanishes for a whirling combination of
    an isotropic pair).
    """
    A = np.conj(_qr_stack(Mr, Dr, Kr, s)).transpose(0, 2, 1)
    W = 2 * s * (Mr @ Y) + Dr @ Y                      # Q_r'(s) y
    p = np.count_nonzero(np.abs(s_all[None, :] - s[:, None]) <= CLUSTER_RTOL * np.abs(s)[:, None], axis=1)
    p = np.maximum(p, 1)
    Z = np.empty_like(W)
    m = Mr.shape[0]
    for q in np.unique(p):
        j = np.flatnonzero(p == q)
        if q == 1 and parity is not None:
            Z[:, j] = parity[:, None] * np.conj(Y[:, j])
            continue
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


def _select_rows(mu: np.ndarray, n_modes: int, with_next: bool = False):
    """:func:`_select` of each row of ``mu`` (``(W, p)``), in one pass; ``None`` if a row has too few.

    The same choice and order: smallest ``|s|`` first, an oscillating mode
    before a real one of the same ``|s|``, then position; the chosen ones by
    ascending damped frequency, then ``|s|``. ``with_next``: also the ``|s|``
    of the first mode left out, per row (``inf`` where there is none), as
    ``(s, next)``.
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
    ranked = np.lexsort((pos, real, np.where(take, mag, np.inf)), axis=-1)
    order = ranked[:, :n_modes]
    sel = np.take_along_axis(s, order, axis=1)
    smag = np.take_along_axis(mag, order, axis=1)
    freq = np.where(np.abs(sel.imag) <= 1e-9 * smag, 0.0, sel.imag)
    out = np.take_along_axis(sel, np.lexsort((smag, freq), axis=-1), axis=1)
    if not with_next:
        return out
    if ranked.shape[1] > n_modes:
        nxt = np.take_along_axis(np.where(take, mag, np.inf), ranked[:, n_modes:n_modes + 1], axis=1)[:, 0]
    else:
        nxt = np.full(mu.shape[0], np.inf)
    return out, nxt


_THREAD = threading.local()


def _workspace() -> _Workspace:
    """This thread's :class:`_Workspace`, kept between sweeps (a few megabytes)."""
    w = getattr(_THREAD, "workspace", None)
    if w is None:
        w = _THREAD.workspace = _Workspace()
    return w
