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


ALUMINIUM = Material(E=72e9, rho=2800.0, nu=0.3)


def bladed_shaft_rotor(stagger: float = 0.35, n_blade_elements: int = 6) -> Rotor:
    """A 0.6 m steel shaft with one row of 20 prismatic blades on a rigid hub.

    The blades are those of Genta and Tonoli's example 2 (J. Sound Vib. 1997,
    sec. 6.2): root radius 66 mm, length 64 mm, 16 mm^2 section with
    principal second moments 5.333 and 85.333 mm^4, aluminium (72 GPa,
    2800 kg/m^3), here with a stagger ``psi`` that couples axial and torsional
    motion. Shaft, hub and bearings are representative: 40 mm shaft with a
    60 mm hub section, a 132 mm x 20 mm hub disc at mid-span, two bearings of
    20 MN/m and 300 N s/m, axial 20 MN/m at node 0, torsion held at node 0.

    Parameters
    ----------
    stagger : float
        Blade stagger angle psi [rad].
    n_blade_elements : int
        Radial elements per blade.
    """
    from .elements.blade_row import BladeRow

    n = 12
    steel = STEEL
    shaft = [ShaftElement(0.6 / n, 0.06 if i in (5, 6) else 0.04, steel) for i in range(n)]
    row = BladeRow(20, 0.066, 0.130, area=16e-6, i2=16 / 3 * 1e-12, i3=256 / 3 * 1e-12,
                   stagger=stagger, material=ALUMINIUM, n_elements=n_blade_elements, node=6,
                   name="row1")
    return Rotor(
        shaft=shaft,
        discs=[RigidDisc.from_geometry(6, 0.06, 0.132, 0.02, steel)],
        blade_rows=[row],
        bearings=[Bearing(0, 2e7, 2e7, kzz=2e7, cxx=300, cyy=300),
                  Bearing(n, 2e7, 2e7, cxx=300, cyy=300)],
        constraints=[Constraint(0, ("rz",))],
    )


EXAMPLES = {"two-disc": two_disc_rotor, "bladed-shaft": bladed_shaft_rotor}
"""Example name -> constructor (used by the command line)."""


def example(name: str) -> Rotor:
    """The built-in example rotor called ``name``."""
    try:
        return EXAMPLES[name]()
    except KeyError:
        raise ValueError(f"example = {name!r}: expected one of {sorted(EXAMPLES)}") from None
