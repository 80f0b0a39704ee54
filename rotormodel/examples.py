"""Built-in example rotors.

Each function returns a :class:`~rotormodel.Rotor`; the numbers are
representative of the machine class, not of a particular machine.
"""

from __future__ import annotations

from .elements import Bearing, Constraint, RigidDisc, ShaftElement
from .materials import Material
from .rotor import Rotor

STEEL = Material(E=211e9, rho=7810.0, nu=0.3)


def two_disc_rotor(n_elements: int = 30) -> Rotor:
    """A 1 m stepped steel shaft with two discs on two anisotropic, damped bearings.

    Shaft: 60 mm diameter over the first half, 50 mm over the second. Discs:
    350 mm x 40 mm at one third, 250 mm x 50 mm at two thirds of the length.
    Bearings at both ends: 50 and 70 MN/m (x, y), 500 N s/m; an axial bearing
    of 100 MN/m at node 0; torsion held at node 0.

    Parameters
    ----------
    n_elements : int
        Number of shaft elements (a multiple of 3 keeps the discs on nodes).
    """
    if n_elements < 3:
        raise ValueError(f"two_disc_rotor.n_elements = {n_elements!r}: must be >= 3")
    L = 1.0 / n_elements
    shaft = [ShaftElement(L, 0.06 if i < n_elements // 2 else 0.05, STEEL) for i in range(n_elements)]
    return Rotor(
        shaft=shaft,
        discs=[RigidDisc.from_geometry(n_elements // 3, 0.06, 0.35, 0.04, STEEL),
               RigidDisc.from_geometry(2 * n_elements // 3, 0.05, 0.25, 0.05, STEEL)],
        bearings=[Bearing(0, 5e7, 7e7, kzz=1e8, cxx=500, cyy=500, czz=200),
                  Bearing(n_elements, 5e7, 7e7, cxx=500, cyy=500)],
        constraints=[Constraint(0, ("rz",))],
    )


EXAMPLES = {"two-disc": two_disc_rotor}
"""Example name -> constructor (used by the command line)."""


def example(name: str) -> Rotor:
    """The built-in example rotor called ``name``."""
    try:
        return EXAMPLES[name]()
    except KeyError:
        raise ValueError(f"example = {name!r}: expected one of {sorted(EXAMPLES)}") from None
