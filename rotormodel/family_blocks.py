"""The lateral and the axial-torsional blocks of an assembled model.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp

from .dofs import AXIAL_TORSIONAL, LATERAL, DofMap

if TYPE_CHECKING:  # annotations only
    from .model import Model

# ---------------------------------------------------------------------------
# family blocks
#
# In linear theory the lateral family (shaft x, y and tilts, one-nodal-diameter
# coefficients of rows and discs) and the axial-torsional family (z, torsion,
# zero-nodal-diameter coefficients) never couple: bearings, magnetic bearings,
# stagger, gyroscopic and centrifugal terms all act inside one family. Each
# family is then an eigen-problem of its own: its modes belong to it exactly
# (no kinetic-energy guess, no mixing inside degenerate clusters of the two
# families) and each problem is about half the size.

FAMILY_COUPLING_RTOL = 1e-12
"""Cross-family entries up to this share of a matrix's largest entry are
round-off and are dropped; larger ones couple the families (one block)."""

_MATRICES = ("M", "C", "G", "K", "K_w", "M_ni", "K_c", "K_amb")


@dataclass(frozen=True)
class Block:
    """The rows and columns of one DOF family, a self-contained model for the solvers.

    Attributes
    ----------
    family : str or None
        ``"lateral"`` or ``"axial-torsional"``; ``None`` for the single block
        of a model whose matrices couple the families.
    index : ndarray of int
        Positions of the block's DOFs among the model's free DOFs.
    dofs : DofMap
        Labels of the block's DOFs.
    M, C, G, K, K_w, M_ni, K_c, K_amb : scipy.sparse.csr_array or None
        The model's matrices restricted to the block.
    """

    family: str | None
    index: np.ndarray
    dofs: DofMap
    M: sp.csr_array
    C: sp.csr_array
    G: sp.csr_array
    K: sp.csr_array
    K_w: sp.csr_array
    M_ni: sp.csr_array
    K_c: sp.csr_array | None = None
    K_amb: sp.csr_array | None = None

    @property
    def n_dofs(self) -> int:
        """Number of DOFs of the block."""
        return int(self.index.size)

    @property
    def speed_independent(self) -> bool:
        """No gyroscopic, circulatory, centrifugal or spin-softening term: the same modes at every speed."""
        return all(X is None or X.nnz == 0 or not np.any(X.data) for X in (self.G, self.K_c, self.K_w, self.M_ni))

    def dynamic_matrices(self, speed: float) -> tuple[sp.csr_array, sp.csr_array, sp.csr_array]:
        """``M``, ``C + speed G`` and ``K + speed K_c + speed^2 (K_w - M_ni)``."""
        if speed == 0.0:      # at rest: the matrices as they are (no sparse sums of zero terms)
            return self.M, self.C, self.K
        K = self.K + speed**2 * (self.K_w - self.M_ni)
        if self.K_c is not None:
            K = K + speed * self.K_c
        return self.M, (self.C + speed * self.G).tocsr(), K.tocsr()


def _coo(X):
    """``(row, col, data)`` of ``X``, and whether they come in canonical CSR order.

    Canonical order (rows ascending, columns ascending within a row, no
    duplicates) lets :func:`family_blocks` build each block's CSR arrays
    directly from the kept entries.
    """
    canonical = sp.issparse(X) and X.format == "csr" and bool(X.has_canonical_format)
    X = sp.coo_array(X)
    return X.row, X.col, X.data, canonical


def _block_csr(row, col, data, keep, local, size, canonical):
    """The CSR array of the entries ``keep`` in the block's ``local`` numbering (``size`` DOFs).

    The local numbering keeps the global order within a block, so entries
    in canonical CSR order stay in it and give the arrays directly (a
    fifth of the cost of the coordinate constructor's sorting, measured
    0.03 against 0.17 ms per matrix at 124 DOFs); otherwise that constructor.
    """
    r, c = local[row[keep]], local[col[keep]]
    if not canonical:
        return sp.csr_array((data[keep], (r, c)), shape=(size, size))
    indptr = np.zeros(size + 1, np.int32 if size < 2**31 - 1 else np.int64)
    np.cumsum(np.bincount(r, minlength=size), out=indptr[1:])
    out = sp.csr_array((data[keep], c.astype(indptr.dtype), indptr), shape=(size, size))
    out.has_canonical_format = True
    return out


def family_coupling(model: Model, entries: dict | None = None) -> dict:
    """Largest cross-family entry of each matrix, relative to its largest entry.

    Parameters
    ----------
    model : rotormodel.Model
        An assembled model.
    entries : dict, optional
        The matrices' coordinate form (row, column, value) by name, if
        already at hand.

    Returns
    -------
    dict of str to float
        Matrix name (``"M"``, ``"K"``, ``"G"`` ...) -> its largest entry that
        couples a lateral DOF with an axial-torsional one, divided by its
        largest entry [-]; matrices that are absent or zero are left out.
    """
    lat = model.dofs.mask(family=LATERAL)
    out = {}
    for name in _MATRICES:
        X = getattr(model, name, None)
        if X is None or X.nnz == 0:
            continue
        row, col, data = (entries[name] if entries is not None else _coo(X))[:3]
        mag = np.abs(data)
        top = float(mag.max(initial=0.0))
        if top == 0.0:
            continue
        cross = mag[lat[row] != lat[col]]
        out[name] = float(cross.max(initial=0.0)) / top
    return out


def family_blocks(model: Model) -> tuple[Block, ...]:
    """The model split into its lateral and axial-torsional blocks (cached on the model).

    If any matrix couples the families beyond round-off
    (``FAMILY_COUPLING_RTOL``), a warning is given once and the model is one
    block (``family=None``), whose modes are then labelled by kinetic energy.
    The blocks are cut from one pass over each matrix's entries (coordinate
    form): sparse fancy indexing, twice per block and matrix, cost more than
    the rest of a Campbell sweep on a small model.

    Parameters
    ----------
    model : rotormodel.Model
        An assembled model.

    Returns
    -------
    tuple of Block
        The lateral and the axial-torsional block (those with DOFs), or one
        block with ``family=None`` when the matrices couple the families.
    """
    cache = getattr(model, "_cache", None)
    if cache is not None and "family_blocks" in cache:
        return cache["family_blocks"]
    entries = {}
    for name in _MATRICES:
        X = getattr(model, name, None)
        entries[name] = None if X is None else _coo(X)
    coupling = family_coupling(model, entries)
    coupled = {k: v for k, v in coupling.items() if v > FAMILY_COUPLING_RTOL}
    n = model.n_dofs
    if coupled:
        warnings.warn("the lateral and axial-torsional DOFs are coupled by "
                      + ", ".join(f"{k} (relative entry {v:.1e})" for k, v in coupled.items())
                      + ": modes are solved as one block and labelled by kinetic energy",
                      RuntimeWarning, stacklevel=3)
        groups = [(None, np.arange(n))]
    else:
        lat = model.dofs.mask(family=LATERAL)
        groups = [(fam, np.flatnonzero(m)) for fam, m in ((LATERAL, lat), (AXIAL_TORSIONAL, ~lat))
                  if np.any(m)]
    owner = np.zeros(n, int)
    local = np.zeros(n, int)
    for g, (_, idx) in enumerate(groups):
        owner[idx] = g
        local[idx] = np.arange(idx.size)
    blocks = []
    for g, (fam, idx) in enumerate(groups):
        mats = {}
        for name, e in entries.items():
            if e is None:
                mats[name] = None
                continue
            row, col, data, canonical = e
            keep = (owner[row] == g) & (owner[col] == g)
            mats[name] = _block_csr(row, col, data, keep, local, idx.size, canonical)
        blocks.append(Block(family=fam, index=idx, dofs=model.dofs.subset(idx), **mats))
    blocks = tuple(blocks)
    if cache is not None:
        cache["family_blocks"] = blocks
    return blocks
