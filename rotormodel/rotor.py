"""Rotor description (parameters only) and its assembly into a model."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from . import _validate as check
from .assembly import MATRIX_NAMES, CooCollector
from .dofs import AXIAL_TORSIONAL, LATERAL, DofMap
from .elements.rigid_disc import RigidDisc
from .elements.shaft import N_NODE_DOFS, NODE_DOFS, ShaftElement, shaft_matrices
from .elements.supports import Bearing, Constraint

_SHAFT_FAMILY = {"x": LATERAL, "y": LATERAL, "rx": LATERAL, "ry": LATERAL,
                 "z": AXIAL_TORSIONAL, "rz": AXIAL_TORSIONAL}


@dataclass(frozen=True)
class Rotor:
    """A rotor: shaft elements along +Z and what is attached to its nodes.

    Parameters
    ----------
    shaft : sequence of ShaftElement
        Elements from node 0 to node ``len(shaft)``; node ``i`` sits at the
        sum of the first ``i`` element lengths.
    discs : sequence of RigidDisc, optional
    blade_rows : sequence, optional
        Blade rows (harmonic blade-array elements).
    bearings : sequence of Bearing, optional
    constraints : sequence of Constraint, optional
    magnetic_bearings : sequence, optional
        Active magnetic bearings with their sensors.
    """

    shaft: Sequence[ShaftElement]
    discs: Sequence[RigidDisc] = ()
    blade_rows: Sequence = ()
    bearings: Sequence[Bearing] = ()
    constraints: Sequence[Constraint] = ()
    magnetic_bearings: Sequence = ()

    def __post_init__(self) -> None:
        for name in ("shaft", "discs", "blade_rows", "bearings", "constraints", "magnetic_bearings"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        if not self.shaft:
            raise ValueError("Rotor.shaft = (): at least one ShaftElement is needed")
        for i, e in enumerate(self.shaft):
            if not isinstance(e, ShaftElement):
                raise ValueError(f"Rotor.shaft[{i}] = {e!r}: expected a ShaftElement")
        n_nodes = self.n_nodes
        for group in ("discs", "bearings", "constraints"):
            for i, item in enumerate(getattr(self, group)):
                check.node_index(f"Rotor.{group}[{i}] ({type(item).__name__})", item.node, n_nodes)
        if self.blade_rows:
            raise ValueError("Rotor.blade_rows: blade rows are not available in this version")
        if self.magnetic_bearings:
            raise ValueError("Rotor.magnetic_bearings: magnetic bearings are not available in this version")

    @property
    def n_nodes(self) -> int:
        """Number of shaft nodes [-]."""
        return len(self.shaft) + 1

    @property
    def node_positions(self) -> np.ndarray:
        """Axial coordinate of every shaft node [m]."""
        return np.concatenate([[0.0], np.cumsum([e.length for e in self.shaft])])

    @property
    def mass(self) -> float:
        """Total mass of shaft and discs [kg]."""
        return sum(e.mass for e in self.shaft) + sum(d.mass for d in self.discs)

    def assemble(self) -> "Model":
        """Assemble the sparse matrices of the rotor.

        Returns
        -------
        Model
            Matrices on the free DOFs (constrained DOFs eliminated).
        """
        from .model import Model

        n_nodes = self.n_nodes
        labels, families, components, nodes = [], [], [], []
        for n in range(n_nodes):
            for d in NODE_DOFS:
                labels.append(f"{d}_{n}")
                families.append(_SHAFT_FAMILY[d])
                components.append("shaft")
                nodes.append(n)
        pairs = []
        for n in range(n_nodes):
            o = N_NODE_DOFS * n
            pairs += [(o + 0, o + 1, 1.0), (o + 4, o + 3, -1.0)]  # x + i y, ry - i rx
        all_dofs = DofMap(tuple(labels), tuple(families), tuple(components), np.array(nodes),
                          tuple(pairs))
        n_all = all_dofs.n_dofs

        coo = CooCollector()
        el = np.arange(len(self.shaft))
        el_dofs = N_NODE_DOFS * el[:, None] + np.arange(2 * N_NODE_DOFS)[None, :]
        sm = shaft_matrices(self.shaft)
        for name in ("M", "G", "K"):
            coo.add(name, el_dofs, sm[name])
        for disc in self.discs:
            dofs = N_NODE_DOFS * disc.node + np.arange(N_NODE_DOFS)
            for name, mat in disc.matrices().items():
                coo.add(name, dofs, mat)
        for brg in self.bearings:
            dofs = N_NODE_DOFS * brg.node + np.arange(N_NODE_DOFS)
            for name, mat in brg.matrices().items():
                coo.add(name, dofs, mat)

        fixed = set()
        for c in self.constraints:
            for d in c.dofs:
                fixed.add(all_dofs.index(node=c.node, dof=d))
        free = np.array([i for i in range(n_all) if i not in fixed], dtype=np.int64)
        full = {name: coo.matrix(name, n_all) for name in MATRIX_NAMES}
        mats = {name: full[name][free][:, free].tocsr() for name in MATRIX_NAMES}
        return Model(rotor=self, all_dofs=all_dofs, free=free, dofs=all_dofs.subset(free), **mats)
