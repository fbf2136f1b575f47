"""Frequency-response plots (style of Figs 19-28), bifurcation diagrams and regime maps.

Consumes only study results (:class:`geardyn.study.Sweep`, :class:`BifurcationDiagram`,
:class:`RegimeMap`). Markers follow the paper's figures: square = harmonic (i), triangle =
period-one non-harmonic (ii), open circle = period-n subharmonic (iii), filled circle =
quasi-periodic (iv) or chaotic (v); a cross = undetermined. The up sweep is blue, the down
sweep red (drawn smaller on top, so coexisting solutions show both), and the response of the
corresponding linear model (eqs. 9-10) is dashed.
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from .._validate import ParameterError
from ._style import axis_label, legend_clear, si_frequency_axis

__all__ = ["plot_response", "plot_bifurcation", "plot_regime_map", "CLASS_STYLE"]

#: class -> (marker, filled, legend label)
CLASS_STYLE = {
    "harmonic": ("s", False, "harmonic"),
    "period-one-nonharmonic": ("^", False, "period-one non-harmonic"),
    "subharmonic": ("o", False, "period-n subharmonic"),
    "quasi-periodic": ("o", True, "quasi-periodic or chaotic"),
    "chaotic": ("o", True, "quasi-periodic or chaotic"),
    "undetermined": ("x", True, "undetermined"),
}
#: markers of one artist above which :func:`plot_bifurcation` rasterizes it in vector output
RASTER_POINTS = 5000
_DIR_COLOR = {"up": "C0", "down": "C3"}
_DIR_SIZE = {"up": 36, "down": 16}
_MAP_COLORS = {"harmonic": "#4c72b0", "period-one-nonharmonic": "#55a868",
               "subharmonic": "#dd8452", "quasi-periodic": "#8172b3", "chaotic": "#c44e52",
               "undetermined": "#bbbbbb", "failed": "#000000"}  # fmt: skip


def _axes(ax, size=(6.4, 4.2)):
    if ax is not None:
        return ax.figure, ax
    fig = Figure(figsize=size)
    return fig, fig.add_subplot(1, 1, 1)


def _linear(sweep, measure):
    """The linear model's amplitude of the measure's coordinate (omega sweeps only)."""
    from ..linear import linear_response

    coord = {"p_a": "p", "y_g1a": "y_g1", "y_g2a": "y_g2", "dte_a": "dte"}.get(measure)
    s = sweep.system
    if coord is None or sweep.parameter != "omega" or coord in s.clamp:
        return None
    exc = ("both" if s.has_internal and s.has_external
           else "external" if s.has_external else "internal")  # fmt: skip
    w = np.linspace(sweep.values[0], sweep.values[-1], max(400, 4 * sweep.values.size))
    return w, linear_response(s, w, excitation=exc).of(coord)


def plot_response(sweep, measure: str = "p_a", *, ax=None, linear: bool = True,
                  title: str | None = None, si_axis: bool = True) -> Figure:  # fmt: skip
    """Frequency-response curve of a sweep: one marker per class, up/down distinguishable.

    Parameters
    ----------
    sweep : Sweep
    measure : str
        A key of :data:`geardyn.analysis.MEASURE_NAMES` (``"p_a"``, ``"y_g1a"``, ...).
    linear : bool
        Overlay the corresponding linear response, dashed (omega sweeps of p_a, y_g1a,
        y_g2a, dte_a).
    si_axis : bool
        For a system with a physical scale, a secondary x axis on top: rpm (Hz without a
        tooth count) over Omega_h, or Omega_h over rpm / Hz
        (:func:`geardyn.plot._style.si_frequency_axis`).

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = _axes(ax)
    kinds_seen = set()
    for d in sweep.directions:
        y = sweep.measure(measure, d)
        kinds, ok = sweep.kinds(d), sweep.ok[sweep._d(d)]
        ax.plot(sweep.values[ok], y[ok], "-", lw=0.6, color=_DIR_COLOR[d], alpha=0.5)
        for kind, (marker, filled, _) in CLASS_STYLE.items():
            sel = ok & (kinds == kind)
            if not sel.any():
                continue
            kinds_seen.add(kind)
            c = _DIR_COLOR[d]
            face = c if filled else "none"
            # an unfilled marker ("x") takes its colour from the face: passing edgecolors
            # too makes matplotlib warn (an error under pytest's filterwarnings)
            edge = None if marker == "x" else c
            ax.scatter(sweep.values[sel], y[sel], s=_DIR_SIZE[d], marker=marker,
                       facecolors=face, edgecolors=edge, linewidths=1.0, zorder=3)  # fmt: skip
    lin = _linear(sweep, measure) if linear else None
    handles = []
    if lin is not None:
        ax.plot(*lin, "k--", lw=1.0, zorder=1)
        handles.append(Line2D([], [], color="k", ls="--", label="linear model"))
    for d in sweep.directions:
        handles.append(Line2D([], [], color=_DIR_COLOR[d], lw=1.5, label=f"{d} sweep"))
    labels_done = set()
    for kind in CLASS_STYLE:
        marker, filled, label = CLASS_STYLE[kind]
        if kind in kinds_seen and label not in labels_done:
            labels_done.add(label)
            handles.append(
                Line2D(
                    [],
                    [],
                    ls="",
                    marker=marker,
                    color="0.3",
                    markerfacecolor="0.3" if filled else "none",
                    label=label,
                )
            )
    ax.set_xlabel(axis_label(sweep.parameter))
    if si_axis:
        si_frequency_axis(ax, sweep.systems or [sweep.system], sweep.parameter)
    ax.set_ylabel(axis_label(measure))
    ax.set_title(title or f"{sweep.system.name or 'system'}: {axis_label(measure)}",
                 fontsize=9)  # fmt: skip
    ax.set_ylim(bottom=0)
    legend_clear(ax, handles)
    return fig


def plot_bifurcation(diagram, *, ax=None, title: str | None = None, marks=(),
                     marks_label: str | None = None, si_axis: bool = True) -> Figure:  # fmt: skip
    """Bifurcation diagram: Poincare points of the observable against the parameter.

    Up sweep blue, down sweep red (smaller, on top). A direction with more than
    :data:`RASTER_POINTS` points is rasterized in vector output (SVG, PDF: one image
    instead of an element per point, a quarter of the SVG time of Fig. 17); raster output
    (PNG) is the same either way.

    Parameters
    ----------
    diagram : BifurcationDiagram
    ax : matplotlib Axes, optional
    title : str, optional
        The axes title (default: the system's name); ``""`` for none.
    marks : sequence of float
        Parameter values marked by dotted vertical lines (e.g. where orbits are shown),
        explained in the legend by ``marks_label``.
    marks_label : str, optional
        Legend entry of the dotted lines (default: the values).
    si_axis : bool
        A secondary rpm / Hz axis, as :func:`plot_response`.
    """
    fig, ax = _axes(ax)
    for d in diagram.sweep.directions:
        x, y = diagram.points(d)
        ax.plot(x, y, ".", ms=2.5 if d == "up" else 1.2, color=_DIR_COLOR[d],
                label=f"{d} sweep", rasterized=x.size > RASTER_POINTS)  # fmt: skip
    for k, v in enumerate(marks):
        vals = ", ".join(f"{m:g}" for m in marks)
        label = marks_label or f"{axis_label(diagram.parameter)} = {vals}"
        ax.axvline(v, color="C3", lw=0.6, ls=":", label=None if k else label)
    ax.set_xlabel(axis_label(diagram.parameter))
    if si_axis:
        sw = diagram.sweep
        si_frequency_axis(ax, sw.systems or [sw.system], diagram.parameter)
    ax.set_ylabel(f"{axis_label(diagram.observable)} (Poincaré section)")
    legend_clear(ax, markerscale=4)
    if title is None:
        title = f"{diagram.sweep.system.name or 'system'}: bifurcation diagram"
    ax.set_title(title, fontsize=9)
    return fig


def _edges(v):
    v = np.asarray(v, dtype=float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def plot_regime_map(rmap, layer: str = "class", *, ax=None, title: str | None = None,
                    si_axis: bool = True) -> Figure:  # fmt: skip
    """A regime map coloured by class (with a legend), Lyapunov exponent, or impact regime.

    Parameters
    ----------
    layer : str
        ``"class"`` (categorical, legend), ``"lyapunov"`` (diverging colour scale), or
        ``"regime_p"``, ``"regime_y_g1"``, ``"regime_y_g2"`` (impact regime of the mesh or a
        bearing, categorical).
    si_axis : bool
        For a system with a physical scale, a secondary axis beside the frequency axis
        (``omega``, ``rpm`` or ``hz``, either x or y): rpm (Hz without a tooth count) over
        Omega_h, or Omega_h over rpm / Hz. Not drawn when the other axis is an SI input
        that changes the scale's natural frequency from cell to cell (``k_h``, a mass, ...).
    """
    from ..analysis import REGIMES

    (xn, xv), (yn, yv) = rmap.x, rmap.y
    fig, ax = _axes(ax, (6.8, 4.6))
    # the twin axes first: the colour bar or the legend go right of a right-hand one
    twins = [(axis, si_frequency_axis(ax, [rmap.system], name, axis=axis))
             for name, axis in (_map_si_axes(rmap) if si_axis else [])]  # fmt: skip
    right = 0.16 if any(axis == "y" and sec is not None for axis, sec in twins) else 0.0
    X, Y = _edges(xv), _edges(yv)
    if layer == "lyapunov":
        lam = np.where(rmap.ok, rmap.lyapunov, np.nan)
        vmax = np.nanmax(np.abs(lam)) if np.isfinite(lam).any() else 1.0
        m = ax.pcolormesh(X, Y, lam, cmap="RdBu_r", vmin=-vmax, vmax=vmax)
        fig.colorbar(m, ax=ax, label="largest Lyapunov exponent per period",
                     pad=0.05 + 0.6 * right)  # fmt: skip
    elif layer == "class" or layer.startswith("regime_"):
        if layer == "class":
            names = list(_MAP_COLORS)
            labels = np.where(rmap.ok, rmap.kinds, "failed")
            colors = list(_MAP_COLORS.values())
        elif layer[7:] in ("p", "y_g1", "y_g2"):
            names = list(REGIMES) + ["n/a"]
            labels = rmap.regime(layer[7:])
            colors = ["#4c72b0", "#dd8452", "#c44e52", "#55a868", "#dddddd"]
        else:
            raise ParameterError(f"`layer` must be 'class', 'lyapunov', 'regime_p', "
                                 f"'regime_y_g1' or 'regime_y_g2' (got {layer!r}).")  # fmt: skip
        code = np.vectorize(names.index)(labels)
        cmap = ListedColormap(colors)
        ax.pcolormesh(X, Y, code, cmap=cmap, norm=BoundaryNorm(np.arange(len(names) + 1) - 0.5,
                                                               len(names)))  # fmt: skip
        present = sorted(set(code.ravel().tolist()))
        ax.legend(handles=[Patch(color=colors[i], label=names[i]) for i in present],
                  fontsize=7, loc="upper left", bbox_to_anchor=(1.01 + right, 1.0))  # fmt: skip
    else:
        raise ParameterError(f"`layer` must be 'class', 'lyapunov', 'regime_p', "
                             f"'regime_y_g1' or 'regime_y_g2' (got {layer!r}).")  # fmt: skip
    ax.set_xlabel(axis_label(xn))
    ax.set_ylabel(axis_label(yn))
    ax.set_title(title or f"{rmap.system.name or 'system'}: {layer}", fontsize=9)
    fig.tight_layout()
    return fig


_FREQUENCY_AXES = ("omega", "rpm", "hz")
#: SI inputs that leave the natural frequency omega_n of the scale unchanged: the other axis of
#: a map may be one of these and the frequency axis still has one rpm per Omega_h
_SCALE_KEEPING = ("T_mean", "T_alt", "F_b1", "F_b2", "backlash", "clearance1", "clearance2",
                  "e_amp", "c_h", "c_b1", "c_b2")  # fmt: skip


def _map_si_axes(rmap) -> list:
    """[(parameter, "x" or "y")]: the frequency axes of a regime map that may get an rpm / Hz
    (or Omega_h) twin: not when the other axis changes the scale's omega_n (whether the
    system has a scale at all is si_frequency_axis's test)."""
    from ..model.si import SI_UNITS

    (xn, _), (yn, _) = rmap.x, rmap.y
    out = []
    for name, other, axis in ((xn, yn, "x"), (yn, xn, "y")):
        if name not in _FREQUENCY_AXES or other in _FREQUENCY_AXES:
            continue
        if other in SI_UNITS and other not in _SCALE_KEEPING:
            continue  # the scale's omega_n differs from cell to cell
        out.append((name, axis))
    return out
