"""Switching events of the exact kernel: where a switching function u_i(tau) -+ b_i of the
current segment crosses its boundary.

Per period a rigorous range bound may rule out every crossing (:func:`_no_crossing`);
otherwise the period is cut into ``n_sub`` sub-intervals and, per interval, the steps of
the main loop: the values (u, u', u'' and a bound on |u'''|) at its start
(:func:`_interval_start`) and end (:func:`_interval_end`), the grid skip over points no
boundary can reach (:func:`_grid_skip`), and the earliest crossing of every element
(:func:`_earliest_crossing`, per boundary :func:`_crossing`, with the root finders and
bounds of :mod:`.roots`). The work rows U are laid out in :mod:`.tables`.
"""

from __future__ import annotations

import math

from .._tables import (
    _B_CV,
    _B_RU,
    _B_RV,
    _B_VL,
    _LAM,
    _PAH,
    _PAT,
    _PUH,
    _PUT,
    _PVH,
    _PVT,
    _ZERO,
)
from ._jit import compiled, inlined
from .roots import (
    _guess_extremum,
    _guess_root,
    _hidden_crossing,
    _rates_at,
    _root_rate,
    _root_value,
    _side_bound,
)
from .segment import _extra_uva, _rate, _state
from .tables import (
    _AA,
    _AB,
    _EHIT,
    _EPH,
    _EROOT,
    _HOM,
    _HOMG,
    _MA,
    _MARGIN,
    _MB,
    _ON_BOUNDARY,
    _SAME_TIME,
    _UA,
    _UB,
    _VA,
    _VB,
)

_NONE, _LEAVING, _ROOT = 0, 1, 2  # outcomes of _crossing


# --- no boundary reachable by the segment, ever ----------------------------------------------
@compiled
def _no_crossing(seg, Vabs, Bt, switching, zone, gap):
    """True if no switching function of the segment's regime can reach a boundary, ever.

    Rigorous range bound of the closed form: u_i(t) = ubar_i + sum_k Re(V_ik (e^{lambda_k d}
    hom_k + periodic_k(t))) with |e^{lambda d}| <= 1 (Re lambda <= 0), so
    |u_i - ubar_i| <= sum_k |V_ik| (|hom_k| + |b+h_k| + |b-h_k| + |b+T_k| + |b-T_k|); the
    hom-free parts (Bt[r, 0] ubar, Bt[r, 1] bound) are tabulated per regime in run(). A
    drifting zero mode (constant forcing on lambda = 0) or a growing mode defeats the bound
    (Bt[r, 2] = 0). This is what makes no-impact responses cost one evaluation per period.
    """
    r, m, Mt, VW, Z = seg.r, seg.m, seg.Mt, seg.VW, seg.Z
    if Bt[r, 2, 0] == 0.0:
        return False
    n = switching.shape[0]
    for i in range(n):
        if not switching[i]:
            continue
        ubar = Bt[r, 0, i]
        bound = Bt[r, 1, i]
        for k in range(m):
            if Mt[r, _ZERO, k].real != 0.0:
                ubar += (VW[r, i, k] * Z[_HOM, k]).real
            else:
                bound += Vabs[r, i, k] * abs(Z[_HOM, k])
        margin = _MARGIN * (1.0 + gap[i] + abs(ubar))
        lo = ubar - bound - margin
        hi = ubar + bound + margin
        if zone[i] == 1 and not lo > gap[i]:
            return False
        if zone[i] == -1 and not hi < -gap[i]:
            return False
        if zone[i] == 0 and not (hi < gap[i] and lo > -gap[i]):
            return False
    return True


@compiled
def _sign_with_rate(g, gd, gdd):
    """Sign of g just after a point where g may be exactly zero (use the rates then)."""
    if g != 0.0:
        return 1.0 if g > 0.0 else -1.0
    if gd != 0.0:
        return 1.0 if gd > 0.0 else -1.0
    return 1.0 if gdd >= 0.0 else -1.0


# --- values at the interval start ------------------------------------------------------------
@inlined
def _interval_start(tab, wk, seg, Eh_a, ET_a, seg_new, ta):
    """U[_UA.._MA] at ta from the state xa (and, for a new segment, its coefficients C)."""
    r, m = seg.r, seg.m
    xa, xd, U, Z, Mt, VW, Bt = wk.xa, wk.xd, wk.U, wk.Z, tab.Mt, tab.VW, tab.Bt
    n = U.shape[1]
    if not tab.grid_ok:
        _rate(seg, xa, tab.Ac, tab.G, Eh_a.imag, ET_a.imag, xd, ta)
    for i in range(n):
        U[_UA, i] = xa[i]
        U[_VA, i] = xa[n + i]
        if not tab.switching[i]:
            continue
        if tab.grid_ok:  # u_i'' at ta from the switching row (the segment starts at ta)
            a = (Bt[r, _B_RV, i] + (Mt[r, _PAH, i] * Eh_a).real
                 + (Mt[r, _PAT, i] * ET_a).real)  # fmt: skip
            for k in range(m):
                a += (VW[r, n + i, k] * Mt[r, _LAM, k] * Z[_HOM, k]).real
            if wk.xh.shape[1] > 0:
                a += _extra_uva(seg, i, ta)[2]
            U[_AA, i] = a
        else:
            U[_AA, i] = xd[n + i]
        b = Bt[r, 4, i]  # bound on |u'''| from here on
        for k in range(m):
            b += Bt[r, _B_VL + k, i] * abs(Z[_HOM, k])
        U[_MA, i] = b
    if tab.grid_ok and seg_new:  # coefficients of the switching rows in this segment
        C, Cm, sw = wk.C, wk.Cm, tab.sw
        for q in range(sw.shape[0]):  # (the switching elements)
            i = sw[q]
            for k in range(m):
                hg = Z[_HOMG, k]
                C[0, i, k] = VW[r, i, k] * hg
                C[1, i, k] = VW[r, n + i, k] * hg
                C[2, i, k] = VW[r, n + i, k] * Mt[r, _LAM, k] * hg
                Cm[i, k] = Bt[r, _B_VL + k, i] * abs(hg)


# --- grid skip -------------------------------------------------------------------------------
@inlined
def _grid_skip(tab, wk, r, j, ta, dt_sub):
    """(jt, skipping): the next grid point to evaluate, past those no boundary can reach.

    Taylor with remainder: u(ta + x) = u + u' x + u'' x^2 / 2 + R, |R| <= M x^3 / 6 with
    M >= |u'''| for all later times of the segment (U[_MA]); _side_bound turns that into a
    bound for every x <= D on each side. The grid points before the first D that fails need
    no bracketing (most of a free flight or a contact).
    """
    jt = j + 1
    skipping = False
    if tab.grid_ok and tab.Bt[r, 3, 0] != 0.0:
        U, zone, gap, sw = wk.U, wk.zone, tab.gap, tab.sw
        n_sub = tab.n_sub
        jn = j
        while jn < n_sub:
            D = (jn + 1) * dt_sub - ta
            ok = True
            for q in range(sw.shape[0]):  # (the switching elements)
                i = sw[q]
                u, v, a, M3 = U[_UA, i], U[_VA, i], U[_AA, i], U[_MA, i]
                margin = _MARGIN * (1.0 + gap[i])
                if zone[i] != -1:  # stays above -b (zone 0) or +b (zone 1)
                    b_lo = -gap[i] if zone[i] == 0 else gap[i]
                    ok = _side_bound(u - b_lo, v, a, M3, D)[0] > margin
                if ok and zone[i] != 1:  # stays below +b (zone 0) or -b (zone -1)
                    b_hi = gap[i] if zone[i] == 0 else -gap[i]
                    ok = _side_bound(b_hi - u, -v, -a, M3, D)[0] > margin
                if not ok:
                    break
            if not ok:
                break
            jn += 1
        if jn > j:
            jt = jn
            skipping = True
    return jt, skipping


# --- values at the interval end --------------------------------------------------------------
@inlined
def _interval_end(tab, wk, seg, jt, tb, eph, epT):
    """U[_UB.._MB] at grid point jt (time tb).

    (u, u', u'') of the switching coordinates and the bound on |u'''| after it: physical
    rows of the particular solution plus the segment's coefficients C times the tabulated
    exp(lambda t_j), no exponential and no modal state. Without the grid tables: the state
    from the closed form.
    """
    r, m = seg.r, seg.m
    U, Mt, Bt = wk.U, tab.Mt, tab.Bt
    if tab.grid_ok:
        C, Cm, Lg, Lga, sw = wk.C, wk.Cm, tab.Lg, tab.Lga, tab.sw
        Eh = tab.Pg[0, jt] * eph
        ET = tab.Pg[1, jt] * epT
        for q in range(sw.shape[0]):  # (the switching elements)
            i = sw[q]
            u = (Bt[r, 0, i] + Bt[r, _B_RU, i] * tb + (Mt[r, _PUH, i] * Eh).real
                 + (Mt[r, _PUT, i] * ET).real)  # fmt: skip
            v = (Bt[r, _B_CV, i] + Bt[r, _B_RV, i] * tb + (Mt[r, _PVH, i] * Eh).real
                 + (Mt[r, _PVT, i] * ET).real)  # fmt: skip
            a = (Bt[r, _B_RV, i] + (Mt[r, _PAH, i] * Eh).real
                 + (Mt[r, _PAT, i] * ET).real)  # fmt: skip
            b = Bt[r, 4, i]
            for k in range(m):
                L = Lg[r, jt, k]
                u += (C[0, i, k] * L).real
                v += (C[1, i, k] * L).real
                a += (C[2, i, k] * L).real
                b += Cm[i, k] * Lga[r, jt, k]
            if wk.xh.shape[1] > 0:
                du, dv, da = _extra_uva(seg, i, tb)
                u += du
                v += dv
                a += da
            U[_UB, i] = u
            U[_VB, i] = v
            U[_AB, i] = a
            U[_MB, i] = b
    else:
        xt, xd = wk.xt, wk.xd
        om_h, om_T = seg.om_h, seg.om_T
        psi_h, psi_T = seg.psi_h, seg.psi_T
        _state(seg, tb, xt)
        _rate(seg, xt, tab.Ac, tab.G, math.sin(om_h * tb + psi_h), math.sin(om_T * tb + psi_T),
              xd, tb)  # fmt: skip
        n = U.shape[1]
        for i in range(n):
            U[_UB, i] = xt[i]
            U[_VB, i] = xt[n + i]
            U[_AB, i] = xd[n + i]


# --- brackets: earliest crossing of every element in (ta, tb] --------------------------------
@inlined
def _earliest_crossing(tab, wk, counters, seg, ta, tb, skipping, Eh_hit, ET_hit):
    """(t_hit, t_eta, Eh_hit, ET_hit): the earliest switch in (ta, tb] (2T when none).

    Per switching element, th_el / side_el get its earliest crossing and the boundary
    crossed; t_eta is the time at which Z[_EHIT] holds the modal state from the root
    finder's Taylor sum (3T when none), Eh_hit, ET_hit the phasors there.
    """
    T, m = tab.T, seg.m
    th_el, side_el, sw, Z = wk.th_el, wk.side_el, tab.sw, wk.Z
    t_hit = 2.0 * T
    t_eta = 3.0 * T  # time at which Z[_EHIT] holds the modal state (none yet)
    for q in range(sw.shape[0]):
        i = sw[q]
        th_el[i] = 2.0 * T
        if skipping:
            continue
        for side in range(2):  # 0: boundary +b (u - b), 1: boundary -b (u + b)
            if wk.zone[i] == 1 and side == 1:
                continue
            if wk.zone[i] == -1 and side == 0:
                continue
            what, th, have_eta = _crossing(tab, wk, counters, seg, i, side, ta, tb)
            if what == _LEAVING:
                th_el[i] = ta
                side_el[i] = side
                t_hit = ta
            elif what == _ROOT and th < th_el[i]:
                th_el[i] = th
                side_el[i] = side
                if have_eta and th < t_eta:
                    t_eta = th
                    for k in range(m):
                        Z[_EHIT, k] = Z[_EROOT, k]
                    Eh_hit = Z[_EPH, 0]
                    ET_hit = Z[_EPH, 1]
        if th_el[i] < t_hit:
            t_hit = th_el[i]
    return t_hit, t_eta, Eh_hit, ET_hit


@inlined
def _crossing(tab, wk, counters, seg, i, side, ta, tb):
    """(what, th, have_eta): the earliest crossing of boundary ``side`` by element i.

    ``what`` is _NONE (no crossing in (ta, tb]), _LEAVING (leaving its zone at ta) or _ROOT
    (a crossing at th; have_eta when the root finder left the modal state in Z[_EROOT]).
    """
    U, gap, stk = wk.U, tab.gap, wk.stk
    T, wjet = tab.T, tab.wjet
    rigorous = tab.grid_ok and tab.Bt[seg.r, 3, 0] != 0.0  # the |u'''| bound holds
    off = gap[i] if side == 0 else -gap[i]
    g0 = U[_UA, i] - off
    g1 = U[_UB, i] - off
    v0 = U[_VA, i]
    v1 = U[_VB, i]
    on_boundary = _ON_BOUNDARY * (1.0 + gap[i])
    if abs(g0) <= on_boundary:
        # on the boundary (just switched, or two elements switched together):
        # the side the motion goes to is given by the rates
        s0 = _sign_with_rate(0.0, v0, U[_AA, i])
        if v0 == 0.0:
            v0 = s0
    else:
        s0 = 1.0 if g0 > 0.0 else -1.0
    inside = -1.0 if (side == 0) == (wk.zone[i] == 0) else 1.0
    if s0 != inside and not wk.fresh[i]:
        # leaving its zone now, or already past the boundary by round-off
        # (it crossed together with an element that switched at ta, and the
        # two roots differ in the last bits): switch at ta
        return _LEAVING, ta, False
    lo = ta
    hi = tb
    a_lo = U[_AA, i]  # u'' at the bracket ends
    a_hi = U[_AB, i]
    found = False
    if s0 * g1 <= 0.0:
        found = True
    elif rigorous:
        # same sign at both ends: a double crossing or a touch inside is ruled
        # out, or bracketed, rigorously (Taylor bounds with the |u'''| bound,
        # which needs Re lambda <= 0 in the regime)
        gh0 = 0.0 if abs(g0) <= on_boundary else g0  # (on it)
        st = _hidden_crossing(seg, i, off, s0, ta, gh0, v0, U[_AA, i], tb, g1,
                              v1, U[_AB, i], U[_MA, i], T, stk)  # fmt: skip
        if st == 1:
            lo, g0, v0, a_lo = stk[0, 0], stk[0, 1], stk[0, 2], stk[0, 3]
            hi, g1, v1, a_hi = stk[0, 4], stk[0, 5], stk[0, 6], stk[0, 7]
            found = True
        elif st == 2:
            counters[3] += 1  # a touch of the boundary within round-off
    else:
        # same sign: an extremum (sign change of u') may cross and return.
        # With u'(te) = 0 inside, |g(te) - g(end)| <= M d^2 / 2 from the
        # nearer end (d <= h/2), so a crossing needs min|g_end| <= M h^2 / 8,
        # M = max|u''| on the interval. M is bounded by the sum of the end
        # values (h is 1/16 of the fastest period: u'' cannot vanish at both
        # ends and peak between); a factor 2 of safety on top. (Used only
        # where the |u'''| bound is not formed or does not hold.)
        reach = (abs(U[_AA, i]) + abs(U[_AB, i])) * (tb - ta) ** 2 / 4.0
        if v0 * v1 < 0.0 and min(abs(g0), abs(g1)) <= reach:
            t0 = _guess_extremum(ta, tb, g0, v0, g1, v1)
            te = _root_rate(seg, i, ta, tb, v0, t0)
            xt = wk.xt
            _state(seg, te, xt)
            if s0 * (xt[i] - off) < 0.0:
                hi = te
                g1 = xt[i] - off
                v1 = 0.0
                found = True
    if not found:
        return _NONE, 0.0, False
    th = hi
    have_eta = False
    for _ in range(8):
        if abs(g0) <= on_boundary:
            # on the boundary at lo: iterate from the far end, away from it
            t0 = hi
        else:
            t0 = _guess_root(lo, hi, s0, g0, v0, g1, v1)
        th, have_eta = _root_value(seg, i, off, lo, hi, s0, t0, wjet)
        if not rigorous:
            break
        # the root is the earliest if g is strictly monotone on the bracket
        # (Taylor bounds on -s0 g' from both ends, |g'''| <= M), else if
        # (lo, th) has no sign change either (the rigorous test up to th)
        D = 0.5 * (hi - lo)
        M3 = U[_MA, i]
        w0 = -s0 * v0 + D * min(0.0, -s0 * a_lo) - M3 * D * D * 0.5
        w1 = -s0 * v1 + D * min(0.0, s0 * a_hi) - M3 * D * D * 0.5
        if (w0 > 0.0 and w1 > 0.0) or th - lo <= _SAME_TIME * (1.0 + T):
            break
        vt, at_ = _rates_at(seg, i, th)
        st = _hidden_crossing(seg, i, off, s0, lo, g0, v0, a_lo, th, 0.0, vt,
                              at_, M3, T, stk)  # fmt: skip
        if st != 1:
            if st == 2:
                counters[3] += 1  # a touch before the crossing: no switch
            # (the root's jet in Z was overwritten: recompute the state)
            th, have_eta = _root_value(seg, i, off, lo, hi, s0, th, wjet)
            break
        lo, g0, v0, a_lo = stk[0, 0], stk[0, 1], stk[0, 2], stk[0, 3]
        hi, g1, v1, a_hi = stk[0, 4], stk[0, 5], stk[0, 6], stk[0, 7]
    if th - ta <= _SAME_TIME * (1.0 + T):
        if wk.fresh[i]:
            counters[3] += 1  # grazing re-touch of the boundary just left
            return _NONE, 0.0, False
        th = ta  # crossing now (it missed a simultaneous switch by round-off)
        have_eta = False
    return _ROOT, th, have_eta
