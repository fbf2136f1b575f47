"""Linear analysis of the corresponding linear model (section 3)."""

from .modes import LinearModes, LinearResponse, linear_modes, linear_response, state_matrix
from .parametric import ParametricStability, parametric_stability

__all__ = ["LinearModes", "LinearResponse", "ParametricStability", "linear_modes",
           "linear_response", "parametric_stability", "state_matrix"]  # fmt: skip
from .lumped_modes import LumpedModes, lumped_modes  # issue 24 (geardyn.LumpedSystem)

__all__ += ["LumpedModes", "lumped_modes"]
