"""Compiled recurrence and matching loops of the basin engine (see ``_engine``).

They run after every chunk of every cell: in NumPy the recurrence search alone (up to 32
candidate periods, a few array temporaries each) cost ~0.15 ms per chunk, more than the
chunk's integration, so they are plain loops here.

:func:`settle_chunks` runs the chunk loop of :meth:`CellEngine.settle` itself, written once
for both solvers (compiled on the stroboscopic map's compiled entry for the exact one,
interpreted on the map for RK): integrate a chunk, keep the window, match it against the
attractors found so far, test its recurrence, until a cell is on an attractor or needs
Python (a new attractor to confirm by shooting or classify). In Python each chunk cost
~40 us of calls around ~25 us of integration (Fig. 4), with the GIL held; compiled, a cell
is one call, with the GIL released.
"""

from __future__ import annotations

import math
import types

import numpy as np
from numba import njit

from .._jitcache import guard_cache
from ..analysis._kernels import recurrence as periodicity
from ..integrate.map import advance_exact, advance_into

__all__ = ["recurrence", "match_periodic", "match_cloud", "settle_chunks", "HIT", "FAILED_RUN",
           "PERIODIC", "CLASSIFY", "END"]  # fmt: skip

#: what :func:`settle_chunks` stopped on
HIT, FAILED_RUN, PERIODIC, CLASSIFY, END = range(5)


@njit(cache=True, nogil=True)
def recurrence(w, max_period, tol):
    """(n, r): the smallest n <= max_period whose residual max over the last 2n points of
    |x_k - x_{k-n}| / max(1, |x|max) is <= tol, else the n of the smallest residual (the
    one periodicity test, :func:`geardyn.analysis._kernels.recurrence`, with the window's
    own scale for every component)."""
    k, ns = w.shape
    ref = 1.0
    for i in range(k):
        for j in range(ns):
            ref = max(ref, abs(w[i, j]))
    return periodicity(w, np.full(ns, ref), max_period, tol, 2, 3, True)


@njit(cache=True, nogil=True)
def _nearest(points, scale, x):
    """(index, distance) of the point of ``points`` nearest to x in max_j |.| / scale_j."""
    best, arg = math.inf, -1
    for i in range(points.shape[0]):
        d = 0.0
        for j in range(points.shape[1]):
            d = max(d, abs(x[j] - points[i, j]) / scale[j])
            if d >= best:
                break
        if d < best:
            best, arg = d, i
    return arg, best


@njit(cache=True, nogil=True)
def match_periodic(points, scale, w, tol):
    """Whether each of the last max(2n, 4) rows of ``w`` lies within ``tol`` of an orbit
    point, the orbit's points visited in cyclic order (n = len(points))."""
    n = points.shape[0]
    L = max(2 * n, 4)
    k = w.shape[0]
    if k < L:
        return False
    prev = -1
    for i in range(k - L, k):
        arg, d = _nearest(points, scale, w[i])
        if d > tol:
            return False
        if prev >= 0 and arg != (prev + 1) % n:
            return False
        prev = arg
    return True


@njit(cache=True, nogil=True)
def match_cloud(points, scale, lo, hi, radius, w, L):
    """Whether each of the last L rows of ``w`` lies in the box [lo, hi] widened by
    radius * scale and within ``radius`` of a point of the cloud ``points``."""
    k, ns = w.shape
    if k < L:
        return False
    for i in range(k - L, k):
        for j in range(ns):
            pad = radius * scale[j]
            if w[i, j] < lo[j] - pad or w[i, j] > hi[j] + pad:
                return False
    for i in range(k - L, k):
        if _nearest(points, scale, w[i])[1] > radius:
            return False
    return True


@njit(cache=True, nogil=True)
def _match(w, e_period, e_stable, e_off, e_pts, e_scale, e_lo, e_hi, e_radius, saddles, tol,
           new_tol, periodic_like, cloud_window):  # fmt: skip
    """``Registry.match``: the first attractor the window ends on, or -1 (unstable periodic
    orbits only with ``saddles``; a converging window matches no cloud)."""
    like = -1
    for i in range(e_period.shape[0]):
        pts = e_pts[e_off[i] : e_off[i + 1]]
        if e_period[i]:
            if not saddles and not e_stable[i]:
                continue
            if match_periodic(pts, e_scale[i], w, tol):
                return i
        else:
            if like < 0:
                tail = w[max(0, w.shape[0] - cloud_window) :]
                like = 1 if recurrence(tail, 5, new_tol)[1] < periodic_like else 0
            if like == 0 and match_cloud(pts, e_scale[i], e_lo[i], e_hi[i], e_radius[i], w,
                                         cloud_window):  # fmt: skip
                return i
    return -1


@njit(cache=True, nogil=True)
def settle_chunks(tabs, mirror, sub, x, wbuf, st, e_period, e_stable, e_off,
                  e_pts, e_scale, e_lo, e_hi, e_radius, max_periods, chunk, max_period, tol,
                  new_tol, periodic_like, cloud_window, max_events, chatter):  # fmt: skip
    """The chunk loop of ``CellEngine.settle`` (see there), from state ``x`` (updated in
    place) with the window ``wbuf[:st[0]]``, ``st[1]`` periods done and the next
    classification at ``st[2]`` periods (updated in place).

    The loop is written once for both solvers: compiled (this function) ``tabs, mirror``
    are the stroboscopic map's compiled entry (:attr:`StroboscopicMap.compiled`, exact
    solver); interpreted (:data:`settle_chunks_py`, any solver, the RK one) ``tabs`` is the
    :class:`~geardyn.integrate.map.StroboscopicMap` itself and ``mirror`` its
    :attr:`mirror` (see :func:`~geardyn.integrate.map.advance_into`).

    Returns (code, value): (HIT, label); (FAILED_RUN, 0) for a failed or non-finite chunk;
    (PERIODIC, n) when the window recurs with period n (to refine by shooting);
    (CLASSIFY, 0) when ``st[2]`` periods are done; (END, 0) at ``max_periods``.
    """
    ns = x.shape[0]
    wmax = wbuf.shape[0]
    P = np.zeros((2 * chunk, ns))
    final = np.zeros(ns)
    counters = np.zeros(5, np.int64)
    empty = (np.zeros((0, ns)), np.empty(0), np.empty((0, 3), np.int64), np.zeros((0, ns, ns)))
    while st[1] < max_periods:
        done = st[1]
        n = min(chunk if done else 2 * chunk, max_periods - done)
        on_sub = ns == 6 and x[0] == -x[1] and x[3] == -x[4]
        if mirror and not sub and on_sub:
            # (see CellEngine.settle: a restart that rounds onto the invariant subspace)
            x[0] = np.nextafter(x[0], np.inf)
        Pn = P[:n]
        Pn[:, :] = 0.0
        final[:] = 0.0
        counters[:] = 0
        status, k = advance_exact(tabs, mirror, x, Pn, final, counters, max_events, chatter,
                                  empty)
        st[1] = done + k
        ok = status == 0
        for j in range(ns):
            x[j] = final[j]
            if not math.isfinite(final[j]):
                ok = False
        if not ok:
            return FAILED_RUN, 0
        # window: the last wmax Poincare points
        wl = st[0]
        if k >= wmax:
            wbuf[:, :] = Pn[k - wmax : k]
            wl = wmax
        else:
            drop = max(0, wl + k - wmax)
            if drop:
                wbuf[: wl - drop] = wbuf[drop:wl].copy()
                wl -= drop
            wbuf[wl : wl + k] = Pn[:k]
            wl += k
        st[0] = wl
        w = wbuf[:wl]
        hit = _match(w, e_period, e_stable, e_off, e_pts, e_scale, e_lo, e_hi, e_radius, sub,
                     tol, new_tol, periodic_like, cloud_window)  # fmt: skip
        if hit >= 0:
            return HIT, hit
        n_rec, r = recurrence(w, max_period, new_tol)
        if r <= new_tol:
            return PERIODIC, n_rec
        if st[1] >= st[2]:
            return CLASSIFY, 0
    return END, 0


#: :func:`settle_chunks` interpreted: the same code, with the map's Python entry
#: (:func:`~geardyn.integrate.map.advance_into`, any solver) bound to ``advance_exact``
settle_chunks_py = types.FunctionType(
    settle_chunks.py_func.__code__,
    {**settle_chunks.py_func.__globals__, "advance_exact": advance_into},
    "settle_chunks_py", settle_chunks.py_func.__defaults__,
)


def _dependencies() -> tuple:
    """The modules settle_chunks compiles into itself: the exact package (every file), the
    stroboscopic map and the analysis kernels."""
    from ..analysis import _kernels as analysis_kernels
    from ..integrate import exact, map

    return (exact, *exact.MODULES, map, analysis_kernels)


guard_cache([settle_chunks], _dependencies(), "settle_chunks.deps")
