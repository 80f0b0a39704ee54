"""Built-in example rotors: each builds, and its key figures match the references
its docstring names."""

import math

import numpy as np
import pytest

import rotormodel as rm
from rotormodel import examples as ex
from rotormodel.elements.blade_row import blade_row_frequencies_hub_fixed


def _lowest(res, tag, n=1):
    return sorted(f for f, d in zip(res.frequencies_hz, res.dominant) if d == tag and f > 1.0)[:n]


def test_paper_pendulum_table_1():
    # Closed form (paper eq. 37, r = l = 0.2 m, W = 1000 rad/s): zero-ND in plane
    # W sqrt(r/l) = 1000 rad/s, out of plane W sqrt(1 + r/l) = 1414.21 rad/s; the paper's
    # model is within 1.3 % of them (Table 1), the validation case allows 2.5 %.
    res = ex.paper_pendulum().assemble().modes(speed=1000.0, n_modes=6)
    zero_nd = np.array(_lowest(res, "pendulums (0 ND)", 2)) * 2 * np.pi
    np.testing.assert_allclose(zero_nd, [1000.0, 1000.0 * math.sqrt(2.0)], rtol=2.5e-2)


@pytest.mark.parametrize("stagger", [0.0, math.pi / 2])
def test_paper_blade_row_tables_2_3(stagger):
    # Closed-form Euler-Bernoulli cantilever: weak-axis bending 399.93 Hz (paper Table 2,
    # in plane for psi = 0) and strong-axis bending exactly 4x (Table 3; the second moments
    # differ by 16); psi = pi / 2 swaps the planes, not the frequencies. Within the
    # paper's model-2 error, 0.2 %.
    res = ex.paper_blade_row(stagger).assemble().modes(speed=0.0, n_modes=8)
    np.testing.assert_allclose(_lowest(res, "row1 (0 ND)", 2), [399.93, 4 * 399.93], rtol=2e-3)


def test_bladed_disc_rotor_couples_disc_and_blades_with_the_shaft():
    rotor = ex.bladed_disc_rotor()
    res = rotor.assemble().modes(speed=0.0, n_modes=12)
    # the blades on a flexible rim: their first 0 ND mode is the tangential cantilever mode
    # (399.93 Hz on a fixed hub, paper Table 2 for psi = 0) shifted by the stagger and the
    # disc's flexibility, here by less than 15 %
    row = _lowest(res, "row1 (0 ND)")
    assert row and abs(row[0] / 399.93 - 1) < 0.15
    assert _lowest(res, "disc1 (1 ND)")
    # pinned-pinned shaft with a heavy disc: the first bending mode lies below the bare
    # shaft's closed form f1 = (pi / L)^2 sqrt(EI / (rho A)) / (2 pi)
    d, L = 0.04, 0.5
    f1_bare = (math.pi / L) ** 2 * math.sqrt(211e9 * d**2 / 16 / 7810.0) / (2 * math.pi)
    shaft = _lowest(res, "shaft")
    assert shaft and shaft[0] < f1_bare


def test_turbomolecular_pump_builds_and_its_blades_are_where_stated():
    rotor = ex.turbomolecular_pump()
    model = rotor.assemble()
    assert set(model.input_names) >= {"amb_a.i_x", "amb_b.i_y", "amb_z.i_z", "unbalance.f_x"}
    assert set(model.output_names) == {"amb_a.x", "amb_a.y", "amb_b.x", "amb_b.y", "amb_z.z"}
    # the first blade bending mode on a fixed hub: closed-form cantilever
    # 1.875^2 / (2 pi L^2) sqrt(EI / (rho A)) = 770 Hz for L = 40 mm, E I = 72e9 * 5.6e-12,
    # rho A = 2800 * 30e-6 (the docstring's "near 770 Hz"); the 4-element blade within 0.1 %
    row = rotor.blade_rows[0]
    closed = 1.875104**2 / (2 * math.pi * 0.04**2) * math.sqrt(72e9 * 5.6e-12 / (2800 * 30e-6))
    fixed = blade_row_frequencies_hub_fixed(row, 0.0, n_modes=1)
    assert float(fixed[0]) == pytest.approx(closed, rel=1e-3)
    assert closed == pytest.approx(770.0, rel=0.01)


def test_rigid_disc_equivalent_keeps_mass_and_inertia():
    # On soft springs (rigid-body modes far below every flexible mode) the rotor and its
    # rigid-disc model have the same rigid-body frequencies: same mass, same transverse
    # inertia (conical modes) and polar inertia (gyroscopic split at speed). The flexible
    # parts add a small static compliance (0.5 % allowed at rest); spinning, flexible blades
    # carry part of their polar inertia less rigidly, which lowers the forward conical mode
    # (1.3 % at 3000 rad/s here): 2 % allowed.
    import dataclasses

    soft = [rm.Bearing(2, 1e5, 1e5, kzz=1e5), rm.Bearing(14, 1e5, 1e5)]
    rotor = dataclasses.replace(ex.turbomolecular_pump(), magnetic_bearings=(), force_inputs=(),
                                bearings=soft, constraints=[rm.Constraint(0, ("rz",))])
    rigid = rotor.rigid_disc_equivalent()
    assert not rigid.blade_rows and all(isinstance(d, rm.RigidDisc) for d in rigid.discs)
    assert rigid.mass == pytest.approx(rotor.mass, rel=1e-12)
    for speed, rtol in ((0.0, 5e-3), (3000.0, 2e-2)):
        f = rotor.assemble().modes(speed=speed, n_modes=5).frequencies_hz
        g = rigid.assemble().modes(speed=speed, n_modes=5).frequencies_hz
        np.testing.assert_allclose(f, g, rtol=rtol)


@pytest.mark.parametrize("name", sorted(ex.EXAMPLES))
def test_every_example_builds(name):
    model = ex.example(name).assemble()
    assert model.n_dofs > 0
    assert np.all(np.isfinite(model.M.data))


def test_ambs_as_bearings_is_the_rotor_on_springs():
    # the same rotor written by hand with bearings of that stiffness: identical matrices
    import dataclasses

    rotor = ex.turbomolecular_pump()
    k = 3e5
    springs = rotor.ambs_as_bearings(k)
    by_hand = dataclasses.replace(
        rotor, magnetic_bearings=(), force_inputs=(),
        bearings=[rm.Bearing(2, k, k), rm.Bearing(14, k, k), rm.Bearing(0, 0.0, 0.0, kzz=k)])
    a, b = springs.assemble(), by_hand.assemble()
    for name in ("M", "K", "G", "K_w", "M_ni"):
        assert (getattr(a, name) != getattr(b, name)).nnz == 0, name
    with pytest.raises(ValueError, match="stiffness"):
        rotor.ambs_as_bearings(-1.0)
