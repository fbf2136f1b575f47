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

__all__ = ["response_figure", "overlay_figure", "bifurcation_figure", "deferred_figure",
           "one_legend"]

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
    fig._geardyn_layout = "constrained"  # type: ignore[attr-defined]  # (read by _finish_figure)
    return fig


def one_legend(axes, order=(), **kw):
    """One legend for a row of panels that share their styles: every entry of every panel
    (each label once; those named in ``order`` first, in that order, then the others as
    met), in the first panel; the other panels' legends removed and the room made for them
    given back to their data.

    A legend repeated in every panel said the same thing again; entries that only one panel
    has (a class found there only) stay in the one legend.
    """
    handles, seen = [], set()
    for ax in axes:
        leg = ax.get_legend()
        if leg is None:
            hs = ax.get_legend_handles_labels()[0]
        elif hasattr(leg, "_geardyn"):  # a legend_clear legend: its handles, the data's top
            hs, _, _, top = leg._geardyn
            leg.remove()
            ax.set_ylim(top=top)
        else:
            hs = leg.legend_handles
            leg.remove()
        for h in hs:
            if h.get_label() not in seen:
                seen.add(h.get_label())
                handles.append(h)
    rank = {name: k for k, name in enumerate(order)}
    handles.sort(key=lambda h: rank.get(h.get_label(), len(rank)))  # (a stable sort)
    return legend_clear(axes[0], handles, **kw)


#: order of the entries of a response legend (the order :func:`plot_response` gives them)
_ORDER = ("linear model", "up sweep", "down sweep")


def response_figure(D, panels, observable, suptitle):
    """One :func:`geardyn.plot.response.plot_response` panel per label (a), (b), (c)...,
    with one legend (in the first panel) of the styles of them all."""
    from ..plot.response import CLASS_STYLE, plot_response

    n = len(panels)
    fig = deferred_figure((4.8 * n, 4.0))
    axes = fig.subplots(1, n, squeeze=False)[0]
    for ax, (label, title) in zip(axes, panels):
        plot_response(D.resp(label), M.MEASURE_OF[observable], ax=ax, title=title,
                      si_axis=False)  # (the paper's figures, as printed)
    one_legend(axes, _ORDER + tuple(s[2] for s in CLASS_STYLE.values()))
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
    legend_clear(axes[0], fontsize=6, ncols=2)  # the same curves in every panel: once
    fig.suptitle(suptitle, fontsize=10)
    return fig


def bifurcation_figure(sw, observable, title, marks=(), marks_label="the orbits shown"):
    """Poincare samples of one observable against Omega_h (:func:`plot_bifurcation`).

    ``title`` is the figure's (suptitle): the reproduction leads it with the paper's
    caption, which an axes title beside it would repeat. ``marks``: the Omega_h of the
    orbits shown in the entry's other figures, dotted, and said so in the legend
    (``marks_label``).
    """
    from ..plot.response import plot_bifurcation
    from ..study import BifurcationDiagram

    fig = deferred_figure((7.5, 4.2))
    ax = fig.add_subplot()
    label = None
    if len(marks):
        vals = ", ".join(f"{m:g}" for m in marks)
        label = rf"$\Omega_h$ = {vals}: {marks_label}"
    plot_bifurcation(BifurcationDiagram(sw, observable), ax=ax, title="", marks=marks,
                     marks_label=label, si_axis=False)  # fmt: skip
    fig.suptitle(title, fontsize=10)
    return fig
