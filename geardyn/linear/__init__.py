"""Linear analysis of the corresponding linear model (section 3)."""

from .modes import LinearModes, LinearResponse, linear_modes, linear_response, state_matrix

__all__ = ["LinearModes", "LinearResponse", "linear_modes", "linear_response", "state_matrix"]
