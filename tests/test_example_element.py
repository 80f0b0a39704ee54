"""The worked example of docs/architecture.md: a new element (an annular seal) through the protocol.

The element lives in tests/example_seal.py and the page shows it verbatim.
Oracles: the closed-form whirl of a one-DOF-pair rotor on the seal (the
complex coordinate ``z = x + i y``), the closed-form Timoshenko stiffness of
the shaft, and the difference of two assembled models (with and without
the seal) against the seal's own 2 x 2 blocks.
"""

from __future__ import annotations

import dataclasses
import inspect
from pathlib import Path

import numpy as np
import pytest

import rotormodel as rm
from doc_blocks import run_file
from example_seal import Seal
from rotormodel.elements import registry

DOC = Path(__file__).resolve().parents[1] / "docs" / "architecture.md"
SEAL = Seal(1, K=3e6, k=8e5, C=450.0, c=60.0, m=0.7)


@pytest.fixture
def seal_registered(monkeypatch):
    """The registry line of the example, undone after the test."""
    monkeypatch.setattr(registry, "ELEMENTS", registry.ELEMENTS + (("bearings", Seal),))


def test_page_shows_the_element_verbatim():
    assert inspect.getsource(Seal) in DOC.read_text()


def test_page_blocks_run(monkeypatch):
    monkeypatch.setattr(registry, "ELEMENTS", registry.ELEMENTS)   # the page appends to it
    run_file(DOC)


def test_unregistered_element_is_refused():
    with pytest.raises(ValueError, match=r"Rotor\.bearings\[0\] = Seal\(.*\): expected a Bearing"):
        rm.Rotor(shaft=[rm.ShaftElement(0.2, 0.03, rm.STEEL)], bearings=[SEAL])


def _guided_cantilever(extra=(), rotating_damping=None):
    """One beam, node 0 clamped, node 1 free to move in x and y only."""
    return rm.Rotor(shaft=[rm.ShaftElement(0.2, 0.03, rm.STEEL)], bearings=list(extra),
                    constraints=[rm.Constraint(0, ("x", "y", "z", "rx", "ry", "rz")),
                                 rm.Constraint(1, ("z", "rx", "ry", "rz"))],
                    rotating_damping=rotating_damping)


def test_whirl_of_a_rotor_on_the_seal_is_the_closed_form(seal_registered):
    bare = _guided_cantilever().assemble()
    model = _guided_cantilever([SEAL]).assemble()
    assert model.dofs.labels == ("x_1", "y_1")
    # the bare beam, x-y isotropic: a guided Timoshenko cantilever,
    # k = 12 E I / (L^3 (1 + Phi)), Phi = 12 E I / (kappa G A L^2) (exact for this element)
    e = rm.ShaftElement(0.2, 0.03, rm.STEEL)
    E, I, L = rm.STEEL.E, e.second_moment, e.length
    phi = 12 * E * I / (e.shear_coefficient * rm.STEEL.shear_modulus * e.area * L ** 2)
    kappa = 12 * E * I / (L ** 3 * (1 + phi))
    K0, M0 = bare.K.toarray(), bare.M.toarray()
    np.testing.assert_allclose(K0, kappa * np.eye(2), rtol=1e-10, atol=1e-6 * kappa)
    mu = M0[0, 0]
    np.testing.assert_allclose(M0, mu * np.eye(2), rtol=1e-12, atol=1e-12 * mu)
    # z = x + i y: (mu + m) z'' + (C - i c) z' + (kappa + K - i k) z = 0 (forward),
    # the conjugate equation for z* (Childs 1993, eq. 4.1, f = -K z + i k z - ...)
    s = SEAL
    fw = np.roots([mu + s.m, s.C - 1j * s.c, kappa + s.K - 1j * s.k])
    expected = np.sort_complex(np.concatenate([fw, fw.conj()]))
    M, C, K = (getattr(model, n).toarray() for n in ("M", "C", "K"))
    Z, Id = np.zeros((2, 2)), np.eye(2)
    A = np.block([[Z, Id], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    got = np.sort_complex(np.linalg.eigvals(A))
    np.testing.assert_allclose(got, expected, rtol=1e-10)
    # cross-coupled stiffness drives forward whirl; here k / C = 1778 rad/s stays below
    # the whirl frequency (about 3800 rad/s), so the rotor is stable
    assert got.real.max() < 0


def test_seal_is_stationary_and_only_adds_its_blocks(seal_registered):
    rd = rm.RotatingDamping(1e-4)
    bare = _guided_cantilever(rotating_damping=rd).assemble()
    model = _guided_cantilever([SEAL], rotating_damping=rd).assemble()
    s = SEAL
    blocks = {"M": s.m * np.eye(2), "C": [[s.C, s.c], [-s.c, s.C]], "K": [[s.K, s.k], [-s.k, s.K]],
              "K_support": [[s.K, s.k], [-s.k, s.K]], "G": np.zeros((2, 2)),
              "K_w": np.zeros((2, 2)), "M_ni": np.zeros((2, 2)),
              # its stiffness is a support's: rotating damping does not act on it
              "K_c": np.zeros((2, 2))}
    for name, block in blocks.items():
        diff = getattr(model, name).toarray() - getattr(bare, name).toarray()
        scale = max(np.abs(getattr(model, name).toarray()).max(), 1.0)
        np.testing.assert_allclose(diff, block, rtol=0, atol=1e-12 * scale, err_msg=name)
    assert np.abs(bare.K_c.toarray()).max() > 0          # the beam's circulatory term exists


def test_seal_sits_beside_the_built_in_elements(seal_registered):
    rotor = rm.examples.two_disc_rotor()
    with_seal = dataclasses.replace(rotor, bearings=list(rotor.bearings) + [Seal(10, K=1e6, k=2e5)])
    a, b = rotor.assemble(), with_seal.assemble()
    i, j = b.dofs.index("x_10"), b.dofs.index("y_10")
    assert (b.K - a.K).nnz == 4 and b.K[i, j] - a.K[i, j] == pytest.approx(2e5, rel=1e-9)
    assert a.dofs.labels == b.dofs.labels
