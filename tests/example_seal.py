"""A new element written against the element protocol: an annular seal.

The worked example of docs/architecture.md ("Adding an element"); the page
shows this class verbatim (tests/test_example_element.py checks it).
"""

from dataclasses import dataclass

import numpy as np

from rotormodel.elements.base import ElementDofs, Loads


@dataclass(frozen=True)
class Seal:
    """An annular seal at a shaft node: stationary stiffness, damping and added mass.

    Lateral force on the shaft (Childs, Turbomachinery Rotordynamics, 1993,
    eq. 4.1)::

        -[f_x; f_y] = [K k; -k K] [x; y] + [C c; -c C] [x'; y'] + m [x''; y'']

    Parameters
    ----------
    node : int
        Shaft node.
    K, k : float
        Direct and cross-coupled stiffness [N/m].
    C, c : float, optional
        Direct and cross-coupled damping [N s/m].
    m : float, optional
        Added mass [kg].
    """

    node: int
    K: float
    k: float = 0.0
    C: float = 0.0
    c: float = 0.0
    m: float = 0.0

    frame = "stationary"        # its stiffness is a support's, not the rotor's

    def element_dofs(self, name=None) -> ElementDofs:
        return ElementDofs(nodes=(self.node,))          # the node's x, y, z, rx, ry, rz

    def element_matrices(self, loads: Loads) -> dict[str, np.ndarray]:
        M, C, K = (np.zeros((6, 6)) for _ in range(3))
        M[:2, :2] = self.m * np.eye(2)
        C[:2, :2] = [[self.C, self.c], [-self.c, self.C]]
        K[:2, :2] = [[self.K, self.k], [-self.k, self.K]]
        return {"M": M, "C": C, "K": K}
