"""The element protocol: what the rotor's assembly asks of every element.

An element of a :class:`~rotormodel.Rotor` (the shaft line, a rigid or
flexible disc, a blade row, a bearing, a constraint, ...) tells the
assembly two things, and nothing else:

``element_dofs(name) -> ElementDofs``
    Its DOFs on the rotor's DOF map: the shaft nodes whose six DOFs
    (:data:`NODE_DOFS`) lead its local DOF vector, then its own new DOFs
    (labels, families, complex pairs), which of its local DOFs are fixed to
    zero, and which follow a carrier element through a transition.
``element_matrices(loads) -> dict``
    Its matrices on that local vector, by name: any of ``M``, ``C``, ``G``,
    ``K``, ``K_w``, ``M_ni``, ``K_c`` (:data:`~rotormodel.assembly.MATRIX_NAMES`),
    ``(n, n)`` for one block or ``(n_blocks, k, k)`` on the rows of
    ``ElementDofs.blocks``. ``loads`` (:class:`Loads`) are the steady loads
    other elements put on it (a blade row pulls on the rim of its disc).

and carries a class attribute ``frame``: ``"rotating"`` (part of the
spinning structure: its ``K`` is what :class:`RotatingDamping` damps) or
``"stationary"`` (a support: its ``K`` is part of ``Model.K_support``).

A transition between two elements (the disc-blade transition) is a
:class:`Transition`, looked up in the registry by the pair of classes
(``rotormodel.elements.registry``): ``q[linked] = T q_carrier[carrier_indices]``.

Elements never learn their global DOFs; the rotor numbers them
(``rotormodel.assembly.place``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np

from ..dofs import AXIAL_TORSIONAL, LATERAL

NODE_DOFS = ("x", "y", "z", "rx", "ry", "rz")
"""DOFs of a shaft node, in local order (translations, rotations about X, Y, Z)."""
N_NODE_DOFS = 6

NODE_FAMILIES = (LATERAL, LATERAL, AXIAL_TORSIONAL, LATERAL, LATERAL, AXIAL_TORSIONAL)
"""Family of each of :data:`NODE_DOFS`."""

NODE_PAIRS = ((0, 1, 1.0), (4, 3, -1.0))
"""Complex pairs of a shaft node, local indices: ``x + i y`` and ``ry - i rx``."""

FRAMES = ("rotating", "stationary")


@dataclass(frozen=True)
class ElementDofs:
    """An element's DOFs on the rotor's DOF map.

    The element's local DOF vector is the six :data:`NODE_DOFS` of each
    shaft node of ``nodes`` in turn, then its own DOFs (``labels``).

    Attributes
    ----------
    nodes : tuple of int
        Shaft nodes whose DOFs lead the local vector.
    labels, families : tuple of str
        Label and family (``"lateral"`` or ``"axial-torsional"``) of each own
        DOF; the rotor numbers them after those of the elements before it.
    kinds : tuple of str
        What each own DOF is within its node (``"ux"``, ``"w0"``, ...): the
        model's ``DofMap.kinds``, by which code finds DOFs without parsing
        their labels.
    pairs : tuple of (int, int, float)
        Complex pairs ``(a, b, sign)`` among the own DOFs, in local indices:
        ``q[a] + i sign q[b]`` whirls like ``x + i y`` (the shaft nodes' pairs
        belong to the shaft).
    fixed : tuple of int
        Local indices held at zero (a bore clamped to the shaft, blade roots
        clamped to a rigid hub, the DOFs of a Constraint).
    blocks : ndarray of int, optional
        ``(n_blocks, k)`` local indices of the blocks of ``element_matrices``
        (the shaft line: one block of 12 per beam element); None for one
        block over the whole local vector.
    carrier : object, optional
        An element of the rotor that this one is attached to through a
        transition (a blade row's Disc); its local ``linked`` DOFs are then
        not free but follow the carrier (:class:`Transition`).
    linked : tuple of int
        Local indices tied to ``carrier``.
    """

    nodes: tuple[int, ...] = ()
    labels: tuple[str, ...] = ()
    families: tuple[str, ...] = ()
    kinds: tuple[str, ...] = ()
    pairs: tuple[tuple[int, int, float], ...] = ()
    fixed: tuple[int, ...] = ()
    blocks: np.ndarray | None = None
    carrier: Any = None
    linked: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if len(self.families) != len(self.labels):
            raise ValueError(f"ElementDofs: {len(self.labels)} labels but {len(self.families)} "
                             "families; give one family per own DOF")
        if len(self.kinds) != len(self.labels):
            raise ValueError(f"ElementDofs: {len(self.labels)} labels but {len(self.kinds)} "
                             "kinds; give one kind per own DOF")
        for k in ("nodes", "labels", "families", "kinds", "pairs", "fixed", "linked"):
            object.__setattr__(self, k, tuple(getattr(self, k)))
        if self.linked and self.carrier is None:
            raise ValueError("ElementDofs.linked: linked DOFs need a carrier element")

    @property
    def n_local(self) -> int:
        """Size of the local DOF vector [-]."""
        return N_NODE_DOFS * len(self.nodes) + len(self.labels)

    def block_dofs(self) -> np.ndarray:
        """``(n_blocks, k)`` local indices of the matrix blocks."""
        if self.blocks is None:
            return np.arange(self.n_local)[None, :]
        return np.asarray(self.blocks, dtype=np.int64)


@dataclass(frozen=True)
class Loads:
    """Steady loads other elements put on an element, per unit speed^2.

    Attributes
    ----------
    rim_pull : float
        Total radial pull on the outer edge [kg m] (the centrifugal pull of
        the blade rows on a disc's rim).
    """

    rim_pull: float = 0.0

    def __add__(self, other: "Loads") -> "Loads":
        return Loads(rim_pull=self.rim_pull + other.rim_pull)


@runtime_checkable
class Element(Protocol):
    """What the assembly asks of an element (see the module docstring)."""

    frame: ClassVar[str]

    def element_dofs(self, name: str | None) -> ElementDofs:
        """Its DOFs; ``name`` is the one the rotor gives it (labels of own DOFs)."""

    def element_matrices(self, loads: Loads) -> dict[str, np.ndarray]:
        """Its matrices on its local DOFs, by name."""


@runtime_checkable
class Transition(Protocol):
    """A kinematic tie ``q[linked] = T q_carrier[carrier_indices]`` between two elements.

    Built by the registry from ``(carrier, element)`` for an element whose
    :class:`ElementDofs` names a ``carrier``. ``loads`` is what the attached
    element puts on the carrier (added to the carrier's :class:`Loads`).
    """

    carrier_indices: np.ndarray
    matrix: np.ndarray
    loads: Loads


def node_dofs(node: int) -> tuple[str, ...]:
    """Labels of the DOFs of shaft node ``node``: ``x_<node>`` ... ``rz_<node>``.

    Parameters
    ----------
    node : int
        Shaft node index (0 at the first shaft end).

    Returns
    -------
    tuple of str
        Six labels in :data:`NODE_DOFS` order (translations [m], then
        rotations [rad]).
    """
    return tuple(f"{d}_{node}" for d in NODE_DOFS)

