"""Rotor description (parameters only) and its assembly into a model."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from . import _validate as check
from .assembly import MATRIX_NAMES, CooCollector, place
from .dofs import DofMap
from .elements.disc import Disc
from .elements.rigid_disc import RigidDisc
from .elements.shaft import ShaftElement
from .elements.supports import Bearing, Constraint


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
        from .elements import registry

        for name in ("shaft", "discs", "blade_rows", "bearings", "constraints", "magnetic_bearings",
                     "force_inputs", "outputs"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        if not self.shaft:
            raise ValueError("Rotor.shaft = (): at least one ShaftElement is needed")
        for group in registry.groups() + tuple(g for g, _ in registry.SIGNAL_COMPONENTS):
            accepted = registry.accepted(group)
            for i, item in enumerate(getattr(self, group)):
                if not isinstance(item, accepted):
                    raise ValueError(f"Rotor.{group}[{i}] = {item!r}: expected a "
                                     + " or a ".join(c.__name__ for c in accepted))
        from .elements.supports import RotatingDamping

        if self.rotating_damping is not None and not isinstance(self.rotating_damping, RotatingDamping):
            raise ValueError(f"Rotor.rotating_damping = {self.rotating_damping!r}: expected a "
                             "RotatingDamping or None")
        object.__setattr__(self, "_names", {g: _default_names(getattr(self, g))
                                            for g in registry.groups()})
        self._check_elements(registry)
        self._check_signal_components(registry)

    def _check_elements(self, registry) -> None:
        """Each element's own checks in the rotor, its nodes, unique DOF-label names."""
        n_nodes = self.n_nodes
        for group in registry.groups():
            if group in registry.BATCHED:
                continue
            for i, (item, name) in enumerate(zip(getattr(self, group), self._names[group])):
                if hasattr(item, "check_in_rotor"):
                    item.check_in_rotor(self, group, i, name)
                for node in item.element_dofs(name).nodes:
                    check.node_index(f"Rotor.{group}[{i}] ({type(item).__name__})", node, n_nodes)
        named = {g: [n for n in names if n is not None] for g, names in self._names.items()}
        for group, names in named.items():
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup:
                raise ValueError(f"Rotor.{group}: names {dup} are not unique")
        owners = [(g, n) for g, names in named.items() for n in names]
        dup = sorted({n for _, n in owners if [m for _, m in owners].count(n) > 1})
        if dup:
            kinds = " or ".join(dict.fromkeys(g.rstrip("s").replace("_", " ")
                                              for g, n in owners if n in dup))
            raise ValueError(f"Rotor: the names {dup} are used by more than one {kinds} "
                             "(DOF labels must be unique)")

    def _check_signal_components(self, registry) -> None:
        """Nodes of the AMBs (and their sensors), inputs and outputs; unique names."""
        n_nodes = self.n_nodes
        for group, cls in registry.SIGNAL_COMPONENTS:
            for i, item in enumerate(getattr(self, group)):
                what = f"Rotor.{group}[{i}] ({type(item).__name__} {item.name!r})"
                check.node_index(what, item.node, n_nodes)
                if hasattr(item, "sensor_node"):
                    check.node_index(f"{what}.sensor", item.sensor_node, n_nodes)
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
        return self._names["blade_rows"]

    @property
    def disc_names(self) -> tuple[str | None, ...]:
        """Names of the discs, one per entry of ``discs``: ``Disc.name`` or
        ``disc1``, ``disc2``, ... for the flexible ones, None for RigidDiscs."""
        return self._names["discs"]

    def elements(self) -> list[tuple[str, object, str | None]]:
        """The rotor's elements of the element protocol, in DOF-numbering order.

        Returns
        -------
        list of (str, element, str or None)
            The Rotor field, the element (``rotormodel.elements.base``: the
            shaft line for ``shaft``, each item of the other fields) and the
            name its own DOF labels carry.
        """
        from .elements import registry

        out = []
        for group in registry.groups():
            items = getattr(self, group)
            if group in registry.BATCHED:
                out.append((group, registry.BATCHED[group](items), None))
            else:
                out += [(group, item, name) for item, name in zip(items, self._names[group])]
        return out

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
        """Assemble the sparse matrices of the rotor on its free DOFs.

        Each element of :meth:`elements` gives its DOFs and matrices by the
        element protocol (docs/architecture.md). All DOFs are numbered
        (``Model.all_dofs``); the ones an element fixes (a Constraint, a
        clamped bore or blade root) are removed, the ones a transition ties
        to a carrier (``q_root = T q_rim``) follow it: ``q_all = S q``
        (``Model.transformation``) and every matrix is ``S^T X S``.
        """
        from .elements.base import Loads
        from .elements.registry import SUMMATION_ORDER, TRANSITIONS

        parts = self.elements()
        dofs_of = [el.element_dofs(name) for _, el, name in parts]
        all_dofs, glob = place(self.n_nodes, [(name, d) for (_, _, name), d in zip(parts, dofs_of)])
        index = {id(el): k for k, (_, el, _) in enumerate(parts)}
        loads = [Loads() for _ in parts]
        fixed, dependent = [], []     # dependent: (DOFs, the carrier's DOFs they follow, T)
        for k, ((_, el, _), d) in enumerate(zip(parts, dofs_of)):
            fixed += glob[k][list(d.fixed)].tolist()
            if d.carrier is not None:
                c = index[id(d.carrier)]
                tie = TRANSITIONS[type(d.carrier), type(el)](d.carrier, el)
                loads[c] = loads[c] + tie.loads
                dependent.append((glob[k][list(d.linked)], glob[c][tie.carrier_indices], tie.matrix))
        coo = CooCollector()
        structure = CooCollector()  # elastic stiffness of the spinning parts (rotating damping)
        support = CooCollector()    # stationary stiffness alone, for modal damping at rest
        rank = {g: i for i, g in enumerate(SUMMATION_ORDER)}
        for k in sorted(range(len(parts)), key=lambda k: rank.get(parts[k][0], len(rank))):
            el, blocks = parts[k][1], glob[k][dofs_of[k].block_dofs()]
            mats = el.element_matrices(loads[k])
            for name, mat in mats.items():
                coo.add(name, blocks, mat)
            if "K" in mats:
                (structure if el.frame == "rotating" else support).add("K", blocks, mats["K"])
        S, free = _transformation(all_dofs.n_dofs, fixed, dependent)
        return self._model(all_dofs, free, S, coo, structure, support)

    def _model(self, all_dofs: DofMap, free, S, coo, structure, support) -> "Model":
        """The Model on the free DOFs: ``S^T X S`` of every matrix, rotating damping, signals."""
        from .model import Model

        n_all = all_dofs.n_dofs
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


def _default_names(items) -> tuple[str | None, ...]:
    """``item.name``, or ``<name_stem><k>`` for the ``k``-th item of its class
    (``disc1``, ``row2``); None for elements without own DOF labels."""
    names, count = [], {}
    for item in items:
        stem = getattr(type(item), "name_stem", None)
        if stem is None:
            names.append(None)
            continue
        count[type(item)] = count.get(type(item), 0) + 1
        names.append(getattr(item, "name", None) or f"{stem}{count[type(item)]}")
    return tuple(names)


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
