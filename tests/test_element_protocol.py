"""Every built-in example, assembled again element by element through the element protocol.

Oracle: a dense re-assembly written here from numpy alone. Each element's
local DOFs are mapped to global ones by their labels (``x_<node>`` and the
element's own labels, looked up in ``Model.all_dofs``, not through the
assembly's numbering), its matrices are added densely, the fixed DOFs are
dropped and the transitions' ``T`` substituted in a dense ``S`` built here,
and ``S^T X S`` is compared with the sparse model (relative 1e-13 of the
matrix's largest entry: the two differ only in the order of the sums).
Per element, the protocol's invariants: symmetric ``M``, ``K_w``, ``M_ni``,
skew ``G``, positive semi-definite ``M``, and a symmetric ``K`` for the
rotating parts.
"""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

import rotormodel as rm
from rotormodel.elements import registry
from rotormodel.elements.base import NODE_DOFS, Element, Loads, node_dofs
from rotormodel.examples import EXAMPLES
from rotormodel.rotorfile import example_file, list_example_files, load_rotor_file

NAMES = ("M", "C", "G", "K", "K_w", "M_ni", "K_c")


def _rotors():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")       # paper examples with odd blade counts
        out = {f"example:{k}": f() for k, f in EXAMPLES.items()}
        out.update({f"file:{n}": load_rotor_file(example_file(n)).rotor for n in list_example_files()})
    out["bladed-disc+rotating-damping"] = dataclasses.replace(
        out["example:bladed-disc"], rotating_damping=rm.RotatingDamping(2e-5))
    return out


ROTORS = _rotors()


def _dense(rotor, model):
    """``S^T X S`` of every matrix from the elements alone (see the module docstring)."""
    index = {lab: i for i, lab in enumerate(model.all_dofs.labels)}
    n = len(index)
    X = {k: np.zeros((n, n)) for k in NAMES}
    K_rot = np.zeros((n, n))
    parts = rotor.elements()
    glob, loads, fixed, ties = {}, {id(el): Loads() for _, el, _ in parts}, set(), []
    for _, el, name in parts:
        d = el.element_dofs(name)
        labels = [lab for node in d.nodes for lab in node_dofs(node)] + list(d.labels)
        glob[id(el)] = np.array([index[lab] for lab in labels])
    for _, el, name in parts:
        d = el.element_dofs(name)
        g = glob[id(el)]
        fixed |= set(g[list(d.fixed)].tolist())
        if d.carrier is not None:
            tie = registry.TRANSITIONS[type(d.carrier), type(el)](d.carrier, el)
            loads[id(d.carrier)] = loads[id(d.carrier)] + tie.loads
            ties.append((g[list(d.linked)], glob[id(d.carrier)][tie.carrier_indices], tie.matrix))
    for _, el, name in parts:
        blocks = glob[id(el)][el.element_dofs(name).block_dofs()]
        for k, mat in el.element_matrices(loads[id(el)]).items():
            mat = np.asarray(mat).reshape(blocks.shape[0], blocks.shape[1], blocks.shape[1])
            for b, m in zip(blocks, mat):
                X[k][np.ix_(b, b)] += m
                if k == "K" and el.frame == "rotating":
                    K_rot[np.ix_(b, b)] += m
    linked = {int(i) for rows, _, _ in ties for i in rows}
    free = [i for i in range(n) if i not in fixed and i not in linked]
    col = {f: j for j, f in enumerate(free)}
    S = np.zeros((n, len(free)))
    S[free, range(len(free))] = 1.0
    for rows, cols, T in ties:
        for a, r in enumerate(rows):
            for b, c in enumerate(cols):
                if c in col:
                    S[r, col[c]] += T[a, b]
    out = {k: S.T @ X[k] @ S for k in NAMES}
    rd = rotor.rotating_damping
    if rd is not None and rd.stiffness_coefficient > 0:
        C_r = rd.stiffness_coefficient * (S.T @ K_rot @ S)
        R = np.zeros((len(free), len(free)))          # +90 degree turn of each complex pair
        for a, b, sg in model.dofs.pairs:
            R[a, b], R[b, a] = -sg, sg
        out["C"] = out["C"] + C_r
        out["K_c"] = -C_r @ R
    return out, free


@pytest.mark.parametrize("key", sorted(ROTORS))
def test_assembly_equals_dense_element_by_element_sum(key):
    rotor = ROTORS[key]
    model = rotor.assemble()
    ref, free = _dense(rotor, model)
    np.testing.assert_array_equal(model.free, free)
    for k in NAMES:
        A = getattr(model, k).toarray()
        scale = max(np.abs(ref[k]).max(initial=0.0), 1e-300)
        # 1e-13: the sparse and dense sums add the same terms in other orders
        assert np.abs(A - ref[k]).max(initial=0.0) <= 1e-13 * scale, (key, k)
    assert np.abs(ref["M"]).max() > 0 and np.abs(ref["K"]).max() > 0
    if rotor.rotating_damping is not None:
        assert np.abs(ref["K_c"]).max() > 0


@pytest.mark.parametrize("key", ["example:turbomolecular-pump", "example:two-disc",
                                 "file:staggered_rotor"])
def test_every_element_obeys_the_protocol_invariants(key):
    rotor = ROTORS[key]
    for group, el, name in rotor.elements():
        assert isinstance(el, Element), (group, el)
        assert el.frame in ("rotating", "stationary")
        d = el.element_dofs(name)
        assert len(d.labels) == len(d.families) and d.n_local == 6 * len(d.nodes) + len(d.labels)
        mats = el.element_matrices(Loads())
        assert set(mats) <= set(NAMES), (group, set(mats))
        k = d.block_dofs().shape[1]
        for nm, mat in mats.items():
            mat = np.asarray(mat).reshape(-1, k, k)
            scale = max(np.abs(mat).max(initial=0.0), 1e-300)
            tr = np.swapaxes(mat, 1, 2)
            if nm == "G":
                assert np.abs(mat + tr).max() <= 1e-13 * scale, (group, nm)
            elif nm in ("M", "K_w", "M_ni") or (nm == "K" and el.frame == "rotating"):
                assert np.abs(mat - tr).max() <= 1e-13 * scale, (group, nm)
            if nm == "M":
                # positive semi-definite: eigenvalues above -1e-12 of the largest
                lam = np.linalg.eigvalsh(0.5 * (mat + tr))
                assert lam.min() >= -1e-12 * lam.max(), group


def test_unknown_element_class_is_refused_with_the_accepted_ones():
    with pytest.raises(ValueError, match=r"Rotor\.bearings\[0\] = 3: expected a Bearing"):
        rm.Rotor(shaft=[rm.ShaftElement(0.1, 0.02, rm.STEEL)], bearings=[3])
    assert set(registry.accepted("discs")) == {rm.RigidDisc, rm.Disc}
    assert NODE_DOFS == ("x", "y", "z", "rx", "ry", "rz")


@pytest.mark.parametrize("key", sorted(ROTORS))
def test_dof_kinds_and_nodes_are_carried_for_every_dof(key):
    # DofMap.kinds and .nodes carry what a DOF is, so that no code parses the
    # labels. Independent oracle, built here from the elements' protocol
    # alone: a shaft node's DOFs are NODE_DOFS in order at that node; an
    # element's own DOFs have the kinds it declares (ElementDofs.kinds, one
    # per own label), node -1 and the element's name as component. The
    # free-DOF map (Model.dofs) is the same restricted to the free DOFs.
    rotor = ROTORS[key]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = rotor.assemble()
    full = model.all_dofs
    expect = {}
    for node in range(len(rotor.node_positions)):
        for lab, kind in zip(node_dofs(node), NODE_DOFS):
            expect[lab] = (kind, node, "shaft")
    for _, el, name in rotor.elements():
        d = el.element_dofs(name)
        assert len(d.kinds) == len(d.labels)
        for lab, kind in zip(d.labels, d.kinds):
            expect[lab] = (kind, -1, name)
    assert set(expect) == set(full.labels)
    for dm in (full, model.dofs):
        for i, lab in enumerate(dm.labels):
            assert (dm.kinds[i], int(dm.nodes[i]), dm.components[i]) == expect[lab]


def test_element_dofs_need_one_kind_per_own_dof():
    from rotormodel.elements.base import ElementDofs

    with pytest.raises(ValueError, match="2 labels but 0 kinds"):
        ElementDofs(nodes=(0,), labels=("a.u", "a.v"), families=("lateral", "lateral"))


@pytest.mark.parametrize("key", ["example:bladed-disc", "example:blade-row", "example:turbomolecular-pump"])
def test_reduction_groups_and_masters_follow_the_carried_kinds(key):
    # The reduction's motion groups (lateral / axial / torsional) and its
    # automatic Craig-Bampton masters come from DofMap.kinds, nodes and
    # components. Oracle: the same sets written here from the labels' text
    # (the conventions of the label formats: "z_<node>", "<row>.r<j>.w0", ...),
    # as the code did before the kinds were carried.
    from controllers.nonlinear import rigid_translation
    from rotormodel._reduction_bases import _auto_masters, _motion_groups

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        model = ROTORS[key].assemble()
    dofs = model.dofs
    lat, axial, tors = _motion_groups(dofs)
    text_axial = np.array([(l.startswith("z_") or l.endswith((".w0", ".beta_v0"))) for l in dofs.labels]) & ~lat
    np.testing.assert_array_equal(axial, text_axial)
    np.testing.assert_array_equal(tors, ~lat & ~text_axial)
    rotor = model.rotor
    nodes = {d.node for d in rotor.discs} | {r.node for r in rotor.blade_rows}
    for amb in rotor.magnetic_bearings:
        nodes |= {amb.node, amb.sensor_node}
    for f in list(rotor.force_inputs) + list(rotor.outputs):
        nodes.add(f.node)
    text = [l for l in dofs.labels if "." not in l and int(l.rsplit("_", 1)[1]) in nodes]
    text += [l for l in dofs.labels if "." in l and l.endswith((".ux", ".uy", ".vx", ".vy", ".wx", ".wy", ".v0", ".w0"))]
    assert _auto_masters(model) == text
    with pytest.raises(ValueError, match="direction"):
        rigid_translation(model, "q")
