"""Closed-form frequencies of uniform Timoshenko beams, bars and shafts.

Independent of the project's elements: exact solutions of the continuum
equations (Timoshenko, Phil. Mag. 41, 1921; Huang, J. Appl. Mech. 28, 1961)
with a root search on the exact frequency determinant where needed.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq


def pinned_pinned(E, G, rho, A, I, kappa, L, n_modes=5):
    """Simply supported Timoshenko beam: the mode shapes are sin(n pi z / L) exactly.

    Returns the lower root of the two-spectrum quadratic in omega^2 [rad/s].
    """
    out = []
    for n in range(1, n_modes + 1):
        k = n * np.pi / L
        kga = kappa * G * A
        # det [[rho A w2 - kGA k^2, kGA k], [kGA k, rho I w2 - EI k^2 - kGA]] = 0
        a = rho * A * rho * I
        b = -(rho * A * (E * I * k**2 + kga) + rho * I * kga * k**2)
        c = kga * k**2 * (E * I * k**2 + kga) - (kga * k) ** 2
        w2 = (-b - np.sqrt(b * b - 4 * a * c)) / (2 * a)
        out.append(np.sqrt(w2))
    return np.array(out)


def euler_bernoulli_pinned(E, rho, A, I, L, n_modes=5):
    """Euler-Bernoulli simply supported beam [rad/s]."""
    n = np.arange(1, n_modes + 1)
    return (n * np.pi / L) ** 2 * np.sqrt(E * I / (rho * A))


def _free_free_det(w, E, G, rho, A, I, kappa, L):
    kga = kappa * G * A
    c = rho * A * w**2 / kga
    # (kGA s^2 + rho A w^2)(EI s^2 - kGA + rho I w^2) + kGA^2 s^2 = 0, quadratic in s^2
    qa = kga * E * I
    qb = kga * (rho * I * w**2 - kga) + rho * A * w**2 * E * I + kga**2
    qc = rho * A * w**2 * (rho * I * w**2 - kga)
    disc = np.sqrt(qb * qb - 4 * qa * qc)
    s2 = np.array([(-qb + disc) / (2 * qa), (-qb - disc) / (2 * qa)])
    a2 = s2.max()
    b2 = -s2.min()
    if a2 <= 0 or b2 <= 0:
        raise ValueError("frequency above the Timoshenko cut-off; not handled")
    a, b = np.sqrt(a2), np.sqrt(b2)

    # basis: w = cosh az, sinh az, cos bz, sin bz; theta from theta' = w'' + c w
    def fields(z):
        ta = (a2 + c) / a
        tb = (b2 - c) / b
        w_ = np.array([np.cosh(a * z), np.sinh(a * z), np.cos(b * z), np.sin(b * z)])
        dw = np.array([a * np.sinh(a * z), a * np.cosh(a * z), -b * np.sin(b * z), b * np.cos(b * z)])
        th = np.array([ta * np.sinh(a * z), ta * np.cosh(a * z), -tb * np.sin(b * z), tb * np.cos(b * z)])
        dth = np.array([ta * a * np.cosh(a * z), ta * a * np.sinh(a * z), -tb * b * np.cos(b * z),
                        -tb * b * np.sin(b * z)])
        return w_, dw, th, dth

    rows = []
    for z in (0.0, L):
        w_, dw, th, dth = fields(z)
        rows.append(dth)          # bending moment EI theta' = 0
        rows.append(dw - th)      # shear force kGA (w' - theta) = 0
    Mx = np.array(rows)
    Mx /= np.linalg.norm(Mx, axis=1, keepdims=True)
    return np.linalg.det(Mx)


def free_free(E, G, rho, A, I, kappa, L, n_modes=5):
    """Free-free Timoshenko beam, flexible modes only [rad/s]."""
    eb = (np.array([4.7300407, 7.8532046, 10.9956078, 14.1371655, 17.2787597, 20.4203522])[: n_modes + 1]
          / L) ** 2 * np.sqrt(E * I / (rho * A))
    grid = np.linspace(0.05 * eb[0], 1.2 * eb[n_modes - 1] if n_modes < len(eb) else 1.2 * eb[-1], 40000)
    d = np.array([_free_free_det(w, E, G, rho, A, I, kappa, L) for w in grid])
    roots = []
    for k in np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:])):
        r = brentq(_free_free_det, grid[k], grid[k + 1], args=(E, G, rho, A, I, kappa, L), xtol=1e-12)
        # reject poles (the normalized determinant does not blow up, but be safe)
        if abs(_free_free_det(r, E, G, rho, A, I, kappa, L)) < 1e-6:
            roots.append(r)
        if len(roots) == n_modes:
            break
    return np.array(roots)


def bar_fixed_free(E, rho, L, n_modes=5):
    """Axial bar clamped at z = 0, free at z = L [rad/s]."""
    n = np.arange(1, n_modes + 1)
    return (2 * n - 1) * np.pi / (2 * L) * np.sqrt(E / rho)


def torsion_free_free(G, rho, L, n_modes=5):
    """Uniform circular shaft in torsion, both ends free [rad/s] (flexible modes)."""
    n = np.arange(1, n_modes + 1)
    return n * np.pi / L * np.sqrt(G / rho)
