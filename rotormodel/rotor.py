"""Rotor description (parameters only) and its assembly into a model."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from . import _validate as check
from .assembly import MATRIX_NAMES, CooCollector
from .dofs import AXIAL_TORSIONAL, LATERAL, DofMap
from .elements.disc import Disc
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
    discs : sequence of RigidDisc or Disc, optional
        Rigid discs (lumped at their node) and flexible harmonic discs
        (:class:`~rotormodel.elements.disc.Disc`, named ``Disc.name`` or
        ``disc1``, ``disc2``, ... in the order of the flexible ones), whose
        bore moves rigidly with the shaft section at their node.
    blade_rows : sequence, optional
        Blade rows (harmonic blade-array elements), on a rigid hub at a shaft
        node or on the rim of a flexible Disc of ``discs`` (``disc=``).
    bearings : sequence of Bearing, optional
    constraints : sequence of Constraint, optional
    magnetic_bearings : sequence of MagneticBearing, optional
        Active magnetic bearings with their (possibly non-collocated) sensors.
    force_inputs : sequence of ForceInput, optional
        Further force inputs of the plant (disturbances, unbalance).
    outputs : sequence of DisplacementOutput, optional
        Further displacement outputs of the plant (probes).
    rotating_damping : RotatingDamping, optional
        Internal damping of the spinning structure (circulatory terms).
    """

    shaft: Sequence[ShaftElement]
    discs: Sequence[RigidDisc | Disc] = ()
    blade_rows: Sequence = ()
    bearings: Sequence[Bearing] = ()
    constraints: Sequence[Constraint] = ()
    magnetic_bearings: Sequence = ()
    force_inputs: Sequence = ()
    outputs: Sequence = ()
    rotating_damping: object = None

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
        for i, item in enumerate(self.discs):
            if not isinstance(item, (RigidDisc, Disc)):
                raise ValueError(f"Rotor.discs[{i}] = {item!r}: expected a RigidDisc or a Disc")
        from .elements.supports import RotatingDamping

        if self.rotating_damping is not None and not isinstance(self.rotating_damping, RotatingDamping):
            raise ValueError(f"Rotor.rotating_damping = {self.rotating_damping!r}: expected a "
                             "RotatingDamping or None")
        for group in ("discs", "bearings", "constraints"):
            for i, item in enumerate(getattr(self, group)):
                check.node_index(f"Rotor.{group}[{i}] ({type(item).__name__})", item.node, n_nodes)
        disc_names, k = [], 0
        for i, item in enumerate(self.discs):
            if isinstance(item, Disc):
                k += 1
                for j in range(i):
                    if self.discs[j] is item:
                        raise ValueError(f"Rotor.discs[{i}] is the same Disc object as "
                                         f"Rotor.discs[{j}]; give each disc once")
                disc_names.append(item.name or f"disc{k}")
                self._check_bore(i, item, disc_names[-1])
            else:
                disc_names.append(None)
        object.__setattr__(self, "_disc_names", tuple(disc_names))
        from .elements.blade_row import BladeRow

        names = []
        for i, row in enumerate(self.blade_rows):
            if not isinstance(row, BladeRow):
                raise ValueError(f"Rotor.blade_rows[{i}] = {row!r}: expected a BladeRow")
            if row.node is None:
                raise ValueError(f"Rotor.blade_rows[{i}].node = None: give the shaft node of the "
                                 "rigid hub (node=) or the flexible Disc that carries the row "
                                 "(disc=)")
            if row.disc is not None and not any(d is row.disc for d in self.discs):
                raise ValueError(f"Rotor.blade_rows[{i}].disc: the Disc the row is attached to "
                                 f"({row.disc!r}) is not in Rotor.discs; add that same Disc "
                                 "object to discs=")
            check.node_index(f"Rotor.blade_rows[{i}] (BladeRow)", row.node, n_nodes)
            names.append(row.name or f"row{i + 1}")
        if len(set(names)) != len(names):
            raise ValueError(f"Rotor.blade_rows: names {names} are not unique")
        owners = [n for n in disc_names if n is not None] + names
        dup = sorted({n for n in owners if owners.count(n) > 1})
        if dup:
            raise ValueError(f"Rotor: the names {dup} are used by more than one disc or blade "
                             "row (DOF labels must be unique)")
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

    def _check_bore(self, i: int, disc: Disc, name: str) -> None:
        """Warn if a Disc's bore radius differs from the shaft radius at its node."""
        n = disc.node
        adjacent = [self.shaft[e] for e in (n - 1, n) if 0 <= e < len(self.shaft)]
        r_shaft = max(e.outer_diameter for e in adjacent) / 2.0
        if math.isclose(disc.inner_radius, r_shaft, rel_tol=1e-9):
            return
        diff = disc.inner_radius - r_shaft
        warnings.warn(
            f"Rotor.discs[{i}] (Disc {name!r}).inner_radius = {disc.inner_radius:.6g} m "
            f"{'exceeds' if diff > 0 else 'is smaller than'} the shaft's outer radius "
            f"{r_shaft:.6g} m at node {n} by {abs(diff) * 1e3:.4g} mm "
            f"({abs(diff) / r_shaft * 100:.3g} %); the bore is still clamped rigidly to the "
            "shaft section, as if the two met", UserWarning, stacklevel=4)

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
    def disc_names(self) -> tuple[str | None, ...]:
        """Names of the discs, one per entry of ``discs``: ``Disc.name`` or
        ``disc1``, ``disc2``, ... for the flexible ones, None for RigidDiscs."""
        return self._disc_names

    @property
    def mass(self) -> float:
        """Total mass of shaft, discs (rigid and flexible) and blade rows [kg]."""
        return (sum(e.mass for e in self.shaft) + sum(d.mass for d in self.discs)
                + sum(r.mass for r in self.blade_rows))

    def rigid_disc_equivalent(self) -> "Rotor":
        """The usual rigid-disc model of this rotor.

        Every flexible disc and every blade row becomes a :class:`RigidDisc` of
        the same mass, polar and transverse inertia at its shaft node (a row on a
        disc goes to the disc's node); everything else is kept. This is the
        model a rigid-rotor controller design sees.
        """
        import dataclasses

        discs = [d if isinstance(d, RigidDisc) else RigidDisc(d.node, d.mass, d.polar_inertia,
                                                              d.transverse_inertia)
                 for d in self.discs]
        for r in self.blade_rows:
            node = r.node if r.disc is None else r.disc.node
            discs.append(RigidDisc(node, r.mass, r.polar_inertia, r.transverse_inertia))
        return dataclasses.replace(self, discs=discs, blade_rows=())

    def ambs_as_bearings(self, stiffness: float) -> "Rotor":
        """The rotor with every magnetic bearing replaced by a spring of ``stiffness`` [N/m].

        Each AMB axis becomes a bearing of that stiffness (the closed-loop
        stiffness a controller is designed for): the usual model for a Campbell
        diagram of an AMB rotor, whose uncontrolled bearings are negative
        springs. Force inputs and outputs are dropped with the AMBs' signals.
        """
        import dataclasses

        k = check.positive("Rotor.ambs_as_bearings", "stiffness", stiffness, "N/m")
        bearings = list(self.bearings)
        for b in self.magnetic_bearings:
            kk = {a: k if a in b.axes else 0.0 for a in ("x", "y", "z")}
            bearings.append(Bearing(b.node, kk["x"], kk["y"], kzz=kk["z"]))
        return dataclasses.replace(self, magnetic_bearings=(), bearings=bearings, force_inputs=(),
                                   outputs=())

    def assemble(self) -> "Model":
        """Assemble the sparse matrices of the rotor.

        All DOFs are numbered first (``Model.all_dofs``): the shaft nodes',
        then each flexible Disc's own DOFs, then each blade row's. Three
        kinds of DOFs are not independent:

        * fixed to zero: the DOFs of a ``Constraint``, the 12 bore DOFs of
          a Disc (the shaft-disc transition: the bore moves rigidly with the
          shaft section, the disc's deviations from the hub frame vanish
          there) and the 14 root DOFs of a row on a rigid hub;
        * dependent: the 14 root DOFs of a row on a Disc, ``q_root = T
          q_rim`` (``disc_blade_transition``, ``q_rim`` the disc's rim-node
          DOFs);
        * free: the rest (``Model.free``, ``Model.dofs``).

        With the sparse transformation ``S`` (``Model.transformation``,
        ``q_all = S q``: unit rows at the free DOFs, zero rows at the fixed
        ones, the rows of ``T`` at the dependent ones) every matrix on the
        free DOFs is ``S^T X S`` of the one assembled on all DOFs.

        Returns
        -------
        Model
            Matrices on the free DOFs.
        """
        from .elements.blade_row import N_HUB_DOFS, N_NODE_DOFS as N_ROW_NODE_DOFS
        from .elements.blade_row import blade_row_dofs, blade_row_matrices
        from .elements.disc import (bore_indices, disc_blade_transition, disc_dofs,
                                    disc_matrices, rim_indices, row_rim_pull)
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

        def append_element(el_labels, el_families, el_pairs, node, name):
            """Append an element's own DOFs (after its 6 hub DOFs); its global DOFs."""
            start = len(labels)
            n_own = len(el_labels) - N_HUB_DOFS
            glob = np.concatenate([N_NODE_DOFS * node + np.arange(N_NODE_DOFS),
                                   start + np.arange(n_own)])
            labels.extend(el_labels[N_HUB_DOFS:])
            families.extend(el_families[N_HUB_DOFS:])
            components.extend([name] * n_own)
            nodes.extend([-1] * n_own)
            pairs.extend((int(glob[a]), int(glob[b]), float(sg)) for a, b, sg in el_pairs)
            return glob

        fixed = []
        # flexible discs: hub DOFs are the shaft node's, the harmonic DOFs are
        # new; the 12 bore DOFs are clamped to the shaft section (eliminated)
        disc_glob = {}
        for disc, name in zip(self.discs, self.disc_names):
            if isinstance(disc, Disc):
                glob = append_element(*disc_dofs(disc, name), disc.node, name)
                disc_glob[id(disc)] = glob
                fixed += glob[bore_indices(disc)].tolist()
        # blade rows: hub DOFs are the shaft node's, the harmonic DOFs are new;
        # the 14 root DOFs are clamped to the rigid hub (eliminated), or follow
        # the rim of their disc through the transition (dependent)
        row_blocks, dependent = [], []          # dependent: (root DOFs, rim DOFs, T)
        for row, name in zip(self.blade_rows, self.row_names):
            glob = append_element(*blade_row_dofs(row, name), row.node, name)
            row_blocks.append((glob, blade_row_matrices(row)))
            root = glob[N_HUB_DOFS:N_HUB_DOFS + N_ROW_NODE_DOFS]
            if row.disc is None:
                fixed += root.tolist()
            else:
                rim = disc_glob[id(row.disc)][rim_indices(row.disc)]
                dependent.append((root, rim, disc_blade_transition(row.disc, row)))
        all_dofs = DofMap(tuple(labels), tuple(families), tuple(components), np.array(nodes),
                          tuple(pairs))
        n_all = all_dofs.n_dofs

        coo = CooCollector()
        structure = CooCollector()  # elastic stiffness of the spinning parts (rotating damping)
        for glob, mats in row_blocks:
            for name, mat in mats.items():
                coo.add(name, glob[None, :], mat[None])
            structure.add("K", glob[None, :], mats["K"][None])
        el = np.arange(len(self.shaft))
        el_dofs = N_NODE_DOFS * el[:, None] + np.arange(2 * N_NODE_DOFS)[None, :]
        sm = shaft_matrices(self.shaft)
        for name in ("M", "G", "K"):
            coo.add(name, el_dofs, sm[name])
        structure.add("K", el_dofs, sm["K"])
        disc_mats = {}                          # one disc_matrices call per disc
        for disc in self.discs:
            if isinstance(disc, Disc):
                if id(disc) not in disc_mats:
                    pull = sum(row_rim_pull(r) for r in self.blade_rows if r.disc is disc)
                    disc_mats[id(disc)] = disc_matrices(disc, pull)
                glob, mats = disc_glob[id(disc)], disc_mats[id(disc)]
                for name, mat in mats.items():
                    coo.add(name, glob[None, :], mat[None])
                structure.add("K", glob[None, :], mats["K"][None])
                continue
            dofs = N_NODE_DOFS * disc.node + np.arange(N_NODE_DOFS)
            for name, mat in disc.matrices().items():
                coo.add(name, dofs, mat)
        support = CooCollector()   # bearing stiffness alone, for modal damping at rest
        for brg in self.bearings:
            dofs = N_NODE_DOFS * brg.node + np.arange(N_NODE_DOFS)
            for name, mat in brg.matrices().items():
                coo.add(name, dofs, mat)
            support.add("K", dofs, brg.matrices()["K"])

        for c in self.constraints:
            for d in c.dofs:
                fixed.append(all_dofs.index(node=c.node, dof=d))
        S, free = _transformation(n_all, fixed, dependent)
        full = {name: coo.matrix(name, n_all) for name in MATRIX_NAMES}
        ST = S.T.tocsr()
        mats = {name: _clean(ST @ full[name] @ S) for name in MATRIX_NAMES}
        mats["K_support"] = _clean(ST @ support.matrix("K", n_all) @ S)
        dofs = all_dofs.subset(free)
        if self.rotating_damping is not None and self.rotating_damping.stiffness_coefficient > 0:
            C_r = self.rotating_damping.stiffness_coefficient * _clean(ST @ structure.matrix("K", n_all) @ S)
            mats["C"] = (mats["C"] + C_r).tocsr()
            mats["K_c"] = _clean(-(C_r @ _rotation(dofs)))
        signals = self._signals(dofs, all_dofs)
        return Model(rotor=self, all_dofs=all_dofs, free=free, dofs=dofs, transformation=S,
                     **mats, **signals)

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


def _rotation(dofs: DofMap):
    """``R``: each complex pair ``a + i s b`` multiplied by ``i`` (a +90 degree turn)."""
    import scipy.sparse as sp

    rows, cols, vals = [], [], []
    for a, b, sg in dofs.pairs:
        rows += [a, b]
        cols += [b, a]
        vals += [-sg, sg]
    return sp.csr_array((np.array(vals, float), (np.array(rows, int), np.array(cols, int))),
                        shape=(dofs.n_dofs, dofs.n_dofs))


def _transformation(n_all: int, fixed, dependent):
    """``S`` with ``q_all = S q`` and the positions ``free`` of ``q`` in ``q_all``.

    ``fixed``: indices set to zero; ``dependent``: ``(rows, cols, T)`` with
    ``q_all[rows] = T q_all[cols]``, the ``cols`` being free (or fixed) DOFs.
    Returns a CSR array of shape ``(n_all, n_free)``.
    """
    import scipy.sparse as sp

    is_dependent = np.zeros(n_all, dtype=bool)
    for rows, _, _ in dependent:
        is_dependent[rows] = True
    removed = is_dependent.copy()
    removed[np.asarray(fixed, dtype=np.int64)] = True
    free = np.flatnonzero(~removed).astype(np.int64)
    column = np.full(n_all, -1, dtype=np.int64)
    column[free] = np.arange(free.size)
    r, c, v = [free], [np.arange(free.size)], [np.ones(free.size)]
    for rows, cols, T in dependent:
        if np.any(is_dependent[cols]):
            raise AssertionError("a dependent DOF is expressed through another dependent DOF")
        i, j = np.nonzero(T)
        keep = column[cols[j]] >= 0          # a fixed master DOF contributes nothing
        r.append(rows[i[keep]])
        c.append(column[cols[j[keep]]])
        v.append(T[i[keep], j[keep]])
    S = sp.coo_array((np.concatenate(v), (np.concatenate(r), np.concatenate(c))),
                     shape=(n_all, free.size)).tocsr()
    return S, free


def _clean(X):
    """CSR with sorted indices and no stored zeros."""
    X = X.tocsr()
    X.eliminate_zeros()
    X.sort_indices()
    return X
