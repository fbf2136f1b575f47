"""Compiled loops of the steady-state analysis (GIL released, like the integration kernels).

A study analyses every point right after integrating it, on the same worker thread. Written
with NumPy calls, the analysis of one point of a default sweep (64 periods x 64 samples)
was ~100 small array operations, twice the cost of the integration, and it held the GIL, so
threads queued behind it. These kernels do the same arithmetic in one pass each, with the
GIL released; the Python functions that call them (:func:`~geardyn.analysis.line_content`,
:func:`~geardyn.analysis.distinct_points`, :func:`~geardyn.analysis.poincare_period`,
:func:`~geardyn.analysis.measures`, the contact regimes) keep their definitions, documented
there.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["line_stats", "greedy_clusters", "first_period", "signal_stats", "regime_spans",
           "column_ranges", "hann"]


@njit(cache=True, nogil=True)
def line_stats(P, contrast, floor, halfwidth):
    """(lines, broadband) of a power spectrum ``P`` with P[0] = 0 (see ``line_content``).

    A line is a local maximum above ``floor * max P`` and above ``contrast`` times the median
    of the ``2 halfwidth + 1`` bins around it (the spectrum reflected at both ends, as
    ``np.pad(mode="reflect")``); the broadband fraction is the power outside the +-2-bin
    main lobes of the lines.
    """
    n = P.shape[0]
    total = 0.0
    top = 0.0
    for j in range(n):
        total += P[j]
        if P[j] > top:
            top = P[j]
    w = 2 * halfwidth + 1
    win = np.empty(w)
    covered = np.zeros(n, np.bool_)
    lines = 0
    for j in range(n):
        left = P[j - 1] if j > 0 else 0.0
        right = P[j + 1] if j + 1 < n else 0.0
        if not (P[j] >= left and P[j] >= right and P[j] > floor * top):
            continue
        for q in range(w):
            k = j - halfwidth + q
            # reflect without repeating the edge (numpy's "reflect"), for any length
            while k < 0 or k >= n:
                if k < 0:
                    k = -k
                if k >= n:
                    k = 2 * (n - 1) - k
            win[q] = P[k]
        if P[j] > contrast * np.median(win):
            lines += 1
            for k in range(max(0, j - 2), min(n, j + 3)):
                covered[k] = True
    out = 0.0
    for j in range(n):
        if not covered[j]:
            out += P[j]
    return lines, out / total


@njit(cache=True, nogil=True)
def greedy_clusters(y, tol):
    """Number of greedy clusters of the rows of ``y`` (max-norm radius ``tol``).

    In order: a row not covered yet starts a cluster and covers every later row within tol.
    """
    N, d = y.shape
    covered = np.zeros(N, np.bool_)
    count = 0
    for i in range(N):
        if covered[i]:
            continue
        count += 1
        for j in range(i, N):
            if covered[j]:
                continue
            far = False
            for c in range(d):
                if not abs(y[j, c] - y[i, c]) <= tol:  # (NaN is far, as in NumPy)
                    far = True
                    break
            if not far:
                covered[j] = True
    return count


@njit(cache=True, nogil=True)
def first_period(x, bound, nmax):
    """Smallest n <= nmax with |x[k+n, c] - x[k, c]| <= bound[c] for all k, c; else 0."""
    N, d = x.shape
    for n in range(1, nmax + 1):
        ok = True
        for k in range(N - n):
            for c in range(d):
                if not abs(x[k + n, c] - x[k, c]) <= bound[c]:
                    ok = False
                    break
            if not ok:
                break
        if ok:
            return n
    return 0


_TWIDDLES: dict = {}


def twiddles(M: int, K: int):
    """cos and sin of 2 pi (K j mod M) / M, j < M (once per (M, K), read-only): the DFT
    bin K of M samples, with the phase reduced exactly so it is accurate for every j."""
    hit = _TWIDDLES.get((M, K))
    if hit is None:
        a = 2.0 * np.pi * ((K * np.arange(M, dtype=np.int64)) % M) / M
        hit = (np.cos(a), np.sin(a))
        for v in hit:
            v.flags.writeable = False
        if len(_TWIDDLES) > 32:
            _TWIDDLES.clear()
        _TWIDDLES[(M, K)] = hit
    return hit


def signal_stats(X, K):
    """Per column of ``X`` (M samples over K whole periods): max, min, mean, RMS of the
    alternating part, and the complex first-harmonic coefficient c_1 (bin K of the DFT,
    times 2 / M: ``harmonic_coefficients(x, n, 1)[1]``).

    Returns
    -------
    stats : ndarray, shape (4, columns)
        Rows max, min, mean, rms.
    c1 : ndarray of complex, shape (columns,)
    """
    X = np.ascontiguousarray(X, dtype=np.float64)
    cs, sn = twiddles(X.shape[0], int(K))
    return _signal_stats(X, cs, sn)


@njit(cache=True, nogil=True)
def _signal_stats(X, cs, sn):
    """The loop of :func:`signal_stats` (twiddles given)."""
    M, m = X.shape
    out = np.empty((4, m))
    c1 = np.empty(m, np.complex128)
    for c in range(m):
        hi = -math.inf
        lo = math.inf
        s = 0.0
        re = 0.0
        im = 0.0
        for j in range(M):
            v = X[j, c]
            if v > hi:
                hi = v
            if v < lo:
                lo = v
            s += v
            re += v * cs[j]
            im -= v * sn[j]
        mean = s / M
        q = 0.0
        for j in range(M):
            a = X[j, c] - mean
            q += a * a
        out[0, c] = hi
        out[1, c] = lo
        out[2, c] = mean
        out[3, c] = math.sqrt(q / M)
        c1[c] = 2.0 * (re + 1j * im) / M
    return out, c1


@njit(cache=True, nogil=True)
def regime_spans(t, to_zone, from_zone, t0, t1, z, drive):
    """Time in each zone and entries into contact of one element, from its switches.

    ``t``, ``to_zone``, ``from_zone``: its switches in time order; ``z``: its zone at t0
    (overridden by the first switch's ``from_zone``, the authoritative value). Returns
    (spans[3] for zones -1, 0, +1; visited[3]; impacts; back impacts).
    """
    spans = np.zeros(3)
    visited = np.zeros(3, np.bool_)
    if t.shape[0]:
        z = from_zone[0]
    visited[z + 1] = True
    tt = t0
    impacts = 0
    back = 0
    for k in range(t.shape[0]):
        tk = min(max(t[k], t0), t1)
        spans[z + 1] += tk - tt
        tt = tk
        z = to_zone[k]
        visited[z + 1] = True
        if z != 0:
            impacts += 1
            if z == -drive:
                back += 1
    spans[z + 1] += t1 - tt
    return spans, visited, impacts, back


@njit(cache=True, nogil=True)
def column_ranges(X):
    """Peak-to-peak range of each column of ``X`` (``np.ptp(X, axis=0)``, NaN propagating)."""
    M, m = X.shape
    hi = np.full(m, -math.inf)
    lo = np.full(m, math.inf)
    bad = np.zeros(m, np.bool_)
    for j in range(M):
        for c in range(m):
            v = X[j, c]
            if v != v:
                bad[c] = True
            if v > hi[c]:
                hi[c] = v
            if v < lo[c]:
                lo[c] = v
    out = hi - lo
    for c in range(m):
        if bad[c]:
            out[c] = math.nan
    return out


_HANN: dict = {}


def hann(M: int) -> np.ndarray:
    """The periodic Hann window of length M (computed once per length, read-only)."""
    w = _HANN.get(M)
    if w is None:
        w = 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(M) / M)
        w.flags.writeable = False
        if len(_HANN) > 32:
            _HANN.clear()
        _HANN[M] = w
    return w
