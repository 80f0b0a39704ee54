"""Checks of the independent rotating-cantilever reference solver."""
import numpy as np
import pytest
from scipy.optimize import brentq

try:
    from tests.reference.rotating_beam import (
        cantilever_frequencies, rotating_cantilever_frequencies)
except ImportError:  # tests/ itself on sys.path (pytest rootdir insertion)
    from reference.rotating_beam import (
        cantilever_frequencies, rotating_cantilever_frequencies)

# Dimensionless beam: E = rho = A = I = L = 1, so omega is w sqrt(rho A L^4/EI)
# and speed is W sqrt(rho A L^4/EI).
UNIT = dict(E=1.0, rho=1.0, area=1.0, inertia=1.0, length=1.0)
# Steel-like blade with a hub, for dimensional checks.
BLADE = dict(E=210e9, rho=7850.0, area=4e-4, inertia=1.3e-9, length=0.5,
             hub_radius=0.2)


@pytest.mark.parametrize("plane", ["out", "in"])
def test_static_matches_closed_form(plane):
    # Source: classical Euler-Bernoulli cantilever, omega_n = (beta_n L)^2
    # sqrt(EI/(rho A L^4)), beta_n L to 9 digits.  Tolerance 5e-8 relative
    # (observed 1.4e-9, the Ritz series' truncation; 35x margin).
    ref = cantilever_frequencies(BLADE["E"], BLADE["rho"], BLADE["area"],
                                 BLADE["inertia"], BLADE["length"])
    got = rotating_cantilever_frequencies(**BLADE, speed=0.0, plane=plane)
    np.testing.assert_allclose(got, ref, rtol=5e-8)


@pytest.mark.parametrize("speed, expected", [
    (0.0, (3.516, 22.035, 61.697)),
    (4.0, (5.585, 24.273, 63.967)),
    (8.0, (9.257, 29.995, 70.293)),
    (12.0, (13.170, 37.603, 79.615)),
])
def test_wright_1982_flapwise(speed, expected):
    # Source: Wright, Smith, Thresher and Wang (1982), J. Appl. Mech. 49,
    # uniform rotating cantilever, flapwise, hub radius 0; tables given to
    # 4-5 digits.  Tolerance 0.1 % relative.
    got = rotating_cantilever_frequencies(**UNIT, hub_radius=0.0, speed=speed,
                                          n_modes=3)
    np.testing.assert_allclose(got, expected, rtol=1e-3)


@pytest.mark.parametrize("tip_mass", [0.0, 0.01])
def test_in_plane_softening_identity(tip_mass):
    # Source: the model itself; the in-plane potential adds -W^2 (rho A v^2 +
    # tip mass) to the flapwise one, so omega_in^2 = omega_out^2 - W^2
    # exactly.  Tolerance 1e-9 relative (round-off only).
    speed = 300.0
    out = rotating_cantilever_frequencies(**BLADE, speed=speed,
                                          tip_mass=tip_mass)
    inp = rotating_cantilever_frequencies(**BLADE, speed=speed, plane="in",
                                          tip_mass=tip_mass)
    np.testing.assert_allclose(inp, np.sqrt(out ** 2 - speed ** 2), rtol=1e-9)


@pytest.mark.parametrize("plane", ["out", "in"])
def test_convergence_in_number_of_terms(plane):
    # Source: self-convergence of the Rayleigh-Ritz series (default vs. twice
    # as many terms), at a high speed (dimensionless 12) with a hub.
    # Tolerance 3e-12 relative on the first five modes (observed 6e-14: the default
    # series is converged to round-off; 50x margin).
    args = dict(**UNIT, hub_radius=0.5, speed=12.0, plane=plane)
    base = rotating_cantilever_frequencies(**args)
    fine = rotating_cantilever_frequencies(**args, n_terms=60)
    np.testing.assert_allclose(base, fine, rtol=3e-12)


def test_static_tip_mass_closed_form():
    # Source: cantilever with tip mass ratio mu = m/(rho A L), characteristic
    # equation 1 + cos(b) cosh(b) + mu b (cos(b) sinh(b) - sin(b) cosh(b)) = 0
    # (e.g. Blevins, Formulas for Natural Frequency and Mode Shape, table 8-1),
    # here divided by cosh(b).  Tolerance 5e-12 relative (observed 1.7e-13; 30x).
    mu = 0.5

    def char(b):
        return 1 / np.cosh(b) + np.cos(b) + mu * b * (
            np.cos(b) * np.tanh(b) - np.sin(b))

    grid = np.linspace(0.1, 16.0, 2000)
    sign_change = np.nonzero(np.diff(np.sign(char(grid))))[0][:5]
    beta = np.array([brentq(char, grid[i], grid[i + 1], xtol=1e-14)
                     for i in sign_change])
    got = rotating_cantilever_frequencies(**UNIT, hub_radius=0.0, speed=0.0,
                                          tip_mass=mu)
    np.testing.assert_allclose(got, beta ** 2, rtol=5e-12)


def test_profile_callables_match_constants():
    # Source: consistency; constant section properties given as callables of r
    # take the numerical tension-integration path.  Tolerance 1e-10 relative.
    args = dict(E=1.0, rho=1.0, length=1.0, hub_radius=0.3, speed=8.0,
                tip_mass=0.1)
    const = rotating_cantilever_frequencies(**args, area=2.0, inertia=0.5)
    call = rotating_cantilever_frequencies(
        **args, area=lambda r: np.full_like(r, 2.0),
        inertia=lambda r: np.full_like(r, 0.5))
    np.testing.assert_allclose(call, const, rtol=1e-10)
