"""Roots and rigorous bounds of a switching function u_i(tau) - b on the closed form.

From the values at the ends of a bracket: a Hermite-cubic guess (:func:`_guess_root`,
:func:`_guess_extremum`), then the root to round-off on the jet of the closed form
(:func:`_root_value`, :func:`_root_rate`); and the Taylor bounds with M >= |u'''| that
clear an interval of a hidden double crossing or bracket it (:func:`_side_bound`,
:func:`_hidden_crossing`).
"""

from __future__ import annotations

import math

from ._jit import compiled
from .segment import _jet, _jet_row
from .tables import (
    _EPH,
    _EROOT,
    _HERMITE_TOL,
    _JET,
    _JT,
    _ROUNDOFF,
    _TAYLOR_SHORT,
    _TIME_ROUNDOFF,
)


@compiled
def _hermite(s, g0, d0, g1, d1):
    """Cubic Hermite interpolant on [0, 1] (d0, d1 = slopes times the interval) and slope."""
    s2 = s * s
    s3 = s2 * s
    H = (2 * s3 - 3 * s2 + 1) * g0 + (s3 - 2 * s2 + s) * d0
    H += (3 * s2 - 2 * s3) * g1 + (s3 - s2) * d1
    dH = (6 * s2 - 6 * s) * (g0 - g1) + (3 * s2 - 4 * s + 1) * d0 + (3 * s2 - 2 * s) * d1
    return H, dH


@compiled
def _guess_root(lo, hi, s0, g0, v0, g1, v1):
    """Initial guess for the root in (lo, hi) from the Hermite cubic of the end data.

    Safeguarded Newton on the cubic (no state evaluations) from the secant point, bisection
    when a step leaves the bracket; the true root finder then needs a single closed-form
    evaluation, as a rule. ``s0`` is the sign just after ``lo``.
    """
    h = hi - lo
    d0 = v0 * h
    d1 = v1 * h
    a = 0.0
    b = 1.0
    s = g0 / (g0 - g1) if g0 != g1 else 0.5
    if not (0.0 < s < 1.0):
        s = 0.5
    for _ in range(30):
        H, dH = _hermite(s, g0, d0, g1, d1)
        if H * s0 > 0.0:
            a = s
        else:
            b = s
        sn = s - H / dH if dH != 0.0 else 0.5 * (a + b)
        if not (a < sn < b):
            sn = 0.5 * (a + b)
        if abs(sn - s) <= _HERMITE_TOL or b - a <= _HERMITE_TOL:
            return lo + sn * h
        s = sn
    return lo + s * h


@compiled
def _guess_extremum(lo, hi, g0, v0, g1, v1):
    """Zero of the Hermite cubic's slope in (lo, hi) (a quadratic), else the midpoint."""
    h = hi - lo
    d0 = v0 * h
    d1 = v1 * h
    # dH(s) = A s^2 + B s + C
    A = 6 * (g0 - g1) + 3 * d0 + 3 * d1
    B = -6 * (g0 - g1) - 4 * d0 - 2 * d1
    C = d0
    best = 0.5
    if A == 0.0:
        if B != 0.0:
            r = -C / B
            if 0.0 < r < 1.0:
                best = r
    else:
        disc = B * B - 4 * A * C
        if disc >= 0.0:
            q = -0.5 * (B + math.copysign(math.sqrt(disc), B))
            for r in (q / A, C / q if q != 0.0 else -1.0):
                if 0.0 < r < 1.0:
                    best = r
                    break
    return lo + best * h


@compiled
def _expi_small(x):
    """exp(i x) for |x| <= 1e-3 by its Taylor series (remainder below x^6 / 720 < 2e-21)."""
    x2 = x * x
    return complex(1.0 - x2 / 2.0 + x2 * x2 / 24.0, x * (1.0 - x2 / 6.0 + x2 * x2 / 120.0))


@compiled
def _root_value(seg, i, off, lo, hi, s0, t0, wjet):
    """Root of g = u_i - off in (lo, hi] where g has sign s0 just after lo.

    Each iterate evaluates the jet of the closed form (u_i and four derivatives, one
    exponential per mode) and steps to the root of its cubic Taylor polynomial; the quartic
    term |u''''| s^4 / 24 / |g'| estimates the error of that step, and the iteration stops
    when the estimate is below round-off. From the Hermite-cubic guess that is one
    evaluation, as a rule. Steps that leave the bracket are replaced by bisection.

    Returns (root, have_eta). When the last step is short (|s| wjet <= 1e-3) the modal
    state at the root is the Taylor sum of the jet, exact to round-off, written to
    Z[_EROOT].
    """
    m, Z = seg.m, seg.Z
    t = t0 if lo < t0 < hi else hi
    for _ in range(100):
        _jet(seg, t)
        u1 = _jet_row(seg, i, 1)
        u2 = _jet_row(seg, i, 2)
        u3 = _jet_row(seg, i, 3)
        u4 = _jet_row(seg, i, 4)
        g = _jet_row(seg, i, 0) - off
        if abs(g) <= _ROUNDOFF * (1.0 + abs(off)):  # at the round-off level of the closed form
            for k in range(m):
                Z[_EROOT, k] = Z[_JET, k]
            return t, True
        if g * s0 > 0.0:
            lo = t
        else:
            hi = t
        tol = _ROUNDOFF * max(abs(t), 1.0)
        # root of the cubic Taylor polynomial near s = 0 (Newton on the polynomial)
        s = -g / u1 if u1 != 0.0 else 0.0
        dp = u1
        for _ in range(4):
            p = g + s * (u1 + s * (0.5 * u2 + s * u3 / 6.0))
            dp = u1 + s * (u2 + 0.5 * s * u3)
            if dp == 0.0:
                break
            s -= p / dp
        tn = t + s
        if not (lo < tn < hi) or s == 0.0:  # (also NaN) bisect
            tn = 0.5 * (lo + hi)
            if hi - lo <= 2.0 * tol:
                return tn, False
            t = tn
            continue
        err = abs(u4) * s**4 / 24.0 / abs(dp) if dp != 0.0 else math.inf
        if err <= tol or abs(s) <= tol:
            if abs(s) * wjet <= _TAYLOR_SHORT:
                for k in range(m):
                    Z[_EROOT, k] = Z[_JET, k] + s * (Z[_JET + 1, k] + s / 2.0 * (
                        Z[_JET + 2, k] + s / 3.0 * (Z[_JET + 3, k] + s / 4.0 * Z[_JET + 4, k])))
                Z[_EPH, 0] *= _expi_small(seg.om_h * s)
                Z[_EPH, 1] *= _expi_small(seg.om_T * s)
                return tn, True
            return tn, False
        if hi - lo <= 2.0 * tol:
            return tn, False
        t = tn
    return t, False


@compiled
def _side_bound(sg, sv, sa, M, D):
    """Lower bound of s g on (0, D] from s g, s g', s g'' at the start and M >= |g'''|.

    s g(t + x) >= s g + x c(x) with c(x) = s g' + min(0, s g'') x / 2 - M x^2 / 6, and c
    decreases in x; returns (bound, c(D)): the bound holds for every x in (0, D].
    """
    c = sv + min(0.0, sa) * D * 0.5 - M * D * D / 6.0
    return sg + min(0.0, c) * D, c


@compiled
def _hidden_crossing(seg, i, off, s0, ta, g0, v0, a0, tb, g1, v1, a1, M, T, stk):
    """Rigorous test of (ta, tb) for a sign change of g = u_i - off between ends of sign s0.

    Each piece is cleared when the Taylor bounds from both of its ends (with M >= |u_i'''|)
    keep s0 g > 0 up to its midpoint; otherwise it is split at the midpoint, where the jet of
    the closed form gives g, g', g''. Pieces are examined left to right, so the first sign
    change found is the earliest. Returns 1 with the bracket (t, g, g', g'') of its ends in
    stk[0, 0:4] and stk[0, 4:8]; 0 when (ta, tb) is clear; 2 when a piece shrank to
    round-off without being cleared (the motion touches the boundary within round-off:
    a grazing contact, no switch).
    """
    depth = stk.shape[0]
    stk[0, 0], stk[0, 1], stk[0, 2], stk[0, 3] = ta, g0, v0, a0
    stk[0, 4], stk[0, 5], stk[0, 6], stk[0, 7] = tb, g1, v1, a1
    top = 1
    tiny = _TIME_ROUNDOFF * (1.0 + T)
    touched = False
    while top > 0:
        top -= 1
        t0, g0, v0, a0 = stk[top, 0], stk[top, 1], stk[top, 2], stk[top, 3]
        t1, g1, v1, a1 = stk[top, 4], stk[top, 5], stk[top, 6], stk[top, 7]
        D = 0.5 * (t1 - t0)
        lo0, c0 = _side_bound(s0 * g0, s0 * v0, s0 * a0, M, D)
        lo1, c1 = _side_bound(s0 * g1, -s0 * v1, s0 * a1, M, D)
        left_ok = lo0 > 0.0 or (s0 * g0 >= 0.0 and c0 > 0.0)
        right_ok = lo1 > 0.0 or (s0 * g1 >= 0.0 and c1 > 0.0)
        if left_ok and right_ok:
            continue
        if D <= tiny or top + 2 > depth:
            touched = True
            continue
        tm = t0 + D
        _jet(seg, tm)
        gm = _jet_row(seg, i, 0) - off
        vm = _jet_row(seg, i, 1)
        am = _jet_row(seg, i, 2)
        if s0 * gm <= 0.0:  # sign change in (t0, tm]: the earliest, as pieces go in order
            stk[0, 0], stk[0, 1], stk[0, 2], stk[0, 3] = t0, g0, v0, a0
            stk[0, 4], stk[0, 5], stk[0, 6], stk[0, 7] = tm, gm, vm, am
            return 1
        # right half below the left half: the left one is examined first
        stk[top, 0], stk[top, 1], stk[top, 2], stk[top, 3] = tm, gm, vm, am
        stk[top, 4], stk[top, 5], stk[top, 6], stk[top, 7] = t1, g1, v1, a1
        stk[top + 1, 0], stk[top + 1, 1], stk[top + 1, 2], stk[top + 1, 3] = t0, g0, v0, a0
        stk[top + 1, 4], stk[top + 1, 5], stk[top + 1, 6], stk[top + 1, 7] = tm, gm, vm, am
        top += 2
    return 2 if touched else 0


@compiled
def _rates_at(seg, i, t):
    """(u_i', u_i'') at t from the jet of the root finder's last iterate (Z[_JET ..], taken
    at the time Z[_JT, 0]): Taylor shift by s = t - t_iterate, which the
    root finder keeps below 1e-3 / wjet, so the terms left out are far below the margins of
    the bounds that use these rates."""
    u1 = _jet_row(seg, i, 1)
    u2 = _jet_row(seg, i, 2)
    u3 = _jet_row(seg, i, 3)
    u4 = _jet_row(seg, i, 4)
    s = t - seg.Z[_JT, 0].real
    return u1 + s * (u2 + 0.5 * s * u3), u2 + s * (u3 + 0.5 * s * u4)


@compiled
def _root_rate(seg, i, lo, hi, v0, t0):
    """Root of u_i' in (lo, hi), where u_i' has sign of v0 at lo (an extremum of u_i).

    Safeguarded Newton, u_i' and u_i'' from the jet of the closed form.
    """
    t = t0 if lo < t0 < hi else 0.5 * (lo + hi)
    for _ in range(100):
        _jet(seg, t)
        v = _jet_row(seg, i, 1)
        a = _jet_row(seg, i, 2)
        if v == 0.0:
            return t
        if v * v0 > 0.0:
            lo = t
        else:
            hi = t
        tn = t - v / a if a != 0.0 else 0.5 * (lo + hi)
        if not (lo < tn < hi):
            tn = 0.5 * (lo + hi)
        if abs(tn - t) <= _ROUNDOFF * max(abs(t), 1.0) or hi - lo <= 2.0 * _ROUNDOFF * max(
            abs(hi), 1.0
        ):
            return tn
        t = tn
    return t
