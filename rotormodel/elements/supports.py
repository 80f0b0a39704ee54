"""Linear bearings and exact DOF constraints."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .. import _validate as check
from ..schema import spec
from .base import NODE_DOFS, ElementDofs, Loads


@dataclass(frozen=True)
class Bearing:
    """Linear bearing (spring and damper to ground) at a shaft node.

    Forces on the shaft are ``-[kxx kxy; kyx kyy] [x; y] - [cxx 0; 0 cyy] [x'; y']``
    laterally and ``-kzz z - czz z'`` axially.

    Parameters
    ----------
    node : int
        Shaft node index.
    kxx, kyy : float
        Direct lateral stiffness [N/m].
    kzz : float, optional
        Axial stiffness [N/m].
    kxy, kyx : float, optional
        Cross-coupled stiffness [N/m] (may make ``K`` non-symmetric).
    cxx, cyy, czz : float, optional
        Viscous damping [N s/m].
    """

    node: int = field(metadata=spec("node"))
    kxx: float = field(metadata=spec("float", "N/m"))
    kyy: float = field(metadata=spec("float", "N/m"))
    kzz: float = field(default=0.0, metadata=spec("float", "N/m"))
    kxy: float = field(default=0.0, metadata=spec("float", "N/m"))
    kyx: float = field(default=0.0, metadata=spec("float", "N/m"))
    cxx: float = field(default=0.0, metadata=spec("float", "N s/m"))
    cyy: float = field(default=0.0, metadata=spec("float", "N s/m"))
    czz: float = field(default=0.0, metadata=spec("float", "N s/m"))

    def __post_init__(self) -> None:
        o = "Bearing"
        object.__setattr__(self, "node", check.node_index(o, self.node))
        for name in ("kxx", "kyy", "kzz", "cxx", "cyy", "czz"):
            unit = "N/m" if name.startswith("k") else "N s/m"
            object.__setattr__(self, name, check.non_negative(o, name, getattr(self, name), unit))
        for name in ("kxy", "kyx"):
            object.__setattr__(self, name, check.finite(o, name, getattr(self, name), "N/m"))

    def matrices(self) -> dict[str, np.ndarray]:
        """Stiffness and damping on the node DOFs ``x, y, z, rx, ry, rz``."""
        K = np.zeros((6, 6))
        C = np.zeros((6, 6))
        K[:3, :3] = [[self.kxx, self.kxy, 0.0], [self.kyx, self.kyy, 0.0], [0.0, 0.0, self.kzz]]
        C[:3, :3] = np.diag([self.cxx, self.cyy, self.czz])
        return {"K": K, "C": C}

    # -- element protocol (rotormodel.elements.base) -----------------------

    frame = "stationary"

    def element_dofs(self, name: str | None = None) -> ElementDofs:
        return ElementDofs(nodes=(self.node,))

    def element_matrices(self, loads: Loads) -> dict[str, np.ndarray]:
        return self.matrices()


@dataclass(frozen=True)
class Constraint:
    """Remove DOFs of a shaft node exactly (they are eliminated, not sprung).

    Parameters
    ----------
    node : int
        Shaft node index.
    dofs : tuple of str
        Any of ``"x", "y", "z", "rx", "ry", "rz"``.
    """

    node: int = field(metadata=spec("node"))
    dofs: tuple[str, ...] = field(metadata=spec("strings"))

    def __post_init__(self) -> None:
        object.__setattr__(self, "node", check.node_index("Constraint", self.node))
        dofs = (self.dofs,) if isinstance(self.dofs, str) else tuple(self.dofs)
        bad = [d for d in dofs if d not in NODE_DOFS]
        if bad or not dofs:
            raise ValueError(f"Constraint.dofs = {self.dofs!r}: each must be one of {NODE_DOFS}")
        object.__setattr__(self, "dofs", dofs)

    # -- element protocol (rotormodel.elements.base) -----------------------

    frame = "stationary"

    def element_dofs(self, name: str | None = None) -> ElementDofs:
        """Its node's DOFs, those of ``dofs`` fixed to zero."""
        return ElementDofs(nodes=(self.node,), fixed=tuple(NODE_DOFS.index(d) for d in self.dofs))

    def element_matrices(self, loads: Loads) -> dict[str, np.ndarray]:
        return {}


@dataclass(frozen=True)
class RotatingDamping:
    """Internal (rotating) damping of the spinning structure.

    Stiffness-proportional viscous damping ``C_r = beta K_s`` of the shaft,
    blade-row and flexible-disc elements, acting on deformation rates seen in
    the rotating frame (so rigid-body motion is not damped). In the inertial
    frame it adds ``C_r`` to the damping and, for lateral and one-nodal-
    diameter motion, the circulatory stiffness ``speed K_c`` with
    ``K_c = -C_r R`` (``R`` turns each complex pair by +90 degrees): the
    mechanism of the classical supercritical instability of rotors with
    internal damping (Jeffcott rotor: unstable for
    ``speed > omega_n (1 + c_n / c_r)``). Zero-nodal-diameter (axial,
    torsional) motion gets no circulatory term.

    Parameters
    ----------
    stiffness_coefficient : float
        ``beta`` [s], >= 0.
    """

    stiffness_coefficient: float = field(default=0.0, metadata=spec("float", "s"))

    def __post_init__(self) -> None:
        object.__setattr__(self, "stiffness_coefficient", check.non_negative(
            "RotatingDamping", "stiffness_coefficient", self.stiffness_coefficient, "s"))

    @classmethod
    def from_loss_factor(cls, loss_factor: float, frequency_hz: float) -> "RotatingDamping":
        """Viscous equivalent of a material loss factor ``eta`` at ``frequency_hz``.

        ``beta = eta / omega``: the modes near that frequency get the damping
        ratio ``eta / 2``.
        """
        eta = check.non_negative("RotatingDamping.from_loss_factor", "loss_factor", loss_factor)
        f = check.positive("RotatingDamping.from_loss_factor", "frequency_hz", frequency_hz, "Hz")
        return cls(stiffness_coefficient=eta / (2 * np.pi * f))
