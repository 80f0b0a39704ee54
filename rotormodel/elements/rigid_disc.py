"""Rigid disc lumped at a shaft node."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import _validate as check
from ..materials import Material
from ..schema import spec
from .base import ElementDofs, Loads


@dataclass(frozen=True)
class RigidDisc:
    """A rigid, axisymmetric disc attached to a shaft node.

    Parameters
    ----------
    node : int
        Shaft node index.
    mass : float
        Mass [kg].
    polar_inertia : float
        Moment of inertia about the spin axis Z [kg m^2].
    transverse_inertia : float
        Moment of inertia about a diameter through the centre of mass [kg m^2].
    """

    node: int = field(metadata=spec("node"))
    mass: float = field(metadata=spec("float", "kg"))
    polar_inertia: float = field(metadata=spec("float", "kg m^2"))
    transverse_inertia: float = field(metadata=spec("float", "kg m^2"))

    def __post_init__(self) -> None:
        o = "RigidDisc"
        object.__setattr__(self, "node", check.node_index(o, self.node))
        object.__setattr__(self, "mass", check.positive(o, "mass", self.mass, "kg"))
        object.__setattr__(self, "polar_inertia",
                           check.non_negative(o, "polar_inertia", self.polar_inertia, "kg m^2"))
        object.__setattr__(self, "transverse_inertia",
                           check.non_negative(o, "transverse_inertia", self.transverse_inertia, "kg m^2"))

    @classmethod
    def from_geometry(cls, node: int, inner_diameter: float, outer_diameter: float,
                      width: float, material: Material) -> "RigidDisc":
        """Disc of a uniform annular cylinder.

        Parameters
        ----------
        node : int
            Shaft node index.
        inner_diameter, outer_diameter : float
            Bore and rim diameters [m].
        width : float
            Axial width [m].
        material : Material
            Only the density is used.
        """
        o = "RigidDisc.from_geometry"
        di = check.non_negative(o, "inner_diameter", inner_diameter, "m")
        do = check.positive(o, "outer_diameter", outer_diameter, "m")
        if di >= do:
            raise ValueError(f"{o}.inner_diameter = {inner_diameter!r}: must be smaller than "
                             f"outer_diameter = {do!r} [m]")
        w = check.positive(o, "width", width, "m")
        m = material.rho * np.pi / 4.0 * (do**2 - di**2) * w
        jp = m * (do**2 + di**2) / 8.0
        jt = jp / 2.0 + m * w**2 / 12.0
        return cls(node=node, mass=m, polar_inertia=jp, transverse_inertia=jt)

    def matrices(self) -> dict[str, np.ndarray]:
        """Mass and gyroscopic matrices on the node DOFs ``x, y, z, rx, ry, rz``.

        ``G`` per unit spin [kg m^2]: ``Jt rx'' + speed Jp ry' = Mx`` and
        ``Jt ry'' - speed Jp rx' = My`` for spin about +Z.
        """
        M = np.diag([self.mass, self.mass, self.mass, self.transverse_inertia,
                     self.transverse_inertia, self.polar_inertia])
        G = np.zeros((6, 6))
        G[3, 4] = self.polar_inertia
        G[4, 3] = -self.polar_inertia
        return {"M": M, "G": G}

    # -- element protocol (rotormodel.elements.base) -----------------------

    frame = "rotating"

    def element_dofs(self, name: str | None = None) -> ElementDofs:
        return ElementDofs(nodes=(self.node,))

    def element_matrices(self, loads: Loads) -> dict[str, np.ndarray]:
        return self.matrices()
