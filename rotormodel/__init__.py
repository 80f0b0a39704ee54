"""rotormodel: finite-element models of bladed rotors on active magnetic bearings.

The public names are those of ``DESIGN.md``: parameter objects
(:class:`Material`, :class:`ShaftElement`, :class:`RigidDisc`, :class:`Disc`,
:class:`BladeRow`, :class:`Bearing`, :class:`Constraint`), the :class:`Rotor` that holds them,
and the :class:`Model` that ``Rotor.assemble()`` returns, whose analyses
(``modes``, ``campbell``) return result objects that plot themselves.
"""

from .campbell import CampbellResult, CriticalSpeed
from .complex_form import ComplexLateralModel, complex_form
from .dofs import AXIAL_TORSIONAL, LATERAL, DofMap
from .elements import Bearing, Constraint, RigidDisc, RotatingDamping, ShaftElement
from .elements.blade_row import BladeRow, BladeSegment
from .elements.disc import Disc
from .elements.magnetic_bearing import MU_0, DisplacementOutput, ForceInput, MagneticBearing
from .materials import STEEL, Material
from .modal import ModalResult
from .model import Model
from .reduction import ReducedModel, ReductionCheck, reduce
from .rotor import Rotor
from .rotorfile import RotorFile, RotorFileError, example_file, load_rotor_file, save_rotor_file
from .state_space import LPVStateSpace, control_name

__version__ = "0.1.0"

__all__ = [
    "RotorFile", "RotorFileError", "example_file", "load_rotor_file", "save_rotor_file",
    "AXIAL_TORSIONAL", "LATERAL", "MU_0", "STEEL", "Bearing", "BladeRow", "BladeSegment",
    "CampbellResult",
    "ComplexLateralModel", "Constraint", "CriticalSpeed", "Disc", "DisplacementOutput", "DofMap",
    "ForceInput", "LPVStateSpace", "MagneticBearing", "Material", "ModalResult", "Model",
    "ReducedModel", "ReductionCheck", "RigidDisc", "RotatingDamping", "Rotor", "ShaftElement", "complex_form",
    "control_name", "reduce",
]
