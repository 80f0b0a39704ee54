"""One sample of the robust study: the closed loop at a speed, its least damping over speed.

:class:`Evaluator` holds the parametric plant and the controller (sent once
to each worker); the numerical pieces it uses (block-wise eigenvalues, the
bracketed minimum over speed) live here too. Importable from
:mod:`controllers.robust`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Callable

if TYPE_CHECKING:  # annotations only
    from numpy.typing import ArrayLike

    from rotormodel.parametric_model import ParametricModel
    from rotormodel.reduced_model import ReducedModel

import numpy as np
import scipy.linalg as la

from .stability import MAX_ADDED_SPEEDS, SPEED_TOLERANCE, _deciding, _flag, _Point, _unstable


# ---------------------------------------------------------------------------
# one sample: the closed loop at a speed, and its least damping over speed


class Evaluator:
    """Closed-loop damping of the parametric plant with a controller (picklable, sent once).

    Parameters
    ----------
    model : rotormodel.parametric.ParametricModel
    controller : control.StateSpace or callable
        Designed on the nominal plant (it is the hardware); a callable
        ``controller(plant, speed)`` is a scheduled design, cached per speed.
    speeds : array
        The speed grid [rad/s].
    delays : dict, optional
        Controller output name -> (nominal delay [s], Pade order) of the
        loops whose delay is a parameter; ``controller`` is then the law
        without that delay.
    band_hz : float, optional
        Band of the damping figures (default: the model's cutoff).
    """

    def __init__(self, model: ParametricModel, controller: Any, speeds: ArrayLike, *,
                 delays: ArrayLike | None = None, band_hz: float | None = None, refine: bool = True,
                 max_added_speeds: int = MAX_ADDED_SPEEDS, nominal: ArrayLike | None = None,
                 converge: bool = True) -> None:
        self.model = model
        self.nominal = model.centre if nominal is None else np.asarray(nominal, float)
        self.controller = controller
        self.speeds = np.asarray(speeds, float)
        self.delays = dict(delays or {})
        band = band_hz if band_hz is not None else model.base.cutoff_hz
        self.band = np.inf if band is None else float(band)
        self.refine = refine
        self.converge = converge
        self.max_added_speeds = int(max_added_speeds)
        self.names = model.names
        self._cache = {}
        self._last_controller = None
        self._sample_family = None
        from rotormodel import control_name

        base = model.base
        self._u = [control_name(n) for n in base.input_names]
        self._y = [control_name(n) for n in base.output_names]

    def __getstate__(self):
        d = dict(self.__dict__)
        d["_cache"] = {}
        d["_last_controller"] = None
        d["_sample_family"] = None
        return d

    # -- the controller of a sample
    def _law(self, speed: float):
        c = self.controller
        if callable(c) and not hasattr(c, "A"):
            # a scheduled controller is a table over speed: designed on a grid of
            # SPEED_TOLERANCE of the range (the refinement's resolution), held between
            step = SPEED_TOLERANCE * max(float(self.speeds[-1] - self.speeds[0]), 1e-300)
            key = float(self.speeds[0] + step * round((float(speed) - self.speeds[0]) / step))
            if key not in self._cache:
                if len(self._cache) > 256:
                    self._cache.clear()
                self._cache[key] = c(self.model.reduced(self.nominal).state_space(key), key)
            c = self._cache[key]
        return c

    def _controller(self, values, speed):
        """(A, B, C, D, dt, input indices, output indices) of the sample's controller.

        Kept for the last law, gain and delay: within a sample they change only
        with the speed of a scheduled law, so the realization is built once.
        """
        K = self._law(speed)
        gain, delay = 1.0, None
        for p, v in zip(self.model.parameters, values):
            if p.component == "controller" and p.field == "gain":
                gain = float(v)
            elif p.component == "controller" and p.field == "delay":
                delay = float(v)
        last = self._last_controller
        if last is not None and last[0] is K and last[1] == gain and last[2] == delay:
            return last[3]
        out = self._realize(K, gain, delay)
        self._last_controller = (K, gain, delay, out)
        return out

    def _realize(self, K, gain: float, delay):
        import control

        A, B, C, D = (np.asarray(x, float) for x in (K.A, K.B, K.C, K.D))
        outs = list(K.output_labels)
        C, D = gain * C, gain * D
        pades = {}
        if delay is not None and self.delays:
            # the loop's delay as the controller has it, a Pade block after the law
            for name, (_, order) in self.delays.items():
                j = outs.index(name)
                if order not in pades:
                    num, den = control.pade(delay, order)
                    P = control.ss(control.tf(num, den))
                    pades[order] = tuple(np.asarray(x, float) for x in (P.A, P.B, P.C, P.D))
                Ap, Bp, Cp, Dp = pades[order]
                n, m = A.shape[0], Ap.shape[0]
                A2 = np.zeros((n + m, n + m))
                A2[:n, :n] = A
                A2[n:, n:] = Ap
                A2[n:, :n] = Bp @ C[j:j + 1]
                B2 = np.vstack([B, Bp @ D[j:j + 1]])
                C2 = np.hstack([C, np.zeros((C.shape[0], m))])
                D2 = D.copy()
                C2[j] = np.concatenate([Dp[0, 0] * C[j], Cp[0]])
                D2[j] = Dp[0, 0] * D[j]
                A, B, C, D = A2, B2, C2, D2
        iy = [self._y.index(s) for s in K.input_labels]
        iu = [self._u.index(s) for s in outs]
        return A, B, C, D, K.dt, iy, iu

    def closed_loop(self, values: ArrayLike, speed: float,
                    reduced: ReducedModel | None = None) -> tuple[np.ndarray, float]:
        """The closed-loop state matrix at ``values`` and ``speed`` [rad/s] (continuous loops)."""
        red = self.model.reduced(values) if reduced is None else reduced
        lpv = red.lpv()
        Ap = lpv.A(float(speed))
        Ak, Bk, Ck, Dk, dt, iy, iu = self._controller(values, speed)
        if dt:
            from .loop import close_loop

            plant = red.state_space(float(speed))
            import control

            K = control.ss(Ak, Bk, Ck, Dk, dt, inputs=[self._y[i] for i in iy],
                           outputs=[self._u[i] for i in iu])
            K.analog = getattr(self._law(speed), "analog", None)
            return np.asarray(close_loop(plant, K).A, float), dt
        Bu = lpv.B[:, iu]
        Cy = lpv.C[iy]
        top = np.hstack([Ap + Bu @ Dk @ Cy, Bu @ Ck])
        bottom = np.hstack([Bk @ Cy, Ak])
        return np.vstack([top, bottom]), 0

    def _family(self, values, red) -> _LoopFamily | None:
        """The sample's continuous closed loop as a family over speed, kept for the sample.

        None where the loop is not one fixed realization over speed (a scheduled law)
        or is sampled (``dt``): those are closed at each speed by :meth:`closed_loop`.
        """
        c = self.controller
        if callable(c) and not hasattr(c, "A"):
            return None
        values = np.asarray(values, float)
        kept = getattr(self, "_sample_family", None)
        if kept is not None and kept[0] is red and np.array_equal(kept[1], values):
            return kept[2]
        Ak, Bk, Ck, Dk, dt, iy, iu = self._controller(values, 0.0)
        fam = None if dt else _LoopFamily(red.lpv(), Ak, Bk, Ck, Dk, iy, iu)
        self._sample_family = (red, values.copy(), fam)
        return fam

    def point(self, values: ArrayLike, speed: float, reduced: ReducedModel | None = None) -> _Point:
        """The deciding mode at one speed, as :func:`controllers.stability` keeps it."""
        red = self.model.reduced(values) if reduced is None else reduced
        fam = self._family(values, red)
        if fam is not None:
            lam, dt = fam.eigvals(float(speed)), 0
        else:
            A, dt = self.closed_loop(values, speed, red)
            lam = block_eigvals(A)
        s = np.log(lam.astype(complex)) / dt if dt else lam.astype(complex)
        s = s[s.imag >= -1e-12 * np.abs(s)]
        mag = np.abs(s)
        zeta = np.where(mag > 0, -s.real / np.where(mag > 0, mag, 1.0), 0.0)
        k = _deciding(s, zeta, self.band)
        watch = (mag / (2 * np.pi) <= self.band) | _unstable(s)
        return _Point(float(speed), bool(np.any(_unstable(s))), float(zeta[k]),
                      f"{mag[k] / (2 * np.pi):.1f} Hz", s[watch], zeta[watch], s)

    def damping(self, values: ArrayLike, speed: float) -> float:
        """Deciding damping ratio at one speed [-] (negative: unstable)."""
        return self.point(values, speed).damping

    def over_speed(self, values: ArrayLike,
                   reduced: ReducedModel | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(speeds evaluated, deciding damping per speed) with the adaptive refinement."""
        red = self.model.reduced(values) if reduced is None else reduced
        pts = {float(w): self.point(values, w, red) for w in self.speeds}
        if self.refine and self.speeds.size > 1:
            tol = SPEED_TOLERANCE * (self.speeds[-1] - self.speeds[0])
            added = 0
            while added < self.max_added_speeds:
                # onsets are not bracketed (priority 0): a sample is unstable as soon as one
                # speed is, and the least damping is not at an onset; the interval rules
                # that find an unstable window between stable speeds stay
                flagged = [f for f in _flag(pts, tol) if f[0] != 0]
                if not flagged:
                    break
                for _, a, b in flagged[: self.max_added_speeds - added]:
                    m = 0.5 * (a + b)
                    pts[m] = self.point(values, m, red)
                    added += 1
        ws = np.array(sorted(pts))
        return ws, np.array([pts[w].damping for w in ws])

    def sample(self, values: ArrayLike) -> tuple[float, float]:
        """(least damping ratio over the speed range [-], the speed where it occurs [rad/s]).

        The least of the refined speeds, then converged: a bounded Brent search
        between the neighbours of the lowest speed, to ``SPEED_TOLERANCE`` of
        the range, started from the damping already known at those speeds
        (:func:`bracketed_minimum`).
        """
        red = self.model.reduced(values)
        ws, d = self.over_speed(values, red)
        k = int(np.argmin(d))
        best, at = float(d[k]), float(ws[k])
        if self.converge and ws.size > 1:
            lo, hi = float(ws[max(k - 1, 0)]), float(ws[min(k + 1, ws.size - 1)])
            tol = SPEED_TOLERANCE * (ws[-1] - ws[0])
            # the known neighbours seed the first parabola (at an end of the range, the
            # next speed beyond the bracket is the third point)
            near = np.argsort(np.abs(np.arange(ws.size) - k), kind="stable")[:3]
            x, fx = bracketed_minimum(lambda w: self.point(values, w, red).damping, lo, hi,
                                      ws[near], d[near], tol)
            if fx < best:
                best, at = fx, x
        return best, at

    def samples(self, rows: ArrayLike) -> np.ndarray:
        """:meth:`sample` for each row of ``rows``: shape (n, 2)."""
        from rotormodel._threads import one_blas_thread

        @one_blas_thread
        def run():
            return np.array([self.sample(r) for r in np.atleast_2d(rows)]).reshape(-1, 2)

        return run()


# ---------------------------------------------------------------------------
# numerical pieces of a sample


def block_eigvals(A: np.ndarray) -> np.ndarray:
    """Eigenvalues of ``A``, block by block where its nonzero pattern is block-diagonal.

    Parameters
    ----------
    A : ndarray
        A square real matrix (a closed-loop state matrix [1/s]).

    Returns
    -------
    ndarray
        Its eigenvalues (complex), block after block.

    The blocks are the connected components of the exact nonzero pattern
    (:func:`rotormodel.parametric.coupled_blocks`): after a permutation ``A``
    is block-diagonal with exact zeros between the blocks, so its spectrum is
    the union of theirs, with no approximation. A rotor on a decentralized
    controller splits into its lateral and axial-torsional loops; the cost
    falls with the sum of the blocks' cubes.
    """
    from rotormodel.parametric import coupled_blocks

    # the pattern is the same at most speeds of most samples: its blocks are kept by pattern
    pattern = A != 0
    key = (A.shape, np.packbits(pattern).tobytes())
    blocks = _BLOCKS.get(key)
    if blocks is None:
        if len(_BLOCKS) >= 64:
            _BLOCKS.clear()
        blocks = _BLOCKS[key] = coupled_blocks(pattern)
    if len(blocks) == 1:
        return la.eigvals(A)
    return np.concatenate([la.eigvals(A[np.ix_(b, b)]) for b in blocks])


_BLOCKS: dict = {}


class _LoopFamily:
    """One sample's continuous closed loop over speed, split once into its exact blocks.

    ``A(speed) = [[A_p(speed) + B_u D_k C_y, B_u C_k], [B_k C_y, A_k]]`` with the
    plant's ``A_p(speed) = A_0 + speed A_1 + speed^2 A_2`` (:meth:`Evaluator.closed_loop`).
    Within a sample only the speed changes, so the loop's terms, the blocks of its
    nonzero pattern (:func:`block_eigvals`) and each block's parts are formed once;
    a speed then costs the blocks' sums and eigen-solves. The sums are those of
    :meth:`Evaluator.closed_loop`, entry by entry in the same order, so the blocks
    and their eigenvalues are the same to the last bit. At rest the spin terms
    vanish and the pattern can split further: it has blocks of its own.
    """

    def __init__(self, lpv, Ak, Bk, Ck, Dk, iy, iu) -> None:
        from rotormodel.parametric import coupled_blocks

        n, m = lpv.A0.shape[0], Ak.shape[0]
        Bu, Cy = lpv.B[:, iu], lpv.C[iy]
        loop = np.block([[Bu @ Dk @ Cy, Bu @ Ck], [Bk @ Cy, Ak]])
        plant = []
        for X in (lpv.A0, lpv.A1, lpv.A2):
            P = np.zeros((n + m, n + m))
            P[:n, :n] = X
            plant.append(P)
        rest = (plant[0] != 0) | (loop != 0)
        spin = rest | (plant[1] != 0) | (plant[2] != 0)

        def parts(pattern):
            # Fortran order, as LAPACK takes them: a block is summed into its own buffer
            # and solved in place (no copy, no new array per speed)
            return [tuple(np.asfortranarray(X[np.ix_(b, b)]) for X in (*plant, loop))
                    + (np.empty((b.size, b.size), order="F"), np.empty((b.size, b.size), order="F"))
                    for b in coupled_blocks(pattern)]

        self._spinning = parts(spin)
        self._rest = self._spinning if np.array_equal(rest, spin) else parts(rest)

    def eigvals(self, speed: float) -> np.ndarray:
        """Eigenvalues of ``A(speed)`` [1/s], block after block (complex)."""
        out = []
        for P0, P1, P2, L, A, t in (self._rest if speed == 0 else self._spinning):
            # A = P0 + speed P1 + speed^2 P2 + L, the operations of closed_loop in its order,
            # in preallocated buffers: a large temporary per speed costs page faults where
            # the allocator returns freed memory at once (dask's workers set
            # MALLOC_TRIM_THRESHOLD_, which also fixes glibc's mmap threshold at 128 KiB)
            np.multiply(P1, speed, out=t)
            np.add(P0, t, out=A)
            np.multiply(P2, speed**2, out=t)
            np.add(A, t, out=A)
            np.add(A, L, out=A)
            out.append(la.eigvals(A, overwrite_a=True, check_finite=False))
        return out[0] if len(out) == 1 else np.concatenate(out)

GOLDEN = 0.5 * (3.0 - math.sqrt(5.0))


def bracketed_minimum(f: Callable[[float], float], lo: float, hi: float, xs: np.ndarray,
                      fs: np.ndarray, xatol: float, maxfun: int = 100) -> tuple[float, float]:
    """Brent's minimization on ``[lo, hi]`` (Brent 1973, ch. 5), seeded with known values.

    The bounded Brent search (as ``scipy.optimize.minimize_scalar(method=
    "bounded")``, same stopping rule: the bracket within ``xatol``) with the best
    of the known points ``xs`` (values ``fs``, inside or beyond the bracket) as
    its current point and the next two as the previous ones, so that its first
    step is a parabola through points already evaluated instead of a golden
    section from scratch.

    Parameters
    ----------
    f : callable
        The function of one variable (a speed [rad/s] -> a damping ratio [-]).
    lo, hi : float
        The bracket.
    xs, fs : ndarray
        Points already evaluated (at least one inside the bracket) and their values.
    xatol : float
        Absolute tolerance on the minimizer (the unit of ``lo``).
    maxfun : int
        Most new evaluations.

    Returns
    -------
    (x, f(x)) : the best point found and its value.
    """
    sqrt_eps = math.sqrt(2.2e-16)
    order = np.argsort(fs, kind="stable")
    pts = [(float(xs[i]), float(fs[i])) for i in order]
    a, b = float(lo), float(hi)
    xf, fx = pts[0]
    nfc, fnfc = pts[1] if len(pts) > 1 else pts[0]
    fulc, ffulc = pts[2] if len(pts) > 2 else (nfc, fnfc)
    if not a <= xf <= b or b - a <= xatol:
        return xf, fx
    # the previous step, for Brent's acceptance test of a parabola: the bracket
    e = b - a
    rat = 0.0
    xm = 0.5 * (a + b)
    tol1 = sqrt_eps * abs(xf) + xatol / 3.0
    tol2 = 2.0 * tol1
    num = 0
    while abs(xf - xm) > tol2 - 0.5 * (b - a) and num < maxfun:
        golden = True
        if abs(e) > tol1:
            golden = False
            r = (xf - nfc) * (fx - ffulc)
            q = (xf - fulc) * (fx - fnfc)
            p = (xf - fulc) * q - (xf - nfc) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            r, e = e, rat
            if abs(p) < abs(0.5 * q * r) and q * (a - xf) < p < q * (b - xf):
                rat = p / q
                x = xf + rat
                if x - a < tol2 or b - x < tol2:
                    rat = tol1 * (1.0 if xm >= xf else -1.0)
            else:
                golden = True
        if golden:
            e = (a - xf) if xf >= xm else (b - xf)
            rat = GOLDEN * e
        x = xf + (1.0 if rat >= 0 else -1.0) * max(abs(rat), tol1)
        fu = float(f(x))
        num += 1
        if fu <= fx:
            if x >= xf:
                a = xf
            else:
                b = xf
            fulc, ffulc = nfc, fnfc
            nfc, fnfc = xf, fx
            xf, fx = x, fu
        else:
            if x < xf:
                a = x
            else:
                b = x
            if fu <= fnfc or nfc == xf:
                fulc, ffulc = nfc, fnfc
                nfc, fnfc = x, fu
            elif fu <= ffulc or fulc == xf or fulc == nfc:
                fulc, ffulc = x, fu
        xm = 0.5 * (a + b)
        tol1 = sqrt_eps * abs(xf) + xatol / 3.0
        tol2 = 2.0 * tol1
    return xf, fx


def _nominal_values(model) -> np.ndarray:
    """The parameters of the rotor as given: scale factors 1, its own stagger and damping."""
    from rotormodel.parametric import _root_stagger, _components

    out = []
    for p, c in zip(model.parameters, model.centre):
        if p.field == "stagger":
            out.append(_root_stagger(_components(model.rotor, p.component, "stagger")[0]))
        elif p.field in ("modal_damping", "loss_factor"):
            v = model.reduction.get(p.field)
            out.append(float(v) if v is not None else c)
        elif p.component == "controller" and p.field == "delay":
            out.append(c)
        else:
            out.append(1.0)
    return np.array(out, float)
