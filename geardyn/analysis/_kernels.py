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

__all__ = ["line_stats", "greedy_clusters", "recurrence", "signal_stats",
           "column_ranges", "hann", "twiddles", "scales", "hann_detrend", "line_pass",
           "select_columns", "distortion_of", "regime_table", "measure_stats"]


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


# --- fused passes of one point's analysis (classify, line_content, measures, regimes) ------
# Each replaces a sequence of small NumPy operations, and its Python glue, by one compiled
# call; the definitions stay those of the public functions that call them.


@njit(cache=True, nogil=True)
def scales(x, rng, has_dense):
    """Per-component size of the motion (see ``classify``): ``rng``, the range of the dense
    samples (of the Poincare samples ``x``, floored at their largest magnitude, without
    dense samples), floored at 1e-3 of the largest; all ones for a motion of size zero."""
    s = rng.copy()
    d = s.shape[0]
    if not has_dense:
        for c in range(d):
            top = 0.0
            bad = False
            for k in range(x.shape[0]):
                v = abs(x[k, c])
                if v != v:
                    bad = True
                if v > top:
                    top = v
            s[c] = math.nan if bad or s[c] != s[c] else max(s[c], top)
    top = -math.inf
    for c in range(d):
        if s[c] > top or s[c] != s[c]:
            top = s[c]
    if d == 0:
        return s
    if top == 0.0:
        return np.ones(d)
    for c in range(d):
        s[c] = math.nan if top != top else max(s[c], 1e-3 * top)
    return s


@njit(cache=True, nogil=True)
def hann_detrend(X, w):
    """(X - column means) times the window ``w`` (one column per signal)."""
    M, m = X.shape
    out = np.empty((M, m))
    for c in range(m):
        s = 0.0
        for j in range(M):
            s += X[j, c]
        mean = s / M
        for j in range(M):
            out[j, c] = (X[j, c] - mean) * w[j]
    return out


@njit(cache=True, nogil=True)
def line_pass(F, M, contrast, floor, halfwidth):
    """(lines, broadband) of every column of the rfft ``F`` of a windowed, detrended signal
    of M samples (:func:`line_stats` of its power spectrum with the mean bin dropped)."""
    nf, m = F.shape
    lines = np.zeros(m, np.int64)
    bb = np.zeros(m)
    P = np.empty(nf)
    for c in range(m):
        total = 0.0
        for j in range(nf):
            a = abs(F[j, c])
            P[j] = a * a if j else 0.0
            total += P[j]
        if total == 0.0 or M < 8:
            continue
        lines[c], bb[c] = line_stats(P, contrast, floor, halfwidth)
    return lines, bb


@njit(cache=True, nogil=True)
def select_columns(X, cols):
    """X[:, cols] as a new C-contiguous array."""
    out = np.empty((X.shape[0], cols.shape[0]))
    for j in range(X.shape[0]):
        for q in range(cols.shape[0]):
            out[j, q] = X[j, cols[q]]
    return out


@njit(cache=True, nogil=True)
def distortion_of(D, rng, cols, cs, sn):
    """Largest harmonic distortion over the columns ``cols`` of D that move (``rng``: the
    column ranges of D; above 1e-3 of the largest), from one :func:`_signal_stats` pass
    (twiddles of bin K)."""
    top = -math.inf
    for q in range(cols.shape[0]):
        top = max(top, rng[cols[q]])
    if top == 0.0:
        return 0.0
    keep = np.zeros(cols.shape[0], np.int64)
    m = 0
    for q in range(cols.shape[0]):
        if rng[cols[q]] > 1e-3 * top:
            keep[m] = cols[q]
            m += 1
    st, c1 = _signal_stats(select_columns(D, keep[:m]), cs, sn)
    worst = -math.inf
    for q in range(m):
        var = st[3, q] ** 2
        if var > 0.0:
            a = abs(c1[q])
            dq = math.sqrt(max(0.0, 1.0 - 0.5 * a**2 / var))
        else:
            dq = 0.0
        worst = max(worst, dq)
    return worst


@njit(cache=True, nogil=True)
def regime_table(t, el, frm, to, n_el, t0, t1, zone0, drive):
    """Time in each zone and entries into contact of every element, from one time-ordered
    switch log (``t``, ``el``, ``frm``, ``to``); ``zone0``: each element's zone at t0,
    overridden by its first switch's ``frm`` (the authoritative value).

    Returns (spans (n_el, 3), visited (n_el, 3), impacts, back impacts, switches (n_el,)).
    """
    spans = np.zeros((n_el, 3))
    visited = np.zeros((n_el, 3), np.bool_)
    impacts = np.zeros(n_el, np.int64)
    back = np.zeros(n_el, np.int64)
    count = np.zeros(n_el, np.int64)
    z = zone0.copy()
    tt = np.full(n_el, t0)
    for k in range(t.shape[0]):  # the first switch's from_zone is authoritative
        i = el[k]
        if count[i] == 0:
            z[i] = frm[k]
        count[i] += 1
    for i in range(n_el):
        visited[i, z[i] + 1] = True
    for k in range(t.shape[0]):
        i = el[k]
        tk = min(max(t[k], t0), t1)
        spans[i, z[i] + 1] += tk - tt[i]
        tt[i] = tk
        z[i] = to[k]
        visited[i, z[i] + 1] = True
        if z[i] != 0:
            impacts[i] += 1
            if z[i] == -drive[i]:
                back[i] += 1
    for i in range(n_el):
        spans[i, z[i] + 1] += t1 - tt[i]
    return spans, visited, impacts, back, count


@njit(cache=True, nogil=True)
def measure_stats(dense, idx, ste, cs, sn):
    """:func:`_signal_stats` of the columns p, y_g1, y_g2 and p + e of the measures: state
    columns ``idx`` of ``dense`` (-1: a clamped coordinate, zeros), ``ste`` the static
    transmission error at the samples."""
    M = dense.shape[0]
    X = np.empty((M, 4))
    for j in range(M):
        for q in range(3):
            X[j, q] = dense[j, idx[q]] if idx[q] >= 0 else 0.0
        X[j, 3] = X[j, 0] + ste[j]
    return _signal_stats(X, cs, sn)


@njit(cache=True, nogil=True)
def recurrence(x, s, nmax, tol, tail, reps, best_of):
    """The one periodicity test of a sequence of Poincare samples (classify, the sweeps'
    settling and the basin engine): (n, r) with n the smallest period in 1..nmax whose
    recurrence residual

        r_n = max over the compared rows i and components c of |x[i, c] - x[i - n, c]| / s[c]

    is <= ``tol`` (and r = r_n), else the n of the smallest residual and that residual
    ((0, inf) when none was formed). The rows compared are i = n .. N - 1 (every pair),
    or with ``tail`` > 0 the last ``tail * n`` rows only; with ``reps`` > 0 the search
    ends at the first n with N < reps * n. A NaN residual is passed over (never a period,
    never the smallest). ``best_of`` False: the caller wants only the verdict, so a
    residual is not formed beyond ``tol`` (r is then inf when no period was found).

    The callers' normalisations are the arguments: classify and the settling divide by the
    size of the motion per component (``s``: the column ranges, floored), the basin engine
    by one scale max(1, |x|max) for every component (``s`` filled with it); the basin
    engine compares the last 2n rows of a window of at least 3n (``tail=2, reps=3``).
    """
    N, d = x.shape
    best_n, best = 0, math.inf
    for n in range(1, nmax + 1):
        if reps > 0 and N < reps * n:
            break
        i0 = max(n, N - tail * n) if tail > 0 else n
        if i0 >= N:
            continue
        r = 0.0
        for i in range(i0, N):
            for c in range(d):
                v = abs(x[i, c] - x[i - n, c]) / s[c]
                if v > r or v != v:
                    r = v
            if r != r or (r > tol and (not best_of or r > best)):
                break
        if r != r:
            continue
        if r <= tol:
            return n, r
        if best_of and r < best:
            best_n, best = n, r
    return best_n, best
