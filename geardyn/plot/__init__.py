"""Matplotlib figures. Every function returns a :class:`matplotlib.figure.Figure` built
without pyplot (no global state, works headless); save it with ``fig.savefig(path)``."""

from .bearing import bearing_curves, plot_bearing_curves
from .branch import plot_branches
from .response import plot_bifurcation, plot_regime_map, plot_response
from .trajectory import plot_trajectory

__all__ = ["bearing_curves", "plot_bearing_curves", "plot_bifurcation", "plot_branches",
           "plot_regime_map", "plot_response", "plot_trajectory"]
