"""Independent reference solutions for annular discs clamped at the bore.

Nothing here uses ``rotormodel``: the tests compare the harmonic disc element
(``rotormodel.elements.disc``) with these solutions.

Geometry: an annulus ``b_in <= r <= a_out`` (inner radius ``b_in``, outer
radius ``a_out``, the notation of Leissa, Vibration of Plates, NASA SP-160,
1969, sec. 2.2, where ``a`` is the outer and ``b`` the inner radius), clamped
at the inner edge and free at the outer edge.

Exact (Bessel-function) solutions, roots of the frequency determinant found
by a sign scan and ``brentq``:

* :func:`transverse_lambda2` - Kirchhoff plate, ``n`` nodal diameters:
  ``w = [A J_n(k r) + B Y_n(k r) + C I_n(k r) + D K_n(k r)] cos(n theta)``,
  ``k^4 = rho h omega^2 / D``; clamped ``w = w_r = 0`` at ``b_in``, free
  ``M_r = V_r = 0`` at ``a_out`` (Leissa eqs. 2.2-2.3, 2.24). Returns
  ``lambda^2 = omega a_out^2 sqrt(rho h / D)``.
* :func:`torsional_frequencies` - in-plane torsion (zero nodal diameter,
  ``v = V(r)``, ``u = 0``): ``V = A J_1(k r) + B Y_1(k r)``,
  ``k = omega / c_s``, ``c_s^2 = G / rho``; ``V(b_in) = 0`` and shear stress
  ``G (V' - V / r) = 0`` at ``a_out``.
* :func:`radial_frequencies` - in-plane axisymmetric radial (breathing)
  vibration: ``U = A J_1(k r) + B Y_1(k r)``, ``k = omega / c_p``,
  ``c_p^2 = E / (rho (1 - nu^2))`` (plane stress); ``U(b_in) = 0`` and
  ``sigma_r = 0`` at ``a_out``.
* :func:`in_plane_frequencies` - in-plane vibration with ``n >= 1`` nodal
  diameters, from the plane-stress Helmholtz potentials ``phi = F(r) cos n
  theta`` (dilatational, ``c_p``) and ``psi = Psi(r) sin n theta``
  (equivoluminal, ``c_s``), ``u = phi_r + psi_theta / r``, ``v = phi_theta / r
  - psi_r`` (Graff, Wave Motion in Elastic Solids, 1975, sec. 8.1; the
  formulation used for annuli by Bashmal, Bhat and Rakheja, JSV 322, 2009).

Rayleigh-Ritz solutions (many global polynomials, spectral convergence):

* :func:`prestress_uniform` - closed-form plane-stress stresses of a uniform
  rotating annulus (Timoshenko and Goodier, Theory of Elasticity, 3rd ed.,
  sec. 32), radial displacement zero at the bore (or free), optional radial
  rim load.
* :func:`prestress_ritz` - the same axisymmetric problem for a linearly
  tapered disc, by Ritz with polynomials ``u = (r - b_in) P_k``.
* :func:`spinning_plate_frequencies` - out-of-plane vibration of the spinning
  prestressed plate in the rotating frame, ``n`` nodal diameters:
  ``(K_e + W^2 K_g) c = omega^2 M c`` with
  ``U_e = 1/2 int D [k_r^2 + k_t^2 + 2 nu k_r k_t + 2 (1 - nu) k_rt^2] r dr``,
  ``U_g = 1/2 int h (s_r w_r^2 + s_t n^2 w^2 / r^2) r dr`` and
  ``T = 1/2 int rho h w^2 r dr`` (the angular factor is common); ``w =
  xi^2 P_k(2 xi - 1)``, ``xi = (r - b_in) / (a_out - b_in)``, so that
  ``w = w_r = 0`` at the bore; the free-edge conditions are natural.
"""

from __future__ import annotations

import numpy as np
from numpy.polynomial import legendre
from scipy import special
from scipy.linalg import eigh
from scipy.optimize import brentq


def _roots(det, x_max, n_roots, n_scan=4000, x_min=1e-3):
    """First ``n_roots`` sign changes of ``det`` on ``(x_min, x_max)``, refined."""
    x = np.linspace(x_min, x_max, n_scan)
    d = np.array([det(v) for v in x])
    out = []
    for k in range(x.size - 1):
        if np.sign(d[k]) != np.sign(d[k + 1]) and np.isfinite(d[k]) and np.isfinite(d[k + 1]):
            root = brentq(det, x[k], x[k + 1], xtol=1e-14, rtol=1e-15, maxiter=200)
            # reject poles: a true root has a small determinant nearby
            if abs(det(root)) < 1e-6 * max(abs(d[k]), abs(d[k + 1])):
                out.append(root)
        if len(out) == n_roots:
            break
    if len(out) < n_roots:
        raise RuntimeError(f"found only {len(out)} roots below {x_max}")
    return np.array(out)


def _bessel(kind, n, x, d=0):
    """``d``-th derivative of the Bessel-type function of order ``n`` at ``x``."""
    f = {"J": (special.jv, special.jvp), "Y": (special.yv, special.yvp),
         "I": (special.iv, special.ivp), "K": (special.kv, special.kvp)}[kind]
    return f[0](n, x) if d == 0 else f[1](n, x, d)


def transverse_lambda2(ratio, n, nu=0.3, n_roots=3, lambda_max=20.0, inner="clamped",
                       outer="free"):
    """Exact ``lambda^2 = omega a^2 sqrt(rho h / D)`` of an annular Kirchhoff plate.

    Parameters
    ----------
    ratio : float
        ``b / a``, inner over outer radius (``0 < ratio < 1``).
    n : int
        Number of nodal diameters.
    nu : float
        Poisson's ratio.
    n_roots : int
        Number of frequency parameters (0, 1, 2 ... nodal circles).
    lambda_max : float
        Upper end of the scan in ``lambda = sqrt(lambda^2)``.
    inner, outer : {"clamped", "free"}
        Edge conditions (default: clamped bore, free rim). ``inner="free",
        outer="clamped"`` with a vanishing ``ratio`` is the clamped circular
        plate of Leissa's Table 2.1, a check of this solver.
    """
    a, b = 1.0, float(ratio)

    def edge(kind, k, r, cond):
        sgn = -1.0 if kind in "JY" else 1.0   # lap_n Z(k r) = sgn k^2 Z
        z = [_bessel(kind, n, k * r, d) * k ** d for d in (0, 1, 2)]
        if cond == "clamped":
            return [z[0], z[1]]
        m_r = z[2] + nu * (z[1] / r - n * n * z[0] / r ** 2)
        # V_r ~ d/dr(lap w) - (1 - nu) n^2 / r^2 (w_r - w / r)
        v_r = sgn * k ** 2 * z[1] - (1 - nu) * n * n / r ** 2 * (z[1] - z[0] / r)
        return [m_r, v_r]

    def column(kind, k):
        col = np.array(edge(kind, k, b, inner) + edge(kind, k, a, outer))
        return col / np.abs(col).max()

    def det(lam):
        k = lam / a
        return np.linalg.det(np.column_stack([column(c, k) for c in "JYIK"]))

    lam = _roots(det, lambda_max, n_roots, n_scan=int(lambda_max / 0.02), x_min=0.05)
    return lam ** 2


def _two_term_roots(columns, k_max, n_roots):
    def det(k):
        return np.linalg.det(np.column_stack([c / np.abs(c).max() for c in columns(k)]))
    return _roots(det, k_max, n_roots, n_scan=6000)


def torsional_frequencies(E, rho, nu, b_in, a_out, n_modes=3):
    """Exact in-plane torsional (zero nodal diameter) frequencies [rad/s]."""
    cs = np.sqrt(E / (2 * (1 + nu)) / rho)

    def columns(k):
        cols = []
        for kind in "JY":
            z0 = _bessel(kind, 1, k * b_in)
            za, dza = _bessel(kind, 1, k * a_out), k * _bessel(kind, 1, k * a_out, 1)
            cols.append(np.array([z0, dza - za / a_out]))
        return cols
    k = _two_term_roots(columns, (n_modes + 1.5) * np.pi / (a_out - b_in), n_modes)
    return k * cs


def radial_frequencies(E, rho, nu, b_in, a_out, n_modes=3):
    """Exact in-plane axisymmetric radial frequencies [rad/s] (plane stress)."""
    cp = np.sqrt(E / (rho * (1 - nu ** 2)))

    def columns(k):
        cols = []
        for kind in "JY":
            z0 = _bessel(kind, 1, k * b_in)
            za, dza = _bessel(kind, 1, k * a_out), k * _bessel(kind, 1, k * a_out, 1)
            cols.append(np.array([z0, dza + nu * za / a_out]))
        return cols
    k = _two_term_roots(columns, (n_modes + 1.5) * np.pi / (a_out - b_in), n_modes)
    return k * cp


def in_plane_frequencies(E, rho, nu, b_in, a_out, n, n_modes=3):
    """Exact in-plane frequencies [rad/s] with ``n >= 1`` nodal diameters."""
    cp = np.sqrt(E / (rho * (1 - nu ** 2)))
    cs = np.sqrt(E / (2 * (1 + nu)) / rho)

    def fields(kind, wave, omega, r):
        """U, V, U', V' of u = U cos, v = V sin from one potential term."""
        k = omega / (cp if wave == "p" else cs)
        z = [_bessel(kind, n, k * r, d) * k ** d for d in (0, 1, 2)]
        if wave == "p":        # phi = Z cos: U = Z', V = -n Z / r
            U, V = z[1], -n * z[0] / r
            dU, dV = z[2], -n * z[1] / r + n * z[0] / r ** 2
        else:                  # psi = Z sin: U = n Z / r, V = -Z'
            U, V = n * z[0] / r, -z[1]
            dU, dV = n * z[1] / r - n * z[0] / r ** 2, -z[2]
        return U, V, dU, dV

    def det(omega):
        cols = []
        for wave in "ps":
            for kind in "JY":
                Ub, Vb, _, _ = fields(kind, wave, omega, b_in)
                Ua, Va, dUa, dVa = fields(kind, wave, omega, a_out)
                s_r = dUa + nu * (Ua + n * Va) / a_out          # sigma_r / C1
                t_r = dVa - Va / a_out - n * Ua / a_out         # tau_rt / G
                c = np.array([Ub, Vb, s_r, t_r])
                cols.append(c / np.abs(c).max())
        return np.linalg.det(np.column_stack(cols))

    w_max = (n_modes + 2.0) * np.pi * cp / (a_out - b_in)
    return _roots(det, w_max, n_modes, n_scan=8000, x_min=1e-3 * cs / a_out)


# ---------------------------------------------------------------- prestress

def prestress_uniform(E, rho, nu, b_in, a_out, h, r, rim_pull=0.0, bore="fixed"):
    """Closed-form ``sigma_r, sigma_theta`` per speed^2 [Pa s^2] of a uniform disc.

    ``u = A r + B / r - (1 - nu^2) rho r^3 / (8 E)`` (Timoshenko and Goodier,
    sec. 32); ``u(b_in) = 0`` (``bore="fixed"``) or ``sigma_r(b_in) = 0``
    (``"free"``), ``sigma_r(a_out) = rim_pull / (2 pi a_out h)``.
    """
    c1 = E / (1 - nu ** 2)
    k = (1 - nu ** 2) * rho / (8 * E)
    t = rim_pull / (2 * np.pi * a_out * h)

    def rows(x):   # (u, sigma_r) at x as linear functions of (A, B) + constant
        return (np.array([x, 1 / x]), -k * x ** 3,
                np.array([c1 * (1 + nu), -c1 * (1 - nu) / x ** 2]), -c1 * (3 + nu) * k * x ** 2)
    ub, ub0, sb, sb0 = rows(b_in)
    _, _, sa, sa0 = rows(a_out)
    first = (ub, -ub0) if bore == "fixed" else (sb, -sb0)
    A, B = np.linalg.solve(np.array([first[0], sa]), np.array([first[1], t - sa0]))
    r = np.asarray(r, float)
    s_r = c1 * ((1 + nu) * A - (1 - nu) * B / r ** 2) - (3 + nu) * rho / 8 * r ** 2
    s_t = c1 * ((1 + nu) * A + (1 - nu) * B / r ** 2) - (1 + 3 * nu) * rho / 8 * r ** 2
    return s_r, s_t


def prestress_ritz(E, rho, nu, b_in, a_out, h_in, h_out, r, rim_pull=0.0, n_terms=24):
    """Ritz solution of the rotating tapered annulus, ``u(b_in) = 0``, per speed^2.

    Minimizes ``1/2 int C1 h (e_r^2 + e_t^2 + 2 nu e_r e_t) r dr - int rho h
    r^2 u r dr - rim_pull / (2 pi) u(a_out)`` over ``u = (r - b_in) P_k(x)``.
    """
    c1 = E / (1 - nu ** 2)
    L = a_out - b_in
    xg, wg = legendre.leggauss(120)
    rg = b_in + L * (xg + 1) / 2
    wg = wg * L / 2
    hg = h_in + (h_out - h_in) * (rg - b_in) / L

    def basis(rr):
        x = 2 * (rr - b_in) / L - 1
        P = np.stack([legendre.legval(x, np.eye(n_terms)[k]) for k in range(n_terms)], -1)
        dP = np.stack([legendre.legval(x, legendre.legder(np.eye(n_terms)[k])) for k in
                       range(n_terms)], -1) * 2 / L
        s = (rr - b_in)[..., None]
        return s * P, P + s * dP

    u, du = basis(rg)
    er, et = du, u / rg[:, None]
    Kmat = np.einsum("q,qi,qj->ij", wg * c1 * hg * rg, er, er) \
        + np.einsum("q,qi,qj->ij", wg * c1 * hg * rg, et, et) \
        + nu * np.einsum("q,qi,qj->ij", wg * c1 * hg * rg, er, et) \
        + nu * np.einsum("q,qi,qj->ij", wg * c1 * hg * rg, et, er)
    f = np.einsum("q,qi->i", wg * rho * hg * rg ** 2, u)
    ua, _ = basis(np.array([a_out]))
    f = f + rim_pull / (2 * np.pi) * ua[0]
    c = np.linalg.solve(Kmat, f)
    r = np.asarray(r, float)
    u, du = basis(r)
    U, dU = u @ c, du @ c
    return c1 * (dU + nu * U / r), c1 * (U / r + nu * dU)


# ---------------------------------------------------------------- spinning plate

def spinning_plate_frequencies(E, rho, nu, b_in, a_out, h_in, h_out, n, speed,
                               stress, n_terms=22, n_modes=3):
    """Rotating-frame out-of-plane frequencies [rad/s] of a spinning plate.

    Parameters
    ----------
    stress : callable
        ``stress(r) -> (sigma_r, sigma_theta)`` per speed^2 [Pa s^2].
    """
    L = a_out - b_in
    xg, wg = legendre.leggauss(100)
    rg = b_in + L * (xg + 1) / 2
    wg = wg * L / 2
    hg = h_in + (h_out - h_in) * (rg - b_in) / L
    Dg = E * hg ** 3 / (12 * (1 - nu ** 2))
    xi = (rg - b_in) / L
    x = 2 * xi - 1
    eye = np.eye(n_terms)
    P = np.stack([legendre.legval(x, eye[k]) for k in range(n_terms)], -1)
    dP = np.stack([legendre.legval(x, legendre.legder(eye[k], 1)) for k in range(n_terms)], -1) * 2
    ddP = np.stack([legendre.legval(x, legendre.legder(eye[k], 2)) for k in range(n_terms)], -1) * 4
    s = xi[:, None]
    w = s ** 2 * P                                    # derivatives in xi, then / L
    w1 = (2 * s * P + s ** 2 * dP) / L
    w2 = (2 * P + 4 * s * dP + s ** 2 * ddP) / L ** 2
    rr = rg[:, None]
    kr = w2
    kt = w1 / rr - n * n * w / rr ** 2
    krt = n * (w1 / rr - w / rr ** 2)                 # |d/dr (w_theta / r)|
    wq = wg * rg

    def form(c, A, B):
        return np.einsum("q,qi,qj->ij", wq * c, A, B)
    Ke = (form(Dg, kr, kr) + form(Dg, kt, kt) + nu * (form(Dg, kr, kt) + form(Dg, kt, kr))
          + 2 * (1 - nu) * form(Dg, krt, krt))
    s_r, s_t = stress(rg)
    Kg = form(hg * s_r, w1, w1) + n * n * form(hg * s_t / rg ** 2, w, w)
    Mm = form(rho * hg, w, w)
    Kt = Ke + speed ** 2 * Kg
    lam = eigh(Mm, Kt, eigvals_only=True)[::-1]       # 1 / omega^2, largest first
    return 1 / np.sqrt(lam[:n_modes])
