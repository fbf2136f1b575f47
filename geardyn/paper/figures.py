"""Figures of the paper from the computed results (matplotlib, no pyplot).

Frequency-response panels are :func:`geardyn.plot.response.plot_response`: the paper's
markers (square harmonic, triangle period-one non-harmonic, open circle period-n
subharmonic, filled circle quasi-periodic or chaotic; cross undetermined), up and down
sweeps in two colours, and the corresponding linear response dashed.
"""

from __future__ import annotations

from matplotlib.figure import Figure

from ..plot._style import legend_clear
from . import measure as M

__all__ = ["response_figure", "overlay_figure", "bifurcation_figure", "deferred_figure"]

_YLABEL = {"p": "$p_a$", "y_g1": "$y_{g1a}$", "y_g2": "$y_{g2a}$", "dte": "DTE$_a$"}


def deferred_figure(figsize) -> Figure:
    """A paper figure whose constrained layout engine comes once its content is final.

    A :func:`~geardyn.plot._style.legend_clear` legend is measured at the figure's layout
    when it is made, and again at the final layout by the reproduction (the fixed margins
    of a grid of axes; constrained layout otherwise). With constrained layout from the
    start, each legend of a multi-panel figure ran a whole constrained-layout pass that the
    final layout then discarded (measured: about a sixth of the figures' CPU of a ``--quick``
    run). The figure is made without a layout engine and marked;
    :func:`geardyn.paper.pipeline._finish_figure` gives it its constrained layout where the
    fixed layout does not apply, before the legends are measured again, so the saved figure
    is the same pixel for pixel.

    Parameters
    ----------
    figsize : tuple of float
        Width and height in inches.

    Returns
    -------
    matplotlib.figure.Figure
        Without a layout engine until :func:`~geardyn.paper.pipeline._finish_figure`.
    """
    fig = Figure(figsize=figsize)
    fig._geardyn_layout = "constrained"
    return fig


def response_figure(D, panels, observable, suptitle):
    """One :func:`geardyn.plot.response.plot_response` panel per label (a), (b), (c)..."""
    from ..plot.response import plot_response

    n = len(panels)
    fig = deferred_figure((4.8 * n, 4.0))
    axes = fig.subplots(1, n, squeeze=False)[0]
    for ax, (label, title) in zip(axes, panels):
        plot_response(D.resp(label), M.MEASURE_OF[observable], ax=ax, title=title,
                      si_axis=False)  # (the paper's figures, as printed)
    fig.suptitle(suptitle, fontsize=10)
    return fig


def overlay_figure(D, curves, observables, suptitle, *, markers=None):
    """Several systems' sweeps on the same axes (Figs 5, 10, 30); ``curves``: (label, name,
    style) with style a matplotlib format; up sweep solid, down sweep thin."""
    fig = deferred_figure((5.0 * len(observables), 4.0))
    axes = fig.subplots(1, len(observables), squeeze=False)[0]
    for ax, obs in zip(axes, observables):
        for label, name, style in curves:
            ds = D.resp(label)
            w = ds.values
            ax.plot(w, M.amplitude(ds, obs, "up"), style, lw=1.2, ms=3, label=f"{name}, up",
                    markevery=max(1, len(w) // 40))  # fmt: skip
            ax.plot(w, M.amplitude(ds, obs, "down"), style, lw=0.6, ms=2, alpha=0.6,
                    label=f"{name}, down", markevery=max(1, len(w) // 40))  # fmt: skip
        ax.set(xlabel=r"$\Omega_h$", ylabel=_YLABEL[obs])
        ax.set_ylim(bottom=0)
        ax.grid(True, alpha=0.25)
        legend_clear(ax, fontsize=6, ncols=2)
    fig.suptitle(suptitle, fontsize=10)
    return fig


def bifurcation_figure(sw, observable, title, marks=()):
    """Poincare samples of one observable against Omega_h (:func:`plot_bifurcation`)."""
    from ..plot.response import plot_bifurcation
    from ..study import BifurcationDiagram

    fig = deferred_figure((7.5, 4.2))
    ax = fig.add_subplot()
    plot_bifurcation(BifurcationDiagram(sw, observable), ax=ax, title=title, si_axis=False)
    for om in marks:
        ax.axvline(om, color="C3", lw=0.6, ls=":")
    return fig
