"""Damped eigen-analysis of the assembled model at a spin speed.

Two solvers, chosen by size:

* dense: the first-order (state) form of the whole model, for small models;
* projected: a Ritz basis of the lowest undamped modes (sparse shift-invert)
  enriched with the Krylov vectors that speed, damping and the speed-dependent
  stiffness excite (``K^-1 G phi``, ``K^-1 C phi``, ...), on which the
  gyroscopic, damped problem is solved densely. Each requested eigenpair is
  checked against the full sparse matrices (residual in the ``M^-1`` norm);
  where a residual is too large the basis is enriched with the corrected
  vectors and the solve repeated.

The basis does not depend on speed, so a Campbell sweep projects the matrices
once and pays only a small dense eigen-solve per speed.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .dofs import AXIAL_TORSIONAL, LATERAL, DofMap

DENSE_LIMIT = 120
"""Models with at most this many DOFs are solved densely."""

RESIDUAL_TOL = 1e-6
"""Largest accepted relative residual of a projected mode:
``||r|| / (||s^2 M phi|| + ||s D phi|| + ||K phi||)`` in the ``M^-1`` norm."""


# ---------------------------------------------------------------------------
# result


@dataclass(frozen=True)
class ModalResult:
    """Modes of a model at one spin speed.

    Attributes
    ----------
    speed : float
        Spin speed [rad/s].
    eigenvalues : ndarray of complex
        ``s = -zeta omega_n + i omega_d`` [rad/s], one per mode (the member of
        each conjugate pair with ``Im(s) >= 0``).
    frequencies_hz : ndarray
        Damped natural frequencies ``Im(s) / 2 pi`` [Hz], ascending.
    damping_ratio : ndarray
        ``-Re(s) / |s|`` [-] (0 for rigid-body modes).
    log_decrement : ndarray
        ``-2 pi Re(s) / Im(s)`` [-] (``inf`` for overdamped, 0 for rigid-body).
    family : tuple of str
        ``"lateral"`` or ``"axial-torsional"``, by kinetic-energy share.
    whirl : tuple of (str or None)
        ``"forward"`` / ``"backward"`` for lateral modes with an elliptic
        orbit at the dominant node; ``None`` for axial-torsional modes, planar
        orbits and at zero speed.
    mode_shapes : ndarray of complex, shape (n_dofs, n_modes)
        Eigenvectors on the free DOFs, mass-normalized, largest entry real.
    dofs : DofMap
        Labels of the rows of ``mode_shapes``.
    is_rigid_body : ndarray of bool
        Zero-frequency (rigid-body) modes.
    kinetic_share : dict
        Share of the modal kinetic energy per component (``"shaft"``, a
        blade-row or disc name), arrays over modes.
    dominant : tuple of str
        Per mode, the component holding most of the kinetic energy; a blade
        row or disc carries its nodal diameter, e.g. ``"row1 (1 ND)"``.
    """

    speed: float
    eigenvalues: np.ndarray
    frequencies_hz: np.ndarray
    damping_ratio: np.ndarray
    log_decrement: np.ndarray
    family: tuple
    whirl: tuple
    mode_shapes: np.ndarray
    dofs: DofMap
    is_rigid_body: np.ndarray
    kinetic_share: dict = field(default_factory=dict)
    dominant: tuple = ()
    node_positions: np.ndarray | None = None
    all_dofs: DofMap | None = None
    free: np.ndarray | None = None
    transformation: object = None

    @property
    def n_modes(self) -> int:
        return self.eigenvalues.size

    @property
    def n_rigid_body(self) -> int:
        """Number of zero-frequency (rigid-body) modes reported."""
        return int(np.count_nonzero(self.is_rigid_body))

    @property
    def undamped_frequencies_hz(self) -> np.ndarray:
        """``|s| / 2 pi`` [Hz]."""
        return np.abs(self.eigenvalues) / (2 * np.pi)

    def shape(self, mode: int, label: str) -> complex:
        """Complex amplitude of DOF ``label`` in mode ``mode``.

        0 for a constrained DOF; for a dependent one (the root of a blade
        row on a flexible disc) the value the transition gives it.
        """
        if label in self.dofs:
            return complex(self.mode_shapes[self.dofs.index(label), mode])
        if self.all_dofs is not None and label in self.all_dofs:
            if self.transformation is None:
                return 0.0j
            row = self.transformation[[self.all_dofs.index(label)], :]
            return complex(np.asarray(row @ self.mode_shapes[:, mode]).ravel()[0])
        self.dofs.index(label)  # raises with the list of labels
        raise AssertionError

    def shaft_deflection(self, mode: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Node positions [m] and complex ``x``, ``y`` amplitudes along the shaft."""
        n_nodes = self.node_positions.size
        x = np.array([self.shape(mode, f"x_{n}") for n in range(n_nodes)])
        y = np.array([self.shape(mode, f"y_{n}") for n in range(n_nodes)])
        return self.node_positions, x, y

    def table(self) -> str:
        """A plain-text table of the modes."""
        rows = [f"{'mode':>4} {'freq [Hz]':>12} {'zeta [-]':>10} {'family':>16} {'whirl':>9}  dominant"]
        for i in range(self.n_modes):
            dom = "rigid body" if self.is_rigid_body[i] else (self.dominant[i] if self.dominant else "")
            rows.append(f"{i:>4} {self.frequencies_hz[i]:>12.4f} {self.damping_ratio[i]:>10.3e} "
                        f"{self.family[i]:>16} {str(self.whirl[i] or '-'):>9}  {dom}")
        return "\n".join(rows)

    def plot(self, mode: int = 0, ax=None):
        """Plot the lateral deflection of mode ``mode`` along the shaft.

        Shows ``Re`` of the ``x`` and ``y`` amplitudes (at the instant of the
        largest ``x``) and the orbit envelope ``sqrt(|x|^2 + |y|^2)``.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 3.5))
        z, x, y = self.shaft_deflection(mode)
        scale = max(np.max(np.abs(x)), np.max(np.abs(y)), 1e-300)
        ax.plot(z, np.real(x) / scale, "o-", label="x")
        ax.plot(z, np.real(y) / scale, "s--", label="y")
        env = np.sqrt(np.abs(x) ** 2 + np.abs(y) ** 2) / scale
        ax.fill_between(z, -env, env, color="0.85", label="orbit envelope")
        whirl = self.whirl[mode] or "-"
        ax.set_title(f"mode {mode}: {self.frequencies_hz[mode]:.2f} Hz, {self.family[mode]}, "
                     f"whirl {whirl}, speed {self.speed:.1f} rad/s")
        ax.set_xlabel("axial position z [m]")
        ax.set_ylabel("normalized deflection [-]")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.legend(loc="best", fontsize="small")
        return ax


# ---------------------------------------------------------------------------
# solvers


def _start_vector(n: int) -> np.ndarray:
    """A fixed ARPACK start vector: the same model gives the same results every run."""
    return np.random.default_rng(12345).standard_normal(n)


def _effective(model, speed: float) -> tuple[sp.csr_array, sp.csr_array, sp.csr_array]:
    return model.dynamic_matrices(speed)


def _quadratic_eig_dense(M: np.ndarray, D: np.ndarray, K: np.ndarray):
    """All eigenpairs of ``(s^2 M + s D + K) phi = 0`` via the state form."""
    n = M.shape[0]
    Minv_K = la.solve(M, K, assume_a="pos") if _is_spd(M) else la.solve(M, K)
    Minv_D = la.solve(M, D, assume_a="pos") if _is_spd(M) else la.solve(M, D)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv_K, -Minv_D]])
    s, V = la.eig(A)
    return s, V[:n, :]


def _is_spd(M: np.ndarray) -> bool:
    try:
        np.linalg.cholesky(M)
        return True
    except np.linalg.LinAlgError:
        return False


def _select(s: np.ndarray, V: np.ndarray, n_modes: int, zero_tol: float):
    """Pick one eigenvalue per conjugate pair, lowest frequency first.

    Zero eigenvalues (rigid-body modes) come in pairs; each pair is one
    reported zero-frequency mode. Overdamped (real, non-zero) eigenvalues are
    reported individually with frequency 0.
    """
    is_zero = np.abs(s) < zero_tol
    n_zero = int(np.count_nonzero(is_zero))
    n_rigid = (n_zero + 1) // 2
    zi = np.flatnonzero(is_zero)
    Vz = V[:, zi]
    # orthonormal representatives of the rigid-body subspace
    if n_rigid:
        Vr = np.concatenate([Vz.real, Vz.imag], axis=1)
        U, sv, _ = la.svd(Vr, full_matrices=False)
        rank = max(1, int(np.sum(sv > 1e-8 * sv[0])))
        rigid_vecs = U[:, :min(n_rigid, rank)].astype(complex)
        n_rigid = rigid_vecs.shape[1]
    else:
        rigid_vecs = np.zeros((V.shape[0], 0), complex)
    rest = ~is_zero
    im = s.imag
    imag_tol = 1e-9 * np.abs(s)
    osc = rest & (im > imag_tol)
    real = rest & (np.abs(im) <= imag_tol)
    idx = np.concatenate([np.flatnonzero(osc), np.flatnonzero(real)])
    # the lowest modes are those of smallest natural frequency |s| (so that
    # heavily overdamped modes far away do not crowd out oscillating ones);
    # they are then reported in ascending damped frequency
    n_take = max(0, n_modes - n_rigid)
    idx = idx[np.argsort(np.abs(s[idx]), kind="stable")[:n_take]]
    freq = np.where(np.abs(s[idx].imag) <= imag_tol[idx], 0.0, s[idx].imag)
    idx = idx[np.lexsort((np.abs(s[idx]), freq))]
    s_out = np.concatenate([np.zeros(n_rigid, complex), s[idx]])
    V_out = np.concatenate([rigid_vecs, V[:, idx]], axis=1)
    rigid = np.zeros(s_out.size, bool)
    rigid[:n_rigid] = True
    real_out = np.zeros(s_out.size, bool)
    real_out[n_rigid:] = np.abs(s[idx].imag) <= imag_tol[idx]
    return s_out[:n_modes], V_out[:, :n_modes], rigid[:n_modes], real_out[:n_modes]


@dataclass
class RitzBasis:
    """An M-orthonormal Ritz basis and the model's matrices projected on it."""

    V: np.ndarray
    omega_top: float
    reduced: dict

    @property
    def size(self) -> int:
        return self.V.shape[1]


class ProjectedSolver:
    """Ritz-basis eigen-solver for one model, reusable across speeds."""

    def __init__(self, model, n_modes: int):
        from ._threads import single_threaded_blas

        with single_threaded_blas():
            self._build(model, n_modes)

    def _build(self, model, n_modes: int) -> None:
        self.model = model
        n = model.n_dofs
        self.n_modes = n_modes
        M = model.M.tocsc()
        Ks = (0.5 * (model.K + model.K.T)).tocsc()
        d = Ks.diagonal()
        m = M.diagonal()
        # positive shift keeps K + shift M non-singular for free-free rotors
        self.shift = 1e-8 * float(np.median(np.abs(d[d != 0]) / m[d != 0])) if np.any(d) else 1.0
        self._lu = spla.splu((Ks + self.shift * M).tocsc())
        self._lu_M = spla.splu(M)
        k = min(n - 2, max(2 * n_modes + 10, 24))
        lam, Phi = spla.eigsh(Ks, k=k, M=M, sigma=-self.shift, which="LM", v0=_start_vector(n))
        order = np.argsort(lam)
        lam, Phi = lam[order], Phi[:, order]
        blocks = [Phi]
        extra = [model.K_c] if getattr(model, "K_c", None) is not None else []
        for X in [model.G, model.C, model.K_w, model.M_ni, model.K - Ks] + extra:
            if X.nnz and abs(X).max() > 0:
                blocks.append(self._lu.solve(np.asarray(X @ Phi)))
        self.omega_top = float(np.sqrt(max(lam[-1], 0.0)))
        self.V = np.zeros((n, 0))
        self._extend(np.concatenate(blocks, axis=1))

    def _extend(self, W: np.ndarray) -> int:
        """Append the M-orthonormalized part of ``W`` not yet in the basis.

        A direction whose part outside the basis is below 1e-7 of the
        largest column of ``W`` (M-norm) is round-off of a vector already in
        the basis: normalizing it would add a near-copy of a basis vector and
        make the reduced mass matrix singular, so it is dropped.
        """
        M = self.model.M
        W = np.asarray(W, float)
        scale = float(np.max(np.einsum("ij,ij->j", W, np.asarray(M @ W)), initial=0.0))
        for _ in range(2):  # two Gram-Schmidt passes against the current basis
            if self.V.shape[1]:
                W = W - self.V @ (self.V.T @ (M @ W))
        G = W.T @ (M @ W)
        G = 0.5 * (G + G.T)
        lam, Q = la.eigh(G)
        keep = (lam > 1e-12 * max(lam.max(), 1e-300)) & (lam > 1e-14 * scale)
        if not np.any(keep):
            return 0
        Wn = W @ (Q[:, keep] / np.sqrt(lam[keep]))
        if self.V.shape[1]:  # a last pass: orthonormal to working accuracy
            Wn = Wn - self.V @ (self.V.T @ (M @ Wn))
            Gn = Wn.T @ (M @ Wn)
            L = np.linalg.cholesky(0.5 * (Gn + Gn.T))
            Wn = la.solve_triangular(L, Wn.T, lower=True).T
        self.V = np.concatenate([self.V, Wn], axis=1)
        mats = {}
        for name in ("M", "C", "G", "K", "K_w", "M_ni", "K_c"):
            X = getattr(self.model, name, None)
            if X is None:
                mats[name] = np.zeros((self.V.shape[1], self.V.shape[1]))
                continue
            mats[name] = self.V.T @ np.asarray(X @ self.V)
        mats["M"] = 0.5 * (mats["M"] + mats["M"].T)
        self.reduced = mats
        return int(np.count_nonzero(keep))

    def _minv_norm(self, X: np.ndarray) -> np.ndarray:
        Y = self._lu_M.solve(np.ascontiguousarray(X.real)) + 1j * self._lu_M.solve(np.ascontiguousarray(X.imag))
        return np.sqrt(np.abs(np.sum(np.conj(X) * Y, axis=0)))

    def solve(self, speed: float, n_modes: int, max_enrich: int = 4):
        from ._threads import single_threaded_blas

        with single_threaded_blas():
            return self._solve(speed, n_modes, max_enrich)

    def _solve(self, speed: float, n_modes: int, max_enrich: int):
        model = self.model
        M, D, K = _effective(model, speed)
        for attempt in range(max_enrich + 1):
            r = self.reduced
            Mr = r["M"]
            Dr = r["C"] + speed * r["G"]
            Kr = r["K"] + speed * r["K_c"] + speed**2 * (r["K_w"] - r["M_ni"])
            s, Y = _quadratic_eig_dense(Mr, Dr, Kr)
            zero_tol = 1e-6 * max(self.omega_top, 1e-300)
            s_sel, Y_sel, rigid, _ = _select(s, Y, n_modes, zero_tol)
            Phi = self.V @ Y_sel
            # residual check on the full matrices, relative to the size of the
            # mode's own inertia, damping and stiffness terms (M^-1 norm)
            Mp, Dp, Kp = (M @ Phi) * s_sel**2, (D @ Phi) * s_sel, K @ Phi
            R = Mp + Dp + Kp
            norm = self._minv_norm
            scale = np.maximum(norm(Mp) + norm(Dp) + norm(Kp), 1e-300)
            eta = np.where(rigid, 0.0, norm(R) / scale)
            bad = eta > RESIDUAL_TOL
            if not np.any(bad) or attempt == max_enrich:
                break
            corr = self._lu.solve(R[:, bad].real) + 1j * self._lu.solve(R[:, bad].imag)
            added = self._extend(np.concatenate([corr.real, corr.imag], axis=1))
            if added == 0:
                break
        if np.any(bad):
            warnings.warn(f"modes at speed {speed} rad/s: {int(bad.sum())} projected modes kept a "
                          f"relative residual above {RESIDUAL_TOL:g} (max {eta.max():.2e})",
                          RuntimeWarning, stacklevel=3)
        return s_sel, Phi, rigid, Y_sel


def dense_modes(model, speed: float, n_modes: int):
    """All-DOF dense solve; returns selected eigenvalues, vectors, rigid flags."""
    from contextlib import nullcontext

    from ._threads import single_threaded_blas

    M, D, K = _effective(model, speed)
    # threads pay off only for large dense problems
    with single_threaded_blas() if model.n_dofs <= 1000 else nullcontext():
        s, V = _quadratic_eig_dense(M.toarray(), D.toarray(), K.toarray())
    zero_tol = 1e-7 * max(np.max(np.abs(s)), 1e-300)
    s_sel, V_sel, rigid, _ = _select(s, V, n_modes, zero_tol)
    return s_sel, V_sel, rigid


# ---------------------------------------------------------------------------
# post-processing


def _normalize(Phi: np.ndarray, M) -> np.ndarray:
    """Mass-normalize and rotate each column so that its largest entry is real."""
    Phi = np.array(Phi, dtype=complex)
    m = np.sqrt(np.abs(np.sum(np.conj(Phi) * (M @ Phi), axis=0)))
    Phi /= np.where(m > 0, m, 1.0)
    k = np.argmax(np.abs(Phi), axis=0)
    ph = Phi[k, np.arange(Phi.shape[1])]
    Phi *= np.conj(ph) / np.where(np.abs(ph) > 0, np.abs(ph), 1.0)
    return Phi


def _families_and_shares(Phi: np.ndarray, M, dofs: DofMap):
    e = np.real(np.conj(Phi) * (M @ Phi))
    tot = np.maximum(np.abs(e.sum(axis=0)), 1e-300)
    lat = dofs.mask(family=LATERAL)
    lat_share = e[lat].sum(axis=0) / tot
    family = tuple(LATERAL if f > 0.5 else AXIAL_TORSIONAL for f in lat_share)
    shares = {}
    for comp in dict.fromkeys(dofs.components):
        shares[comp] = e[dofs.mask(component=comp)].sum(axis=0) / tot
    return family, shares


def _whirl(Phi: np.ndarray, s: np.ndarray, family, dofs: DofMap, speed: float, rigid):
    """Whirl direction from the orbit at the node of largest lateral amplitude."""
    out = []
    pairs = _lateral_pairs(dofs)
    if not pairs or speed == 0.0:
        return tuple(None for _ in range(Phi.shape[1]))
    a_idx = np.array([p[0] for p in pairs])
    b_idx = np.array([p[1] for p in pairs])
    b_sign = np.array([p[2] for p in pairs])
    for j in range(Phi.shape[1]):
        if family[j] != LATERAL or rigid[j] or s[j].imag <= 0:
            out.append(None)
            continue
        X = Phi[a_idx, j]
        Y = Phi[b_idx, j] * b_sign
        amp = np.abs(X) ** 2 + np.abs(Y) ** 2
        k = int(np.argmax(amp))
        ell = 2.0 * np.imag(X[k] * np.conj(Y[k])) / max(amp[k], 1e-300)
        if abs(ell) < 1e-3:
            out.append(None)
        else:
            out.append("forward" if ell > 0 else "backward")
    return tuple(out)


def _lateral_pairs(dofs: DofMap):
    """Pairs (index of a, index of b, sign) with ``a + i sign b`` whirling like ``x + i y``."""
    return list(dofs.pairs)


def _split_rigid(Phi: np.ndarray, rigid: np.ndarray, dofs: DofMap) -> np.ndarray:
    """Re-express the rigid-body subspace family by family.

    The eigen-solver returns an arbitrary basis of the (degenerate) zero
    eigenvalue; lateral and axial-torsional motions are decoupled, so each
    rigid-body mode can be made to belong to one family.
    """
    ri = np.flatnonzero(rigid)
    if ri.size == 0:
        return Phi
    R = Phi[:, ri]
    per_family = {}
    for fam in (LATERAL, AXIAL_TORSIONAL):
        m = dofs.mask(family=fam)
        if not np.any(m):
            continue
        Rf = np.where(m[:, None], R, 0.0)
        U, sv, _ = la.svd(np.concatenate([Rf.real, Rf.imag], axis=1), full_matrices=False)
        keep = sv > 1e-6 * max(sv.max(initial=0.0), 1e-300)
        per_family[fam] = U[:, keep]
    # More null directions than zero-frequency modes happen for a spinning free
    # rotor: the two tilts are one zero-frequency precession (the other became
    # the nutation). Axial and torsional rigid motions always stay zero modes,
    # so the lateral family gives way; columns come lateral first, then
    # axial-torsional, so that the order does not depend on the solver.
    at = per_family.get(AXIAL_TORSIONAL, np.zeros((R.shape[0], 0)))[:, : ri.size]
    lat = per_family.get(LATERAL, np.zeros((R.shape[0], 0)))[:, : ri.size - at.shape[1]]
    C = np.concatenate([lat, at], axis=1)
    Phi = Phi.copy()
    Phi[:, ri[: C.shape[1]]] = C
    return Phi


def build_result(model, speed: float, s: np.ndarray, Phi: np.ndarray, rigid: np.ndarray) -> ModalResult:
    s = np.where(rigid, 0.0, s)
    Phi = _split_rigid(np.asarray(Phi, complex), rigid, model.dofs)
    Phi = _normalize(Phi, model.M)
    family, shares = _families_and_shares(Phi, model.M, model.dofs)
    whirl = _whirl(Phi, s, family, model.dofs, speed, rigid)
    freq = np.maximum(s.imag, 0.0) / (2 * np.pi)
    mag = np.abs(s)
    zeta = np.where(mag > 0, -s.real / np.where(mag > 0, mag, 1.0), 0.0)
    # round-off of an undamped conservative system is ~1e-14; it is not damping
    noise = np.abs(zeta) < 1e-11
    zeta = np.where(noise, 0.0, zeta)
    s = np.where(noise, 1j * s.imag, s)
    with np.errstate(divide="ignore", invalid="ignore"):
        logdec = np.where(rigid, 0.0, np.where(s.imag > 0, -2 * np.pi * s.real / s.imag, np.inf))
    comps = list(shares)
    dominant = []
    for j in range(Phi.shape[1]):
        c = comps[int(np.argmax([shares[k][j] for k in comps]))]
        if c != "shaft":
            c += " (0 ND)" if family[j] == AXIAL_TORSIONAL else " (1 ND)"
        dominant.append(c)
    return ModalResult(
        speed=float(speed), eigenvalues=s, dominant=tuple(dominant), frequencies_hz=freq, damping_ratio=zeta,
        log_decrement=logdec, family=family, whirl=whirl, mode_shapes=Phi, dofs=model.dofs,
        is_rigid_body=np.asarray(rigid, bool), kinetic_share=shares,
        node_positions=model.node_positions, all_dofs=model.all_dofs, free=model.free,
        transformation=getattr(model, "transformation", None),
    )
