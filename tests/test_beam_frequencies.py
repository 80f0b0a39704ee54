"""Shaft element frequencies against closed-form continuum solutions."""

import numpy as np
import pytest

import rotormodel as rm
from tests.reference import timoshenko as ref

STEEL = rm.Material(E=2.1e11, rho=7800.0, nu=0.3)


def _shaft(n_el, length, od, idi=0.0, material=STEEL):
    return [rm.ShaftElement(length / n_el, od, material, inner_diameter=idi) for _ in range(n_el)]


def _lateral_planar(res):
    """Frequencies of the lateral flexible modes, one per x/y pair."""
    f = np.array([fr for fr, fam, rb in zip(res.frequencies_hz, res.family, res.is_rigid_body)
                  if fam == "lateral" and not rb])
    return f[::2], f


@pytest.mark.parametrize("od,idi", [(0.1, 0.0), (0.1, 0.06)], ids=["solid", "hollow"])
def test_pinned_pinned_timoshenko(od, idi):
    # Closed form: Timoshenko simply supported beam (sin modes are exact).
    # Tolerance 0.1 % on the first five (docs/validation.md). With elements
    # shorter than the diameter the shear-interpolated element converges as h^2
    # (its shape functions tend to linear ones as 12 EI / (k G A h^2) grows), so a
    # beam of slenderness 10 needs ~80 elements for mode 5.
    L, n_el = 1.0, 80
    shaft = _shaft(n_el, L, od, idi)
    cons = [rm.Constraint(0, ("x", "y", "z", "rz")), rm.Constraint(n_el, ("x", "y"))]
    res = rm.Rotor(shaft=shaft, constraints=cons).assemble().modes(0.0, n_modes=16)
    f, both = _lateral_planar(res)
    e = shaft[0]
    exact = ref.pinned_pinned(STEEL.E, STEEL.shear_modulus, STEEL.rho, e.area, e.second_moment,
                              e.shear_coefficient, L) / (2 * np.pi)
    np.testing.assert_allclose(f[:5], exact, rtol=1e-3)
    # x and y planes give identical (degenerate) pairs
    np.testing.assert_allclose(both[0::2][:5], both[1::2][:5], rtol=1e-9)
    # halving the mesh reduces the error at least fourfold (observed rate >= 2)
    coarse = rm.Rotor(shaft=_shaft(n_el // 2, L, od, idi),
                      constraints=[rm.Constraint(0, ("x", "y", "z", "rz")),
                                   rm.Constraint(n_el // 2, ("x", "y"))]).assemble().modes(0.0, n_modes=16)
    fc, _ = _lateral_planar(coarse)
    assert np.all(np.abs(fc[:5] / exact - 1) > 3.9 * np.abs(f[:5] / exact - 1))


def test_free_free_timoshenko():
    # Closed form: exact Timoshenko free-free frequency determinant (Huang 1961), 0.1 %.
    L, od, n_el = 1.0, 0.1, 80
    shaft = _shaft(n_el, L, od)
    res = rm.Rotor(shaft=shaft).assemble().modes(0.0, n_modes=20)
    # six rigid-body modes: four lateral (x, y, rx, ry) and two axial-torsional (z, rz)
    assert res.n_rigid_body == 6
    fam = [f for f, rb in zip(res.family, res.is_rigid_body) if rb]
    assert fam.count("lateral") == 4 and fam.count("axial-torsional") == 2
    f, _ = _lateral_planar(res)
    e = shaft[0]
    exact = ref.free_free(STEEL.E, STEEL.shear_modulus, STEEL.rho, e.area, e.second_moment,
                          e.shear_coefficient, L) / (2 * np.pi)
    assert exact.size == 5
    np.testing.assert_allclose(f[:5], exact, rtol=1e-3)


def test_slender_limit_tends_to_euler_bernoulli():
    # As L/d grows the shear and rotary-inertia corrections vanish like (d/L)^2:
    # the first pinned-pinned frequency tends to the Euler-Bernoulli value.
    errs = []
    for slender in (10, 40, 160):
        L, od, n_el = 1.0, 1.0 / slender, 20
        shaft = _shaft(n_el, L, od)
        cons = [rm.Constraint(0, ("x", "y", "z", "rz")), rm.Constraint(n_el, ("x", "y"))]
        res = rm.Rotor(shaft=shaft, constraints=cons).assemble().modes(0.0, n_modes=4)
        f, _ = _lateral_planar(res)
        e = shaft[0]
        eb = ref.euler_bernoulli_pinned(STEEL.E, STEEL.rho, e.area, e.second_moment, L, 1) / (2 * np.pi)
        errs.append(abs(f[0] / eb[0] - 1))
    assert errs[0] > errs[1] > errs[2]
    # quadratic decay: a 4x longer beam has ~16x smaller correction
    assert 10 < errs[0] / errs[1] < 20
    assert errs[2] < 1e-4


def test_axial_bar_fixed_free():
    # Closed form: bar clamped-free, (2n-1) pi c / 2L. Linear elements with consistent
    # mass converge as h^2 from above: error ~ (k h)^2 / 24, < 0.1 % for k h < 0.15.
    L, n_el = 1.0, 120
    shaft = _shaft(n_el, L, 0.05)
    cons = [rm.Constraint(0, ("x", "y", "z", "rx", "ry", "rz"))]
    model = rm.Rotor(shaft=shaft, constraints=cons).assemble()
    res = model.modes(0.0, n_modes=60)
    f = np.array([fr for fr, fam, lab in zip(res.frequencies_hz, res.family, range(res.n_modes))
                  if fam == "axial-torsional"])
    # separate axial from torsional by the participating DOFs
    z = np.array([np.sum(np.abs(res.mode_shapes[[i for i, l in enumerate(model.dofs.labels)
                                                  if l.startswith("z_")], j]) ** 2)
                  for j in range(res.n_modes)])
    ax = [res.frequencies_hz[j] for j in range(res.n_modes)
          if res.family[j] == "axial-torsional" and z[j] > 1e-6]
    exact = ref.bar_fixed_free(STEEL.E, STEEL.rho, L, 5) / (2 * np.pi)
    np.testing.assert_allclose(ax[:5], exact, rtol=1e-3)
    assert np.all(np.array(ax[:5]) >= exact)  # consistent mass: upper bounds
    assert f.size >= 10


def test_torsion_free_free_hollow():
    # Closed form: free-free torsion n pi/L sqrt(G/rho), independent of the section.
    L, n_el = 0.8, 120
    shaft = _shaft(n_el, L, 0.08, 0.05)
    # hold every DOF but rz: only torsional modes remain
    cons = [rm.Constraint(n, ("x", "y", "z", "rx", "ry")) for n in range(n_el + 1)]
    res = rm.Rotor(shaft=shaft, constraints=cons).assemble().modes(0.0, n_modes=6)
    assert res.n_rigid_body == 1
    exact = ref.torsion_free_free(STEEL.shear_modulus, STEEL.rho, L, 5) / (2 * np.pi)
    np.testing.assert_allclose(res.frequencies_hz[1:6], exact, rtol=1e-3)
