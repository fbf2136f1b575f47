"""Basins of attraction and coexisting attractors (issue 16): geardyn.basins, geardyn.attractors.

Small grids only (the default tier); the physics checked: the Fig. 4 system at Omega 1.15
has the harmonic solution and a stable period-3 orbit; a linear system has one basin; the
mirror symmetry of the symmetric 3-DOF system maps basins onto each other; each attractor
is re-reached from its cells by the other solver; periodic attractors agree with an
independent shooting to 1e-8; the basin entropies match a hand count.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import geardyn
from geardyn.basins import basin_entropy


@pytest.fixture(scope="module")
def fig4():
    return geardyn.basins(geardyn.preset("fig4"), 1.15, x=("p", -6, 6, 12),
                          y=("p_dot", -6, 6, 12), progress=False)  # fmt: skip


def _cyclic_distance(points, x):
    return float(np.min(np.max(np.abs(points - x), axis=1)))


def test_fig4_finds_harmonic_and_period_three(fig4):
    kinds = sorted((a.kind, a.period) for a in fig4.attractors)
    assert kinds == [("harmonic", 1), ("subharmonic", 3)]
    assert fig4.labels.shape == (12, 12) and set(np.unique(fig4.labels)) == {0, 1}
    assert math.isclose(sum(a.fraction for a in fig4.attractors), 1.0)
    for a in fig4.attractors:
        assert a.stable and np.max(np.abs(a.multipliers)) < 1
        assert a.lyapunov == pytest.approx(math.log(np.max(np.abs(a.multipliers))) / a.period)
        # the attractor's own period: its orbit returns after n periods, not before
        assert a.orbit.period == a.period and len(a.points) == a.period
    # the early stop: a cell costs far less than a fixed 2000-period run
    assert fig4.periods.mean() < 400


def test_other_solver_lands_on_the_same_attractor(fig4):
    landed = fig4.verify(method="rk", cells=2)
    assert landed == {a.index: [a.index] * 2 for a in fig4.attractors}


def test_periodic_attractors_agree_with_shoot(fig4):
    sys_ = fig4.system
    for a in fig4.attractors:
        iy, ix = np.argwhere(fig4.labels == a.index)[0]
        tr = geardyn.simulate(sys_, fig4.omega, periods=1, transient=1500,
                              y0=fig4.start(ix, iy))  # fmt: skip
        orbit = geardyn.shoot(sys_, fig4.omega, period=a.period, y0=tr.final_state, tol=1e-12)
        assert orbit.ok
        assert _cyclic_distance(a.points, orbit.y0) < 1e-8


def test_linear_system_has_one_basin():
    lin = geardyn.preset("fig4", bb2=0.0)
    b = geardyn.basins(lin, 1.15, x=("p", -6, 6, 6), y=("y_g2", -4, 4, 6), progress=False)
    assert len(b.attractors) == 1 and np.all(b.labels == 0)
    a = b.attractors[0]
    assert a.kind == "harmonic" and a.period == 1 and a.fraction == 1.0
    # the one attractor is the forced response that every start decays to (a long run)
    tr = geardyn.simulate(lin, 1.15, periods=1, transient=3000)
    assert _cyclic_distance(a.points, tr.final_state) < 1e-8


def _mirror(x):
    """S: (y_g1, y_g2, p) -> (-y_g2, -y_g1, p), rates alike."""
    y1, y2, p, v1, v2, vp = np.moveaxis(np.atleast_2d(x), -1, 0)
    return np.stack([-y2, -y1, p, -v2, -v1, vp], axis=-1)


def _fates(b, ix, iy, deltas):
    """Attractors reached from the start of cell (iy, ix) shifted by +-delta in y_g1 or y_g2
    (the grid's solver and run length, no early stop)."""
    out = set()
    for d in (0.0, *deltas, *(-v for v in deltas)):
        for c in (0, 1):
            y0 = b.start(ix, iy).copy()
            y0[c] += d
            tr = geardyn.simulate(b.system, b.omega, periods=64, y0=y0, save=None,
                                  transient=b.settings["max_periods"], tangent=False)  # fmt: skip
            out.add(b.attractor_of(tr.poincare))
    return out


def test_mirror_symmetry_maps_basins_onto_each_other():
    # the grid values are exact binary fractions, so cell (i, j) mirrors exactly to
    # (n-1-j, n-1-i); Figs 12/15's system at 0.85: mirror pairs of quasi-periodic
    # attractors around a symmetric (transversally unstable) period-2 orbit
    b = geardyn.basins(geardyn.preset("fig12"), 0.85, x=("y_g1", -1.5, 1.5, 13),
                       y=("y_g2", -1.5, 1.5, 13), progress=False)  # fmt: skip
    assert np.array_equal(b.x, -b.x[::-1])
    mirror = {}
    for a in b.attractors:
        pts = _mirror(a.points)
        w = np.concatenate([pts] * (16 // len(pts) + 2)) if a.periodic else pts
        mirror[a.index] = b.attractor_of(w)
    assert all(v >= 0 for v in mirror.values()), mirror
    assert all(mirror[mirror[k]] == k for k in mirror)
    n = len(b.x)
    odd = [(iy, ix) for iy in range(n) for ix in range(n)
           if b.labels[iy, ix] != mirror[b.labels[n - 1 - ix, n - 1 - iy]]]  # fmt: skip
    # the basins of the two tori interleave finely; a start on their boundary is decided by
    # round-off (the mirror image of a start is not integrated bit for bit as its mirror),
    # so a cell may differ from its mirror only when starts within 1e-9 of it end on
    # different attractors (the other cells keep their attractor under such perturbations)
    assert len(odd) <= 4, odd
    for iy, ix in odd:
        assert len(_fates(b, ix, iy, (1e-13, 1e-11, 1e-9))) > 1, (iy, ix)
    assert _fates(b, 2, 2, (1e-13, 1e-11, 1e-9)) == {b.labels[2, 2]}  # (an interior cell)
    kinds = {a.kind for a in b.attractors}
    assert "quasi-periodic" in kinds
    # the symmetric orbit: on the invariant subspace, unstable across it
    sym = [a for a in b.attractors if a.periodic and mirror[a.index] == a.index]
    for a in sym:
        assert a.stable is False
    # the quasi-periodic attractors and the symmetric orbit, re-reached by the RK solver
    assert b.verify(method="rk", cells=1) == {a.index: [a.index] for a in b.attractors}


def test_basin_entropy_hand_count():
    lab = np.array([[0, 0, 1, 1],
                    [0, 0, 1, 1],
                    [0, 1, 0, 1],
                    [0, 1, 1, 1]])  # fmt: skip
    sb, sbb = basin_entropy(lab, 2)
    s3 = -(0.25 * math.log(0.25) + 0.75 * math.log(0.75))
    assert sb == pytest.approx((math.log(2) + s3) / 4, rel=1e-15)
    assert sbb == pytest.approx((math.log(2) + s3) / 2, rel=1e-15)
    assert basin_entropy(np.zeros((6, 6), int), 3) == (0.0, 0.0)
    with pytest.raises(geardyn.ParameterError, match="`box`"):
        basin_entropy(lab, 5)


def test_to_xarray_attributes(fig4):
    ds = fig4.to_xarray()
    assert ds["label"].dims == ("p_dot", "p")
    assert list(ds["label"].attrs["flag_values"]) == [-1, 0, 1]
    assert ds["label"].attrs["flag_meanings"].split()[0] == "escape_or_failed"
    for name in ("label", "periods", "fraction", "lyapunov", "points", "p", "p_dot"):
        assert ds[name].attrs["units"] == "1" and ds[name].attrs["long_name"]
    assert ds.attrs["study_kind"] == "basins" and ds.attrs["omega"] == 1.15
    assert ds.attrs["param_bb2"] == 1.0 and ds.attrs["geardyn_version"] == geardyn.__version__
    assert ds.attrs["setting_tol"] == 1e-3 and ds.attrs["basin_entropy"] >= 0
    assert sorted(ds["period"].values.tolist()) == [1, 3]


def test_plot(fig4):
    fig = fig4.plot()
    texts = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("harmonic" in t and "%" in t for t in texts)


def test_attractor_scan_counts_coexistence():
    scan = geardyn.attractors(geardyn.preset("fig4"), omega=[0.8, 1.15], samples=16,
                              progress=False)  # fmt: skip
    assert scan.count.tolist() == [1, 2]
    at115 = {(a.kind, a.period) for a in scan.attractors[1]}
    assert at115 == {("harmonic", 1), ("subharmonic", 3)}
    assert all(math.isclose(sum(a.fraction for a in atts), 1.0) for atts in scan.attractors)
    ds = scan.to_xarray()
    assert ds["count"].values.tolist() == [1, 2] and ds.attrs["study_kind"] == "attractors"
    assert scan.plot() is not None


@pytest.mark.parametrize("kw, match", [
    (dict(x=("q", 0, 1, 4)), "`x` coordinate must be one of y_g2, p"),
    (dict(x=("p", 1, 0, 4)), "`x` low must be < high"),
    (dict(x=("p", 0, 1, 1)), "`x cells`"),
    (dict(x=("p", 0, 1)), r"`x` must be \(coordinate, low, high, cells\)"),
    (dict(y=("p", 0, 1, 4)), "different coordinates"),
    (dict(fixed={"p": 1.0}), "an axis of the grid"),
    (dict(fixed={"y_g1": 1.0}), "`fixed` coordinate must be one of"),
    (dict(max_periods=10), "`max_periods`"),
    (dict(tol=0.5), r"`tol` must be in \(0, 0.1\]"),
    (dict(method="euler"), "`method` must be one of"),
])  # fmt: skip
def test_errors_name_the_field(kw, match):
    args = dict(x=("p", -1, 1, 4), y=("p_dot", -1, 1, 4), progress=False)
    args.update(kw)
    with pytest.raises(geardyn.ParameterError, match=match):
        geardyn.basins(geardyn.preset("fig4"), 1.15, **args)


def test_store_resumes(tmp_path):
    sys_ = geardyn.preset("fig4")
    kw = dict(x=("p", -6, 6, 5), y=("p_dot", -6, 6, 4), progress=False, store=tmp_path / "s")
    a = geardyn.basins(sys_, 1.15, **kw)
    b = geardyn.basins(sys_, 1.15, **kw)
    assert b.stats["tasks_loaded"] == 4 and b.stats["tasks_computed"] == 0
    assert np.array_equal(a.labels, b.labels)
    assert [(x.kind, x.period) for x in a.attractors] == [(x.kind, x.period) for x in b.attractors]
    with pytest.raises(geardyn.study.StoreMismatchError):
        geardyn.basins(sys_, 1.2, **kw)


@pytest.mark.slow
def test_uncertainty_exponent_fig4():
    b = geardyn.basins(geardyn.preset("fig4"), 1.15, x=("p", -6, 6, 40),
                       y=("p_dot", -6, 6, 40), progress=False)  # fmt: skip
    u = b.uncertainty_exponent(samples=200)
    # a smooth boundary in the grid plane: f(eps) ~ eps (alpha near 1)
    assert 0.6 < u.alpha < 1.3, u
    assert np.all(np.diff(u.fraction) <= 0)


def test_results_pickle(fig4):
    # the paper builds its figures in other processes: results travel pickled
    import pickle

    b = pickle.loads(pickle.dumps(fig4))
    assert np.array_equal(b.labels, fig4.labels)
    a = b.attractors[1]
    assert b.attractor_of(np.concatenate([a.points] * 3)) == a.index


def test_paper_section_beyond_the_paper(tmp_path):
    from geardyn.paper import reproduce

    rep = reproduce(tmp_path / "p", only="basins", quick=True, progress=False)
    res = rep.results["basins"]
    assert not res["errors"], res["errors"]
    verdicts = {k: r.verdict for k, _, r in res["checks"]}
    assert verdicts["basins-fig4-coexist"] == "agrees"
    # from rest and from every (p, p_dot) start at 1.1 the Fig. 18 system settles on a
    # period-one non-harmonic orbit, not the paper's period three (as fig18-1.1 from rest)
    assert verdicts["basins-fig18-p3"] == "differs"
    html = (tmp_path / "p" / "report.html").read_text()
    assert "Beyond the paper" in html and "figures/basins-fig4-1.15.png" in html
    assert len(res["datasets"]) == 5


def test_workers_none_runs_a_basin_on_threads():
    """With the exact solver a start's chunk loop runs compiled with the GIL released (Fig. 4
    at 1.15: 0.13 of its 0.165 ms in the kernel; 200 x 200: 4.2 s on 2 threads, 6.6 s on
    one), so the engine's estimate lets workers=None share a basin between threads."""
    from geardyn.basins.basins import basin_plan
    from geardyn.study.executors import estimate_seconds, worth_threads

    plan = basin_plan(geardyn.preset("fig4"), 1.15, x=("p", -6, 6, 50), y=("p_dot", -6, 6, 50))
    free, held = estimate_seconds(plan.jobs)
    assert free > held > 0 and worth_threads(free, held)


def test_compiled_chunk_loop_equals_the_python_loop():
    """The exact solver's chunk loop (compiled, _kernels.settle_chunks) and the Python loop
    (used with RK) give the same labels and periods per cell, the mirror case included."""
    import importlib

    from geardyn.basins.basins import basin_plan

    engine = importlib.import_module("geardyn.basins._engine")
    for name, w, x, y in (("fig4", 1.15, ("p", -6, 6, 12), ("p_dot", -6, 6, 12)),
                          ("fig12", 0.85, ("y_g1", -1.5, 1.5, 7), ("y_g2", -1.5, 1.5, 7))):
        s = geardyn.preset(name)
        starts = np.concatenate([j.starts for j in basin_plan(s, w, x=x, y=y).jobs])
        got = []
        for compiled in (True, False):
            eng = engine.CellEngine(s, w, "exact", 500, 4000)
            if not compiled:
                eng._compiled = None
            got.append([eng.settle(x0) for x0 in starts])
        assert got[0] == got[1], name
        assert len({label for label, _ in got[0]}) >= 2  # (more than one attractor met)
