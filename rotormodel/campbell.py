"""Campbell diagram: modes tracked across speeds and critical speeds."""

from __future__ import annotations

import dataclasses
import sys
from dataclasses import dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np
import scipy.sparse as sp

from .campbell_sweep import LOST_MAC, sweep_by_blocks
from .modal import sweep_point

if TYPE_CHECKING:  # annotations only
    from matplotlib.axes import Axes
    from numpy.typing import ArrayLike

    from .model import Model



@dataclass(frozen=True)
class CriticalSpeed:
    """A crossing of a branch with the excitation line ``order * speed``."""

    branch: int
    order: float
    speed: float
    frequency_hz: float
    whirl: str | None
    family: str

    @property
    def speed_rpm(self) -> float:
        return self.speed * 60.0 / (2 * np.pi)


@dataclass(frozen=True)
class CampbellResult:
    """Tracked modal branches over a speed sweep.

    Attributes
    ----------
    speeds : ndarray
        Spin speeds [rad/s], shape ``(n_speeds,)``.
    frequencies_hz, damping_ratio : ndarray
        Shape ``(n_speeds, n_branches)``; NaN where a branch was lost.
    eigenvalues : ndarray of complex
        Same shape [rad/s].
    mac : ndarray
        Modal assurance criterion of each branch with its previous speed.
    whirl : tuple
        Per branch: the whirl seen at most speeds > 0 (``None`` if never).
    family : tuple
        Per branch, at the first speed.
    """

    speeds: np.ndarray
    frequencies_hz: np.ndarray
    damping_ratio: np.ndarray
    eigenvalues: np.ndarray
    mac: np.ndarray
    whirl: tuple
    family: tuple
    whirl_per_speed: tuple

    @property
    def n_branches(self) -> int:
        return self.frequencies_hz.shape[1]

    def critical_speeds(self, orders: Sequence[float] = (1.0,),
                        families: Sequence[str] = ("lateral",)) -> list[CriticalSpeed]:
        """Crossings of each branch with the lines ``order * speed / (2 pi)`` [Hz].

        Parameters
        ----------
        orders : sequence of float
            Excitation orders (1 = synchronous, unbalance).
        families : sequence of str
            Branch families to consider; lateral by default, since unbalance
            excites lateral modes (pass ``("lateral", "axial-torsional")`` for
            all crossings).

        Linear interpolation between the sweep points; the rigid-body branches
        (identically zero) are skipped.
        """
        out = []
        w = self.speeds
        for order in orders:
            line = order * w / (2 * np.pi)
            for b in range(self.n_branches):
                if self.family[b] not in families:
                    continue
                f = self.frequencies_hz[:, b]
                if np.all(np.nan_to_num(f) == 0.0):
                    continue
                g = f - line
                for k in range(len(w) - 1):
                    g0, g1 = g[k], g[k + 1]
                    if not (np.isfinite(g0) and np.isfinite(g1)):
                        continue
                    if g0 == 0.0 and k > 0:
                        continue
                    if g0 == 0.0 or g0 * g1 < 0:
                        t = 0.0 if g0 == 0.0 else g0 / (g0 - g1)
                        ws = w[k] + t * (w[k + 1] - w[k])
                        fs = f[k] + t * (f[k + 1] - f[k])
                        if ws <= 0.0 and fs <= 0.0:
                            continue   # a zero-frequency mode at rest is no critical speed
                        out.append(CriticalSpeed(b, float(order), float(ws),
                                                 float(f[k] + t * (f[k + 1] - f[k])),
                                                 self.whirl[b], self.family[b]))
        return sorted(out, key=lambda c: c.speed)

    def plot(self, ax: Axes | None = None, orders: Sequence[float] = (1.0,),
             mark_critical: bool = True) -> Axes:
        """Campbell diagram against speed in rad/s (rpm on a secondary axis).

        Each branch is coloured and styled by what it is, and the legend says
        so: forward whirl solid blue, backward whirl dashed red, lateral
        branches without a whirl (at rest, planar orbits) dotted grey,
        axial-torsional dash-dotted green; ``k x speed`` lines black;
        critical speeds open circles.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            _, ax = plt.subplots(figsize=(7, 5))
        kinds = {"forward": ("-", "tab:blue", "lateral, forward whirl"),
                 "backward": ("--", "tab:red", "lateral, backward whirl"),
                 None: (":", "0.45", "lateral, no whirl"),
                 "axial-torsional": ("-.", "tab:green", "axial-torsional")}
        seen = set()
        for b in range(self.n_branches):
            key = self.whirl[b] if self.family[b] == "lateral" else "axial-torsional"
            style, color, label = kinds[key]
            ax.plot(self.speeds, self.frequencies_hz[:, b], style, color=color, lw=1.2,
                    label=None if label in seen else label)
            seen.add(label)
        for order in orders:
            ax.plot(self.speeds, order * self.speeds / (2 * np.pi), "k-", lw=0.8,
                    label=f"{order:g}X" if order != 1 else "1X (synchronous)")
        if mark_critical:
            crit = self.critical_speeds(orders)
            if crit:
                ax.plot([c.speed for c in crit], [c.frequency_hz for c in crit], "o", color="k",
                        mfc="none", ms=7, label="critical speeds")
        ax.set_xlabel("speed [rad/s]")
        ax.set_ylabel("frequency [Hz]")
        ax.set_xlim(self.speeds[0], self.speeds[-1])
        rpm = 60.0 / (2 * np.pi)
        top = ax.secondary_xaxis("top", functions=(lambda w: w * rpm, lambda n: n / rpm))
        top.set_xlabel("speed [rpm]")
        fmax = np.nanmax(self.frequencies_hz) if np.any(np.isfinite(self.frequencies_hz)) else 1.0
        ax.set_ylim(0, 1.05 * fmax)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
        ax.set_title("Campbell diagram", fontsize=10)
        return ax


def _mac(A: np.ndarray, B: np.ndarray, M) -> np.ndarray:
    """MAC matrix of the columns of ``A`` and ``B`` in the ``M``-inner product (``None``: the identity)."""
    if M is None:
        num = np.abs(np.conj(A).T @ B) ** 2
        na = np.einsum("ij,ij->j", np.conj(A), A).real
        nb = np.einsum("ij,ij->j", np.conj(B), B).real
        return num / np.maximum(np.outer(na, nb), 1e-300)
    MB = M @ B
    num = np.abs(np.conj(A).T @ MB) ** 2
    na = np.real(np.sum(np.conj(A) * (M @ A), axis=0))
    nb = np.real(np.sum(np.conj(B) * MB, axis=0))
    return num / np.maximum(np.outer(na, nb), 1e-300)


def _align_clusters(prev: np.ndarray, s: np.ndarray, Phi: np.ndarray, M) -> np.ndarray:
    """Rotate eigenvectors of (numerically) repeated eigenvalues towards ``prev``.

    Within a degenerate cluster (e.g. the x and y planes of an isotropic rotor
    at rest, or rigid-body modes) the solver returns an arbitrary basis; the
    basis closest to the previous speed's vectors keeps MAC tracking continuous.
    ``M`` ``None``: the identity.
    """
    n = s.size
    tol = 1e-7
    mag = np.abs(s)
    # two zero eigenvalues (rigid-body modes) are alike too: 0 <= 0
    close = np.abs(s[:, None] - s[None, :]) <= tol * np.maximum.outer(mag, mag)
    if np.count_nonzero(close) == n:       # no two eigenvalues alike: nothing to rotate
        return Phi
    if M is None:
        M = np.eye(Phi.shape[0])
    Phi = Phi.copy()
    order = np.argsort(mag)
    used = np.zeros(n, bool)
    for a in order:
        if used[a]:
            continue
        cl = np.flatnonzero(close[a] & ~used).tolist()
        used[cl] = True
        if len(cl) < 2:
            continue
        B = Phi[:, cl]
        G = np.conj(B).T @ (M @ B)
        w, U = np.linalg.eigh(0.5 * (G + np.conj(G).T))
        keep = w > 1e-12 * w.max()
        Q = B @ (U[:, keep] / np.sqrt(w[keep]))          # M-orthonormal cluster basis
        C = np.conj(Q).T @ (M @ prev)                     # (k, n_prev)
        pn = np.real(np.sum(np.conj(prev) * (M @ prev), axis=0))
        captured = np.sum(np.abs(C) ** 2, axis=0) / np.maximum(pn, 1e-300)
        new = []
        for j in np.argsort(-captured)[: len(cl)]:
            if captured[j] < 1e-3:
                break
            v = Q @ C[:, j]
            for u in new:
                v = v - u * (np.conj(u) @ (M @ v))
            nv = np.sqrt(abs(np.conj(v) @ (M @ v)))
            if nv > 1e-6:
                new.append(v / nv)
        # complete with the rest of the cluster space
        for k in range(Q.shape[1]):
            if len(new) == len(cl):
                break
            v = Q[:, k]
            for u in new:
                v = v - u * (np.conj(u) @ (M @ v))
            nv = np.sqrt(abs(np.conj(v) @ (M @ v)))
            if nv > 1e-6:
                new.append(v / nv)
        for c, v in zip(cl, new):
            Phi[:, c] = v
    return Phi


def _assign(score: np.ndarray):
    """Rows and columns of the one-to-one assignment of largest total ``score`` (MAC).

    Same total as ``scipy.optimize.linear_sum_assignment(-score)`` for
    ``rows <= cols``, from scipy.sparse.csgraph, which is light to import
    (scipy.optimize costs about a second the first time).
    """
    from scipy.sparse.csgraph import min_weight_full_bipartite_matching

    n_r, n_c = score.shape
    if n_r == 0 or n_c == 0:
        return np.zeros(0, int), np.zeros(0, int)
    best = np.argmax(score, axis=1)
    if n_r <= n_c and len(set(best.tolist())) == n_r:
        # every row gets its own largest score: no assignment can total more
        return np.arange(n_r), best
    if n_r > n_c:
        c, r = _assign(score.T)
        o = np.argsort(r)
        return r[o], c[o]
    # strictly positive weights (a stored zero would read as no edge)
    w = sp.csr_array(((2.0 - np.clip(score, 0.0, 1.0)).ravel(), np.tile(np.arange(n_c), n_r),
                      np.arange(0, n_r * n_c + 1, n_c)), shape=(n_r, n_c))
    rows, cols = min_weight_full_bipartite_matching(w)
    o = np.argsort(rows)
    return np.asarray(rows, int)[o], np.asarray(cols, int)[o]


def campbell(model: Model, speeds: ArrayLike, n_modes: int, *, method: str = "auto",
             progress: bool | None = None) -> CampbellResult:
    """Modes of ``model`` over a speed sweep, tracked by eigenvector continuity (MAC).

    The implementation of :meth:`rotormodel.model.Model.campbell`.

    Parameters
    ----------
    model : Model
        The assembled model.
    speeds : array_like
        Spin speeds [rad/s], at least two, finite and strictly ascending.
    n_modes : int
        Number of branches to track (the lowest at the first speed).
    method : {"auto", "dense", "projected"}
        As for :meth:`rotormodel.model.Model.modes`.
    progress : bool, optional
        Show a progress bar (default: for sweeps of more than 20 speeds when
        standard error is a terminal).

    Returns
    -------
    CampbellResult
        Frequencies [Hz], damping ratios, eigenvalues, MAC, whirl and family
        per tracked branch and speed.

    Raises
    ------
    ValueError
        If ``speeds`` has fewer than two entries, is not finite or not
        strictly ascending, or ``n_modes`` is not a valid count.
    """
    speeds = np.asarray(speeds, dtype=float)
    if speeds.ndim != 1 or speeds.size < 2:
        raise ValueError(f"speeds: expected at least two speeds [rad/s], got {speeds!r}")
    if not np.all(np.isfinite(speeds)):
        raise ValueError("speeds: must be finite (no NaN or inf) [rad/s]")
    if np.any(np.diff(speeds) <= 0):
        raise ValueError("speeds: must be strictly ascending [rad/s]")
    n_modes = model._check_n_modes(n_modes)
    n_comp = min(model.n_dofs, n_modes + max(4, n_modes // 2))
    if progress is None:
        progress = speeds.size > 20 and sys.stderr.isatty()
    it = range(speeds.size)
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc="Campbell", unit="speed")
    from ._threads import single_threaded_blas

    with single_threaded_blas():
        return _sweep(model, speeds, n_modes, n_comp, method, it, _assign)


def _sweep(model, speeds, n_modes, n_comp, method, it, match) -> CampbellResult:
    out = sweep_by_blocks(model, speeds, n_modes, n_comp, method, it, match, _align_clusters, _mac)
    if out is not None:
        S, F, Z, mac, whirl_ps, family = out
        return _result(speeds, F, Z, S, mac, whirl_ps, family)
    return _sweep_coupled(model, speeds, n_modes, n_comp, method, it, match)


def _result(speeds, F, Z, S, mac, whirl_ps, family) -> CampbellResult:
    whirl = []
    for b in range(F.shape[1]):
        ws = [w[b] for w in whirl_ps if w[b] is not None]
        if not ws:
            whirl.append(None)
        else:
            whirl.append("forward" if ws.count("forward") >= ws.count("backward") else "backward")
    return CampbellResult(speeds=speeds, frequencies_hz=F, damping_ratio=Z, eigenvalues=S, mac=mac,
                          whirl=tuple(whirl), family=tuple(family), whirl_per_speed=tuple(whirl_ps))


def _sweep_coupled(model, speeds, n_modes, n_comp, method, it, match) -> CampbellResult:
    """The sweep of a model whose matrices couple the families: one block, labelled by kinetic energy."""
    from .modal import warn_residual

    n_s = speeds.size
    F = np.full((n_s, n_modes), np.nan)
    Z = np.full((n_s, n_modes), np.nan)
    S = np.full((n_s, n_modes), np.nan, complex)
    mac = np.ones((n_s, n_modes))
    whirl_ps = []
    prev = None
    family0 = None
    group0 = None
    residual = 0.0
    for k in it:
        # every family block gives its own n_comp lowest modes: a branch is
        # tracked among the candidates of its own block (the families never
        # couple), so that a family whose modes rise never runs short of them
        sol = model._solve(float(speeds[k]), n_comp, method, truncate=prev is None,
                           sweep=True)
        res = sweep_point(model, float(speeds[k]), sol.s, sol.Phi, sol.rigid, sol.family)
        if prev is None:
            assign = np.arange(n_modes)
            family0 = res.family[:n_modes]
            group0 = sol.block[:n_modes]
        else:
            shapes = res.mode_shapes.copy()
            assign = np.zeros(n_modes, int)
            mac_k = np.zeros(n_modes)
            for g in np.unique(group0):
                rows = np.flatnonzero(group0 == g)
                cols = np.flatnonzero(sol.block == g)
                shapes[:, cols] = _align_clusters(prev[:, rows], res.eigenvalues[cols],
                                                  shapes[:, cols], model.M)
                Mac = _mac(prev[:, rows], shapes[:, cols], model.M)
                r_, c_ = match(Mac)
                # rows left unassigned (fewer candidates than branches) keep MAC 0: lost
                assign[rows[r_]] = cols[c_]
                mac_k[rows[r_]] = Mac[r_, c_]
            res = dataclasses.replace(res, mode_shapes=shapes)
            mac[k] = mac_k
        lost = mac[k] < LOST_MAC
        F[k] = np.where(lost, np.nan, res.frequencies_hz[assign])
        Z[k] = np.where(lost, np.nan, res.damping_ratio[assign])
        S[k] = np.where(lost, np.nan, res.eigenvalues[assign])
        whirl_ps.append(tuple(res.whirl[a] for a in assign))
        if sol.residuals is not None:      # accuracy of the tracked branches only
            residual = max(residual, float(sol.residuals[assign].max(initial=0.0)))
        new = res.mode_shapes[:, assign]
        prev = new if prev is None else np.where(lost[None, :], prev, new)
    warn_residual(residual, f"campbell over {speeds[0]:g}..{speeds[-1]:g} rad/s")
    return _result(speeds, F, Z, S, mac, tuple(whirl_ps), family0)
