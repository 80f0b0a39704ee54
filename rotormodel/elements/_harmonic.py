"""The shared base of the harmonic elements (blade rows and discs).

Both describe deviations from a rigid hub frame that follows one shaft node
by zero and one nodal diameter coefficients on radial nodes, with the same
kinematics (``rotating_frame_operators``), the same radial interpolation
(linear and cubic Hermite, :func:`radial_shapes`), the same exact angle
averages (:data:`N_ANGLES`) and the same DOF bookkeeping
(:class:`HarmonicLayout`); they differ in their node DOFs and strain energy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _validate as check
from ..dofs import AXIAL_TORSIONAL, LATERAL
from .base import N_NODE_DOFS, NODE_DOFS, NODE_FAMILIES, ElementDofs, node_dofs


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


# ------------------------------------------------------- shared layout and base

N_ANGLES = 8
"""Trapezoid rule in the blade / disc angle: exact for harmonics below 8 (the
energies of zero and one nodal diameter fields have harmonics <= 2)."""

HUB_DOFS = NODE_DOFS
"""Hub (shaft node) DOFs, first in the local DOF vector of a harmonic element."""
N_HUB_DOFS = N_NODE_DOFS

COS, SIN, ONE = "cos", "sin", "one"


@dataclass(frozen=True)
class HarmonicLayout:
    """The local DOFs of a harmonic element (blade row or disc).

    The local vector is the 6 hub DOFs, then ``node_dofs`` for each radial
    node ``0`` (root or bore) ... ``n`` (tip or rim).

    Attributes
    ----------
    node_dofs : tuple of str
        Harmonic DOFs of one radial node, in local order.
    zero_nd_dofs : tuple of str
        The zero-nodal-diameter (axial-torsional) ones; the others are lateral.
    lateral_pairs : tuple of (str, str, float)
        Complex pairs ``(a, b, sign)``: ``a + i sign b`` whirls like ``x + i y``.
    sub_families : dict
        Named DOF subsets (``family=`` of the hub-fixed frequencies).
    fields : tuple
        ``(node DOF indices, "lin" | "her", component 0 = u, 1 = v, 2 = w,
        (sign, "cos" | "sin" | "one"))`` per displacement coefficient.
    """

    node_dofs: tuple[str, ...]
    zero_nd_dofs: tuple[str, ...]
    lateral_pairs: tuple[tuple[str, str, float], ...]
    sub_families: dict
    fields: tuple

    @property
    def n_node_dofs(self) -> int:
        return len(self.node_dofs)

    def local_families(self, n_radial_nodes: int) -> list[str]:
        """Family of every local DOF."""
        node = [AXIAL_TORSIONAL if d in self.zero_nd_dofs else LATERAL for d in self.node_dofs]
        return list(NODE_FAMILIES) + node * n_radial_nodes

    def local_dofs(self, name: str, n_radial_nodes: int, hub_labels: tuple[str, ...]
                   ) -> tuple[tuple[str, ...], tuple[str, ...], tuple[tuple[int, int, float], ...]]:
        """Labels, families and complex pairs of the local DOFs.

        What ``blade_row_dofs`` and ``disc_dofs`` return.

        Returns
        -------
        labels : tuple of str
            ``hub_labels`` (6), then ``<name>.r<j>.<dof>`` for radial node
            ``j`` and each of ``node_dofs``.
        families : tuple of str
            ``"lateral"`` or ``"axial-torsional"`` per local DOF.
        pairs : tuple of (int, int, float)
            Complex pairs ``(a, b, sign)`` of the element's own lateral DOFs,
            local indices: ``q[a] + i sign q[b]`` whirls like ``x + i y`` of
            the hub. The hub pairs ``(x, y, +1)``, ``(ry, rx, -1)`` belong to
            the shaft and are not repeated.
        """
        labels = list(hub_labels)
        pairs = []
        pos = {d: k for k, d in enumerate(self.node_dofs)}
        for j in range(n_radial_nodes):
            base = N_HUB_DOFS + self.n_node_dofs * j
            labels += [f"{name}.r{j}.{d}" for d in self.node_dofs]
            pairs += [(base + pos[a], base + pos[b], s) for a, b, s in self.lateral_pairs]
        return tuple(labels), tuple(self.local_families(n_radial_nodes)), tuple(pairs)

    def node_indices(self, j: int) -> np.ndarray:
        """Local indices of the DOFs of radial node ``j``."""
        return N_HUB_DOFS + self.n_node_dofs * j + np.arange(self.n_node_dofs)

    def hub_fixed_indices(self, n_radial_nodes: int, family: str | None = None) -> np.ndarray:
        """Local indices left with the hub fixed and radial node 0 clamped.

        ``family``: None for all, or a key of ``sub_families``.
        """
        if family is not None and family not in self.sub_families:
            raise ValueError(f"family = {family!r}: expected None or one of "
                             f"{sorted(self.sub_families)}")
        keep = self.node_dofs if family is None else self.sub_families[family]
        sel = np.array([d in keep for d in self.node_dofs])
        mask = np.concatenate([np.zeros(N_HUB_DOFS + self.n_node_dofs, bool),
                               np.tile(sel, n_radial_nodes - 1)])
        return np.flatnonzero(mask)

    def element_dofs(self, name: str, node: int, n_radial_nodes: int, *, fixed=(),
                     carrier=None, linked=()) -> ElementDofs:
        """The element-protocol DOFs of the element on shaft node ``node``."""
        labels, families, pairs = self.local_dofs(name, n_radial_nodes, node_dofs(node))
        return ElementDofs(nodes=(node,), labels=labels[N_HUB_DOFS:],
                           families=families[N_HUB_DOFS:], kinds=self.node_dofs * n_radial_nodes, pairs=pairs,
                           fixed=tuple(int(i) for i in fixed), carrier=carrier,
                           linked=tuple(int(i) for i in linked))

    def scatter(self, el: dict) -> dict:
        """Radial-element matrices summed into the element's matrices (:func:`scatter_elements`)."""
        ne = el["M"].shape[0]
        lat = np.array([f == LATERAL for f in self.local_families(ne + 1)])
        return scatter_elements(el, N_HUB_DOFS, self.n_node_dofs, lat)


def radial_shapes(xi: np.ndarray, dr: np.ndarray) -> dict[str, tuple]:
    """Radial shape functions and r-derivatives at ``xi``, shape ``(n_el, n_q, k)``.

    Linear ``[1 - xi, xi]`` (the paper's eq. 5) and cubic Hermite on (value,
    d/dr) at both ends: ``{"lin": (f, f', f''), "her": (f, f', f'')}`` (the
    linear ``f''`` is zero). (Eq. 6 of the scan prints B, C, D with the
    opposite sign; the standard Hermite functions are used.)
    """
    x = np.broadcast_to(xi[None, :], (dr.size, xi.size))
    h = dr[:, None]
    lin = np.stack([1 - x, x], axis=-1)
    lin_d = np.stack([-1 / h + 0 * x, 1 / h + 0 * x], axis=-1)
    her = np.stack([1 - 3 * x**2 + 2 * x**3, h * (x - 2 * x**2 + x**3),
                    3 * x**2 - 2 * x**3, h * (x**3 - x**2)], axis=-1)
    her_d = np.stack([(-6 * x + 6 * x**2) / h, 1 - 4 * x + 3 * x**2,
                      (6 * x - 6 * x**2) / h, 3 * x**2 - 2 * x], axis=-1)
    her_dd = np.stack([(-6 + 12 * x) / h**2, (-4 + 6 * x) / h,
                       (6 - 12 * x) / h**2, (6 * x - 2) / h], axis=-1)
    return {"lin": (lin, lin_d, np.zeros_like(lin)), "her": (her, her_d, her_dd)}


def angle_factor(kind: tuple[float, str], th: np.ndarray):
    """``g(th)``, ``dg/dth``, ``d2g/dth2`` of a field's angular factor ``(sign, kind)``."""
    sgn, f = kind
    if f == COS:
        return sgn * np.cos(th), -sgn * np.sin(th), -sgn * np.cos(th)
    if f == SIN:
        return sgn * np.sin(th), sgn * np.cos(th), -sgn * np.sin(th)
    one = np.ones_like(th)
    return one, 0 * one, 0 * one


def element_fields(layout: HarmonicLayout, xi: np.ndarray, dr: np.ndarray, r: np.ndarray):
    """Displacement fields of the radial elements and their velocity operators.

    Parameters
    ----------
    layout : HarmonicLayout
    xi : ndarray
        Quadrature points on ``[0, 1]``.
    dr : ndarray
        Element lengths [m], ``(n_el,)``.
    r : ndarray
        Radii of the quadrature points [m], ``(n_el, n_q)``.

    Returns
    -------
    F : dict
        ``S`` (the deviation ``(u, v, w)`` per element DOF), its derivatives
        ``S_t`` (d/dth), ``S_tt``, ``S_r``, ``S_rr``, ``S_rt``: arrays
        ``(3, n_el, n_q, n_th, 6 + 2 n_node)``.
    rq : ndarray
        ``r`` broadcast to ``(n_el, n_q, n_th)``.
    A, B, D : ndarray
        :func:`rotating_frame_operators` at those points.
    """
    ne, nq = r.shape
    sh = radial_shapes(xi, dr)
    th = 2 * np.pi * np.arange(N_ANGLES) / N_ANGLES
    n_node = layout.n_node_dofs
    shp = (ne, nq, th.size, N_HUB_DOFS + 2 * n_node)
    names = ("S", "S_t", "S_tt", "S_r", "S_rr", "S_rt")
    F = {k: np.zeros((3,) + shp) for k in names}
    for idx, interp, comp, kind in layout.fields:
        g, g_t, g_tt = (a[None, None, :, None] for a in angle_factor(kind, th))
        f, f_d, f_dd = (a[:, :, None, :] for a in sh[interp])
        cols = [N_HUB_DOFS + node * n_node + k for node in (0, 1) for k in idx]
        F["S"][comp][..., cols] += g * f
        F["S_t"][comp][..., cols] += g_t * f
        F["S_tt"][comp][..., cols] += g_tt * f
        F["S_r"][comp][..., cols] += g * f_d
        F["S_rr"][comp][..., cols] += g * f_dd
        F["S_rt"][comp][..., cols] += g_t * f_d
    rq = np.broadcast_to(r[:, :, None], (ne, nq, th.size))
    cq = np.broadcast_to(np.cos(th), rq.shape)
    sq = np.broadcast_to(np.sin(th), rq.shape)
    A, B, D = rotating_frame_operators(F["S"], F["S_t"], cq, sq, rq, N_HUB_DOFS)
    return F, rq, A, B, D


def kinetic_matrices(A, B, D, mass_weight: np.ndarray, r: np.ndarray) -> dict[str, np.ndarray]:
    """``M``, ``G``, ``M_ni`` of the radial elements from the velocity operators.

    ``M = <A^T A>``, ``G = <A^T B + r D> - transpose``, ``M_ni = <B^T B>``
    (:func:`rotating_frame_operators`); ``mass_weight`` ``(n_el, n_q)`` is the
    mass per quadrature point and angle sample (weights included) [kg].
    """
    M = np.einsum("eq,eqtci,eqtcj->eij", mass_weight, A, A)
    Nm = np.einsum("eq,eqtci,eqtcj->eij", mass_weight, A, B)
    Nm[:, :N_HUB_DOFS, :] += np.einsum("eq,eqtij->eij", mass_weight * r, D)
    G = Nm - np.swapaxes(Nm, 1, 2)
    M_ni = np.einsum("eq,eqtci,eqtcj->eij", mass_weight, B, B)
    return {"M": M, "G": G, "M_ni": M_ni}


def hub_fixed_indices(element, family: str | None = None) -> np.ndarray:
    """Local indices of the DOFs left with the hub fixed and radial node 0 clamped.

    Parameters
    ----------
    element : BladeRow or Disc
        Radial node 0 is the blade root or the disc's bore.
    family : str, optional
        None for all, or a key of the element's ``SUB_FAMILIES``.
    """
    return element.layout.hub_fixed_indices(element.n_radial_nodes, family)


def frequencies_hub_fixed(element, m: dict, speed: float, n_modes: int | None,
                          family: str | None, coupled: str, *, owner: str) -> np.ndarray:
    """Frequencies [Hz] of a harmonic element on a fixed hub, radial node 0 clamped.

    The hub DOFs and those of radial node 0 (blade root, disc bore) are
    eliminated; the frequencies are the positive imaginary parts of the
    eigenvalues of ``M q'' + speed G q' + (K + speed^2 (K_w - M_ni)) q = 0``
    (:func:`gyroscopic_frequencies`), in the inertial frame.

    Parameters
    ----------
    element : BladeRow or Disc
    m : dict
        Its matrices (``M``, ``G``, ``K``, ``K_w``, ``M_ni``).
    speed : float
        Spin speed [rad/s].
    n_modes : int or None
        Number of frequencies returned (None: all).
    family : str or None
        Restrict to a DOF subset, a key of the element's ``SUB_FAMILIES``. It
        must be decoupled from the rest (relative 1e-12 in ``M``, ``speed G``
        and the effective stiffness), otherwise a ``ValueError`` says through
        what (``coupled``, formatted with ``nm``).
    owner : str
        The public function, for the message on a bad ``speed``.

    Returns
    -------
    numpy.ndarray
        Frequencies [Hz], ascending.
    """
    speed = check.finite(owner, "speed", speed, "rad/s")
    free = hub_fixed_indices(element)
    keep = hub_fixed_indices(element, family)
    other = np.setdiff1d(free, keep)
    Keff = m["K"] + speed ** 2 * (m["K_w"] - m["M_ni"])
    if other.size:
        for nm, X in (("M", m["M"]), ("G", speed * m["G"]), ("K", Keff)):
            scale = np.abs(X[np.ix_(free, free)]).max(initial=0.0)
            if np.abs(X[np.ix_(keep, other)]).max(initial=0.0) > 1e-12 * scale:
                raise ValueError(f"family = {family!r}: these DOFs are coupled to the rest of "
                                 f"{coupled.format(nm=nm)}; use a wider family")
    ix = np.ix_(keep, keep)
    return gyroscopic_frequencies(m["M"][ix], speed * m["G"][ix], Keff[ix], n_modes)
