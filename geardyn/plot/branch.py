"""Branches of periodic solutions: stable (solid) and unstable (dashed), with bifurcations.

Consumes only :class:`geardyn.continuation.Branch` results (and optionally sweep points:
any arrays of parameter and amplitude, e.g. from an up/down sweep with jumps).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .._validate import ParameterError
from ._style import axis_label, legend_clear

__all__ = ["plot_branches"]

_MARKERS = {"fold": "o", "period-doubling": "s", "neimark-sacker": "D", "branch-point": "^"}


def plot_branches(branches, measure: str = "p_a", *, sweeps=None, ax=None, labels=None,
                  xlabel=None, ylabel=None, bifurcations: bool = True) -> Figure:  # fmt: skip
    """Overlay branches: stable segments solid, unstable dashed; bifurcation markers.

    Parameters
    ----------
    branches : Branch or list of Branch
    measure : str
        A key of ``Branch.measures``: ``"p_a"`` (half peak-to-peak of p, the paper's p_a),
        ``"y_g2_a"``, ``"p_h1"`` (first-harmonic amplitude, HB only), ...
    sweeps : dict or list of dict, optional
        Sweep points to overlay, each ``{"x": ..., "y": ..., "label": ...}``.
    ax : matplotlib Axes, optional
        Draw into this axes; a new figure otherwise.
    labels : list of str, optional
        One legend label per branch.
    bifurcations : bool
        Mark folds (o), period doublings (s), Neimark-Sacker (D), branch points (^).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if not isinstance(branches, (list, tuple)):
        branches = [branches]
    if not branches:
        raise ParameterError("`branches` must hold at least one Branch.")
    if ax is None:
        fig = Figure(figsize=(6.4, 4.2))
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    for k, br in enumerate(branches):
        if measure not in br.measures:
            raise ParameterError(
                f"`measure` {measure!r} is not on this branch; available: {', '.join(br.measures)}."
            )
        color = f"C{k}"
        label = labels[k] if labels else f"{br.kind}, period {br.period}"
        first = True
        for x, y, stable in br.segments(measure):
            ax.plot(x, y, "-" if stable else "--", color=color, lw=1.4,
                    label=label if first else None)  # fmt: skip
            first = False
        if bifurcations:
            for b in br.bifurcations:
                y = _measure_at(br, b, measure)
                ax.plot([b.value], [y], _MARKERS.get(b.kind, "x"), color=color, ms=6, mfc="none")
    for sw in [] if sweeps is None else (sweeps if isinstance(sweeps, (list, tuple)) else [sweeps]):
        ax.plot(sw["x"], sw["y"], ".", ms=4, label=sw.get("label"))
    name = branches[0].parameter
    ax.set_xlabel(xlabel or axis_label(name))
    ax.set_ylabel(ylabel or axis_label(measure))
    legend_clear(ax, fontsize="small")
    ax.set_title("solid: stable, dashed: unstable", fontsize="small")
    return fig


def _measure_at(branch, bif, measure):
    """Measure at a bifurcation, interpolated between its neighbouring branch points."""
    i = min(max(bif.index, 0), len(branch) - 2)
    x0, x1 = branch.values[i], branch.values[i + 1]
    y = branch.measures[measure]
    if x1 == x0:
        return float(y[i])
    s = np.clip((bif.value - x0) / (x1 - x0), 0.0, 1.0)
    return float(y[i] + s * (y[i + 1] - y[i]))
