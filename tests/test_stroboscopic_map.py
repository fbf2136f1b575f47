"""The one stroboscopic map (issue 23): StroboscopicMap.advance, its compiled entry, the one
periodicity test and the one basin chunk loop for both solvers."""

import numpy as np
import pytest

import geardyn as gd
from geardyn.analysis import poincare_period
from geardyn.analysis._kernels import recurrence
from geardyn.basins import _kernels as bk
from geardyn.basins._engine import (
    CHATTER,
    CHUNK,
    CLOUD_WINDOW,
    MAX_EVENTS,
    NEW_TOL,
    PERIODIC_LIKE,
    CellEngine,
    Registry,
)
from geardyn.integrate import Status
from geardyn.integrate.map import Chunk, StroboscopicMap, mirror_symmetric
from geardyn.model.core import core_arrays
from geardyn.study._task import recurrence_residual

FIG17 = gd.preset("fig17")
METHODS = ("exact", "rk")


@pytest.mark.parametrize("method", METHODS)
def test_a_chunk_is_what_simulate_returns(method):
    y0 = np.array([0.01, -0.02, 0.9, 0.0, 0.01, 0.0])
    tr = gd.simulate(FIG17, 1.48, periods=12, transient=30, y0=y0, method=method, save=16,
                     tangent=True)
    c = StroboscopicMap(FIG17, 1.48, method=method).advance(
        y0, 12, tangent=True, dense=16, skip=30, events=tr.settings["max_events"])
    assert isinstance(c, Chunk) and c.ok and c.periods == 12
    for a, b in ((c.poincare, tr.poincare), (c.final, tr.final_state), (c.dense, tr.dense),
                 (c.jacobians, tr.jacobians), (c.monodromy, tr.monodromy)):
        assert np.array_equal(a, b)  # bit for bit: simulate is this chunk
    assert np.array_equal(c.events, tr.events) and len(c.events) > 0


@pytest.mark.parametrize("method", METHODS)
def test_two_halves_are_one_chunk(method):
    P = StroboscopicMap(FIG17, 1.48, method=method)
    x = np.array([0.01, -0.02, 0.9, 0.0, 0.01, 0.0])
    whole = P.advance(x, 40)
    a = P.advance(x, 20)
    b = P.advance(a.final, 20)
    # (a restart at a period end starts a new closed-form segment / RK step: round-off)
    tol = 1e-12 if method == "exact" else 1e-8
    np.testing.assert_allclose(np.concatenate([a.poincare, b.poincare]), whole.poincare,
                               rtol=0, atol=tol)
    np.testing.assert_allclose(b.final, whole.final, rtol=0, atol=tol)


@pytest.mark.parametrize("method", METHODS)
def test_tangent_jacobians_match_finite_differences(method):
    P = StroboscopicMap(FIG17, 1.58, method=method, rtol=1e-12, atol=1e-14)
    x = P.advance(np.zeros(6), 1, skip=200).final  # on the period-one orbit (with impacts)
    J = P.advance(x, 1, tangent=True).jacobians[0]
    h = 1e-6
    fd = np.empty((6, 6))
    for j in range(6):
        e = np.zeros(6)
        e[j] = h
        fd[:, j] = (P.advance(x + e, 1).final - P.advance(x - e, 1).final) / (2 * h)
    np.testing.assert_allclose(J, fd, rtol=0, atol=1e-5 * np.abs(J).max())


def test_map_holds_method_tables_and_mirror():
    P = StroboscopicMap(FIG17, 1.58)
    assert P.method == "exact" and P.mirror and P.T == pytest.approx(2 * np.pi / 1.58)
    tabs, mirror = P.compiled
    assert mirror is True and tabs is P.compiled[0]  # (the tables are cached per period)
    assert StroboscopicMap(gd.preset("fig4"), 0.6).mirror is mirror_symmetric(
        core_arrays(gd.preset("fig4")))
    assert StroboscopicMap(FIG17, 1.58, method="rk").method == "rk"
    with pytest.raises(ValueError, match="exact"):
        _ = StroboscopicMap(FIG17, 1.58, method="rk").compiled
    with pytest.raises(gd.ParameterError, match="omega"):
        StroboscopicMap(FIG17, -1.0)
    with pytest.raises(gd.ParameterError, match="method"):
        StroboscopicMap(FIG17, 1.58, method="euler")
    with pytest.raises(gd.ParameterError, match="chatter"):
        StroboscopicMap(FIG17, 1.58, chatter=0)


def test_a_runaway_start_is_a_status_not_a_kernel_call():
    c = StroboscopicMap(FIG17, 1.58).advance(np.full(6, 1e13), 4, tangent=True)
    assert c.status == Status.RUNAWAY and c.periods == 0 and not c.ok
    assert c.poincare.shape == (0, 6) and c.jacobians.shape == (0, 6, 6)
    assert np.array_equal(c.final, np.full(6, 1e13)) and np.array_equal(c.monodromy, np.eye(6))


def _window(method, omega, n=96):
    P = StroboscopicMap(FIG17, omega, method=method)
    c = P.advance(np.zeros(6), n, dense=64, skip=300)
    assert c.ok
    return c


@pytest.mark.parametrize("omega, period", [(1.30, 1), (1.48, 2)])
def test_one_periodicity_test_one_verdict_for_both_solvers(omega, period):
    for method in METHODS:
        c = _window(method, omega)
        x = np.ascontiguousarray(c.poincare)
        # classify's reading, the sweep settling's residual, the basin engine's window test
        assert poincare_period(x, tol=1e-5) == period
        tr = gd.simulate(FIG17, omega, periods=96, transient=300, method=method, save=64)
        assert recurrence_residual(tr) <= 1e-7
        assert bk.recurrence(x, 32, NEW_TOL)[0] == period
        # all three are the one compiled test with their own normalisation
        s = np.full(6, max(1.0, float(np.abs(x).max())))
        assert recurrence(x, s, 32, NEW_TOL, 2, 3, True)[0] == period


def test_periodicity_test_semantics():
    rng = np.random.default_rng(1)
    base = rng.standard_normal((3, 2))
    x = np.array([base[k % 3] for k in range(30)])
    s = np.ones(2)
    assert recurrence(x, s, 9, 1e-9, 0, 0, True) == (3, 0.0)
    assert recurrence(x, s, 9, 1e-9, 0, 0, False) == (3, 0.0)
    y = rng.standard_normal((30, 2))
    n, r = recurrence(y, s, 9, 1e-9, 0, 0, True)  # none: the smallest residual
    res = [np.max(np.abs(y[m:] - y[:-m])) for m in range(1, 10)]
    assert n == 1 + int(np.argmin(res)) and r == min(res)
    assert recurrence(y, s, 9, 1e-9, 0, 0, False) == (0, np.inf)  # verdict only
    y[5, 0] = np.nan  # a NaN residual is never a period
    assert recurrence(y, s, 9, 1e-9, 0, 0, False)[0] == 0
    # tail / reps: the last 2n rows of a window of at least 3n (the basin engine's)
    z = np.concatenate([rng.standard_normal((10, 2)), np.tile(base[:2], (4, 1))])
    assert recurrence(z, s, 6, 1e-9, 2, 3, True)[0] == 2
    assert recurrence(z, s, 6, 1e-9, 0, 0, True)[0] != 2


@pytest.mark.parametrize("omega, period", [(1.30, 1), (1.48, 2)])
def test_one_settle_loop_one_attractor_for_both_solvers(omega, period):
    found = {}
    for method in METHODS:
        eng = CellEngine(FIG17, omega, method, transient=200, max_periods=2000)
        label, done = eng.settle(np.zeros(6))
        assert label == 0 and done > 0
        e = eng.registry.entries[label]
        found[method] = e
        assert e.period == period
    a, b = found["exact"], found["rk"]
    assert a.kind == b.kind
    np.testing.assert_allclose(np.sort(a.points, axis=0), np.sort(b.points, axis=0), atol=1e-6)


def test_the_chunk_loop_compiled_and_interpreted_agree_bit_for_bit():
    eng = CellEngine(FIG17, 1.48, "exact", transient=200, max_periods=2000)
    ns = eng.ns
    tabs, mirror = eng.map.compiled
    runs = []
    for loop, first in ((bk.settle_chunks, tabs), (bk.settle_chunks_py, eng.map)):
        x = np.array([0.01, -0.02, 0.9, 0.0, 0.01, 0.0])
        wbuf = np.empty((4 * eng.max_period + CLOUD_WINDOW, ns))
        st = np.array([0, 0, eng.transient], dtype=np.int64)
        code, value = loop(first, mirror, False, x, wbuf, st, *Registry(1e-3).packed(),
                           eng.max_periods, CHUNK, eng.max_period, eng.tol, NEW_TOL,
                           PERIODIC_LIKE, CLOUD_WINDOW, MAX_EVENTS, CHATTER)
        runs.append((int(code), int(value), x.copy(), wbuf[: st[0]].copy(), st.copy()))
    (c1, v1, x1, w1, s1), (c2, v2, x2, w2, s2) = runs
    assert (c1, v1) == (c2, v2) and c1 == bk.PERIODIC
    assert np.array_equal(x1, x2) and np.array_equal(w1, w2) and np.array_equal(s1, s2)
