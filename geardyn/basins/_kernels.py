"""Compiled recurrence and matching loops of the basin engine (see ``_engine``).

They run after every chunk of every cell: in NumPy the recurrence search alone (up to 32
candidate periods, a few array temporaries each) cost ~0.15 ms per chunk, more than the
chunk's integration, so they are plain loops here.
"""

from __future__ import annotations

import math

from numba import njit

__all__ = ["recurrence", "match_periodic", "match_cloud"]


@njit(cache=True, nogil=True)
def recurrence(w, max_period, tol):
    """(n, r): the smallest n <= max_period whose residual max over the last 2n points of
    |x_k - x_{k-n}| / max(1, |x|max) is <= tol, else the n of the smallest residual."""
    k, ns = w.shape
    ref = 1.0
    for i in range(k):
        for j in range(ns):
            ref = max(ref, abs(w[i, j]))
    best_n, best = 0, math.inf
    for n in range(1, max_period + 1):
        if k < 3 * n:
            break
        r = 0.0
        for i in range(k - 2 * n, k):
            for j in range(ns):
                r = max(r, abs(w[i, j] - w[i - n, j]))
            if r > best * ref and r > tol * ref:
                break
        r /= ref
        if r < best:
            best_n, best = n, r
        if r <= tol:
            return n, r
    return best_n, best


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
