"""Isotropic linear-elastic material."""

from __future__ import annotations

from dataclasses import dataclass, field

from . import _validate as check
from .schema import MAX_MODULUS, MAX_DENSITY, spec


@dataclass(frozen=True)
class Material:
    """Isotropic linear-elastic material.

    Parameters
    ----------
    E : float
        Young's modulus [Pa].
    rho : float
        Density [kg/m^3].
    nu : float, optional
        Poisson's ratio [-], in (-1, 0.5). Default 0.3.
    G : float, optional
        Shear modulus [Pa]. Default ``E / (2 (1 + nu))``.
    """

    E: float = field(metadata=spec("float", "Pa", le=MAX_MODULUS))
    rho: float = field(metadata=spec("float", "kg/m^3", le=MAX_DENSITY))
    nu: float = field(default=0.3, metadata=spec("float"))
    G: float | None = field(default=None, metadata=spec("float", "Pa", le=MAX_MODULUS))

    def __post_init__(self) -> None:
        object.__setattr__(self, "E", check.positive("Material", "E", self.E, "Pa"))
        object.__setattr__(self, "rho", check.positive("Material", "rho", self.rho, "kg/m^3"))
        nu = check.finite("Material", "nu", self.nu)
        if not -1.0 < nu < 0.5:
            raise ValueError(f"Material.nu = {self.nu!r}: must lie in (-1, 0.5)")
        object.__setattr__(self, "nu", nu)
        if self.G is not None:
            object.__setattr__(self, "G", check.positive("Material", "G", self.G, "Pa"))

    @property
    def shear_modulus(self) -> float:
        """Shear modulus [Pa], given or from ``E`` and ``nu``."""
        return self.G if self.G is not None else self.E / (2.0 * (1.0 + self.nu))


STEEL = Material(E=211e9, rho=7810.0, nu=0.3)
"""Structural steel, a convenient default for examples [SI]."""
