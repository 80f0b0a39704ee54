"""Global DOF numbering and readable labels."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

LATERAL = "lateral"
AXIAL_TORSIONAL = "axial-torsional"


@dataclass(frozen=True)
class DofMap:
    """Numbering of all DOFs of an assembled model.

    Attributes
    ----------
    labels : tuple of str
        One label per global DOF, e.g. ``"x_3"`` (shaft node 3) or
        ``"row1.r2.w0"`` (a blade-row harmonic DOF).
    families : tuple of str
        ``"lateral"`` or ``"axial-torsional"`` per DOF.
    components : tuple of str
        The part each DOF belongs to (``"shaft"``, a blade-row name, ...).
    nodes : ndarray of int
        Shaft node of each DOF, ``-1`` for internal DOFs of blades and discs.
    kinds : tuple of str
        What each DOF is, within its node: ``"x"``, ``"y"``, ``"z"``,
        ``"rx"``, ``"ry"``, ``"rz"`` for a shaft node, the harmonic
        coefficient (``"ux"``, ``"w0"``, ``"beta_v0"``, ...) for a blade row's
        or disc's radial node. Code asks for DOFs by ``kinds``, ``nodes``,
        ``components`` and ``families``, never by parsing ``labels``.
    pairs : tuple of (int, int, float)
        Lateral DOF pairs ``(a, b, sign)``: ``q[a] + i sign q[b]`` whirls like
        ``x + i y`` (the paper's complex coordinates: ``x + i y``,
        ``ry - i rx``, and the blade-row harmonic pairs).
    """

    labels: tuple[str, ...]
    families: tuple[str, ...]
    components: tuple[str, ...]
    nodes: np.ndarray
    kinds: tuple[str, ...]
    pairs: tuple = ()
    _index: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        index = {lab: i for i, lab in enumerate(self.labels)}
        if len(index) != len(self.labels):
            raise ValueError("DofMap.labels: duplicate DOF labels")
        if len(self.kinds) != len(self.labels):
            raise ValueError(f"DofMap.kinds: {len(self.kinds)} kinds for {len(self.labels)} DOFs; "
                             "give one kind per DOF")
        object.__setattr__(self, "_index", index)

    @property
    def n_dofs(self) -> int:
        return len(self.labels)

    def index(self, label: str | None = None, *, node: int | None = None,
              dof: str | None = None) -> int:
        """Global index of a DOF, by label or by ``(node, dof)`` of the shaft."""
        if label is None:
            if node is None or dof is None:
                raise ValueError("DofMap.index: give a label, or both node= and dof=")
            label = f"{dof}_{int(node)}"
        try:
            return self._index[label]
        except KeyError:
            raise ValueError(f"DOF label {label!r} is not in the model "
                             f"(e.g. {', '.join(self.labels[:6])}, ...)") from None

    def __contains__(self, label: str) -> bool:
        return label in self._index

    def mask(self, *, family: str | None = None, component: str | None = None,
             kinds: tuple[str, ...] | None = None) -> np.ndarray:
        """Boolean mask of the DOFs of a family, a component and/or one of ``kinds``."""
        m = np.ones(self.n_dofs, dtype=bool)
        if family is not None:
            m &= np.array([f == family for f in self.families], dtype=bool)
        if component is not None:
            m &= np.array([c == component for c in self.components], dtype=bool)
        if kinds is not None:
            m &= np.array([k in kinds for k in self.kinds], dtype=bool)
        return m

    def subset(self, keep: np.ndarray) -> "DofMap":
        """The map restricted to the DOFs at positions ``keep`` (renumbered)."""
        keep = np.asarray(keep)
        new = {int(old): k for k, old in enumerate(keep)}
        pairs = tuple((new[a], new[b], sg) for a, b, sg in self.pairs if a in new and b in new)
        return DofMap(
            labels=tuple(self.labels[i] for i in keep),
            families=tuple(self.families[i] for i in keep),
            components=tuple(self.components[i] for i in keep),
            nodes=self.nodes[keep],
            kinds=tuple(self.kinds[i] for i in keep),
            pairs=pairs,
        )
