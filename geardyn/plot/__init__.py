"""Matplotlib figures. Every function returns a :class:`matplotlib.figure.Figure` built
without pyplot (no global state, works headless); save it with ``fig.savefig(path)``."""

from .bearing import bearing_curves, plot_bearing_curves

__all__ = ["bearing_curves", "plot_bearing_curves"]
