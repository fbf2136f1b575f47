"""Physics only: parameters, nonlinear elements, excitation, presets."""

from .core import CoreArrays, core_arrays
from .elements import BALL, ROLLER, CompiledLaw, Element, RollingBearing
from .scale import MissingScaleError, PhysicalScale
from .stiffness import MeshStiffness
from .system import COORDINATES, DIMENSIONLESS_PARAMETERS, GearRotorSystem

__all__ = [
    "BALL", "ROLLER", "COORDINATES", "DIMENSIONLESS_PARAMETERS", "CompiledLaw", "CoreArrays",
    "Element",
    "GearRotorSystem", "MeshStiffness", "MissingScaleError", "PhysicalScale", "RollingBearing",
    "core_arrays",
]  # fmt: skip
from .lumped import Clearance, Harmonic, LumpedArrays, LumpedSystem  # issue 24

__all__ += ["Clearance", "Harmonic", "LumpedArrays", "LumpedSystem"]
