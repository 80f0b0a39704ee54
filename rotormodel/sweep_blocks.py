"""One family block of a Campbell sweep: projected (certified Ritz branches) or dense.

:class:`_ProjectedSweep` solves a block's candidates on its Ritz basis, a
window of speeds at a time, with the error estimate derived in
:mod:`rotormodel.campbell_sweep`; :class:`_DenseSweep` solves a small block
densely. :func:`rotormodel.campbell_sweep.sweep_by_blocks` tracks the
branches across them.
"""

from __future__ import annotations

import numpy as np

from .low_modes import undamped_low_modes
from .modal import ProjectedSolver, _merge_order, low_modes, stiffness_null_space
from .reduced_eigen import (
    CLUSTER_RTOL,
    _left_vectors,
    _null_vectors,
    _qr_stacks,
    _real_times,
    _select_rows,
    _workspace,
    reduced_low_modes,
)

REFINE_STRIDE = 3
"""With a plane parity, ``geev`` solves every this many speeds of a window
(and its last); the speeds between are refined from the two solved ones
(:meth:`_ProjectedSweep._refine`)."""

WINDOW = 12
"""Most speeds whose reduced problems are solved in one stacked call. A basis
enlargement discards the rest of its window, so windows start short after
one (``FIRST_WINDOW``) and double while the basis holds: on the torsion-free
benchmark rotor the enlargements come at 4 of the first 26 speeds, and fixed
windows of 12 solved 84 speeds for 50."""

FIRST_WINDOW = 2
"""Speeds of the first window after the basis has grown (and of the sweep's first)."""

SWEEP_ENRICH_RTOL = 1e-1
"""Corrections added to the basis of a sweep: directions below this share of
the largest new one (M-norm, outside the basis) are left out. Each speed is
certified on its own, so a direction left out comes back where it matters.
On the benchmark rotor 1e-2 against 1e-3 gave 28 against 29 vectors and a
fifth less time; 1e-1 keeps the 28 there and gives the torsion-free rotor 32
vectors where 1e-2 gave 34 (38 against 32 at 300 elements), with the same
number of enlargements."""

_NAMES = ("M", "C", "G", "K", "K_c", "K_q")


def _quotient(Y: np.ndarray, K: np.ndarray, D: np.ndarray, parity: np.ndarray, near: np.ndarray) -> np.ndarray:
    """Two-sided Rayleigh quotients of ``(s^2 I + s D + K) y = 0`` with left vectors ``S_r conj(y)``, stacked.

    ``Y`` ``(R, n, m)``: ``n`` unit vectors per row, ``K``, ``D`` ``(R, m, m)``; per
    vector the root of ``a s^2 + b s + c = 0`` (``a = y^T S y``, ``b = y^T S D y``,
    ``c = y^T S K y``) nearest ``near`` ``(R, n)``.
    """
    SY = Y * parity
    Dt, Kt = D.transpose(0, 2, 1), K.transpose(0, 2, 1)
    yr, yi = Y.real, Y.imag                  # real products: no complex copy of D, K
    a = np.sum(SY * Y, axis=2)
    b = np.sum(SY * (yr @ Dt + 1j * (yi @ Dt)), axis=2)
    c = np.sum(SY * (yr @ Kt + 1j * (yi @ Kt)), axis=2)
    disc = np.sqrt(b * b - 4.0 * a * c)
    # the root by the formula that does not cancel, the other from the product c / a
    q = -0.5 * (b + np.where(np.real(np.conj(b) * disc) >= 0, disc, -disc))
    r1 = q / a
    r2 = c / np.where(q == 0, 1.0, q)
    return np.where(np.abs(r1 - near) <= np.abs(r2 - near), r1, r2)


def _require_finite(s: np.ndarray, Y: np.ndarray) -> None:
    """Refuse candidates with a non-finite eigenvalue or vector (checked once where they are solved)."""
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(Y))):
        raise ValueError("campbell: the eigen-solvers return non-finite modes on this model; "
                         "allowed: physical SI values")


def _coefficients(s: np.ndarray, speed: float, names) -> list:
    """Multiples of a reduced vector that make ``Q(s) V y = P c`` (``s`` per mode)."""
    one = np.ones_like(s)
    c = {"M": s**2, "C": s, "G": speed * s, "K": one, "K_c": speed * one, "K_q": speed**2 * one}
    return [c[k] for k in names]


class _Certificate:
    """Per-basis matrices of the error estimate (module notes), rebuilt when the basis grows.

    ``previous``: the certificate of a smaller basis whose vectors are the
    first ones of this one (a basis only grows by appending): its responses
    ``K~^-1 P`` are kept for those columns and only the new ones solved.
    With a plane parity (:mod:`rotormodel.parity`) the transposed products
    are ``X^T V = S X V S_r`` and their responses ``S K~^-1 X V S_r``: no
    product with a transpose.
    """

    def __init__(self, solver: ProjectedSolver, previous: _Certificate | None = None):
        blk = solver.model
        V = solver.V
        m = self.size = V.shape[1]
        derived = solver._derived
        mats = {"M": blk.M, "C": blk.C, "G": blk.G, "K": blk.K, "K_c": blk.K_c, "K_q": derived["K_q"]}
        if "names" not in derived:
            derived["names"] = [k for k in _NAMES if mats[k] is not None and mats[k].nnz
                                and abs(mats[k]).max() > 0]
        self.names = derived["names"]
        trans = derived["T"]
        prods = solver._prods             # X V for every X of the estimate, formed with the basis
        parity = solver.parity_r
        m0 = previous.size if previous is not None and previous.size <= m else 0
        inv, pl = [], []
        for i, k in enumerate(self.names):
            P_k = prods[k]
            new = solver._inverse(P_k[:, m0:])
            inv.append(np.concatenate([previous._inv[i][:, :m0], new], axis=1) if m0 else new)
            if parity is not None:
                pl.append(solver.parity[:, None] * P_k * parity[None, :])
            else:
                if k not in trans:
                    trans[k] = mats[k].T.tocsr()
                pl.append(np.asarray(trans[k] @ V))
        self._solver = solver
        self._inv = inv
        self.inv_P = np.concatenate(inv, axis=1)
        self._PL = np.concatenate(pl, axis=1)
        self._inv_PL = None
        self.B = self._PL.T @ self.inv_P
        # with a parity the left stacks are S~ conj of the right ones (S~ = S_r per
        # name): c_L^H B c_R = c_R^T (S~ B) c_R, no left stack needed
        self.B_parity = None if parity is None else np.tile(parity, len(self.names))[:, None] * self.B

    def inv_PL(self) -> np.ndarray:
        """``K~^-1 P_L`` (the left corrections' responses), formed when first asked for."""
        if self._inv_PL is None:
            sv = self._solver
            if sv.parity_r is not None:
                self._inv_PL = sv.parity[:, None] * self.inv_P * np.tile(sv.parity_r, len(self.names))[None, :]
            else:
                self._inv_PL = sv._inverse(self._PL)
        return self._inv_PL

    def stacks(self, s, speed, Y, Z):
        cr = np.concatenate([c * Y for c in _coefficients(s, speed, self.names)], axis=0)
        cl = np.concatenate([c * Z for c in _coefficients(np.conj(s), speed, self.names)], axis=0)
        return cr, cl


class _ProjectedSweep:
    """One family block swept on its Ritz basis, with the tracked branches certified."""

    def __init__(self, solver: ProjectedSolver, n_comp: int, fixed: bool = False, rtol: float = np.inf,
                 slot: int = 0):
        self.solver = solver
        self._slot = f"A{slot}"   # the workspace buffer of this block's window stack (kept while the window is)
        self.rtol = rtol          # the sweep's accepted estimate (:meth:`note`, :meth:`_room`)
        self._notes = []          # (speed index, basis size, worst accepted estimate)
        self.n_comp = n_comp      # candidates at the first speed, where the branches are chosen
        self.n_cand = n_comp      # candidates at the later speeds (:meth:`track`)
        self.hint = None          # candidates the last speed assigned: the batch estimates those
        self.fixed = fixed        # speed-independent: certified at the first speed, then kept
        self._cert = None
        self._win = None
        self._width = FIRST_WINDOW // 2
        self._work = _workspace()
        self._A = None            # the window's stack Q_r(s) (its left vectors, without a parity)

    def track(self, n_branches: int) -> None:
        """After the first speed: the block holds ``n_branches`` branches.

        Its later candidates are those and the margin of the whole sweep's
        rule (``n + max(4, n // 2)``), applied to the block: a branch crosses
        only modes of its own block. The batch estimates the candidates in
        ``hint``, those the previous speed assigned (the same ones but where
        a branch crosses another mode; such a speed is estimated on its own).
        """
        self.n_cand = min(self.n_comp, n_branches + max(4, n_branches // 2))

    def note(self, k: int, worst: float) -> None:
        """The worst estimate of the branches accepted at ``speeds[k]`` (the window's forecast)."""
        self._notes.append((k, self.solver.V.shape[1], worst))
        del self._notes[:-2]

    def _room(self, k: int) -> int:
        """Speeds from ``speeds[k]`` up to the first where the basis is forecast to fail, inclusive.

        The estimates of a fixed basis grow nearly geometrically with the
        speed (on the benchmark rotors by 1.2 to 1.4 a step), so the last two
        accepted ones forecast the speed where a branch first passes
        ``rtol``: the window ends there, since the enlargement it then needs
        discards the rest of the window (the basis grows; the speeds after it
        are solved again). A wrong forecast costs a window call or a few
        discarded speeds, never accuracy: every speed is certified. No
        forecast (``WINDOW``) without two estimates on the current basis or
        where they do not grow.
        """
        m = self.solver.V.shape[1]
        if len(self._notes) < 2:
            return WINDOW
        (k1, m1, e1), (k2, m2, e2) = self._notes
        if not (m1 == m2 == m and k1 < k2 < k + 1 and 0 < e1 < e2 and e2 < self.rtol):
            return WINDOW
        rate = np.log(e2 / e1) / (k2 - k1)           # per speed step
        steps = np.log(self.rtol / e2) / rate        # from speeds[k2] to the forecast crossing
        return int(min(WINDOW, max(1, np.ceil(k2 + steps) - k + 1)))

    @property
    def M(self) -> np.ndarray:
        return self.solver.reduced["M"]

    @property
    def metric(self) -> np.ndarray | None:
        """The mass matrix of the MAC in the reduced coordinates; ``None``: the identity."""
        return None if self.solver.unit_mass else self.solver.reduced["M"]

    def candidates(self, speed: float):
        """The ``n_cand`` lowest modes of the block's reduced problem at ``speed``: ``(s, Y, rigid)``."""
        s, Y, rigid = self._candidates(speed)
        _require_finite(s, Y)
        return s, Y, rigid

    def _candidates(self, speed: float):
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
                halves = self._plane_halves(Dr, Kr)
                if halves is not None:
                    return halves
                return reduced_low_modes(r["M"], Dr, Kr, self.n_cand)
            except np.linalg.LinAlgError:     # a zero-frequency mode at this speed
                pass
        return low_modes(r["M"], Dr, Kr, Nr, self.n_cand)

    def _plane_halves(self, Dr: np.ndarray, Kr: np.ndarray):
        """The candidates from the two planes apart, where this speed's matrices do not couple them.

        With a plane parity only the skew terms (gyroscopic, circulatory)
        couple the planes; at rest they vanish, unless the stiffness has a
        skew part of its own, and the reduced problem falls into the two sets'
        halves: two companion matrices of half the size (an eighth of the
        ``geev`` each), merged in the order of :func:`rotormodel.modal.low_modes`.
        ``None`` where the planes are coupled (beyond round-off) or no parity.
        """
        parity = self.solver.parity_r
        if parity is None or not self.solver.unit_mass or np.all(parity == parity[0]):
            return None
        a, b = np.flatnonzero(parity > 0), np.flatnonzero(parity < 0)
        for X in (Dr, Kr):
            cross = max(np.abs(X[np.ix_(a, b)]).max(initial=0.0), np.abs(X[np.ix_(b, a)]).max(initial=0.0))
            if cross > 1e-13 * np.abs(X).max(initial=0.0):
                return None
        m = Kr.shape[0]
        parts = []
        for idx in (a, b):
            sub = np.ix_(idx, idx)
            s, Y, rigid = reduced_low_modes(np.eye(idx.size), Dr[sub], Kr[sub], min(self.n_cand, 2 * idx.size))
            Yf = np.zeros((m, s.size), complex)
            Yf[idx] = Y
            parts.append((s, Yf, rigid))
        s = np.concatenate([p[0] for p in parts])
        Y = np.concatenate([p[1] for p in parts], axis=1)
        rigid = np.concatenate([p[2] for p in parts])
        order = _merge_order(s, rigid, self.n_cand)
        return s[order], Y[:, order], rigid[order]

    def ready(self, k: int) -> bool:
        """Whether the current window holds ``speeds[k]`` on the current basis (nothing to solve)."""
        win = self._win
        return win is not None and win["size"] == self.solver.V.shape[1] and win["k0"] <= k < win["k1"]

    def candidates_at(self, k: int, speeds: np.ndarray):
        """The candidates at ``speeds[k]``, from a batch over the next speeds (``WINDOW``)."""
        win = self._win
        if win is None or win["size"] != self.solver.V.shape[1] or not win["k0"] <= k < win["k1"]:
            grown = win is not None and win["size"] != self.solver.V.shape[1]
            self._width = FIRST_WINDOW if grown else min(2 * self._width, WINDOW)
            win = self._win = self._batch(k, speeds, min(self._width, self._room(k)))
        if win is None:
            return self.candidates(float(speeds[k]))
        i = k - win["k0"]
        return win["s"][i], win["Y"][i], np.zeros(win["s"][i].size, bool)

    def estimate_at(self, k: int, speeds: np.ndarray, s, Y, rigid, assign):
        """:meth:`estimate` of the assigned modes, from the batch where it holds them."""
        win = self._win
        if (win is not None and win["size"] == self.solver.V.shape[1] and win["k0"] <= k < win["k1"]
                and not win["cluster"][k - win["k0"]]):
            i = k - win["k0"]
            missing = np.isnan(win["est"][i][assign])
            if np.any(missing):       # the rest of the window, for the newly assigned candidates
                self._estimates(win, i, np.unique(assign[missing]))
            return win["est"][i][assign], None
        return self.estimate(float(speeds[k]), s[assign], Y[:, assign], rigid[assign], s)

    def _batch(self, k0: int, speeds: np.ndarray, width: int):
        """Candidates and their error estimates at the window's speeds from ``k0``, stacked.

        The per-speed work of :func:`reduced_low_modes` and :meth:`estimate`
        as stacked LAPACK calls (one ``geev``, one ``gesv`` per kind of
        vector): the reduced matrices are affine in the speed, so the stacks
        are sums of a few small matrices. ``None`` where the batch does not
        apply (rigid-body modes, a singular reduced stiffness): the caller
        solves speed by speed. The estimates hold for candidates outside
        degenerate clusters; a speed with a cluster is flagged and estimated
        after the tracking has aligned its vectors. With a plane parity
        ``geev`` solves every ``REFINE_STRIDE``-th speed (and the last; a window
        on the same basis as the one before starts from that one's last
        speed), and :meth:`_refine` the speeds between from their two solved
        neighbours, where that is safe.
        """
        sv = self.solver
        if sv.null.shape[1]:
            return None
        ws = np.asarray(speeds[k0:k0 + width], float)
        W, nc = ws.size, self.n_cand
        # small index sets as Python sets: numpy's set routines cost tens of microseconds here
        cols = np.arange(nc) if self.hint is None else np.array(sorted({int(h) for h in self.hint if h < nc}), int)
        r = sv.reduced
        m = sv.V.shape[1]
        w3 = ws[:, None, None]
        Mr = r["M"]
        Dr = r["C"] + w3 * r["G"]
        Kr = r["K"] + w3 * r["K_c"] + w3**2 * (r["K_w"] - r["M_ni"])
        om = np.sqrt(np.maximum(np.abs(Kr).max(axis=(1, 2)), 1e-300) / max(float(np.abs(Mr).max()), 1e-300))
        Ks, Ds = Kr / om[:, None, None] ** 2, Dr / om[:, None, None]
        refine = sv.parity_r is not None and sv.unit_mass
        prev = self._win
        # the window before, on the same basis and ending here: its last speed is
        # the solved neighbour of this window's first (row 0 of the stacks below)
        chain = (refine and prev is not None and prev["size"] == m and prev["k1"] == k0
                 and prev["s"].shape[1] == nc)
        p0 = 1 if chain else 0
        E = W + p0
        refine = refine and E >= 3
        full = np.array(sorted(set(range(0, E, REFINE_STRIDE)) | {E - 1})) if refine else np.arange(E)
        sh = np.empty((E, nc), complex)
        Y = np.empty((E, m, nc), complex)
        nxt = np.empty(E)
        if chain:
            Ks = np.concatenate([np.zeros((1, m, m)), Ks])      # row 0 is never solved again
            Ds = np.concatenate([np.zeros((1, m, m)), Ds])
            om = np.concatenate([prev["om"][-1:], om])
            sh[0], Y[0], nxt[0] = prev["sh"][-1], prev["Y"][-1], prev["nxt"][-1]
        solve = full[full >= p0]
        if not self._solve_rows(solve, Mr, Ks, Ds, sh, Y, nxt, keep=not refine):
            return None
        if refine:
            rest = np.array(sorted(set(range(E)) - set(full.tolist())), int)
            bad = self._refine(rest, full, Ks, Ds, sh, Y, nxt, om)
            if bad.size and not self._solve_rows(bad, Mr, Ks, Ds, sh, Y, nxt, keep=False):
                return None
        sh, Y, nxt, om = sh[p0:], Y[p0:], nxt[p0:], om[p0:]
        s = sh * om[:, None]
        if self._cert is None or self._cert.size != m:
            self._cert = _Certificate(sv, self._cert)
        close = np.abs(s[:, :, None] - s[:, None, :]) <= CLUSTER_RTOL * np.abs(s)[:, :, None]
        cluster = np.count_nonzero(close, axis=(1, 2)) > nc
        _require_finite(s, Y)
        win = {"k0": k0, "k1": k0 + W, "size": m, "s": s, "Y": Y, "Z": np.zeros_like(Y),
               "est": np.full((W, nc), np.nan), "cluster": cluster,     # NaN: not estimated in the batch
               "A": self._A if not refine else None, "ws": ws, "Dr": Dr,
               "sh": sh, "nxt": nxt, "om": om}
        self._estimates(win, 0, cols)
        return win

    def _solve_rows(self, rows, Mr, Ks, Ds, sh, Y, nxt, keep: bool) -> bool:
        """``geev`` and inverse iteration at the window's speeds ``rows``, into ``sh``, ``Y``, ``nxt``.

        ``sh``: the scaled candidates ``s / om``, ``Y`` their vectors, ``nxt``
        the ``|s / om|`` of the first mode left out. ``keep``: the stack
        ``Q_r(s)`` stays in this block's buffer for the left vectors (all rows
        of the window). ``False`` where the batch does not apply.
        """
        sv = self.solver
        m = Ks.shape[1]
        nc = self.n_cand
        F = rows.size
        wk = self._work
        rhs = wk.get("rhs", (F, m, 2 * m))
        rhs[:, :, :m] = Mr
        rhs[:, :, m:] = Ds[rows]
        try:
            X = np.linalg.solve(Ks[rows], rhs)
        except np.linalg.LinAlgError:
            return False
        T = wk.get("T", (F, 2 * m, 2 * m))
        T[:, :m, :m] = 0.0
        T[:, :m, m:] = np.eye(m)
        np.negative(X, out=T[:, m:])
        got = _select_rows(np.linalg.eigvals(T), nc, with_next=True)       # scaled eigenvalues s / om
        if got is None:
            return False
        sh[rows], nxt[rows] = got
        A4 = _qr_stacks(None if sv.unit_mass else Mr, Ds[rows], Ks[rows], sh[rows],
                        out=wk.get(self._slot if keep else "A_rows", (F, nc, m, m), complex))
        Y[rows] = _null_vectors(A4.reshape(F * nc, m, m)).T.reshape(F, nc, m).transpose(0, 2, 1)
        if keep:
            self._A = A4
        return True

    def _refine(self, rows, full, Ks, Ds, sh, Y, nxt, om) -> np.ndarray:
        """The candidates at ``rows`` (each between two solved speeds) by one Rayleigh-quotient step each.

        With a plane parity the left vector of ``y`` is ``S_r conj(y)``, so the
        two-sided Rayleigh quotient of the quadratic problem (the root near
        the prediction of ``y^T S_r Q_r(s) y = 0``) costs no solve, and its
        error is the square of the vector's. The prediction interpolates the
        two neighbours' matched eigenpairs linearly in the speed (error about
        1e-4 relative on the benchmark rotor for neighbours 60 rad/s apart);
        its quotient is then good to about 1e-8 (a few 1e-6 for neighbours
        three steps apart), one step of inverse iteration there gives the
        vector, and its quotient is the eigenvalue to round-off (measured
        3e-15): one
        ``gesv`` per candidate instead of a ``geev`` per speed and one (two
        where the first quotient moved by more than 1e-6).

        Safe only where the two neighbours hold the same modes: each
        candidate's MAC with exactly one candidate of the other neighbour is
        above 0.9, the matched eigenvalues move by less than the distance to
        the next candidate, and the first mode left out at either neighbour
        stays farther out than a quarter of the candidates' largest move (a
        mode that would enter the set in between must dip by more than that
        within two steps; the set's outermost candidates are the tracking's
        margin, the branches lie inside it). The refined ones must stay on
        their mode (MAC with the prediction above 0.99, the last two
        quotients within 1e-6) and apart. Returns the rows that are not
        safe, to be solved by ``geev``.
        """
        if rows.size == 0:
            return rows
        parity = self.solver.parity_r
        nc = sh.shape[1]
        after = np.searchsorted(full, rows)
        a, b = full[after - 1], full[after]              # the solved speeds on either side
        t = ((rows - a) / (b - a))[:, None]              # the row's place between them
        Ya = Y[a].transpose(0, 2, 1)                     # (R, nc, m): one vector per row
        Yb = Y[b].transpose(0, 2, 1)
        G = np.conj(Ya) @ Yb.transpose(0, 2, 1)          # (R, nc, nc), unit vectors
        mac = np.abs(G) ** 2
        match = np.argmax(mac, axis=2)
        best = np.take_along_axis(mac, match[:, :, None], axis=2)[:, :, 0]
        one_to_one = np.all(np.sort(match, axis=1) == np.arange(nc), axis=1)
        # in rad/s: each speed's own scale om differs a little (spin softening)
        sa = sh[a] * om[a, None]
        sb = np.take_along_axis(sh[b], match, axis=1) * om[b, None]
        move = np.abs(sb - sa)
        gap = np.where(np.eye(nc, dtype=bool)[None], np.inf, np.abs(sa[:, :, None] - sa[:, None, :]))
        edge = np.minimum(nxt[a] * om[a], nxt[b] * om[b]) - np.maximum(np.abs(sa).max(axis=1), np.abs(sb).max(axis=1))
        ok = one_to_one & np.all(best > 0.9, axis=1) & np.all(move < gap.min(axis=2), axis=1) \
            & (edge > 0.25 * move.max(axis=1))
        good = rows[ok]
        if good.size:
            i = ok
            phase = np.take_along_axis(G[i], match[i][:, :, None], axis=2)            # (g, nc, 1)
            y0 = (1.0 - t[i])[:, :, None] * Ya[i] \
                + t[i][:, :, None] * np.take_along_axis(Yb[i], match[i][:, :, None], axis=1) * (np.conj(phase) / np.abs(phase))
            y0 /= np.linalg.norm(y0, axis=2, keepdims=True)
            s_pred = ((1.0 - t[i]) * sa[i] + t[i] * sb[i]) / om[good, None]
            Kg, Dg = Ks[good], Ds[good]
            s1 = _quotient(y0, Kg, Dg, parity, s_pred)
            m = Ks.shape[1]
            y1, s2 = y0, s1
            todo = np.arange(good.size)
            for _ in range(2):
                # a step: inverse iteration at the quotient, then its quotient; a change
                # below 1e-6 bounds the error of the quotient it started from, and so
                # leaves the new one at round-off (the error squares); a row whose
                # change is larger takes one more step
                A = _qr_stacks(None, Dg[todo], Kg[todo], s2[todo],
                               out=self._work.get("A_rows", (todo.size, nc, m, m), complex))
                y = np.linalg.solve(A.reshape(-1, m, m), y1[todo].reshape(-1, m, 1)).reshape(todo.size, nc, m)
                y /= np.linalg.norm(y, axis=2, keepdims=True)
                sn = _quotient(y, Kg[todo], Dg[todo], parity, s2[todo])
                change = np.max(np.abs(sn - s2[todo]) / np.abs(sn), axis=1)
                y1, s2 = y1.copy(), s2.copy()
                y1[todo], s2[todo] = y, sn
                todo = todo[~(change <= 1e-6)]
                if todo.size == 0:
                    break
            converged = np.ones(good.size, bool)
            converged[todo] = False
            stay = np.abs(np.sum(np.conj(y0) * y1, axis=2)) ** 2
            d2 = np.where(np.eye(nc, dtype=bool)[None], np.inf, np.abs(s2[:, :, None] - s2[:, None, :]))
            fine = converged & np.all((stay > 0.99) & (d2.min(axis=2) > 1e-6 * np.abs(s2)) & np.isfinite(s2),
                                      axis=1)
            # kept in the order of the solved speed before: the same modes at the same places
            done = good[fine]
            sh[done] = s2[fine]
            Y[done] = y1[fine].transpose(0, 2, 1)
            ok[np.flatnonzero(ok)[~fine]] = False
        return rows[~ok]

    def _estimates(self, win: dict, i0: int, cols: np.ndarray) -> None:
        """Fill the window's estimates (and left vectors) of candidates ``cols`` at its speeds from ``i0``.

        Stacked as in :meth:`_batch`, on the window's own matrices
        ``Q_r(s)``: :meth:`estimate_at` calls it again for the rest of a
        window when the tracking assigns a branch to a candidate the batch
        did not estimate (a crossing: the next speeds assign it too), instead
        of one estimate per speed (measured 0.8 ms each).
        """
        cert = self._cert
        W, m, nc = win["Y"][i0:].shape
        nl = cols.size
        Mr = self.M
        ws, Dr = win["ws"][i0:], win["Dr"][i0:]
        Y, s = win["Y"][i0:], win["s"][i0:]
        Yl, sl = Y[:, :, cols], s[:, cols]
        parity = self.solver.parity_r
        if parity is not None:
            # X^T = S X S (rotormodel.parity): z = S conj(y), no solve; and
            # c_R^T (S~ B) c_R with c_R = a + i b laid out as (names x m, W x nl):
            # two real products with the per-basis matrix, no complex copy of it
            coef = np.stack(_coefficients(sl, ws[:, None], cert.names))           # (n, W, nl)
            C = (coef[:, :, None, :] * Yl[None]).transpose(0, 2, 1, 3).reshape(len(cert.names) * m, W * nl)
            a, b = np.ascontiguousarray(C.real), np.ascontiguousarray(C.imag)
            Ba, Bb = cert.B_parity @ a, cert.B_parity @ b
            num = np.abs(np.sum(a * Ba - b * Bb, axis=0) + 1j * np.sum(a * Bb + b * Ba, axis=0)).reshape(W, nl)
            # z^H (2 s M + D) y with z = S conj(y): y^T S (2 s y + D y)
            DY = Dr @ Yl.real + 1j * (Dr @ Yl.imag)
            SY = Yl * parity[None, :, None]
            den = np.abs(sl) * np.abs(np.sum(SY * (2 * sl[:, None, :] * Yl + DY), axis=1))
            Zl = np.conj(SY)
        else:
            A4 = win["A"][i0:]
            Al = np.take(A4, cols, axis=1, out=self._work.get("A_left", (W, nl, m, m), complex), mode="clip")
            Zl = _null_vectors(Al.reshape(W * nl, m, m), seed=11, adjoint=True).T.reshape(W, nl, m).transpose(0, 2, 1)
            cr = np.concatenate([c[:, None, :] * Yl for c in _coefficients(sl, ws[:, None], cert.names)], axis=1)
            cl = np.concatenate([c[:, None, :] * Zl for c in _coefficients(np.conj(sl), ws[:, None], cert.names)],
                                axis=1)
            num = np.abs(np.sum(np.conj(cl) * _real_times(cert.B, cr), axis=1))
            MY = Yl if self.solver.unit_mass else Mr @ Yl
            den = np.abs(sl) * np.abs(np.sum(np.conj(Zl) * (2 * sl[:, None, :] * MY + Dr @ Yl), axis=1))
        win["est"][i0:, cols] = np.where(den > 0, num / np.where(den > 0, den, 1.0), np.inf)
        win["Z"][i0:, :, cols] = Zl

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
            self._cert = _Certificate(sv, self._cert)
        cert = self._cert
        r = sv.reduced
        Dr = r["C"] + speed * r["G"]
        Kr = r["K"] + speed * r["K_c"] + speed**2 * (r["K_w"] - r["M_ni"])
        Z = _left_vectors(r["M"], Dr, Kr, s, Y, s_all, sv.parity_r)
        cr, cl = cert.stacks(s, speed, Y, Z)
        num = np.abs(np.sum(np.conj(cl) * (cert.B @ cr), axis=0))
        den = np.abs(s) * np.abs(np.sum(np.conj(Z) * (2 * s * (r["M"] @ Y) + Dr @ Y), axis=0))
        # a zero denominator (no pairing of left and right vectors) certifies nothing
        est = np.where(rigid, 0.0, np.where(den > 0, num / np.where(den > 0, den, 1.0), np.inf))
        return est, (cert, cr, cl)

    def enrich(self, work, bad: np.ndarray) -> int:
        """Add the corrections ``K~^-1 r`` and ``K~^-1 l`` of the ``bad`` branches to the basis.

        With a plane parity the left correction is ``S conj`` of the right one
        (``l = S conj(r)``, :mod:`rotormodel.parity`): the right one alone,
        split by the basis into its two sets, spans the same directions.
        """
        cert, cr, cl = work
        def times(X, C):         # real X, complex C: two real products, no complex copy of X
            return X @ C.real + 1j * (X @ C.imag)

        if self.solver.parity_r is not None:
            corr = times(cert.inv_P, cr[:, bad])
        else:
            corr = np.concatenate([times(cert.inv_P, cr[:, bad]), times(cert.inv_PL(), cl[:, bad])], axis=1)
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

    An undamped symmetric part (no damping, gyroscopic or circulatory
    term: the torsion of a rotor) by :func:`rotormodel.low_modes.undamped_low_modes`.
    Otherwise, without rigid-body modes, by :func:`reduced_low_modes` (eigenvalues of the
    companion matrix, vectors by inverse iteration: measured 8.5 against 10.7
    ms with the companion's eigenvectors for the 61-DOF axial-torsional block
    of the benchmark rotor); with them, or for a singular stiffness, by
    :func:`rotormodel.modal.low_modes`, which deflates them exactly (vectors
    by inverse iteration too).
    """
    N = stiffness_null_space(K)
    if not D.any() and np.array_equal(K, K.T) and np.array_equal(M, M.T):
        out = undamped_low_modes(M, K, N, n_modes)
        if out is not None:
            return out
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
        self.M = self.metric = block.M
        self.fixed = fixed        # speed-independent: the same modes at every speed
        self._memo = None
        self._parts = None

    def candidates(self, speed: float):
        if self.fixed and self._memo is not None:
            return self._memo
        if self._parts is None:
            self._parts = _independent_parts(self.block)
        out = _dense_candidates(self.block, speed, self.n_comp, self._parts)
        _require_finite(out[0], out[1])
        if self.fixed:
            self._memo = out
        return out

    def pad(self, Y):
        return Y

    def shapes_rows(self, rows, Y):
        return Y[rows]
