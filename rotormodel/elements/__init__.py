"""Element parameter objects and their (pure) matrix functions."""

from .disc import Disc
from .rigid_disc import RigidDisc
from .shaft import NODE_DOFS, ShaftElement, shaft_matrices
from .supports import Bearing, Constraint, RotatingDamping

__all__ = ["RotatingDamping", "NODE_DOFS", "Bearing", "Constraint", "Disc", "RigidDisc", "ShaftElement", "shaft_matrices"]
