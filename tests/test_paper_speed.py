"""What makes ``geardyn paper`` cheaper must not change what it draws or reports.

A figure made by :func:`geardyn.paper.figures.deferred_figure` (no layout engine until the
reproduction finishes it) is saved pixel for pixel as the same figure made with constrained
layout from the start; the build timings split the CPU of jobs and figures. No timed
assertions: the speed itself is measured by ``benchmarks/bench_paper.py``.
"""

from __future__ import annotations

import io

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.layout_engine import ConstrainedLayoutEngine
from PIL import Image

from geardyn.paper import reproduce
from geardyn.paper.figures import deferred_figure
from geardyn.paper.pipeline import _finish_figure
from geardyn.plot._style import legend_clear


def _draw(fig, n):
    axes = fig.subplots(1, n, squeeze=False)[0]
    x = np.linspace(0.0, 3.0, 200)
    for k, ax in enumerate(axes):
        ax.plot(x, np.sin(x * (k + 1)) + 1.0, label="up sweep")
        ax.plot(x, np.cos(x) + 1.0, "--", label="linear model")
        ax.set(xlabel=r"$\Omega_h$", ylabel=r"$p_a$", title=f"({chr(97 + k)}) panel")
        legend_clear(ax)
    fig.suptitle(f"Fig. {n}: a test figure", fontsize=10)
    return fig


def _png(fig) -> np.ndarray:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=60)
    return np.asarray(Image.open(io.BytesIO(buf.getvalue())))


@pytest.mark.parametrize("n", [1, 3])
def test_deferred_layout_saves_the_same_figure(n):
    """One panel keeps constrained layout (set at the end), three get the fixed margins;
    either way the image equals that of the figure laid out from the start."""
    ref = _draw(Figure(figsize=(4.8 * n, 4.0), layout="constrained"), n)
    new = _draw(deferred_figure((4.8 * n, 4.0)), n)
    assert new.get_layout_engine() is None  # no layout pass while the legends are made
    _finish_figure(ref, f"fig{n}")
    _finish_figure(new, f"fig{n}")
    engine = new.get_layout_engine()
    assert isinstance(engine, ConstrainedLayoutEngine) if n == 1 else engine is None
    a, b = _png(ref), _png(new)
    assert a.shape == b.shape and np.array_equal(a, b)


def test_timings_split_the_build_cpu(tmp_path):
    rep = reproduce(tmp_path / "out", only="table1,fig3", quick=True, workers=1,
                    progress=False, report=False)  # fmt: skip
    t = rep.timings
    assert set(t["build_cpu_by_item_s"]) == {"table1", "fig3"}
    assert t["build_cpu_s"] == pytest.approx(sum(t["build_cpu_by_item_s"].values()), abs=0.01)
    assert t["build_cpu_by_item_s"]["fig3"] > 0 and t["build_processes_cpu_s"] >= 0
