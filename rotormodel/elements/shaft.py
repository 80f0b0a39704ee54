"""Timoshenko shaft element with axial bar and torsional shaft.

Each element joins two shaft nodes that carry the real DOFs
``x, y, z, rx, ry, rz`` (local order per node, 12 per element). Lateral
bending uses the shear-deformable interpolation of Friedman and Kosmatka
(Computers & Structures 47, 1993, 473-481): cubic displacements and
quadratic rotations that solve the static Timoshenko equations exactly, so
the stiffness is exact and mass, rotary inertia and gyroscopic matrices are
consistent with it. Axial and torsional fields are linear.

Sign conventions (docs/conventions.md): in the XZ plane the pair
``(x, ry)`` is the textbook ``(w, dw/dz)``; in the YZ plane a positive
rotation about +X turns +Z towards -Y, so the textbook pair is ``(y, -rx)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .. import _validate as check
from ..materials import Material
from ..quadrature import gauss01
from ..schema import LENGTH, spec
from .base import N_NODE_DOFS, NODE_DOFS, ElementDofs, Loads


@dataclass(frozen=True)
class ShaftElement:
    """A shaft beam element between two consecutive shaft nodes.

    Parameters
    ----------
    length : float
        Element length along Z [m].
    outer_diameter : float
        Outer diameter [m].
    material : Material
        Shaft material.
    inner_diameter : float, optional
        Bore diameter [m], ``0 <= inner_diameter < outer_diameter``. Default 0.
    """

    length: float = field(metadata=spec("float", "m", **LENGTH))
    outer_diameter: float = field(metadata=spec("float", "m", **LENGTH))
    material: Material = field(metadata=spec("material"))
    inner_diameter: float = field(default=0.0, metadata=spec("float", "m", **LENGTH))

    def __post_init__(self) -> None:
        o = "ShaftElement"
        object.__setattr__(self, "length", check.positive(o, "length", self.length, "m"))
        od = check.positive(o, "outer_diameter", self.outer_diameter, "m")
        idi = check.non_negative(o, "inner_diameter", self.inner_diameter, "m")
        if idi >= od:
            raise ValueError(
                f"ShaftElement.inner_diameter = {self.inner_diameter!r}: must be smaller than "
                f"outer_diameter = {od!r} [m]"
            )
        if not isinstance(self.material, Material):
            raise ValueError(f"ShaftElement.material = {self.material!r}: expected a Material")
        object.__setattr__(self, "outer_diameter", od)
        object.__setattr__(self, "inner_diameter", idi)

    @property
    def area(self) -> float:
        """Cross-section area [m^2]."""
        return np.pi / 4.0 * (self.outer_diameter**2 - self.inner_diameter**2)

    @property
    def second_moment(self) -> float:
        """Diametral second moment of area I [m^4]."""
        return np.pi / 64.0 * (self.outer_diameter**4 - self.inner_diameter**4)

    @property
    def polar_moment(self) -> float:
        """Polar second moment of area ``2 I`` [m^4]."""
        return 2.0 * self.second_moment

    @property
    def shear_coefficient(self) -> float:
        """Cowper's shear coefficient of a hollow circle [-].

        Cowper, J. Appl. Mech. 33 (1966) 335-340, Table 1.
        """
        nu = self.material.nu
        m2 = (self.inner_diameter / self.outer_diameter) ** 2
        return 6.0 * (1 + nu) * (1 + m2) ** 2 / ((7 + 6 * nu) * (1 + m2) ** 2 + (20 + 12 * nu) * m2)

    @property
    def mass(self) -> float:
        """Element mass [kg]."""
        return self.material.rho * self.area * self.length


def _section_arrays(elements: Sequence[ShaftElement]) -> dict[str, np.ndarray]:
    return {
        "L": np.array([e.length for e in elements]),
        "A": np.array([e.area for e in elements]),
        "I": np.array([e.second_moment for e in elements]),
        "rho": np.array([e.material.rho for e in elements]),
        "E": np.array([e.material.E for e in elements]),
        "G": np.array([e.material.shear_modulus for e in elements]),
        "kappa": np.array([e.shear_coefficient for e in elements]),
    }


def _interpolation(L: np.ndarray, phi: np.ndarray, xi: np.ndarray) -> dict[str, np.ndarray]:
    """Field interpolation rows at points ``xi`` for every element.

    Returns arrays of shape ``(n_el, n_q, 12)`` for the fields ``x, y, z, rx,
    ry, rz`` and their derivatives along Z (suffix ``_d``).
    """
    ne, nq = L.size, xi.size
    L = L[:, None]
    p = phi[:, None]
    s = xi[None, :]
    c = 1.0 / (1.0 + p)
    # Friedman-Kosmatka: displacement w and rotation theta of the textbook pair
    # (w, theta = dw/dz in the shear-free limit), DOF order (w1, t1, w2, t2).
    nw = np.stack(
        [
            c * (2 * s**3 - 3 * s**2 - p * s + 1 + p),
            c * L * (s**3 - (2 + p / 2) * s**2 + (1 + p / 2) * s),
            c * (-2 * s**3 + 3 * s**2 + p * s),
            c * L * (s**3 - (1 - p / 2) * s**2 - (p / 2) * s),
        ],
        axis=-1,
    )
    nw_d = np.stack(
        [
            c * (6 * s**2 - 6 * s - p) / L,
            c * (3 * s**2 - (4 + p) * s + (1 + p / 2)),
            c * (-6 * s**2 + 6 * s + p) / L,
            c * (3 * s**2 - (2 - p) * s - p / 2),
        ],
        axis=-1,
    )
    nt = np.stack(
        [
            c * 6 * (s**2 - s) / L,
            c * (3 * s**2 - (4 + p) * s + 1 + p),
            -c * 6 * (s**2 - s) / L,
            c * (3 * s**2 - (2 - p) * s),
        ],
        axis=-1,
    )
    nt_d = np.stack(
        [
            c * 6 * (2 * s - 1) / L**2 * np.ones_like(s),
            c * (6 * s - (4 + p)) / L,
            -c * 6 * (2 * s - 1) / L**2 * np.ones_like(s),
            c * (6 * s - (2 - p)) / L,
        ],
        axis=-1,
    )
    lin = np.stack([np.broadcast_to(1 - s, (ne, nq)), np.broadcast_to(s, (ne, nq))], axis=-1)
    lin_d = np.stack([np.broadcast_to(-1 / L, (ne, nq)), np.broadcast_to(1 / L, (ne, nq))], axis=-1)

    out = {k: np.zeros((ne, nq, 12)) for k in
           ("x", "y", "z", "rx", "ry", "rz", "x_d", "y_d", "z_d", "rx_d", "ry_d", "rz_d")}
    xz = [0, 4, 6, 10]            # (x1, ry1, x2, ry2)
    yz = [1, 3, 7, 9]             # (y1, rx1, y2, rx2), theta = -rx
    yz_sign = np.array([1.0, -1.0, 1.0, -1.0])
    out["x"][..., xz] = nw
    out["x_d"][..., xz] = nw_d
    out["ry"][..., xz] = nt
    out["ry_d"][..., xz] = nt_d
    out["y"][..., yz] = nw * yz_sign
    out["y_d"][..., yz] = nw_d * yz_sign
    out["rx"][..., yz] = -nt * yz_sign
    out["rx_d"][..., yz] = -nt_d * yz_sign
    out["z"][..., [2, 8]] = lin
    out["z_d"][..., [2, 8]] = lin_d
    out["rz"][..., [5, 11]] = lin
    out["rz_d"][..., [5, 11]] = lin_d
    return out


def shaft_matrices(elements: Sequence[ShaftElement], n_gauss: int = 4) -> dict[str, np.ndarray]:
    """Element matrices of a list of shaft elements, in one vectorized pass.

    Parameters
    ----------
    elements : sequence of ShaftElement
    n_gauss : int
        Gauss points per element; 4 integrates every product exactly.

    Returns
    -------
    dict
        ``M``, ``G``, ``K`` as arrays of shape ``(n_el, 12, 12)`` on the local
        DOFs ``(x, y, z, rx, ry, rz)`` of node 1 then node 2. ``G`` is the
        gyroscopic matrix per unit spin speed [kg m^2], skew-symmetric, entering
        the equations as ``speed * G @ qdot``.
    """
    p = _section_arrays(elements)
    L, A, I, rho, E, G, kappa = (p[k] for k in ("L", "A", "I", "rho", "E", "G", "kappa"))
    Ip = 2.0 * I
    phi = 12.0 * E * I / (kappa * G * A * L**2)
    xi, w = gauss01(n_gauss)
    N = _interpolation(L, phi, xi)
    wl = w[None, :] * L[:, None]  # (n_el, n_q) integration weights [m]

    def form(coef, a, b):
        return np.einsum("eq,eqi,eqj->eij", wl * coef[:, None], N[a], N[b])

    M = (form(rho * A, "x", "x") + form(rho * A, "y", "y") + form(rho * A, "z", "z")
         + form(rho * I, "rx", "rx") + form(rho * I, "ry", "ry") + form(rho * Ip, "rz", "rz"))
    Gm = form(rho * Ip, "rx", "ry")
    Gm = Gm - np.swapaxes(Gm, 1, 2)
    gam_x = N["x_d"] - N["ry"]   # shear strain in XZ: dx/dz - ry
    gam_y = N["y_d"] + N["rx"]   # shear strain in YZ: dy/dz + rx
    kga = kappa * G * A
    K = (form(E * I, "rx_d", "rx_d") + form(E * I, "ry_d", "ry_d")
         + np.einsum("eq,eqi,eqj->eij", wl * kga[:, None], gam_x, gam_x)
         + np.einsum("eq,eqi,eqj->eij", wl * kga[:, None], gam_y, gam_y)
         + form(E * A, "z_d", "z_d") + form(G * Ip, "rz_d", "rz_d"))
    return {"M": M, "G": Gm, "K": K}


@dataclass(frozen=True)
class ShaftLine:
    """The shaft elements from node 0 to node ``n`` as one element of the protocol.

    One element rather than ``n``: the beam matrices are computed in one
    vectorized pass (:func:`shaft_matrices`), one block of 12 DOFs (node
    ``i`` then node ``i + 1``) per beam element. Its local DOF vector is the
    DOFs of every shaft node, which it owns.

    Parameters
    ----------
    elements : tuple of ShaftElement
        ``Rotor.shaft``.
    """

    elements: tuple[ShaftElement, ...]

    frame = "rotating"

    def element_dofs(self, name: str | None = None) -> ElementDofs:
        n = len(self.elements)
        blocks = N_NODE_DOFS * np.arange(n)[:, None] + np.arange(2 * N_NODE_DOFS)[None, :]
        return ElementDofs(nodes=tuple(range(n + 1)), blocks=blocks)

    def element_matrices(self, loads: Loads) -> dict[str, np.ndarray]:
        return shaft_matrices(self.elements)
