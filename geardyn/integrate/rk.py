"""Compiled adaptive Dormand-Prince 8(5,3) back end with event location at every clearance.

Integrates the first-order form of eq. (3a) of Kahraman & Singh (1991), x = (q, q')::

    q'' = -Ci q' - Ki f(q) + F0i + Fhi Omega_h^2 sin(Omega_h t + phi_h) + FTi sin(Omega_T t + phi_T)

with the element laws (4)-(7) of :mod:`geardyn.model.elements`, for any law (the exact
rolling-element law (6) included), and optionally the variational equations
dX/dt = J(t, x) X, J = [[0, I], [-Ki diag(f'(q)), -Ci]].

Method
------
The pair is DOP853 (Hairer, Norsett & Wanner, *Solving ODEs I*, sec. II.10): order 8 with the
combined 5th/3rd-order error estimate and the 7th-order dense output. The coefficient tables
are SciPy's (``scipy.integrate._ivp.dop853_coefficients``), imported, never retyped; step,
error norm, step-size controller (safety 0.9, factors in [0.2, 10]) and initial step follow
``scipy.integrate._ivp.rk.DOP853`` and ``select_initial_step``. The whole integration runs
in one Numba kernel with preallocated buffers and integer status codes.

Clearance boundaries
--------------------
Every element with a clearance (dead zone, or Hertz law with a gap) has zones -1
(q < -b), 0 (|q| <= b), +1 (q > b). The current zone is part of the kernel state and each
zone's right-hand side is evaluated with the zone's own smooth law, extended beyond the zone
(the dead zone's q - b keeps its form below b; the free zone's force stays 0 beyond the gap),
so the stages of a step never see a kink and the pair keeps its order across switches. After
every accepted step the switching functions of the current zones are checked on the dense
output: the interpolant is sampled at ``_NSUB`` sub-intervals and, inside a sub-interval
without a sign change, an interior minimum of the switching function (a root of the
interpolated velocity) is located and tested, so a crossing and return within one step is
not missed. The earliest crossing is located to round-off with the Illinois method on the
interpolant, the step is truncated there, the zone is switched, the event logged and the
integrator restarts from the event point. The point kept is the bracket end just past the
boundary, so the new zone's switching function starts non-negative (no spurious re-trigger).
The Hertz law (6) is also non-smooth where further rolling elements enter contact
(q = b / cos alpha_r); those points are not events and are left to the error control.

Time and phase
--------------
Time is kept as the integer forcing-period index k and the local time tau in [0, T]; the
forcing phases are 2 pi frac(k Omega T / 2 pi) + Omega tau, with the integer cycle count of
each period snapped exactly, so long runs keep the phase to round-off. Steps are clamped to
the period end, so Poincare samples are step end points at exactly t = (n_transient + k) T;
dense samples come from the dense output.

Tangent dynamics
----------------
With ``job.tangent`` the 2n x 2n matrix X is integrated with the state during the kept
periods (reset to I at the start of each), and stored into ``jac[k]`` at each period end.
The clearance forces are continuous, so no saltation matrix is needed at switches. The
tangent components *are* in the error control: the error norm is the larger of the RMS
norms of the state part and of the tangent part, so the Jacobians are as accurate as the
state; the price is that a run with ``tangent=True`` takes other steps (results agree to
the tolerance, not bit for bit).

References
----------
A. Kahraman, R. Singh, J. Sound Vib. 144(3) (1991) 469-506.
E. Hairer, S. P. Norsett, G. Wanner, Solving Ordinary Differential Equations I (1993).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _dop

from ..model.elements import DEADZONE, HERTZ, element_force, element_stiffness
from ._common import (
    CHATTER,
    MAX_EVENTS,
    MAX_STEPS,
    RUNAWAY,
    RUNAWAY_LIMIT,
    STEP_TOO_SMALL,
    SUCCESS,
    CoreArrays,
    Job,
    KernelOutput,
)

__all__ = ["run"]

# -- DOP853 tables (SciPy's) ---------------------------------------------------------------
_NS = int(_dop.N_STAGES)  # 12 stages
_NX = int(_dop.N_STAGES_EXTENDED)  # 16 with the 3 extra dense-output stages
_NP = int(_dop.INTERPOLATOR_POWER)  # 7 interpolant coefficient rows
_A = np.ascontiguousarray(_dop.A, dtype=np.float64)
_B = np.ascontiguousarray(_dop.B, dtype=np.float64)
_C = np.ascontiguousarray(_dop.C, dtype=np.float64)
_E3 = np.ascontiguousarray(_dop.E3, dtype=np.float64)
_E5 = np.ascontiguousarray(_dop.E5, dtype=np.float64)
_D = np.ascontiguousarray(_dop.D, dtype=np.float64)

SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0
#: error-estimator order of DOP853 (the controller exponent is -1/8)
_ERR_ORDER = 7
#: sub-intervals of each step on which the switching functions are sampled
_NSUB = 8
_EPS = 2.220446049250313e-16
_TWO_PI = 2.0 * math.pi


# -- element laws per zone -----------------------------------------------------------------
@njit(cache=True)
def _switches(kind, gap):
    return kind == DEADZONE or (kind == HERTZ and gap > 0.0)


@njit(cache=True)
def _zone_of(kind, gap, u):
    if not _switches(kind, gap):
        return 0
    if u > gap:
        return 1
    if u < -gap:
        return -1
    return 0


@njit(cache=True)
def _force(kind, gap, expo, scale, nelem, zone, u):
    """Force of the zone's own smooth law, extended beyond the zone."""
    if _switches(kind, gap):
        if zone == 0:
            return 0.0
        if kind == DEADZONE:
            return u - zone * gap
    return element_force(kind, gap, expo, scale, nelem, u)


@njit(cache=True)
def _stiff(kind, gap, expo, scale, nelem, zone, u):
    if _switches(kind, gap):
        if zone == 0:
            return 0.0
        if kind == DEADZONE:
            return 1.0
    return element_stiffness(kind, gap, expo, scale, nelem, u)


# -- right-hand side -----------------------------------------------------------------------
@njit(cache=True)
def _rhs(tau, y, out, m, n, zone, Ci, Ki, F0i, Fhi, FTi, kind, gap, expo, scl, nelem,
         wh, wT, base_h, base_T, fq):  # fmt: skip
    """dy/dtau at local time tau; y = (q, q', X row-major) with m = 2n or 2n + (2n)^2."""
    sh = wh * wh * math.sin(wh * tau + base_h)
    sT = math.sin(wT * tau + base_T)
    for i in range(n):
        fq[i] = _force(kind[i], gap[i], expo[i], scl[i], nelem[i], zone[i], y[i])
    for i in range(n):
        acc = F0i[i] + Fhi[i] * sh + FTi[i] * sT
        for j in range(n):
            acc -= Ci[i, j] * y[n + j] + Ki[i, j] * fq[j]
        out[i] = y[n + i]
        out[n + i] = acc
    ns = 2 * n
    if m > ns:
        for i in range(n):
            fq[i] = _stiff(kind[i], gap[i], expo[i], scl[i], nelem[i], zone[i], y[i])
        for c in range(ns):
            for r in range(n):
                out[ns + r * ns + c] = y[ns + (n + r) * ns + c]
            for r in range(n):
                acc = 0.0
                for j in range(n):
                    acc -= Ki[r, j] * fq[j] * y[ns + j * ns + c] + Ci[r, j] * y[ns + (n + j) * ns + c]
                out[ns + (n + r) * ns + c] = acc


# -- dense output --------------------------------------------------------------------------
@njit(cache=True)
def _interp1(F, y_old, c, x):
    """Component c of the DOP853 interpolant at x = (tau - tau_old) / h (SciPy's recursion)."""
    v = 0.0
    for r in range(F.shape[0] - 1, -1, -1):
        v += F[r, c]
        if (F.shape[0] - 1 - r) % 2 == 0:
            v *= x
        else:
            v *= 1.0 - x
    return y_old[c] + v


@njit(cache=True)
def _root(F, y_old, c, s, off, lo, hi, flo, fhi, tol):
    """Illinois on g = s * interp_c + off over [lo, hi] with g(lo) >= 0 > g(hi); returns hi."""
    side = 0
    for _ in range(200):
        if hi - lo <= tol:
            break
        x = hi - fhi * (hi - lo) / (fhi - flo)
        if not (lo < x < hi):
            x = 0.5 * (lo + hi)
            if not (lo < x < hi):
                break
        g = s * _interp1(F, y_old, c, x) + off
        if g >= 0.0:
            if side == 1:
                fhi *= 0.5
            lo, flo, side = x, g, 1
        else:
            if side == -1:
                flo *= 0.5
            hi, fhi, side = x, g, -1
    return hi


@njit(cache=True)
def _crossing(F, y_old, n, i, s, off, best, tol):
    """Earliest x in (0, best) where g = s q_i + off becomes negative on the interpolant.

    Returns ``best`` when there is none. g >= 0 in the current zone.
    """
    xa = 0.0
    ga = s * y_old[i] + off
    da = s * _interp1(F, y_old, n + i, 0.0)
    for k in range(1, _NSUB + 1):
        xb = k / _NSUB
        if xa >= best:
            return best
        gb = s * _interp1(F, y_old, i, xb) + off
        db = s * _interp1(F, y_old, n + i, xb)
        if gb < 0.0:
            return min(best, _root(F, y_old, i, s, off, xa, xb, ga, gb, tol))
        if da < 0.0 and db > 0.0:
            # interior minimum of g: root of its derivative (the interpolated velocity)
            xm = _root(F, y_old, n + i, -s, 0.0, xa, xb, -da, -db, 1e-10)
            gm = s * _interp1(F, y_old, i, xm) + off
            if gm < 0.0:
                return min(best, _root(F, y_old, i, s, off, xa, xm, ga, gm, tol))
        xa, ga, da = xb, gb, db
    return best


@njit(cache=True)
def _boundary(zone, gap, side):
    """(s, off, to_zone) of boundary ``side`` (0 or 1) of ``zone``: g = s q + off."""
    if zone == 0:
        if side == 0:
            return -1.0, gap, 1
        return 1.0, gap, -1
    if zone == 1:
        return 1.0, -gap, 0
    return -1.0, -gap, 0


# -- the kernel ----------------------------------------------------------------------------
@njit(cache=True)
def _error_norm(K, h, y, y_new, lo, hi, rtol, atol, E3, E5):
    """SciPy's DOP853 error norm over components lo..hi-1."""
    e5 = 0.0
    e3 = 0.0
    for c in range(lo, hi):
        sc = atol + max(abs(y[c]), abs(y_new[c])) * rtol
        a5 = 0.0
        a3 = 0.0
        for j in range(E5.shape[0]):
            a5 += K[j, c] * E5[j]
            a3 += K[j, c] * E3[j]
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * (hi - lo))


@njit(cache=True)
def _kernel(Ci, Ki, F0i, Fhi, FTi, kind, gap, expo, scl, nelem, phi_h, phi_T,
            wh, wT, T, ch, cT, x0, n_transient, n_periods, n_dense, max_events, max_log,
            chatter, tangent, rtol, atol, h0, max_steps, A, B, C, E3, E5, D,
            poincare, dense, final, ev_t, ev_el, ev_from, ev_to, counters, jac):  # fmt: skip
    n = Ci.shape[0]
    ns = 2 * n
    mmax = ns + ns * ns if tangent else ns
    n_total = n_transient + n_periods
    nst = B.shape[0]
    K = np.zeros((A.shape[0], mmax))
    F = np.zeros((D.shape[0] + 3, mmax))
    y = np.zeros(mmax)
    y_new = np.zeros(mmax)
    ytmp = np.zeros(mmax)
    f = np.zeros(mmax)
    fq = np.zeros(n)
    zone = np.zeros(n, dtype=np.int64)
    any_switch = False
    for i in range(n):
        y[i] = x0[i]
        y[n + i] = x0[n + i]
        zone[i] = _zone_of(kind[i], gap[i], x0[i])
        any_switch = any_switch or _switches(kind[i], gap[i])
    status = SUCCESS
    kp = 0  # global period index
    tau = 0.0  # local time in the period
    m = ns
    n_ev = 0
    n_ev_period = 0
    n_log = 0
    n_kept_ev = 0
    steps = 0
    rejected = 0
    next_j = n_dense  # next dense sample index of the current period (n_dense = none)
    min_step = 10.0 * _EPS * T
    # -- start of period kp (also done at every period boundary below) --
    base_h = _TWO_PI * ((kp * ch) % 1.0) + phi_h
    base_T = _TWO_PI * ((kp * cT) % 1.0) + phi_T
    if n_transient == 0:
        poincare[0, :] = y[:ns]
        if n_dense > 0:
            dense[0, :] = y[:ns]
            next_j = 1
        if tangent:
            m = mmax
            for r in range(ns):
                for c in range(ns):
                    y[ns + r * ns + c] = 1.0 if r == c else 0.0
    _rhs(0.0, y, f, m, n, zone, Ci, Ki, F0i, Fhi, FTi, kind, gap, expo, scl, nelem,
         wh, wT, base_h, base_T, fq)  # fmt: skip
    # -- initial step (SciPy's select_initial_step, on the state part) --
    if h0 > 0.0:
        h_abs = min(h0, T)
    else:
        d0 = 0.0
        d1 = 0.0
        for c in range(ns):
            sc = atol + abs(y[c]) * rtol
            d0 += (y[c] / sc) ** 2
            d1 += (f[c] / sc) ** 2
        d0 = math.sqrt(d0 / ns)
        d1 = math.sqrt(d1 / ns)
        hh = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        hh = min(hh, T)
        for c in range(m):
            ytmp[c] = y[c] + hh * f[c]
        _rhs(hh, ytmp, y_new, m, n, zone, Ci, Ki, F0i, Fhi, FTi, kind, gap, expo, scl,
             nelem, wh, wT, base_h, base_T, fq)  # fmt: skip
        d2 = 0.0
        for c in range(ns):
            sc = atol + abs(y[c]) * rtol
            d2 += ((y_new[c] - f[c]) / sc) ** 2
        d2 = math.sqrt(d2 / ns) / hh
        if d1 <= 1e-15 and d2 <= 1e-15:
            h1 = max(1e-6, hh * 1e-3)
        else:
            h1 = (0.01 / max(d1, d2)) ** (1.0 / (_ERR_ORDER + 1))
        h_abs = min(100.0 * hh, h1, T)
    rejected_last = False
    expo_err = -1.0 / (_ERR_ORDER + 1)
    while kp < n_total:
        # ---- one attempted step from tau ----
        if steps + rejected >= max_steps:
            status = MAX_STEPS
            break
        at_end = h_abs >= T - tau
        h = T - tau if at_end else h_abs
        if not at_end and h < min_step:
            status = STEP_TOO_SMALL
            break
        for c in range(m):
            K[0, c] = f[c]
        for s in range(1, nst):
            for c in range(m):
                acc = 0.0
                for j in range(s):
                    acc += A[s, j] * K[j, c]
                ytmp[c] = y[c] + h * acc
            _rhs(tau + C[s] * h, ytmp, K[s], m, n, zone, Ci, Ki, F0i, Fhi, FTi, kind, gap,
                 expo, scl, nelem, wh, wT, base_h, base_T, fq)  # fmt: skip
        for c in range(m):
            acc = 0.0
            for j in range(nst):
                acc += B[j] * K[j, c]
            y_new[c] = y[c] + h * acc
        tau_end = T if at_end else tau + h
        _rhs(tau_end, y_new, K[nst], m, n, zone, Ci, Ki, F0i, Fhi, FTi, kind, gap, expo,
             scl, nelem, wh, wT, base_h, base_T, fq)  # fmt: skip
        err = _error_norm(K[: nst + 1], h, y, y_new, 0, ns, rtol, atol, E3, E5)
        if m > ns:
            err = max(err, _error_norm(K[: nst + 1], h, y, y_new, ns, m, rtol, atol, E3, E5))
        if not err < 1.0:
            fac = MIN_FACTOR
            if err == err:  # not NaN
                fac = max(MIN_FACTOR, SAFETY * err**expo_err)
            h_abs = h * fac
            rejected += 1
            rejected_last = True
            continue
        fac_raw = math.inf if err == 0.0 else SAFETY * err**expo_err
        fac = min(MAX_FACTOR, fac_raw)
        if rejected_last:
            fac = min(1.0, fac)
        if at_end:
            # a step cut short by the period end: keep the proposal unless the error of
            # the short step says it is too long (its growth factor is no guide)
            h_abs = min(h_abs, h * fac_raw)
        else:
            h_abs = h * fac
        rejected_last = False
        steps += 1
        # ---- dense output, needed for events and samples ----
        need_dense = any_switch or (next_j < n_dense and next_j * T / n_dense <= tau_end)
        if need_dense:
            for s in range(nst + 1, A.shape[0]):
                for c in range(m):
                    acc = 0.0
                    for j in range(s):
                        acc += A[s, j] * K[j, c]
                    ytmp[c] = y[c] + h * acc
                _rhs(tau + C[s] * h, ytmp, K[s], m, n, zone, Ci, Ki, F0i, Fhi, FTi, kind,
                     gap, expo, scl, nelem, wh, wT, base_h, base_T, fq)  # fmt: skip
            for c in range(m):
                dy = y_new[c] - y[c]
                F[0, c] = dy
                F[1, c] = h * K[0, c] - dy
                F[2, c] = 2.0 * dy - h * (K[nst, c] + K[0, c])
                for r in range(D.shape[0]):
                    acc = 0.0
                    for j in range(A.shape[0]):
                        acc += D[r, j] * K[j, c]
                    F[3 + r, c] = h * acc
        # ---- events: earliest boundary crossing of any element on the interpolant ----
        x_ev = 2.0
        el = -1
        to = 0
        if any_switch:
            tol = 4.0 * _EPS * (tau + h) / h
            for i in range(n):
                if not _switches(kind[i], gap[i]):
                    continue
                for side in range(2 if zone[i] == 0 else 1):
                    s, off, tz = _boundary(zone[i], gap[i], side)
                    xc = _crossing(F, y, n, i, s, off, x_ev, tol)
                    if xc < x_ev:
                        x_ev, el, to = xc, i, tz
        if el >= 0:
            # the interpolant at x_ev is past the boundary (g < 0 there, by the bracket), so
            # the new zone's switching function starts >= 0: no spurious re-trigger
            if x_ev < 1.0:
                tau_end = tau + x_ev * h
                if tau_end >= T:
                    tau_end = T
                else:
                    at_end = False
            for c in range(m):
                y_new[c] = _interp1(F, y, c, x_ev)
        # ---- dense samples in (tau, tau_end] ----
        while next_j < n_dense:
            tj = next_j * T / n_dense
            if tj > tau_end:
                break
            row = (kp - n_transient) * n_dense + next_j
            for c in range(ns):
                dense[row, c] = _interp1(F, y, c, (tj - tau) / h)
            next_j += 1
        # ---- accept ----
        bad = False
        for c in range(ns):
            v = y_new[c]
            if not (abs(v) <= RUNAWAY_LIMIT):
                bad = True
        for c in range(m):
            y[c] = y_new[c]
        tau = tau_end
        if bad:
            status = RUNAWAY
            break
        if el >= 0:
            n_ev += 1
            n_ev_period += 1
            if kp >= n_transient:
                n_kept_ev += 1
                if n_log < max_log:
                    ev_t[n_log] = kp * T + tau
                    ev_el[n_log] = el
                    ev_from[n_log] = zone[el]
                    ev_to[n_log] = to
                    n_log += 1
            zone[el] = to
            if n_ev > max_events:
                status = MAX_EVENTS
                break
            if n_ev_period > chatter:
                status = CHATTER
                break
            if not at_end:
                _rhs(tau, y, f, m, n, zone, Ci, Ki, F0i, Fhi, FTi, kind, gap, expo, scl,
                     nelem, wh, wT, base_h, base_T, fq)  # fmt: skip
        else:
            for c in range(m):
                f[c] = K[nst, c]
        if not at_end:
            continue
        # ---- end of period kp ----
        k = kp - n_transient
        if k >= 0 and tangent:
            for r in range(ns):
                for c in range(ns):
                    jac[k, r, c] = y[ns + r * ns + c]
        kp += 1
        tau = 0.0
        n_ev_period = 0
        if kp == n_total:
            break
        base_h = _TWO_PI * ((kp * ch) % 1.0) + phi_h
        base_T = _TWO_PI * ((kp * cT) % 1.0) + phi_T
        k = kp - n_transient
        if k >= 0:
            poincare[k, :] = y[:ns]
            if n_dense > 0:
                dense[k * n_dense, :] = y[:ns]
                next_j = 1
            if tangent:
                m = mmax
                for r in range(ns):
                    for c in range(ns):
                        y[ns + r * ns + c] = 1.0 if r == c else 0.0
        _rhs(0.0, y, f, m, n, zone, Ci, Ki, F0i, Fhi, FTi, kind, gap, expo, scl, nelem,
             wh, wT, base_h, base_T, fq)  # fmt: skip
    final[:] = y[:ns]
    counters[0] = steps
    counters[1] = rejected
    counters[2] = n_ev
    counters[3] = 0
    counters[4] = n_kept_ev
    return status, max(0, kp - n_transient), n_log


# -- Python wrapper ------------------------------------------------------------------------
def _cycles(omega: float, T: float) -> float:
    """Forcing cycles per sampling period, snapped to an integer when it is one."""
    c = omega * T / (2.0 * math.pi)
    r = round(c)
    return float(r) if abs(c - r) <= 1e-12 * max(1.0, abs(c)) else c


def run(core: CoreArrays, job: Job) -> KernelOutput:
    """Integrate eq. (3a) with DOP853 and event location; contract of ``_common.py``.

    Parameters
    ----------
    core : CoreArrays
        Arrays of the system (:func:`geardyn.model.core.core_arrays`).
    job : Job
        What to integrate and keep (built and validated by :func:`geardyn.simulate`).

    Returns
    -------
    KernelOutput
        ``poincare`` (n_periods, 2n), ``dense`` (n_periods * n_dense, 2n), ``final`` (2n,),
        event log trimmed to the switches logged, counters ``[steps (accepted), rejected,
        events, 0, events_kept]``, ``jac`` (n_periods, 2n, 2n) or (0, 2n, 2n), and
        ``periods_done``; rows past ``periods_done`` are zero when the run stopped early.
    """
    n = int(core.n)
    ns = 2 * n
    npk = int(job.n_periods)
    poincare = np.zeros((npk, ns))
    dense = np.zeros((npk * int(job.n_dense), ns))
    final = np.zeros(ns)
    nlog = int(job.max_log)
    ev_t = np.zeros(nlog)
    ev_el = np.zeros(nlog, dtype=np.int64)
    ev_from = np.zeros(nlog, dtype=np.int64)
    ev_to = np.zeros(nlog, dtype=np.int64)
    counters = np.zeros(5, dtype=np.int64)
    jac = np.zeros((npk if job.tangent else 0, ns, ns))
    T = float(job.T)
    status, done, n_log = _kernel(
        np.ascontiguousarray(core.Ci, dtype=np.float64),
        np.ascontiguousarray(core.Ki, dtype=np.float64),
        np.ascontiguousarray(core.F0i, dtype=np.float64),
        np.ascontiguousarray(core.Fhi, dtype=np.float64),
        np.ascontiguousarray(core.FTi, dtype=np.float64),
        np.ascontiguousarray(core.kind, dtype=np.int64),
        np.ascontiguousarray(core.gap, dtype=np.float64),
        np.ascontiguousarray(core.expo, dtype=np.float64),
        np.ascontiguousarray(core.scale, dtype=np.float64),
        np.ascontiguousarray(core.nelem, dtype=np.int64),
        float(core.phi_h), float(core.phi_T),
        float(job.omega_h), float(job.omega_T), T,
        _cycles(job.omega_h, T), _cycles(job.omega_T, T),
        np.ascontiguousarray(job.x0, dtype=np.float64),
        int(job.n_transient), npk, int(job.n_dense), int(job.max_events), nlog,
        int(job.chatter), bool(job.tangent), float(job.rtol), float(job.atol),
        float(job.h0), int(job.max_steps),
        _A, _B, _C, _E3, _E5, _D,
        poincare, dense, final, ev_t, ev_el, ev_from, ev_to, counters, jac,
    )  # fmt: skip
    return KernelOutput(
        status=int(status), poincare=poincare, dense=dense, final=final,
        ev_t=ev_t[:n_log].copy(), ev_el=ev_el[:n_log].copy(), ev_from=ev_from[:n_log].copy(),
        ev_to=ev_to[:n_log].copy(), counters=counters, jac=jac, periods_done=int(done),
    )  # fmt: skip
