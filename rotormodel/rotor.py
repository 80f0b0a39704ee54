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
    magnetic_bearings : sequence of MagneticBearing, optional
        Active magnetic bearings with their (possibly non-collocated) sensors.
    force_inputs : sequence of ForceInput, optional
        Further force inputs of the plant (disturbances, unbalance).
    outputs : sequence of DisplacementOutput, optional
        Further displacement outputs of the plant (probes).
    """

    shaft: Sequence[ShaftElement]
    discs: Sequence[RigidDisc] = ()
    blade_rows: Sequence = ()
    bearings: Sequence[Bearing] = ()
    constraints: Sequence[Constraint] = ()
    magnetic_bearings: Sequence = ()
    force_inputs: Sequence = ()
    outputs: Sequence = ()

    def __post_init__(self) -> None:
        for name in ("shaft", "discs", "blade_rows", "bearings", "constraints", "magnetic_bearings",
                     "force_inputs", "outputs"):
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
        from .elements.blade_row import BladeRow

        names = []
        for i, row in enumerate(self.blade_rows):
            if not isinstance(row, BladeRow):
                raise ValueError(f"Rotor.blade_rows[{i}] = {row!r}: expected a BladeRow")
            if row.node is None:
                raise ValueError(f"Rotor.blade_rows[{i}].node = None: give the shaft node of the "
                                 "rigid hub (node=)")
            check.node_index(f"Rotor.blade_rows[{i}] (BladeRow)", row.node, n_nodes)
            names.append(row.name or f"row{i + 1}")
        if len(set(names)) != len(names):
            raise ValueError(f"Rotor.blade_rows: names {names} are not unique")
        object.__setattr__(self, "_row_names", tuple(names))
        from .elements.magnetic_bearing import DisplacementOutput, ForceInput, MagneticBearing

        for group, cls in (("magnetic_bearings", MagneticBearing), ("force_inputs", ForceInput),
                           ("outputs", DisplacementOutput)):
            for i, item in enumerate(getattr(self, group)):
                if not isinstance(item, cls):
                    raise ValueError(f"Rotor.{group}[{i}] = {item!r}: expected a {cls.__name__}")
                check.node_index(f"Rotor.{group}[{i}] ({cls.__name__} {item.name!r})", item.node, n_nodes)
                if group == "magnetic_bearings":
                    check.node_index(f"Rotor.{group}[{i}] ({cls.__name__} {item.name!r}).sensor",
                                     item.sensor_node, n_nodes)
        signal_owners = [m.name for m in self.magnetic_bearings] + [f.name for f in self.force_inputs] \
            + [o.name for o in self.outputs]
        dup = sorted({n for n in signal_owners if signal_owners.count(n) > 1})
        if dup:
            raise ValueError(f"Rotor: signal component names {dup} are used more than once")

    @property
    def n_nodes(self) -> int:
        """Number of shaft nodes [-]."""
        return len(self.shaft) + 1

    @property
    def node_positions(self) -> np.ndarray:
        """Axial coordinate of every shaft node [m]."""
        return np.concatenate([[0.0], np.cumsum([e.length for e in self.shaft])])

    @property
    def row_names(self) -> tuple[str, ...]:
        """Names of the blade rows (``name`` or ``row1``, ``row2``, ...)."""
        return self._row_names

    @property
    def mass(self) -> float:
        """Total mass of shaft, discs and blade rows [kg]."""
        return (sum(e.mass for e in self.shaft) + sum(d.mass for d in self.discs)
                + sum(r.mass for r in self.blade_rows))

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
        # blade rows: hub DOFs are the shaft node's, the harmonic DOFs are new;
        # the 14 root DOFs are clamped to the rigid hub (eliminated below)
        from .elements.blade_row import N_HUB_DOFS, N_NODE_DOFS as N_ROW_NODE_DOFS
        from .elements.blade_row import blade_row_dofs, blade_row_matrices

        row_blocks, root_dofs = [], []
        for row, name in zip(self.blade_rows, self.row_names):
            r_labels, r_families, r_pairs = blade_row_dofs(row, name)
            start = len(labels)
            n_own = len(r_labels) - N_HUB_DOFS
            glob = np.concatenate([N_NODE_DOFS * row.node + np.arange(N_NODE_DOFS),
                                   start + np.arange(n_own)])
            labels += list(r_labels[N_HUB_DOFS:])
            families += list(r_families[N_HUB_DOFS:])
            components += [name] * n_own
            nodes += [-1] * n_own
            pairs += [(int(glob[a]), int(glob[b]), float(sg)) for a, b, sg in r_pairs]
            row_blocks.append((glob, blade_row_matrices(row)))
            root_dofs += list(start + np.arange(N_ROW_NODE_DOFS))
        all_dofs = DofMap(tuple(labels), tuple(families), tuple(components), np.array(nodes),
                          tuple(pairs))
        n_all = all_dofs.n_dofs

        coo = CooCollector()
        for glob, mats in row_blocks:
            for name, mat in mats.items():
                coo.add(name, glob[None, :], mat[None])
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

        fixed = set(int(i) for i in root_dofs)
        for c in self.constraints:
            for d in c.dofs:
                fixed.add(all_dofs.index(node=c.node, dof=d))
        free = np.array([i for i in range(n_all) if i not in fixed], dtype=np.int64)
        full = {name: coo.matrix(name, n_all) for name in MATRIX_NAMES}
        mats = {name: full[name][free][:, free].tocsr() for name in MATRIX_NAMES}
        dofs = all_dofs.subset(free)
        signals = self._signals(dofs, all_dofs)
        return Model(rotor=self, all_dofs=all_dofs, free=free, dofs=dofs, **mats, **signals)

    def _signals(self, dofs: DofMap, all_dofs: DofMap) -> dict:
        """Input and output maps on the free DOFs, and the AMBs' negative stiffness."""
        import scipy.sparse as sp

        n = dofs.n_dofs

        def free_index(owner: str, node: int, dof: str) -> int:
            label = f"{dof}_{node}"
            if label not in dofs:
                raise ValueError(f"{owner} acts on {label}, which a Constraint removes; "
                                 "remove the constraint or move the component")
            return dofs.index(label)

        in_names, in_rows, in_vals = [], [], []
        out_names, out_cols = [], []
        kamb_idx, kamb_val = [], []
        for amb in self.magnetic_bearings:
            for axis, iname, oname in zip(amb.axes, amb.input_names, amb.output_names):
                i = free_index(f"MagneticBearing {amb.name!r}", amb.node, axis)
                in_names.append(iname)
                in_rows.append(i)
                in_vals.append(amb.k_i)
                kamb_idx.append(i)
                kamb_val.append(-amb.k_s)
                out_names.append(oname)
                out_cols.append(free_index(f"MagneticBearing {amb.name!r} sensor", amb.sensor_node, axis))
        for f in self.force_inputs:
            for d, iname in zip(f.dofs, f.input_names):
                in_names.append(iname)
                in_rows.append(free_index(f"ForceInput {f.name!r}", f.node, d))
                in_vals.append(1.0)
        for o in self.outputs:
            for d, oname in zip(o.dofs, o.output_names):
                out_names.append(oname)
                out_cols.append(free_index(f"DisplacementOutput {o.name!r}", o.node, d))
        B = sp.csr_array((np.array(in_vals, float), (np.array(in_rows, int), np.arange(len(in_rows)))),
                         shape=(n, len(in_rows)))
        Cq = sp.csr_array((np.ones(len(out_cols)), (np.arange(len(out_cols)), np.array(out_cols, int))),
                          shape=(len(out_cols), n))
        K_amb = sp.csr_array((np.array(kamb_val, float), (np.array(kamb_idx, int), np.array(kamb_idx, int))),
                             shape=(n, n))
        return {"K_amb": K_amb, "B": B, "C_out": Cq, "input_names": tuple(in_names),
                "output_names": tuple(out_names)}
