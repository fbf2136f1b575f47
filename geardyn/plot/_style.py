"""One label style and legends that never cover data, for every geardyn figure.

Labels are matplotlib math text throughout: coordinates ``$y_{g1}$``, measures ``$y_{g1a}$``,
frequencies ``$\\Omega_h$`` (:func:`axis_label`). Legends sit in a strip at the top of their
axes that the data are kept out of (:func:`legend_clear`): the y-range is extended just enough
that the highest data point stays below the legend, measured with the figure's own renderer
at its final layout, so a legend is never drawn over a curve or a marker.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["axis_label", "legend_clear", "clear_legends", "si_frequency_axis"]

_BASE = {
    "omega": r"$\Omega_h$", "rpm": "speed of gear 1 (rpm)", "hz": "mesh frequency (Hz)",
    "omega_T": r"$\Omega_T$", "Fm": r"$F_m$", "Fah": r"$F_{ah}$",
    "FaT": r"$F_{aT}$", "k_hat": r"$\hat k$", "bh": r"$b_h$", "p": r"$p$",
    "y_g1": r"$y_{g1}$", "y_g2": r"$y_{g2}$", "dte": r"DTE ($p + e$)",
    "p_a": r"$p_a$", "y_g1a": r"$y_{g1a}$", "y_g2a": r"$y_{g2a}$", "dte_a": r"DTE$_a$",
    "mesh_force_peak": r"peak mesh force $f_{h,\max}$",
    "mesh_force_min": r"least mesh force $f_{h,\min}$",
    "dynamic_factor": r"dynamic factor $f_{h,\max} / F_m$",
    "p_a_um": r"$p_a$ (µm)", "y_g1a_um": r"$y_{g1a}$ (µm)", "y_g2a_um": r"$y_{g2a}$ (µm)",
    "dte_a_um": r"DTE$_a$ (µm)", "mesh_force_peak_N": r"peak mesh force $f_{h,\max}$ (N)",
}  # fmt: skip
_SUFFIX = {"_mean": r"\overline{%s}", "_rms": r"{%s}_{\mathrm{rms}}", "_h1": r"|{%s}_1|",
           "_h1_phase": r"\arg {%s}_1"}  # fmt: skip
_SYMBOL = {"p": "p", "y_g1": "y_{g1}", "y_g2": "y_{g2}", "dte": r"\mathrm{DTE}"}


def _per_omega(systems, unit: str) -> float | None:
    """rpm (or Hz) per unit of Omega_h, shared by every system; None if one has no scale
    (or no tooth count, for rpm) or they differ."""
    factors = set()
    for s in systems:
        sc = getattr(s, "scale", None)
        if sc is None or sc.omega_n is None or (unit == "rpm" and not sc.teeth):
            return None
        factors.add(sc.omega_n / (2.0 * math.pi) * (60.0 / sc.teeth if unit == "rpm" else 1.0))
    return factors.pop() if len(factors) == 1 else None


def si_frequency_axis(ax, systems, parameter: str, axis: str = "x"):
    """A secondary x axis on top of a frequency plot of systems with a physical scale: the
    speed of gear 1 in rpm (the mesh frequency in Hz when the tooth count is unknown) over
    an ``omega`` axis, Omega_h over an ``rpm`` / ``hz`` axis. None (no axis) when the
    systems have no scale, or do not share one omega_n (a sweep of ``k_h``). ``axis="y"``
    puts it on the right of a frequency y axis (a regime map with Omega_h vertical).

    Returns
    -------
    matplotlib.axes.Axes or None
    """
    if parameter == "omega":
        unit = "rpm" if _per_omega(systems, "rpm") is not None else "hz"
        k = _per_omega(systems, unit)
        label = axis_label(unit)
    elif parameter in ("rpm", "hz"):
        per = _per_omega(systems, parameter)
        k, label = (None, "") if per is None else (1.0 / per, axis_label("omega"))
    else:
        return None
    if k is None:
        return None
    # (plain linear maps, not the scale's checked conversions: matplotlib also transforms
    # negative and non-finite limits while it lays the axes out)
    funcs = (lambda w: w * k, lambda f: f / k)
    if axis == "y":
        sec = ax.secondary_yaxis("right", functions=funcs)
        sec.set_ylabel(label, fontsize=8)
    else:
        sec = ax.secondary_xaxis("top", functions=funcs)
        sec.set_xlabel(label, fontsize=8)
    sec.tick_params(labelsize=7)
    return sec


def axis_label(name: str) -> str:
    """Axis label of a coordinate, measure or study parameter, in math text.

    ``axis_label("y_g1a")`` is ``"$y_{g1a}$"``, ``axis_label("p_dot")`` is ``"$p'$"``;
    an unknown name is returned as it is.
    """
    if name in _BASE:
        return _BASE[name]
    if name.endswith("_dot") and name[:-4] in _SYMBOL:
        return f"${_SYMBOL[name[:-4]]}'$"
    for suffix in sorted(_SUFFIX, key=len, reverse=True):
        base = name[: -len(suffix)]
        if name.endswith(suffix) and base in _SYMBOL:
            return "$" + _SUFFIX[suffix] % _SYMBOL[base] + "$"
    return name


#: gap between the top of the data and the bottom of the legend, as a fraction of the axes
_PAD = 0.04
#: a legend taller than this share of its axes goes beside the axes instead
_MAX_SHARE = 0.45


def legend_clear(ax, handles=None, *, ncols: int | None = None, fontsize=7, **kw):
    """Draw the legend of ``ax`` in a strip at the top that the data are kept out of.

    Entries are laid out in up to three columns, fewer where the legend would be wider
    than its axes; the y-limit is raised (linear or log axes) so that the highest data
    point sits below the legend. :func:`clear_legends` repeats the measurement once a
    figure's layout is final (the paper's fixed layout).
    """
    if handles is None:
        handles, _ = ax.get_legend_handles_labels()
    if not handles:
        return None
    kw = dict(kw, fontsize=fontsize)
    top = ax.get_ylim()[1]  # the data's own upper limit, before any room is made
    return _make_room(ax, handles, ncols or min(len(handles), 3), kw, top)


def clear_legends(fig) -> None:
    """Re-measure every :func:`legend_clear` legend of ``fig`` at its current layout."""
    for ax in fig.get_axes():
        leg = ax.get_legend()
        if leg is not None and hasattr(leg, "_geardyn"):
            handles, ncols, kw, top = leg._geardyn
            _make_room(ax, handles, ncols, kw, top)


def _renderer(fig):
    try:
        return fig.canvas.get_renderer()
    except AttributeError:  # a bare Figure: give it an Agg canvas (what savefig uses)
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        return FigureCanvasAgg(fig).get_renderer()


def _data_top(ax, r) -> float:
    """Highest finite data value drawn in ``ax`` (lines, markers, bars, data-placed text),
    within the x-view."""
    x0, x1 = sorted(ax.get_xlim())
    top = -math.inf
    for line in ax.get_lines():
        x, y = (np.asarray(v, dtype=float) for v in line.get_data())
        if x.shape == y.shape and y.size:
            y = y[(x >= x0) & (x <= x1) & np.isfinite(y)]
            if y.size:
                top = max(top, float(y.max()))
    for patch in ax.patches:  # bars
        bb = patch.get_bbox()
        if bb.x1 >= x0 and bb.x0 <= x1 and np.isfinite(bb.y1):
            top = max(top, float(bb.y1))
    for text in ax.texts:  # annotations in data coordinates (counts above bars): their top
        if text.get_transform() == ax.transData and x0 <= text.get_position()[0] <= x1:
            y1 = ax.transData.inverted().transform((0.0, text.get_window_extent(r).y1))[1]
            if np.isfinite(y1):
                top = max(top, float(y1))
    for coll in ax.collections:
        off = np.asarray(coll.get_offsets(), dtype=float)
        if off.ndim == 2 and off.shape[0] and off.shape[1] == 2:
            sel = (off[:, 0] >= x0) & (off[:, 0] <= x1) & np.isfinite(off[:, 1])
            if sel.any():
                top = max(top, float(off[sel, 1].max()))
    return top


def _make_room(ax, handles, ncols, kw, top0):
    fig = ax.figure
    ax.set_ylim(top=top0)
    engine = fig.get_layout_engine()
    if engine is not None and hasattr(engine, "execute"):
        engine.execute(fig)  # final axes sizes (constrained layout), as savefig will have
    r = _renderer(fig)
    box = ax.get_window_extent(r)
    for n in range(ncols, 0, -1):  # the widest layout that fits the axes
        leg = ax.legend(handles=handles, loc="upper center", ncols=n, framealpha=0.9, **kw)
        if leg.get_window_extent(r).width <= 0.98 * box.width:
            break
    leg._geardyn = (handles, ncols, kw, top0)
    share = leg.get_window_extent(r).height / box.height if box.height > 0 else 1.0
    if share > _MAX_SHARE:  # too tall to sit above the data: beside the axes
        leg.set_loc("upper left")
        leg.set_bbox_to_anchor((1.01, 1.0), transform=ax.transAxes)
        return leg
    top = _data_top(ax, r)
    log = ax.get_yscale() == "log"
    y0, y1 = ax.get_ylim()
    if not math.isfinite(top) or log and (top <= 0 or y0 <= 0):
        return leg
    f = math.log10 if log else (lambda v: v)
    g0, g1, gt = f(y0), f(y1), f(top)
    keep = 1.0 - share - _PAD  # data must stay below this fraction of the axes height
    if g1 > g0 and (gt - g0) / (g1 - g0) > keep:
        new = g0 + (gt - g0) / keep
        ax.set_ylim(y0, 10.0**new if log else new)
    return leg
