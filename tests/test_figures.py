"""Figures a reviewer would accept: legends clear of the data, one label style (math text
that renders), the paper's caption words in the titles, panel labels that follow what is
computed."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

import geardyn
from geardyn.analysis import MEASURE_NAMES
from geardyn.paper.captions import CAPTIONS, caption_title, wrap
from geardyn.plot._style import _renderer, axis_label, clear_legends, legend_clear
from geardyn.plot.response import plot_bifurcation, plot_response


def _inside_legend(ax) -> int:
    """Data vertices (lines, markers) of ``ax`` drawn inside its legend's box."""
    r = _renderer(ax.figure)
    bb = ax.get_legend().get_window_extent(r)
    pts = [np.column_stack([np.asarray(v, float) for v in ln.get_data()])
           for ln in ax.get_lines() if len(ln.get_xdata())]  # fmt: skip
    pts += [np.asarray(c.get_offsets(), float) for c in ax.collections
            if len(c.get_offsets())]  # fmt: skip
    n = 0
    for p in pts:
        d = ax.transData.transform(p[np.isfinite(p).all(axis=1)])
        n += int(np.sum((d[:, 0] >= bb.x0) & (d[:, 0] <= bb.x1) & (d[:, 1] >= bb.y0)
                        & (d[:, 1] <= bb.y1)))  # fmt: skip
    return n


def _legend_fits(ax) -> bool:
    r = _renderer(ax.figure)
    return ax.get_legend().get_window_extent(r).width <= ax.get_window_extent(r).width


@pytest.fixture(scope="module")
def sweep():
    # Fig. 19(c)'s system: jumps and several classes, so the legend has many entries
    s = geardyn.preset("fig19c")
    return geardyn.sweep(s, np.linspace(0.6, 1.9, 14), direction="both",
                         transient=150, periods=32, progress=False)  # fmt: skip


def test_response_legend_never_covers_data(sweep):
    fig = Figure(figsize=(4.8, 4.0), layout="constrained")
    ax = fig.add_subplot()
    plot_response(sweep, "y_g1a", ax=ax)
    assert len(ax.get_legend().get_texts()) >= 5
    assert _inside_legend(ax) == 0 and _legend_fits(ax)
    # the layout changes (the paper's fixed margins): measured again, still clear
    fig.set_layout_engine(None)
    fig.subplots_adjust(left=0.2, right=0.98, bottom=0.15, top=0.7)
    clear_legends(fig)
    assert _inside_legend(ax) == 0 and _legend_fits(ax)


def test_bifurcation_legend_never_covers_data(sweep):
    fig = Figure(figsize=(5, 3.5), layout="constrained")
    ax = fig.add_subplot()
    plot_bifurcation(geardyn.BifurcationDiagram(sweep, "p"), ax=ax)
    assert _inside_legend(ax) == 0


@pytest.mark.parametrize("scale", ["linear", "log"])
def test_legend_clear_makes_room_above_data_that_fill_the_axes(scale):
    fig = Figure(figsize=(4, 3))
    ax = fig.add_subplot()
    x = np.linspace(0, 1, 400)
    y = 1.0 + 9.0 * x if scale == "linear" else 10.0 ** (3 * x)  # the top right is full
    for k in range(4):
        ax.plot(x, y * (1 - 0.1 * k), label=f"curve {k}")
    ax.set_yscale(scale)
    top_before = ax.get_ylim()[1]
    legend_clear(ax)
    assert ax.get_ylim()[1] > top_before
    assert _inside_legend(ax) == 0


def test_a_legend_too_tall_for_its_axes_goes_beside_it():
    fig = Figure(figsize=(3, 1.6))
    ax = fig.add_subplot()
    for k in range(12):
        ax.plot([0, 1], [k, k + 1], label=f"curve {k}")
    leg = legend_clear(ax, ncols=1)
    r = _renderer(fig)
    assert leg.get_window_extent(r).x0 >= ax.get_window_extent(r).x1


def test_every_measure_label_is_math_text_that_renders():
    fig = Figure(figsize=(3, 2))
    ax = fig.add_subplot()
    names = list(MEASURE_NAMES) + ["p", "y_g1", "y_g2", "p_dot", "y_g2_dot", "omega", "Fm",
                                   "k_hat"]  # fmt: skip
    for name in names:
        lab = axis_label(name)
        assert "$" in lab, name  # one style: every quantity in math text
        ax.set_ylabel(lab)
        fig.canvas = None  # a fresh canvas per label: a mathtext error raises at draw
        _renderer(fig)
        fig.draw_without_rendering()
    assert axis_label("nothing_known") == "nothing_known"


def test_captions_lead_every_paper_figure_title():
    assert caption_title("fig19", "Fig. 19") == f"Fig. 19. {CAPTIONS[19]}"
    t = caption_title("fig30a", "Fig. 30(a)")
    assert t.startswith("Fig. 30(a). Effect of (a) alternating load")
    t = caption_title("fig15-kick", "fig12, $\\Omega_h$ = 0.85\ngeardyn: (iv) quasi-periodic")
    # geardyn measured another class than the caption states: the caption is the paper's
    assert t.splitlines()[0] == "Fig. 15. paper: a chaotic response"
    assert "geardyn: (iv) quasi-periodic" in t  # what was computed stays beside the claim
    assert caption_title("warm-up", "x") is None and caption_title("fig99", "x") is None
    assert set(CAPTIONS) == set(range(3, 34)) - {1, 2}


def test_wrap_never_breaks_a_math_span():
    title = r"Fig. 19. $y_{g1a}$ versus $\Omega_h$: backlash, linear bearings, $\hat{k}$ = 1"
    lines = wrap(title, 2.5, 10).splitlines()
    assert len(lines) > 1 and all(line.count("$") % 2 == 0 for line in lines)
    assert " ".join(lines) == title


def test_fig16_panel_e_shows_the_motion_of_the_fig15_figure():
    """Fig. 16(e) is the spectrum of Fig. 15's motion: the same start (the asymmetric kick),
    not the start from rest, whose symmetric subspace holds the period-two orbit of (b)."""
    from geardyn.paper import sections56 as S
    from geardyn.paper._base import RunConfig

    specs = S._fig16_specs(RunConfig(quick=True))
    assert tuple(specs["fig15"].y0) == S._ASYM
    assert specs["fig12"].y0 is None or not any(specs["fig12"].y0)
    assert S._twins_specs(RunConfig(quick=True))["kick"].y0 == specs["fig15"].y0


def test_basin_figures_keep_their_legends_off_the_basins_and_bars():
    s = geardyn.preset("fig4")
    b = geardyn.basins(s, 1.15, x=("p", -6, 6, 12), y=("p_dot", -6, 6, 12), progress=False)
    fig = b.plot()
    ax = fig.axes[0]
    r = _renderer(fig)
    fig.get_layout_engine().execute(fig)
    assert ax.get_legend().get_window_extent(r).y1 < ax.get_window_extent(r).y0  # below
    scan = geardyn.attractors(s, omega=np.linspace(1.1, 1.2, 3), samples=8, progress=False)
    fig = scan.plot()
    for ax in fig.axes:  # amplitudes above, stacked fractions with their counts below
        assert _inside_legend(ax) == 0
        leg = ax.get_legend().get_window_extent(r := _renderer(fig))
        for t in ax.texts:
            assert not leg.overlaps(t.get_window_extent(r))
        for p in ax.patches:
            assert not leg.overlaps(p.get_window_extent(r))


def test_titles_state_the_paper_class_as_the_papers_where_geardyn_measures_another():
    ok = caption_title("fig12-rest", "$\\Omega_h$ = 0.85\ngeardyn: (iii) subharmonic, period 2")
    assert ok.splitlines()[0] == f"Fig. 12. {CAPTIONS[12]}"  # the same class: as it is
    for name, found in (("fig12-rest", "(iii) subharmonic, period 4"),
                        ("fig13-rest", "(v) chaotic"), ("fig11-rest", "(i) harmonic"),
                        ("fig14-rest", "(?) undetermined")):  # fmt: skip
        t = caption_title(name, f"$\\Omega_h$ = 1\ngeardyn: {found}; Poincare points 8/8")
        head = t.splitlines()[0]
        number = int(name[3:5])
        assert head == f"Fig. {number}. paper: {CAPTIONS[number][0].lower()}{CAPTIONS[number][1:]}"
        assert f"geardyn: {found}" in t
    # a caption that states no class, or a figure that says nothing measured: as it is
    assert caption_title("fig17-1.4", "geardyn: (iv) quasi-periodic").startswith(
        f"Fig. 17. {CAPTIONS[17]}")
    assert caption_title("fig15-kick", "$\\Omega_h$ = 0.85") == \
        f"Fig. 15. {CAPTIONS[15]}\n$\\Omega_h$ = 0.85"


def _titles(fig):
    """Every title of a figure as the reproduction saves it: suptitle and axes titles."""
    sup = [fig._suptitle.get_text()] if fig._suptitle is not None else []
    return sup + [ax.get_title() for ax in fig.axes if ax.get_title()]


def test_fig3_title_is_said_once():
    from geardyn.paper.pipeline import _finish_figure
    from geardyn.plot.bearing import plot_bearing_curves

    fig = plot_bearing_curves(n_points=51)
    _finish_figure(fig, "fig3")
    text = "\n".join(_titles(fig)).lower()
    assert text.count("bearing deflection functions") == 1, _titles(fig)
    assert text.count("fig. 3") == 1


def test_fig17_bifurcation_title_once_and_its_dotted_lines_explained(sweep):
    from geardyn.paper.figures import bifurcation_figure
    from geardyn.paper.pipeline import _finish_figure

    fig = bifurcation_figure(sweep, "p", "Fig. 17: Poincare samples of p, warm-started down "
                             "sweep", marks=(1.0, 1.5))  # fmt: skip
    _finish_figure(fig, "fig17-bifurcation")
    text = "\n".join(_titles(fig))
    assert text.count("Fig. 17") == 1 and "Period-doubling route to chaos" in text, text
    assert "Poincare samples of p" in text
    ax = fig.axes[0]
    dotted = [ln for ln in ax.get_lines() if ln.get_linestyle() == ":"]
    assert len(dotted) == 2
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    explained = [t for t in legend if "1, 1.5" in t and "orbits shown" in t]
    assert len(explained) == 1, legend  # one entry for the dotted lines, saying what they are
    assert _inside_legend(ax) == 0


class _Resp:
    """Stands in for a reproduction's data: every label is the same sweep."""

    def __init__(self, sw):
        self.sw = sw

    def resp(self, label):
        return self.sw


def test_multi_panel_figures_have_one_legend(sweep):
    from geardyn.paper.figures import overlay_figure, response_figure

    fig = response_figure(_Resp(sweep), [("a", "(a)"), ("b", "(b)"), ("c", "(c)")], "y_g1",
                          "Fig. 19")  # fmt: skip
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert len(legends) == 1 and fig.axes[0].get_legend() is legends[0]
    labels = [t.get_text() for t in legends[0].get_texts()]
    assert labels[:3] == ["linear model", "up sweep", "down sweep"] and len(labels) >= 5
    assert len(labels) == len(set(labels))
    assert _inside_legend(fig.axes[0]) == 0
    # the panels without a legend keep their data's own top (the same data here: only the
    # first made room for a legend)
    assert fig.axes[1].get_ylim() == fig.axes[2].get_ylim()
    assert fig.axes[1].get_ylim()[1] < fig.axes[0].get_ylim()[1]
    fig = overlay_figure(_Resp(sweep), [("a", "one", "k-"), ("b", "two", "r-")], ("p", "y_g1"),
                         "Fig. 5")  # fmt: skip
    assert sum(ax.get_legend() is not None for ax in fig.axes) == 1
