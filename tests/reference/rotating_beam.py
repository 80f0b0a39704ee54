"""Independent reference solver for rotating Euler-Bernoulli cantilevers.

The beam lies along the radial coordinate ``r`` from the hub radius ``R`` to
the tip ``R + L``; it is clamped at ``r = R``, free at the tip, and rotates
about the Z axis at a constant speed ``W``.  The natural frequencies follow
from the Rayleigh quotient (rotating frame, linearized)::

    U = 1/2 int EI u''^2 dr + 1/2 int F u'^2 dr - s/2 W^2 (int rho A u^2 dr
        + m_tip u(R+L)^2)
    T = 1/2 int rho A udot^2 dr + 1/2 m_tip udot(R+L)^2
    F(r) = W^2 (int_r^{R+L} rho A(s) s ds + m_tip (R + L))

with ``s = 0`` for the out-of-plane (flapwise) displacement along the rotation
axis and ``s = 1`` for the in-plane (lead-lag) displacement, where the
centrifugal softening lowers every ``omega^2`` by exactly ``W^2``.  Coriolis
coupling with the radial extension is neglected.

Method: Rayleigh-Ritz with admissible functions whose second derivative is a
Legendre polynomial, ``u_k'' = P_k(xi)``, integrated twice from the clamped
root so that ``u_k = u_k' = 0`` there (the free-end conditions are natural).
The bending stiffness matrix of a uniform beam is then diagonal and the
convergence is spectral; the eigenproblem is solved for ``1/omega^2`` to avoid
the ill conditioning of the mass matrix.  No beam finite elements are used.
"""
import numpy as np
from numpy.polynomial import chebyshev, legendre
from scipy.linalg import eigh

# beta_n L of the clamped-free Euler-Bernoulli beam (roots of 1 + cos cosh = 0).
_CANTILEVER_BETA_L = np.array(
    [1.87510407, 4.69409113, 7.85475744, 10.99554073, 14.13716839])


def cantilever_beta_l(n_modes=5):
    """Eigenvalues ``beta_n L`` of the static clamped-free beam.

    Parameters
    ----------
    n_modes : int
        Number of modes.

    Returns
    -------
    numpy.ndarray
        ``beta_n L`` (dimensionless): tabulated values for the first five
        modes, the asymptotic ``(2n - 1) pi / 2`` beyond.
    """
    n = np.arange(1, n_modes + 1)
    beta = (2 * n - 1) * np.pi / 2
    k = min(n_modes, _CANTILEVER_BETA_L.size)
    beta[:k] = _CANTILEVER_BETA_L[:k]
    return beta


def cantilever_frequencies(E, rho, area, inertia, length, n_modes=5):
    """Closed-form natural frequencies of a non-rotating uniform cantilever.

    ``omega_n = (beta_n L)^2 sqrt(E I / (rho A L^4))``.

    Parameters
    ----------
    E : float
        Young's modulus [Pa].
    rho : float
        Density [kg/m^3].
    area : float
        Cross-section area [m^2].
    inertia : float
        Second moment of area about the bending axis [m^4].
    length : float
        Beam length [m].
    n_modes : int
        Number of modes.

    Returns
    -------
    numpy.ndarray
        Natural frequencies [rad/s], ascending.
    """
    return cantilever_beta_l(n_modes) ** 2 * np.sqrt(
        E * inertia / (rho * area * length ** 4))


def _profile(value, r):
    """Evaluate a section property given as a constant or a callable of r."""
    return np.broadcast_to(value(r) if callable(value) else value, r.shape)


def rotating_cantilever_frequencies(E, rho, area, inertia, length, hub_radius,
                                    speed, plane="out", n_modes=5,
                                    tip_mass=0.0, n_terms=None):
    """Natural frequencies of a rotating Euler-Bernoulli cantilever.

    Parameters
    ----------
    E : float
        Young's modulus [Pa].
    rho : float
        Density [kg/m^3].
    area : float or callable
        Cross-section area [m^2], constant or ``area(r)`` of the radial
        coordinate ``r`` [m] (vectorized), e.g. a linear taper.
    inertia : float or callable
        Second moment of area about the axis of the bending considered [m^4],
        constant or ``inertia(r)``.
    length : float
        Beam length ``L`` [m].
    hub_radius : float
        Radius ``R`` of the clamped root from the rotation axis [m].
    speed : float
        Rotation speed ``W`` about Z [rad/s].
    plane : {"out", "in"}
        ``"out"``: out-of-plane (flapwise) bending, displacement along the
        rotation axis.  ``"in"``: in-plane (lead-lag) bending, displacement
        tangential in the plane of rotation, with centrifugal softening.
    n_modes : int
        Number of frequencies returned.
    tip_mass : float
        Point mass at the tip [kg] (inertia and centrifugal load, no rotary
        inertia).
    n_terms : int, optional
        Number of Ritz functions; default ``max(30, 2 * n_modes + 20)``.

    Returns
    -------
    numpy.ndarray
        The ``n_modes`` lowest natural frequencies [rad/s] in the rotating
        frame, ascending.  A non-positive eigenvalue (buckling/divergence)
        gives ``nan``.
    """
    if plane not in ("out", "in"):
        raise ValueError("plane must be 'out' or 'in'")
    n = n_terms or max(30, 2 * n_modes + 20)
    if n < n_modes:
        raise ValueError("n_terms must be >= n_modes")
    r_tip = hub_radius + length
    half = length / 2.0

    # Gauss-Legendre quadrature on xi in [-1, 1], r = R + (xi + 1) L / 2;
    # exact for uniform beams, over-resolved for smooth tapers.
    xi, wq = legendre.leggauss(2 * n + 20)
    r = hub_radius + half * (xi + 1.0)
    wq = wq * half

    # Ritz functions: rows of b0, b1, b2 are u_k, du_k/dr, d2u_k/dr2 at r.
    c2 = np.eye(n)
    c1 = legendre.legint(c2, lbnd=-1, scl=half, axis=0)
    c0 = legendre.legint(c1, lbnd=-1, scl=half, axis=0)
    b2, b1, b0 = (legendre.legval(xi, c) for c in (c2, c1, c0))
    b0_tip = legendre.legval(1.0, c0)

    rho_a = rho * _profile(area, r)
    e_i = E * _profile(inertia, r)
    # Centrifugal tension F(r) = W^2 (int_r^tip rho A s ds + m_tip r_tip).
    if callable(area):
        dens = chebyshev.Chebyshev.interpolate(
            lambda s: rho * _profile(area, s) * s, 64, domain=[hub_radius, r_tip])
        tension = -dens.integ(lbnd=r_tip)(r)
    else:
        tension = 0.5 * rho * area * (r_tip ** 2 - r ** 2)
    tension = speed ** 2 * (tension + tip_mass * r_tip)

    stiff = (b2 * e_i * wq) @ b2.T + (b1 * tension * wq) @ b1.T
    mass = (b0 * rho_a * wq) @ b0.T + tip_mass * np.outer(b0_tip, b0_tip)
    if plane == "in":
        stiff -= speed ** 2 * mass
    try:
        # Lowest omega^2 = largest 1/omega^2 of (M, K): accurate to machine
        # precision, whereas M is ill conditioned (its spectrum decays ~k^-4).
        mu = eigh(mass, stiff, eigvals_only=True,
                  subset_by_index=[n - n_modes, n - 1])
        return np.sqrt(1.0 / mu[::-1])
    except np.linalg.LinAlgError:  # K not positive definite: unstable beam
        lam = eigh(stiff, mass, eigvals_only=True,
                   subset_by_index=[0, n_modes - 1])
        with np.errstate(invalid="ignore"):
            return np.sqrt(np.where(lam > 0, lam, np.nan))
