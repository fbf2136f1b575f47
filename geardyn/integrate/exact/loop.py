"""The exact kernel's main loop and its steps.

Each forcing period: the segment of the current regime (carried over, or formed from the
state at the period start), then the bracketing grid of ``n_sub`` sub-intervals with, per
interval, the steps of :mod:`.events`; at each crossing the switches (:func:`_switches`:
new zones, new segment); at the period end the state, the Jacobian and the segment carried
into the next period (:func:`_period_end`). The rectangular mesh stiffness adds time
events (:func:`_stiffness_time`, :func:`_after_stiffness`).
"""

from __future__ import annotations

import cmath
import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .._common import CHATTER, MAX_EVENTS, RUNAWAY, RUNAWAY_LIMIT, SUCCESS
from .._tables import _LAM
from ._jit import compiled, inlined
from .events import (
    _earliest_crossing,
    _grid_skip,
    _interval_end,
    _interval_start,
    _no_crossing,
)
from .segment import (
    Segment,
    _at,
    _dense_until,
    _phasors,
    _propagate_tangent,
    _start_segment,
    _state,
    _state_carry,
    _to_state,
)
from .tables import (
    _AA,
    _AB,
    _EHIT,
    _HOM,
    _HOMG,
    _MA,
    _MB,
    _NZ,
    _TIME_ROUNDOFF,
    _UA,
    _UB,
    _VA,
    _VB,
    _Control,
    _Out,
)

__all__ = ["kernel", "Control", "Outputs"]


class _Work(NamedTuple):
    """Work arrays of one run (allocated by :func:`_kernel`)."""

    x: np.ndarray  # (ns,) state at the period start
    xa: np.ndarray  # (ns,) state at the interval start / a switch
    xd: np.ndarray  # (ns,) a rate
    xt: np.ndarray  # (ns,) a state
    Z: np.ndarray  # (_NZ, ns) complex modal work rows
    U: np.ndarray  # (8, n) switching-row values at the interval ends
    C: np.ndarray  # (3, n, ns) complex segment coefficients of u, u', u'' per element
    Cm: np.ndarray  # (n, ns) and of the bound on the third derivative
    tmpc: np.ndarray  # (ns, ns) complex
    tmpr: np.ndarray  # (ns, ns)
    J: np.ndarray  # (ns, ns) tangent flow of the current period
    fresh: np.ndarray  # (n,) bool: switched at the interval start
    th_el: np.ndarray  # (n,) earliest crossing time of each element in an interval
    side_el: np.ndarray  # (n,) int64 boundary it crosses (0: +b, 1: -b)
    zone: np.ndarray  # (n,) int64 current zones
    stk: np.ndarray  # (64, 8) pieces of an interval under test (_hidden_crossing)
    xh: np.ndarray  # (2, L - 1) frequency and phase (this period) of TE harmonics 2 .. L


@compiled
def _copy(dst, src):
    """dst[:] = src without a slice (see _integrate)."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@compiled
def _project_mirror(x):
    """x <- (x + S x) / 2 on the mirror-invariant subspace y_g1 = -y_g2."""
    y = 0.5 * (x[0] - x[1])
    x[0] = y
    x[1] = -y
    v = 0.5 * (x[3] - x[4])
    x[3] = v
    x[4] = -v


@njit(cache=True, nogil=True)
def _kernel(tab, ctl, out, x0):
    """Allocate the work arrays and run :func:`_integrate`."""
    n = tab.switching.shape[0]
    ns = 2 * n
    wk = _Work(
        x=x0.copy(), xa=np.zeros(ns), xd=np.zeros(ns), xt=np.zeros(ns),
        Z=np.zeros((_NZ, ns), np.complex128), U=np.zeros((8, n)),
        C=np.zeros((3, n, ns), np.complex128), Cm=np.zeros((n, ns)),
        tmpc=np.zeros((ns, ns), np.complex128), tmpr=np.zeros((ns, ns)), J=np.eye(ns),
        fresh=np.zeros(n, np.bool_), th_el=np.full(n, 2.0 * tab.T),
        side_el=np.zeros(n, np.int64), zone=np.ones(n, np.int64), stk=np.zeros((64, 8)),
        xh=np.zeros((2, tab.wx.shape[0])),
    )  # fmt: skip
    for x in range(tab.wx.shape[0]):
        wk.xh[0, x] = tab.wx[x]
    return _integrate(tab, ctl, out, wk)


@compiled
def _integrate(tab, ctl, out, wk):
    """The event-driven integration, on work arrays allocated by :func:`_kernel`.

    Each forcing period: the segment of the current regime (carried over, or formed from x
    at the period start), then the bracketing grid of ``n_sub`` sub-intervals, each step
    (1) the values at its start (:func:`_interval_start`), (2) the grid skip
    (:func:`_grid_skip`), (3) the values at its end (:func:`_interval_end`), (4) the
    earliest crossing of every element (:func:`_earliest_crossing`), then either the advance
    to the next grid point (:func:`_advance`) or the switches at the crossing
    (:func:`_switches`); finally the period end (:func:`_period_end`). The helpers are
    inlined (``inline="always"``), so this is the same machine code as one loop.

    Compiled without Numba's reference counting (``_nrt=False``: nothing here creates an
    array, slices are written out as loops), which otherwise costs two atomic updates for
    every array a call or a loop touches, a sixth of the run time. Its helpers likewise.
    """
    T = tab.T
    n_sub = tab.n_sub
    n_dense = ctl.n_dense
    Z = wk.Z
    counters = out.counters
    _initial_zones(tab, wk)
    n_total = ctl.n_transient + ctl.n_periods
    theta_h = 0.0
    theta_T = 0.0
    n_events = 0
    n_log = 0
    dt_sub = T / n_sub
    Eh_hit = 1.0 + 0j  # phasors at the earliest root of an interval
    ET_hit = 1.0 + 0j
    restart = True  # the segment must be formed from x at the period start
    safe = False
    ev_period = 0  # switches in the current (at its start: the previous) period
    # rectangular mesh stiffness: level (0 two pairs, 1 one pair), mesh phase at the period
    # start, and the next switch in this period (time t_k, phase e_k, level after lev_k)
    lev = 0
    u_start = tab.kt_u0
    t_k = 4.0 * T  # (none in this period)
    e_k = 0.0
    lev_k = 0
    for kp in range(n_total):
        kept = kp - ctl.n_transient
        psi_h = theta_h + tab.phi_h
        psi_T = theta_T + tab.phi_T
        for x in range(tab.wx.shape[0]):  # TE harmonic te_x: phase te_x theta_h + phi_x
            wk.xh[1, x] = tab.tex[x] * theta_h + tab.phx[x]
        if kept >= 0:
            _store_period_start(ctl, out, wk, kept)
        nd = 1  # next dense sample of this period (sample 0 is the period start)
        if kept < 0:
            nd = n_dense
        if tab.kt_rect:
            lev0 = 0 if u_start < tab.kt_cr1 else 1
            if lev0 != lev:  # a switch at the period boundary: the carried segment is stale
                lev = lev0
                restart = True
            e_k = tab.kt_cr1 if lev == 0 else 1.0
            lev_k = 1 - lev
            t_k = _stiffness_time(tab, e_k, u_start)
        r = _regime(wk.zone, tab.n_reg, lev)
        seg = Segment(r, tab.nm[r], 0.0, tab.Mt, tab.VW, Z, tab.om_h, psi_h, tab.om_T, psi_T,
                      wk.xh)  # fmt: skip
        eph = cmath.exp(1j * psi_h)
        epT = cmath.exp(1j * psi_T)
        if restart:
            _start_segment(seg, wk.x, eph, epT)
            safe = False
            ev_period = 0
        if not safe and ev_period == 0:
            # (a safe segment carried over stays safe, as its bound only shrinks; after a
            # period with switches the bound of the last switch is recent enough)
            safe = _no_crossing(seg, tab.Vabs, tab.Bt, tab.switching, wk.zone, tab.gap)
        if tab.grid_ok:
            for k in range(seg.m):
                Z[_HOMG, k] = Z[_HOM, k]  # segment starts at 0: exp(-lambda 0) = 1
        Eh_a = eph  # excitation phasors at ta
        ET_a = epT
        ta = 0.0
        _copy(wk.xa, wk.x)
        for i in range(wk.fresh.shape[0]):
            wk.fresh[i] = False  # True for elements that switched at ta (function zero there)
        ev_period = 0
        a_valid = False
        seg_new = True
        j = 0
        while j < n_sub:
            if safe:
                # no boundary reachable in this regime: jump to the end of the period, or to
                # the next stiffness switch (the bound holds for this segment only)
                t_end = min(t_k, T)
                if nd < n_dense:  # (no call in the transient: a Segment is ~50 words)
                    nd = _dense_until(seg, t_end, nd, n_dense, T, kept, tab.Bt, tab.Ld, tab.Pd,
                                      eph, epT, tab.grid_ok, wk.xt, out.dense)  # fmt: skip
                counters[0] += 1
                if t_k >= T:
                    break
                for q in range(tab.sw.shape[0]):
                    wk.th_el[tab.sw[q]] = 2.0 * T  # (no contact switch at t_k)
                status, seg, n_events, ev_period, n_log, Eh_a, ET_a = _switches(
                    tab, ctl, out, wk, kp, kept, seg, t_k, 3.0 * T, Eh_hit, ET_hit, n_events,
                    ev_period, n_log, lev_k,
                )  # fmt: skip
                j = max(j, min(n_sub - 1, int(t_k / dt_sub)))
                lev, e_k, lev_k, t_k, ta, a_valid, seg_new, safe = _after_stiffness(
                    tab, wk, seg, lev_k, e_k, u_start, True)  # fmt: skip
                if status != SUCCESS:  # (no contact switch here: a budget spent before)
                    return status, max(kept, 0), n_log
                continue
            if not a_valid:  # values at ta (kept from the previous interval otherwise)
                _interval_start(tab, wk, seg, Eh_a, ET_a, seg_new, ta)
                if tab.grid_ok:
                    seg_new = False
                a_valid = True
            # next grid point: j + 1, or further when no boundary can be reached before it
            jt, skipping = _grid_skip(tab, wk, seg.r, j, ta, dt_sub)
            tb = jt * dt_sub
            if jt == n_sub:
                tb = T
            _interval_end(tab, wk, seg, jt, tb, eph, epT)
            t_hit, t_eta, Eh_hit, ET_hit = _earliest_crossing(
                tab, wk, counters, seg, ta, tb, skipping, Eh_hit, ET_hit
            )
            # a stiffness switch first (or together with a contact switch, within round-off)
            stiff = t_k <= tb and t_k <= t_hit + _TIME_ROUNDOFF * (1.0 + T)
            pure = stiff and t_k < t_hit - _TIME_ROUNDOFF * (1.0 + T)
            if pure:
                t_hit = t_k  # (every th_el is later: no contact switch at t_k)
            # dense samples of the current segment up to the switch (or the grid point)
            if nd < n_dense:
                nd = _dense_until(seg, min(t_hit, tb), nd, n_dense, T, kept, tab.Bt, tab.Ld,
                                  tab.Pd, eph, epT, tab.grid_ok, wk.xt, out.dense)  # fmt: skip
            if t_hit > T and not stiff:
                # no switch: advance to the next grid point
                if not _advance(tab, wk, seg, tb, out.final):
                    return RUNAWAY, max(kept, 0), n_log
                a_valid = True
                counters[0] += 1
                ta = tb
                j = jt
                continue
            status, seg, n_events, ev_period, n_log, Eh_a, ET_a = _switches(
                tab, ctl, out, wk, kp, kept, seg, t_hit, t_eta, Eh_hit, ET_hit, n_events,
                ev_period, n_log, lev_k if stiff else lev,
            )  # fmt: skip
            if stiff:
                j = max(j, min(jt - 1, int(t_hit / dt_sub)))
                lev, e_k, lev_k, t_k, ta, a_valid, seg_new, safe = _after_stiffness(
                    tab, wk, seg, lev_k, e_k, u_start, pure)  # fmt: skip
                if status != SUCCESS:
                    return status, max(kept, 0), n_log
                continue
            ta = t_hit  # (the new segment starts there: seg.tau_s = t_hit)
            a_valid = False
            seg_new = True
            # the range bound is checked at the start of the next period without switches
            # (a period late at worst): right after a switch it holds hardly ever
            safe = False
            if status != SUCCESS:
                return status, max(kept, 0), n_log
        if not _period_end(tab, ctl, out, wk, kept, seg, eph, epT):
            return RUNAWAY, max(kept, 0), n_log
        restart = ctl.mirror  # the projection moved x off the carried segment
        theta_h = np.fmod(theta_h + tab.om_h * T, 2.0 * math.pi)
        theta_T = np.fmod(theta_T + tab.om_T * T, 2.0 * math.pi)
        if tab.kt_rect:
            u_start += tab.kt_rho
            u_start -= math.floor(u_start)
    _copy(out.final, wk.x)
    return SUCCESS, ctl.n_periods, n_log


# --- period start ----------------------------------------------------------------------------
@inlined
def _regime(zone, n_reg, lev):
    """Regime number sum_i (z_i + 1) 3^i of the zones, + n_reg lev at stiffness level lev."""
    r = 0
    for i in range(zone.shape[0]):
        r += (zone[i] + 1) * 3**i
    return r + n_reg * lev


# --- rectangular mesh stiffness: time events -------------------------------------------------
@inlined
def _stiffness_time(tab, e, u_start):
    """Time in the period of the switch at mesh phase e (cycles from the period start phase
    u_start), or 4T when it is not before the period end (the next period starts at the
    level after it)."""
    t = (e - u_start) * tab.kt_c
    return t if t < tab.T else 4.0 * tab.T


@inlined
def _after_stiffness(tab, wk, seg, lev_new, e_k, u_start, pure):
    """State of the loop after a stiffness switch at seg.tau_s (the new segment, formed by
    :func:`_switches`): (lev, e_k, lev_k, t_k, ta, a_valid, seg_new, safe).

    The next switch alternates: from phase m + cr - 1 (to one pair) to m + 1 (to two pairs),
    from an integer m to m + cr - 1. After a switch with no contact switch at the same
    instant, the range bound of the new segment is checked at once (a no-impact motion then
    costs one evaluation per stiffness interval).
    """
    if lev_new == 1:
        e_next = math.floor(e_k) + 1.0
    else:
        e_next = e_k + tab.kt_cr1
    safe = False
    if pure:
        safe = _no_crossing(seg, tab.Vabs, tab.Bt, tab.switching, wk.zone, tab.gap)
    return (lev_new, e_next, 1 - lev_new, _stiffness_time(tab, e_next, u_start), seg.tau_s,
            False, True, safe)  # fmt: skip


@inlined
def _initial_zones(tab, wk):
    """Zones of the switching elements at x0 (a state on a boundary goes the way it moves)."""
    x, gap, zone = wk.x, tab.gap, wk.zone
    n = zone.shape[0]
    for i in range(n):
        if tab.switching[i]:
            u, v = x[i], x[n + i]
            if u > gap[i] or (u == gap[i] and v > 0.0):
                zone[i] = 1
            elif u < -gap[i] or (u == -gap[i] and v < 0.0):
                zone[i] = -1
            else:
                zone[i] = 0


@inlined
def _store_period_start(ctl, out, wk, kept):
    """Poincare sample and dense sample 0 of kept period ``kept``; tangent flow reset."""
    x = wk.x
    ns = x.shape[0]
    for i in range(ns):
        out.poincare[kept, i] = x[i]
    if ctl.n_dense > 0:
        for i in range(ns):
            out.dense[kept * ctl.n_dense, i] = x[i]
    if ctl.tangent:
        J = wk.J
        for i in range(ns):
            for jj in range(ns):
                J[i, jj] = 1.0 if i == jj else 0.0


# --- no switch: advance to the next grid point -----------------------------------------------
@inlined
def _advance(tab, wk, seg, tb, final):
    """The interval end becomes the next start; False (state in ``final``) on a runaway."""
    U, sw = wk.U, tab.sw
    for q in range(sw.shape[0]):
        i = sw[q]
        U[_UA, i] = U[_UB, i]
        U[_VA, i] = U[_VB, i]
        U[_AA, i] = U[_AB, i]
        U[_MA, i] = U[_MB, i]
        wk.fresh[i] = False
        if not abs(U[_UB, i]) <= RUNAWAY_LIMIT:  # also catches NaN
            _state(seg, tb, final)
            return False
    return True


# --- switches at t_hit (all elements crossing within round-off of it) ------------------------
@inlined
def _switches(tab, ctl, out, wk, kp, kept, seg, t_hit, t_eta, Eh_hit, ET_hit, n_events,
              ev_period, n_log, lev):  # fmt: skip
    """Switch every element crossing at t_hit and start the new regime's segment there, at
    stiffness level ``lev`` (a stiffness switch at t_hit changes it; none crossing then: a
    time event only, the state passes unchanged).

    Returns (status, segment, n_events, ev_period, n_log, Eh_a, ET_a): SUCCESS, or
    MAX_EVENTS / CHATTER (state in out.final) when a budget is spent; the new regime's
    segment from t_hit and the phasors at t_hit.
    """
    T, Mt, gap = tab.T, tab.Mt, tab.gap
    xa, Z, zone, th_el, side_el, fresh = wk.xa, wk.Z, wk.zone, wk.th_el, wk.side_el, wk.fresh
    counters, ev_t, ev_i = out.counters, out.ev_t, out.ev_i
    at_root = t_eta == t_hit
    if at_root:  # the root finder's Taylor sum gave the modal state there
        _to_state(seg, _EHIT, xa)
    else:
        _state(seg, t_hit, xa)
    if ctl.tangent and kept >= 0:
        _propagate_tangent(seg, t_hit - seg.tau_s, wk.J, wk.tmpc, wk.tmpr)
    tol = t_hit + _TIME_ROUNDOFF * (1.0 + T)
    if ctl.mirror:
        # on the mirror subspace the two bearings switch together, on mirrored sides
        if th_el[0] <= tol and th_el[1] > tol:
            th_el[1] = t_hit
            side_el[1] = 1 - side_el[0]
        elif th_el[1] <= tol and th_el[0] > tol:
            th_el[0] = t_hit
            side_el[0] = 1 - side_el[1]
    for e in range(zone.shape[0]):
        fresh[e] = False
        if th_el[e] > tol:
            continue
        side = side_el[e]
        xa[e] = gap[e] if side == 0 else -gap[e]
        old = zone[e]
        new = (1 if side == 0 else -1) if old == 0 else 0
        zone[e] = new
        fresh[e] = True
        counters[2] += 1
        n_events += 1
        ev_period += 1
        if kept >= 0:
            counters[4] += 1
            if n_log < ev_t.shape[0]:
                ev_t[n_log] = kp * T + t_hit
                ev_i[n_log, 0] = e
                ev_i[n_log, 1] = old
                ev_i[n_log, 2] = new
                n_log += 1
    if ctl.mirror:
        _project_mirror(xa)
    r = _regime(zone, tab.n_reg, lev)
    m = tab.nm[r]
    seg = _at(seg, r, m, t_hit)
    if at_root:  # (and the phasors)
        Eh_a = Eh_hit
        ET_a = ET_hit
    else:
        Eh_a, ET_a = _phasors(seg, t_hit)
    _start_segment(seg, xa, Eh_a, ET_a)
    if tab.grid_ok:
        for k in range(m):
            Z[_HOMG, k] = Z[_HOM, k] * cmath.exp(-Mt[r, _LAM, k] * t_hit)
    status = SUCCESS
    if n_events >= ctl.max_events:
        _copy(out.final, xa)
        status = MAX_EVENTS
    elif ev_period > ctl.chatter:
        _copy(out.final, xa)
        status = CHATTER
    return status, seg, n_events, ev_period, n_log, Eh_a, ET_a


# --- end of period: state at T, and the segment carried into the next period -----------------
@inlined
def _period_end(tab, ctl, out, wk, kept, seg, eph, epT):
    """x <- x(T) (projected on the mirror subspace), the per-period Jacobian of a kept
    period; False (state in out.final) on a runaway."""
    T, xa, x = tab.T, wk.xa, wk.x
    _state_carry(seg, T, tab.grid_ok, tab.Lg, tab.Pg, eph, epT, xa)
    ns = x.shape[0]
    for i in range(ns):
        if not abs(xa[i]) <= RUNAWAY_LIMIT:  # also catches NaN
            _copy(out.final, xa)
            return False
    if ctl.mirror:
        _project_mirror(xa)
    for i in range(ns):
        x[i] = xa[i]
    if ctl.tangent and kept >= 0:
        J = wk.J
        _propagate_tangent(seg, T - seg.tau_s, J, wk.tmpc, wk.tmpr)
        for i in range(ns):
            for jj in range(ns):
                out.jac[kept, i, jj] = J[i, jj]
    return True


#: the compiled kernel and its argument types, for compiled callers (see compiled_inputs)
kernel, Control, Outputs = _kernel, _Control, _Out
