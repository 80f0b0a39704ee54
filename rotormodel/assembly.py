"""Sparse assembly through a single COO path."""

from __future__ import annotations

from typing import TYPE_CHECKING

from collections import defaultdict

import numpy as np

if TYPE_CHECKING:  # annotations only
    from typing import Sequence

    from .elements.base import ElementDofs

MATRIX_NAMES = ("M", "C", "G", "K", "K_w", "M_ni", "K_c")


class CooCollector:
    """Collect element matrices with their global DOFs, then sum them once.

    ``add(name, dofs, mats)`` takes ``dofs`` of shape ``(n_el, n_local)`` and
    ``mats`` of shape ``(n_el, n_local, n_local)``; duplicates are summed by
    ``tocsr``.
    """

    def __init__(self) -> None:
        self._rows: dict[str, list] = defaultdict(list)
        self._cols: dict[str, list] = defaultdict(list)
        self._vals: dict[str, list] = defaultdict(list)

    def add(self, name: str, dofs: np.ndarray, mats: np.ndarray) -> None:
        if name not in MATRIX_NAMES:
            raise ValueError(f"matrix name {name!r}: expected one of {MATRIX_NAMES}")
        dofs = np.atleast_2d(np.asarray(dofs, dtype=np.int64))
        mats = np.asarray(mats, dtype=float).reshape(dofs.shape[0], dofs.shape[1], dofs.shape[1])
        n = dofs.shape[1]
        self._rows[name].append(np.repeat(dofs, n, axis=1).ravel())
        self._cols[name].append(np.tile(dofs, (1, n)).ravel())
        self._vals[name].append(mats.ravel())

    def matrix(self, name: str, n_dofs: int) -> "scipy.sparse.csr_array":
        import scipy.sparse as sp   # here: building a Rotor does not load scipy

        if not self._vals[name]:
            return sp.csr_array((n_dofs, n_dofs))
        rows = np.concatenate(self._rows[name])
        cols = np.concatenate(self._cols[name])
        vals = np.concatenate(self._vals[name])
        keep = vals != 0.0
        A = sp.coo_array((vals[keep], (rows[keep], cols[keep])), shape=(n_dofs, n_dofs)).tocsr()
        A.sum_duplicates()
        return A


def place(n_nodes: int, parts: Sequence[tuple[str | None, ElementDofs]]) -> tuple["DofMap", list[np.ndarray]]:
    """Number all DOFs: the shaft nodes', then each element's own DOFs in turn.

    Parameters
    ----------
    n_nodes : int
        Number of shaft nodes.
    parts : sequence of (str or None, ElementDofs)
        The name of each element (the ``components`` of its own DOFs) and its
        DOFs (``rotormodel.elements.base.ElementDofs``), in numbering order.

    Returns
    -------
    all_dofs : DofMap
        Every DOF: shaft nodes first (component ``"shaft"``), then the own
        DOFs of the elements (node ``-1``), with all complex pairs.
    glob : list of ndarray
        Per element, the global index of each of its local DOFs.
    """
    from .dofs import DofMap
    from .elements.base import N_NODE_DOFS, NODE_DOFS, NODE_FAMILIES, NODE_PAIRS, node_dofs

    labels, families, components, nodes, kinds, pairs = [], [], [], [], [], []
    for n in range(n_nodes):
        labels += node_dofs(n)
        families += NODE_FAMILIES
        components += ["shaft"] * N_NODE_DOFS
        nodes += [n] * N_NODE_DOFS
        kinds += NODE_DOFS
    for n in range(n_nodes):
        pairs += [(N_NODE_DOFS * n + a, N_NODE_DOFS * n + b, s) for a, b, s in NODE_PAIRS]
    glob = []
    for name, d in parts:
        start = len(labels)
        g = np.concatenate([N_NODE_DOFS * node + np.arange(N_NODE_DOFS) for node in d.nodes]
                           + [start + np.arange(len(d.labels))])
        labels += d.labels
        families += d.families
        components += [name] * len(d.labels)
        nodes += [-1] * len(d.labels)
        kinds += d.kinds
        pairs += [(int(g[a]), int(g[b]), float(sg)) for a, b, sg in d.pairs]
        glob.append(g)
    return DofMap(tuple(labels), tuple(families), tuple(components), np.array(nodes, int),
                  tuple(kinds), tuple(pairs)), glob
