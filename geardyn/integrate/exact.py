"""Exact event-driven solver for piecewise-linear systems (dead-zone mesh and bearings).

In each contact regime (every element in its negative / free / positive zone) eq. (3a) is
linear time-invariant with constant plus sinusoidal forcing,

    x' = A_r x + c_r + g_h sin(Omega_h t + phi_h) + g_T sin(Omega_T t + phi_T),

so between switches the solution is closed form. With A_r = V diag(lambda) V^-1 and modal
coordinates eta = V^-1 x, every mode is a scalar linear ODE

    eta_k' = lambda_k eta_k + c_k + gh_k sin(Omega_h t + psi_h) + gT_k sin(Omega_T t + psi_T)

with particular solution P_k(t) = -c_k / lambda_k (or c_k t when lambda_k = 0)
+ b+_k exp(i(Omega t + psi)) + b-_k exp(-i(Omega t + psi)), b+- = +-g / (2i (+-i Omega - lambda)),
and eta_k(t) = exp(lambda_k (t - t_s)) (eta_k(t_s) - P_k(t_s)) + P_k(t).

Switching times are roots of the smooth function u_i(t) -+ b_i of the closed form. Each
forcing period is cut into sub-intervals no longer than 1/16 of the fastest period present
(modes and excitations); in each sub-interval a root is bracketed by a sign change of the
switching function, and a possible double crossing (or a grazing touch) by a sign change of
its derivative: the extremum is located and tested. Roots are refined by safeguarded
Newton (derivative from the closed form) to round-off. The vector field is continuous across
every boundary (the element forces are continuous), so the state and the tangent flow pass
through a switch unchanged (no saltation); the per-period Jacobian is the product of the
regime propagators V exp(lambda d) V^-1.

There is no truncation error: the result is the accuracy reference for the RK solver.
Limits (checked before the kernel runs, see :func:`applicable`): each regime matrix must be
diagonalisable with a well-conditioned eigenbasis (an undamped free flight, zero stiffness and
zero damping on one coordinate, is a Jordan block), and no excitation frequency may coincide
with an undamped natural frequency of a regime. ``method="auto"`` falls back to RK there.
"""

from __future__ import annotations

import cmath
import math

import numpy as np
from numba import njit

from ..model.core import CoreArrays
from ..model.elements import DEADZONE, LINEAR
from ._common import (
    CHATTER,
    MAX_EVENTS,
    RUNAWAY,
    RUNAWAY_LIMIT,
    SUCCESS,
    Job,
    KernelOutput,
)

__all__ = ["run", "applicable", "regimes"]

_COND_LIMIT = 1e8  # eigenbasis condition number above which the closed form is refused
_SUBDIVISION = 16  # sub-intervals per fastest period


# ---------------------------------------------------------------------------------------------
# Python side: regime tables
# ---------------------------------------------------------------------------------------------
def _regime_index(zones) -> int:
    return int(sum((z + 1) * 3**i for i, z in enumerate(zones)))


def _zone_sets(core: CoreArrays):
    """All zone vectors: switching elements take -1, 0, 1; linear ones +1."""
    sets = [[0]]
    for i in range(core.n):
        choices = (-1, 0, 1) if core.kind[i] == DEADZONE else (1,)
        sets = [s + [z] for s in sets for z in choices]
    return [s[1:] for s in sets]


_EIG_CACHE: dict = {}
_EIG_CACHE_SIZE = 128


def _eigen_tables(core: CoreArrays):
    """Frequency-independent part of the regime tables (cached: a sweep reuses it)."""
    key = tuple(np.ascontiguousarray(a).tobytes() for a in (core.Ci, core.Ki, core.F0i,
                                                             core.gap, core.kind))  # fmt: skip
    hit = _EIG_CACHE.get(key)
    if hit is not None:
        return hit
    n = core.n
    ns = 2 * n
    R = 3**n
    V = np.zeros((R, ns, ns), complex)
    W = np.zeros((R, ns, ns), complex)
    A = np.zeros((R, ns, ns))
    c = np.zeros((R, ns))
    lam = np.zeros((R, ns), complex)
    cm = np.zeros((R, ns), complex)
    zero = np.zeros((R, ns), np.bool_)
    valid = np.zeros(R, np.bool_)
    problem = ""
    w_max = 0.0
    for zones in _zone_sets(core):
        r = _regime_index(zones)
        z = np.array(zones, float)
        Ar = np.zeros((ns, ns))
        Ar[:n, n:] = np.eye(n)
        Ar[n:, :n] = -core.Ki * np.abs(z)[None, :]
        Ar[n:, n:] = -core.Ci
        cr = np.zeros(ns)
        cr[n:] = core.F0i + core.Ki @ (z * core.gap)
        lr, Vr = np.linalg.eig(Ar)
        cond = np.linalg.cond(Vr)
        if not np.isfinite(cond) or cond > _COND_LIMIT:
            problem = problem or (
                f"regime {zones} is (nearly) defective (eigenbasis condition {cond:.3g}); "
                "typically an undamped free flight inside a clearance"
            )
            continue
        Wr = np.linalg.inv(Vr)
        w_max = max(w_max, float(np.max(np.abs(lr.imag))))
        V[r], W[r], A[r], c[r], lam[r], valid[r] = Vr, Wr, Ar, cr, lr, True
        cm[r] = Wr @ cr
        zero[r] = np.abs(lr) < 1e-13 * max(1.0, float(np.max(np.abs(lr))))
    tables = dict(V=V, W=W, A=A, c=c, lam=lam, cm=cm, zero=zero, valid=valid, w_max=w_max)
    if len(_EIG_CACHE) >= _EIG_CACHE_SIZE:
        _EIG_CACHE.pop(next(iter(_EIG_CACHE)))
    _EIG_CACHE[key] = (tables, problem)
    return tables, problem


def regimes(core: CoreArrays, omega_h: float, omega_T: float):
    """Tables of every contact regime: eigen-decomposition and particular-solution terms.

    Returns a dict of arrays indexed by regime number sum_i (z_i + 1) 3^i, and ``problem``,
    a message when the closed form does not apply (else ``""``).
    """
    eig, problem = _eigen_tables(core)
    n = core.n
    ns = 2 * n
    lam, W, valid = eig["lam"], eig["W"], eig["valid"]
    gh = np.zeros(ns)
    gT = np.zeros(ns)
    gh[n:] = core.Fhi * omega_h**2
    gT[n:] = core.FTi
    tables = dict(eig, gh=gh, gT=gT)
    w_max = eig["w_max"]
    scale = np.maximum(1.0, np.max(np.abs(lam), axis=1))  # (R,)
    for w, g, name in ((omega_h, gh, "h"), (omega_T, gT, "T")):
        gm = W @ g  # (R, ns) modal amplitudes
        den_p = 2j * (1j * w - lam)
        den_m = 2j * (-1j * w - lam)
        active = valid[:, None] & (gm != 0)
        if not problem and np.any(active & (np.abs(1j * w - lam) < 1e-10 * scale[:, None])):
            problem = (
                f"excitation frequency {w} coincides with an undamped natural frequency of a "
                "contact regime"
            )
        with np.errstate(divide="ignore", invalid="ignore"):
            tables["bp" + name] = np.where(active, gm / den_p, 0)
            tables["bm" + name] = np.where(active, -gm / den_m, 0)
        if np.any(g != 0):
            w_max = max(w_max, w)
    tables["w_max"] = max(w_max, 1e-3)
    return tables, problem


def applicable(core: CoreArrays, omega_h: float, omega_T: float) -> str:
    """``""`` when the exact solver applies to this system and frequency, else the reason."""
    return prepare(core, omega_h, omega_T)[1]


def prepare(core: CoreArrays, omega_h: float, omega_T: float):
    """(tables, problem): the regime tables, or the reason the exact solver does not apply."""
    if np.any((core.kind != LINEAR) & (core.kind != DEADZONE)):
        return None, "the exact rolling-element bearing law is not piecewise linear"
    return regimes(core, omega_h, omega_T)


def _mirror_invariant(core: CoreArrays, x0) -> bool:
    """True if the 3-DOF system is mirror-symmetric and x0 lies on its invariant subspace.

    With identical bearings (kappa11 = kappa22, kappa13 = kappa23, zeta11 = zeta22,
    zeta13 = zeta23, F_b1 = F_b2, same clearance) eq. (3a) is equivariant under
    S: (y_g1, y_g2, p) -> (-y_g2, -y_g1, p), so a motion that starts with y_g1 = -y_g2 keeps
    it for ever (the paper's "y_g1a = y_g2a for a one-to-one gear ratio"). Round-off of the
    modal arithmetic (the eigenvectors are not exactly S-symmetric) would leave that
    subspace at 1e-14 and, where the symmetric orbit is transversally unstable (Fig. 12),
    grow; the kernel projects back onto it at every switch and period end, which is what
    the exact flow does. RK keeps it without help (its arithmetic is mirror-symmetric).
    """
    if core.n != 3:
        return False
    S = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    for Mx in (core.Ci, core.Ki):
        if not np.allclose(S @ Mx, Mx @ S, rtol=0.0, atol=1e-14 * (1.0 + np.abs(Mx).max())):
            return False
    for v in (core.F0i, core.Fhi, core.FTi):
        if not np.allclose(S @ v, v, rtol=0.0, atol=1e-14 * (1.0 + np.abs(v).max())):
            return False
    if core.kind[0] != core.kind[1] or core.gap[0] != core.gap[1]:
        return False
    x0 = np.asarray(x0)
    return bool(x0[0] == -x0[1] and x0[3] == -x0[4])


@njit(cache=True)
def _project_mirror(x):
    """x <- (x + S x) / 2 on the mirror-invariant subspace y_g1 = -y_g2."""
    y = 0.5 * (x[0] - x[1])
    x[0] = y
    x[1] = -y
    v = 0.5 * (x[3] - x[4])
    x[3] = v
    x[4] = -v


def run(core: CoreArrays, job: Job, tables=None) -> KernelOutput:
    """Integrate ``job`` with the closed-form event-driven kernel.

    ``tables`` is the result of :func:`regimes` for this core and frequency, if the caller
    has it already (``simulate`` checks applicability with it).
    """
    tab, problem = tables if tables is not None else regimes(core, job.omega_h, job.omega_T)
    if problem:
        raise ValueError(f"the exact solver does not apply: {problem}; use method='rk'.")
    ns = 2 * core.n
    h_max = 2.0 * math.pi / tab["w_max"] / _SUBDIVISION
    n_sub = max(8, math.ceil(job.T / h_max))
    n_log = job.max_log
    poincare = np.zeros((job.n_periods, ns))
    dense = np.zeros((job.n_periods * job.n_dense, ns))
    final = np.zeros(ns)
    ev_t = np.zeros(n_log)
    ev_i = np.zeros((n_log, 3), np.int64)
    counters = np.zeros(5, np.int64)
    jac = np.zeros((job.n_periods if job.tangent else 0, ns, ns))
    switching = (core.kind == DEADZONE).astype(np.int64)
    mirror = _mirror_invariant(core, job.x0)
    # grid tables: exp(lambda t_j) and exp(i Omega t_j) at the bracketing grid t_j = j T / n_sub,
    # so that a grid evaluation needs no exponential (segments fold exp(-lambda t_s) into
    # their amplitudes); refused when exp(-lambda t_s) could overflow (|Re lambda| T > 600)
    tj = np.arange(n_sub + 1) * (job.T / n_sub)
    tj[-1] = job.T
    lam = tab["lam"]
    grid_ok = bool(np.max(np.abs(lam.real)) * job.T < 600.0)
    Lg = np.exp(lam[:, None, :] * tj[None, :, None]) if grid_ok else np.ones((1, 1, 1), complex)
    Ph = np.exp(1j * job.omega_h * tj)
    PT = np.exp(1j * job.omega_T * tj)
    # constant part of the particular solution, -c_k / lambda_k (the ramp rate c_k itself
    # for a zero mode), so the kernel divides nothing
    with np.errstate(divide="ignore", invalid="ignore"):
        pc = np.where(tab["zero"], tab["cm"], -tab["cm"] / np.where(tab["zero"], 1.0, lam))
    pc = np.where(tab["valid"][:, None], pc, 0)
    status, done, n_logged = _kernel(
        tab["V"], tab["W"], tab["A"], tab["c"], tab["lam"], pc,
        tab["bph"], tab["bmh"], tab["bpT"], tab["bmT"], tab["zero"], tab["gh"], tab["gT"],
        switching, core.gap, core.phi_h, core.phi_T,
        job.omega_h, job.omega_T, job.T, np.ascontiguousarray(job.x0, dtype=np.float64),
        job.n_transient, job.n_periods, job.n_dense, n_sub, job.max_events, job.chatter,
        job.tangent, poincare, dense, final, ev_t, ev_i, counters, jac, grid_ok, Lg, Ph, PT,
        mirror,
    )  # fmt: skip
    return KernelOutput(
        status=status, poincare=poincare, dense=dense, final=final,
        ev_t=ev_t[:n_logged], ev_el=ev_i[:n_logged, 0], ev_from=ev_i[:n_logged, 1],
        ev_to=ev_i[:n_logged, 2], counters=counters, jac=jac, periods_done=done,
    )  # fmt: skip


# ---------------------------------------------------------------------------------------------
# Compiled kernel
# ---------------------------------------------------------------------------------------------
@njit(cache=True)
def _particular(r, tau, lam, cm, bph, bmh, bpT, bmT, zero, Eh, ET, out):
    """Modal particular solution P(tau) of regime r; Eh = exp(i(Om_h tau + psi_h)), ET alike.

    ``cm`` here is the kernel's constant table (see :func:`run`): -c_k / lambda_k for a
    decaying mode, the ramp rate c_k for a zero mode.
    """
    ns = lam.shape[1]
    Ehc = Eh.conjugate()  # |Eh| = |ET| = 1 (real frequencies)
    ETc = ET.conjugate()
    for k in range(ns):
        if zero[r, k]:
            p = cm[r, k] * tau
        else:
            p = cm[r, k]  # -c_k / lambda_k, precomputed (see run)
        out[k] = p + bph[r, k] * Eh + bmh[r, k] * Ehc + bpT[r, k] * ET + bmT[r, k] * ETc


@njit(cache=True)
def _state(r, tau, tau_s, hom, V, lam, cm, bph, bmh, bpT, bmT, zero, om_h, psi_h, om_T, psi_T,
           eta, x):  # fmt: skip
    """x(tau) of regime r from the homogeneous modal amplitudes ``hom`` fixed at tau_s."""
    ns = x.shape[0]
    Eh = cmath.exp(1j * (om_h * tau + psi_h))
    ET = cmath.exp(1j * (om_T * tau + psi_T))
    _particular(r, tau, lam, cm, bph, bmh, bpT, bmT, zero, Eh, ET, eta)
    d = tau - tau_s
    for k in range(ns):
        eta[k] += cmath.exp(lam[r, k] * d) * hom[k]
    _to_state(r, V, eta, x)


@njit(cache=True)
def _to_state(r, V, eta, x):
    """x = Re(V_r eta): modal to physical state."""
    ns = x.shape[0]
    for i in range(ns):
        s = 0.0
        for k in range(ns):
            s += (V[r, i, k] * eta[k]).real
        x[i] = s


@njit(cache=True)
def _coords_grid(r, j, tau, homg, V, lam, cm, bph, bmh, bpT, bmT, zero, Lg, Eh, ET, om_h, om_T,
                 switching, eta, etad, ub, vb, accb):  # fmt: skip
    """(u, u', u'') of every switching coordinate at grid point j, from the modal form.

    Only the rows the bracketing needs are formed (no full state, no exponential): modal
    state eta = P(t) + Lg homg and modal rate eta' = P'(t) + lambda Lg homg.
    """
    ns = eta.shape[0]
    n = ns // 2
    Ehc = Eh.conjugate()
    ETc = ET.conjugate()
    for k in range(ns):
        hk = Lg[r, j, k] * homg[k]
        if zero[r, k]:
            p = cm[r, k] * tau
            pd = cm[r, k]
        else:
            p = cm[r, k]
            pd = 0j
        ah = bph[r, k] * Eh
        bh = bmh[r, k] * Ehc
        aT = bpT[r, k] * ET
        bT = bmT[r, k] * ETc
        eta[k] = p + ah + bh + aT + bT + hk
        etad[k] = pd + 1j * om_h * (ah - bh) + 1j * om_T * (aT - bT) + lam[r, k] * hk
    for i in range(n):
        if not switching[i]:
            continue
        u = 0.0
        v = 0.0
        a = 0.0
        for k in range(ns):
            u += (V[r, i, k] * eta[k]).real
            v += (V[r, n + i, k] * eta[k]).real
            a += (V[r, n + i, k] * etad[k]).real
        ub[i] = u
        vb[i] = v
        accb[i] = a


@njit(cache=True)
def _rate(r, tau, x, A, c, gh, gT, om_h, psi_h, om_T, psi_T, xd):
    """x' = A_r x + c_r + forcing (real arithmetic)."""
    ns = x.shape[0]
    sh = math.sin(om_h * tau + psi_h)
    sT = math.sin(om_T * tau + psi_T)
    for i in range(ns):
        s = c[r, i] + gh[i] * sh + gT[i] * sT
        for j in range(ns):
            s += A[r, i, j] * x[j]
        xd[i] = s


@njit(cache=True)
def _start_segment(r, tau, x, W, lam, cm, bph, bmh, bpT, bmT, zero, om_h, psi_h, om_T, psi_T,
                   tmp, hom):  # fmt: skip
    """Homogeneous modal amplitudes hom = W x - P(tau) for a segment starting at tau."""
    ns = x.shape[0]
    Eh = cmath.exp(1j * (om_h * tau + psi_h))
    ET = cmath.exp(1j * (om_T * tau + psi_T))
    _particular(r, tau, lam, cm, bph, bmh, bpT, bmT, zero, Eh, ET, tmp)
    for k in range(ns):
        s = 0j
        for j in range(ns):
            s += W[r, k, j] * x[j]
        hom[k] = s - tmp[k]


@njit(cache=True)
def _no_crossing(r, hom, V, lam, cm, bph, bmh, bpT, bmT, zero, switching, zone, gap):
    """True if no switching function of regime r can reach a boundary, ever.

    Rigorous range bound of the closed form: u_i(t) = ubar_i + sum_k Re(V_ik (e^{lambda_k d}
    hom_k + periodic_k(t))) with |e^{lambda d}| <= 1 (Re lambda <= 0), so
    |u_i - ubar_i| <= sum_k |V_ik| (|hom_k| + |b+h_k| + |b-h_k| + |b+T_k| + |b-T_k|).
    A drifting zero mode (constant forcing on lambda = 0) or a growing mode defeats the bound.
    This is what makes no-impact responses cost one evaluation per period.
    """
    n = switching.shape[0]
    ns = 2 * n
    for k in range(ns):
        if lam[r, k].real > 0.0 or (zero[r, k] and cm[r, k] != 0.0):
            return False
    for i in range(n):
        if not switching[i]:
            continue
        ubar = 0.0
        bound = 0.0
        for k in range(ns):
            a = abs(V[r, i, k])
            if zero[r, k]:
                ubar += (V[r, i, k] * hom[k]).real
            else:
                ubar += (V[r, i, k] * cm[r, k]).real
                bound += a * abs(hom[k])
            bound += a * (abs(bph[r, k]) + abs(bmh[r, k]) + abs(bpT[r, k]) + abs(bmT[r, k]))
        margin = 1e-12 * (1.0 + gap[i] + abs(ubar))
        lo = ubar - bound - margin
        hi = ubar + bound + margin
        if zone[i] == 1 and not lo > gap[i]:
            return False
        if zone[i] == -1 and not hi < -gap[i]:
            return False
        if zone[i] == 0 and not (hi < gap[i] and lo > -gap[i]):
            return False
    return True


@njit(cache=True)
def _propagate_tangent(r, d, V, W, lam, J, tmpc, tmpr):
    """J <- Re(V exp(lambda d) W) J."""
    ns = J.shape[0]
    for i in range(ns):
        for j in range(ns):
            s = 0j
            for k in range(ns):
                s += V[r, i, k] * cmath.exp(lam[r, k] * d) * W[r, k, j]
            tmpc[i, j] = s
    for i in range(ns):
        for j in range(ns):
            s = 0.0
            for k in range(ns):
                s += tmpc[i, k].real * J[k, j]
            tmpr[i, j] = s
    J[:, :] = tmpr


@njit(cache=True)
def _sign_with_rate(g, gd, gdd):
    """Sign of g just after a point where g may be exactly zero (use the rates then)."""
    if g != 0.0:
        return 1.0 if g > 0.0 else -1.0
    if gd != 0.0:
        return 1.0 if gd > 0.0 else -1.0
    return 1.0 if gdd >= 0.0 else -1.0


@njit(cache=True)
def _dense_until(t_end, nd, n_dense, T, kept, r, tau_s, hom, V, lam, cm, bph, bmh, bpT, bmT,
                 zero, om_h, psi_h, om_T, psi_T, eta, xt, dense):  # fmt: skip
    """Store the dense samples j T / n_dense <= t_end (j >= nd) of the current segment."""
    while nd < n_dense and nd * T / n_dense <= t_end:
        _state(r, nd * T / n_dense, tau_s, hom, V, lam, cm, bph, bmh, bpT, bmT, zero, om_h,
               psi_h, om_T, psi_T, eta, xt)  # fmt: skip
        dense[kept * n_dense + nd, :] = xt
        nd += 1
    return nd


@njit(cache=True)
def _kernel(V, W, A, c, lam, cm, bph, bmh, bpT, bmT, zero, gh, gT, switching, gap,
            phi_h, phi_T, om_h, om_T, T, x0, n_transient, n_periods, n_dense, n_sub,
            max_events, chatter, tangent, poincare, dense, final, ev_t, ev_i, counters, jac,
            grid_ok, Lg, Ph, PT, mirror):  # fmt: skip
    n = switching.shape[0]
    ns = 2 * n
    x = x0.copy()
    xa = np.zeros(ns)
    xb = np.zeros(ns)
    xd = np.zeros(ns)
    xt = np.zeros(ns)
    eta = np.zeros(ns, np.complex128)
    hom = np.zeros(ns, np.complex128)
    homg = np.zeros(ns, np.complex128)  # hom * exp(-lambda t_s), for grid evaluations
    etad = np.zeros(ns, np.complex128)
    ua = np.zeros(n)  # switching coordinates, rates at the interval ends
    va = np.zeros(n)
    ub = np.zeros(n)
    vb = np.zeros(n)
    tmpc = np.zeros((ns, ns), np.complex128)
    tmpr = np.zeros((ns, ns))
    J = np.eye(ns)
    fresh = np.zeros(n, np.bool_)
    th_el = np.zeros(n)  # earliest crossing time of each element in the current interval
    side_el = np.zeros(n, np.int64)
    aa = np.zeros(n)  # accelerations of the coordinates at the interval ends
    ab = np.zeros(n)
    # initial zones
    zone = np.ones(n, np.int64)
    for i in range(n):
        if switching[i]:
            u, v = x[i], x[n + i]
            if u > gap[i] or (u == gap[i] and v > 0.0):
                zone[i] = 1
            elif u < -gap[i] or (u == -gap[i] and v < 0.0):
                zone[i] = -1
            else:
                zone[i] = 0
    n_total = n_transient + n_periods
    theta_h = 0.0
    theta_T = 0.0
    n_events = 0
    n_log = 0
    dt_sub = T / n_sub
    for kp in range(n_total):
        kept = kp - n_transient
        psi_h = theta_h + phi_h
        psi_T = theta_T + phi_T
        if kept >= 0:
            poincare[kept, :] = x
            if n_dense > 0:
                dense[kept * n_dense, :] = x
            if tangent:
                for i in range(ns):
                    for jj in range(ns):
                        J[i, jj] = 1.0 if i == jj else 0.0
        nd = 1  # next dense sample of this period (sample 0 is the period start)
        if kept < 0:
            nd = n_dense
        r = 0
        for i in range(n):
            r += (zone[i] + 1) * 3**i
        tau_s = 0.0
        _start_segment(r, 0.0, x, W, lam, cm, bph, bmh, bpT, bmT, zero, om_h, psi_h, om_T,
                       psi_T, eta, hom)  # fmt: skip
        eph = cmath.exp(1j * psi_h)
        epT = cmath.exp(1j * psi_T)
        if grid_ok:
            homg[:] = hom  # segment starts at 0: exp(-lambda 0) = 1
        ta = 0.0
        xa[:] = x
        for i in range(n):
            fresh[i] = False  # True for elements that switched at ta (function zero there)
        ev_period = 0
        a_valid = False
        end_full = True  # xa holds the full state at ta
        j = 0
        safe = _no_crossing(r, hom, V, lam, cm, bph, bmh, bpT, bmT, zero, switching, zone, gap)
        while j < n_sub:
            if safe:
                # no boundary reachable in this regime: jump to the end of the period
                nd = _dense_until(T, nd, n_dense, T, kept, r, tau_s, hom, V, lam, cm, bph,
                                  bmh, bpT, bmT, zero, om_h, psi_h, om_T, psi_T, eta, xt,
                                  dense)  # fmt: skip
                _state(r, T, tau_s, hom, V, lam, cm, bph, bmh, bpT, bmT, zero, om_h, psi_h,
                       om_T, psi_T, eta, xa)  # fmt: skip
                counters[0] += 1
                end_full = True
                break
            tb = (j + 1) * dt_sub
            if j + 1 == n_sub:
                tb = T
            if grid_ok:
                _coords_grid(r, j + 1, tb, homg, V, lam, cm, bph, bmh, bpT, bmT, zero, Lg,
                             Ph[j + 1] * eph, PT[j + 1] * epT, om_h, om_T, switching, eta,
                             etad, ub, vb, ab)  # fmt: skip
            else:
                _state(r, tb, tau_s, hom, V, lam, cm, bph, bmh, bpT, bmT, zero, om_h, psi_h,
                       om_T, psi_T, eta, xb)  # fmt: skip
                _rate(r, tb, xb, A, c, gh, gT, om_h, psi_h, om_T, psi_T, xd)
                for i in range(n):
                    ub[i] = xb[i]
                    vb[i] = xb[n + i]
                    ab[i] = xd[n + i]
            if not a_valid:  # values at ta (kept from the previous interval otherwise)
                _rate(r, ta, xa, A, c, gh, gT, om_h, psi_h, om_T, psi_T, xd)
                for i in range(n):
                    ua[i] = xa[i]
                    va[i] = xa[n + i]
                    aa[i] = xd[n + i]
            # --- earliest crossing of every element in (ta, tb] ------------------------------
            t_hit = 2.0 * T
            for i in range(n):
                th_el[i] = 2.0 * T
                if not switching[i]:
                    continue
                for side in range(2):  # 0: boundary +b (u - b), 1: boundary -b (u + b)
                    if zone[i] == 1 and side == 1:
                        continue
                    if zone[i] == -1 and side == 0:
                        continue
                    off = gap[i] if side == 0 else -gap[i]
                    g0 = ua[i] - off
                    g1 = ub[i] - off
                    v0 = va[i]
                    v1 = vb[i]
                    if abs(g0) <= 1e-15 * (1.0 + gap[i]):
                        # on the boundary (just switched, or two elements switched together):
                        # the side the motion goes to is given by the rates
                        s0 = _sign_with_rate(0.0, v0, aa[i])
                        if v0 == 0.0:
                            v0 = s0
                    else:
                        s0 = 1.0 if g0 > 0.0 else -1.0
                    inside = -1.0 if (side == 0) == (zone[i] == 0) else 1.0
                    if s0 != inside and not fresh[i]:
                        # leaving its zone now, or already past the boundary by round-off
                        # (it crossed together with an element that switched at ta, and the
                        # two roots differ in the last bits): switch at ta
                        th_el[i] = ta
                        side_el[i] = side
                        t_hit = ta
                        continue
                    lo = ta
                    hi = tb
                    found = False
                    if s0 * g1 <= 0.0:
                        found = True
                    else:
                        # same sign: an extremum (sign change of u') may cross and return.
                        # With u'(te) = 0 inside, |g(te) - g(end)| <= M d^2 / 2 from the
                        # nearer end (d <= h/2), so a crossing needs min|g_end| <= M h^2 / 8,
                        # M = max|u''| on the interval. M is bounded by the sum of the end
                        # values (h is 1/16 of the fastest period: u'' cannot vanish at both
                        # ends and peak between); a factor 2 of safety on top.
                        reach = (abs(aa[i]) + abs(ab[i])) * (tb - ta) ** 2 / 4.0
                        if v0 * v1 < 0.0 and min(abs(g0), abs(g1)) <= reach:
                            t0 = _guess_extremum(ta, tb, g0, v0, g1, v1)
                            te = _root_rate(r, i, ta, tb, v0, t0, tau_s, hom, V, A, c, lam,
                                            cm, bph, bmh, bpT, bmT, zero, gh, gT, om_h, psi_h,
                                            om_T, psi_T, eta, xt, xd)  # fmt: skip
                            _state(r, te, tau_s, hom, V, lam, cm, bph, bmh, bpT, bmT, zero,
                                   om_h, psi_h, om_T, psi_T, eta, xt)  # fmt: skip
                            if s0 * (xt[i] - off) < 0.0:
                                hi = te
                                g1 = xt[i] - off
                                v1 = 0.0
                                found = True
                    if not found:
                        continue
                    if abs(g0) <= 1e-15 * (1.0 + gap[i]):
                        # on the boundary at lo: Newton from the far end, away from that root
                        t0 = hi
                    else:
                        t0 = _guess_root(lo, hi, s0, g0, v0, g1, v1)
                    th = _root_value(r, i, off, lo, hi, s0, t0, tau_s, hom, V, lam, cm, bph,
                                     bmh, bpT, bmT, zero, om_h, psi_h, om_T, psi_T,
                                     eta)  # fmt: skip
                    if th - ta <= 1e-12 * (1.0 + T):
                        if fresh[i]:
                            counters[3] += 1  # grazing re-touch of the boundary just left
                            continue
                        th = ta  # crossing now (it missed a simultaneous switch by round-off)
                    if th < th_el[i]:
                        th_el[i] = th
                        side_el[i] = side
                if th_el[i] < t_hit:
                    t_hit = th_el[i]
            # dense samples of the current segment up to the switch (or the grid point)
            nd = _dense_until(min(t_hit, tb), nd, n_dense, T, kept, r, tau_s, hom, V, lam, cm,
                              bph, bmh, bpT, bmT, zero, om_h, psi_h, om_T, psi_T, eta, xt,
                              dense)  # fmt: skip
            if t_hit > T:
                # no switch: advance to the next grid point
                for i in range(n):
                    ua[i] = ub[i]
                    va[i] = vb[i]
                    aa[i] = ab[i]
                    fresh[i] = False
                    if not abs(ub[i]) <= RUNAWAY_LIMIT:  # also catches NaN
                        _state(r, tb, tau_s, hom, V, lam, cm, bph, bmh, bpT, bmT, zero, om_h,
                               psi_h, om_T, psi_T, eta, final)  # fmt: skip
                        return RUNAWAY, max(kept, 0), n_log
                a_valid = True
                counters[0] += 1
                ta = tb
                j += 1
                end_full = False
                continue
            # --- switches at t_hit (all elements crossing within round-off of it) ------------
            _state(r, t_hit, tau_s, hom, V, lam, cm, bph, bmh, bpT, bmT, zero, om_h, psi_h,
                   om_T, psi_T, eta, xa)  # fmt: skip
            if tangent and kept >= 0:
                _propagate_tangent(r, t_hit - tau_s, V, W, lam, J, tmpc, tmpr)
            if mirror:
                # on the mirror subspace the two bearings switch together, on mirrored sides
                tol = t_hit + 1e-13 * (1.0 + T)
                if th_el[0] <= tol and th_el[1] > tol:
                    th_el[1] = t_hit
                    side_el[1] = 1 - side_el[0]
                elif th_el[1] <= tol and th_el[0] > tol:
                    th_el[0] = t_hit
                    side_el[0] = 1 - side_el[1]
            for e in range(n):
                fresh[e] = False
                if th_el[e] > t_hit + 1e-13 * (1.0 + T):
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
            if mirror:
                _project_mirror(xa)
            r = 0
            for i in range(n):
                r += (zone[i] + 1) * 3**i
            ta = t_hit
            tau_s = t_hit
            a_valid = False
            end_full = True
            _start_segment(r, ta, xa, W, lam, cm, bph, bmh, bpT, bmT, zero, om_h, psi_h, om_T,
                           psi_T, eta, hom)  # fmt: skip
            if grid_ok:
                for k in range(ns):
                    homg[k] = hom[k] * cmath.exp(-lam[r, k] * ta)
            safe = _no_crossing(r, hom, V, lam, cm, bph, bmh, bpT, bmT, zero, switching, zone,
                                gap)  # fmt: skip
            if n_events >= max_events:
                final[:] = xa
                return MAX_EVENTS, max(kept, 0), n_log
            if ev_period > chatter:
                final[:] = xa
                return CHATTER, max(kept, 0), n_log
        # end of period
        if not end_full:  # the last grid step formed only the switching rows
            _state(r, T, tau_s, hom, V, lam, cm, bph, bmh, bpT, bmT, zero, om_h, psi_h, om_T,
                   psi_T, eta, xa)  # fmt: skip
        for i in range(ns):
            if not abs(xa[i]) <= RUNAWAY_LIMIT:  # also catches NaN
                final[:] = xa
                return RUNAWAY, max(kept, 0), n_log
        if mirror:
            _project_mirror(xa)
        x[:] = xa
        if tangent and kept >= 0:
            _propagate_tangent(r, T - tau_s, V, W, lam, J, tmpc, tmpr)
            jac[kept, :, :] = J
        theta_h = np.fmod(theta_h + om_h * T, 2.0 * math.pi)
        theta_T = np.fmod(theta_T + om_T * T, 2.0 * math.pi)
    final[:] = x
    return SUCCESS, n_periods, n_log


@njit(cache=True)
def _hermite(s, g0, d0, g1, d1):
    """Cubic Hermite interpolant on [0, 1] (d0, d1 = slopes times the interval) and slope."""
    s2 = s * s
    s3 = s2 * s
    H = (2 * s3 - 3 * s2 + 1) * g0 + (s3 - 2 * s2 + s) * d0
    H += (3 * s2 - 2 * s3) * g1 + (s3 - s2) * d1
    dH = (6 * s2 - 6 * s) * (g0 - g1) + (3 * s2 - 4 * s + 1) * d0 + (3 * s2 - 2 * s) * d1
    return H, dH


@njit(cache=True)
def _guess_root(lo, hi, s0, g0, v0, g1, v1):
    """Initial guess for the root in (lo, hi) from the Hermite cubic of the end data.

    Bisection on the cubic (no state evaluations), then two Newton steps on it; the true
    root finder then needs only a couple of closed-form evaluations. ``s0`` is the sign just
    after ``lo`` (g0 may be zero there).
    """
    h = hi - lo
    d0 = v0 * h
    d1 = v1 * h
    a = 0.0
    b = 1.0
    for _ in range(12):
        m = 0.5 * (a + b)
        H, _ = _hermite(m, g0, d0, g1, d1)
        if H * s0 > 0.0:
            a = m
        else:
            b = m
    s = 0.5 * (a + b)
    for _ in range(2):
        H, dH = _hermite(s, g0, d0, g1, d1)
        if dH == 0.0:
            break
        sn = s - H / dH
        if not (a <= sn <= b):
            break
        s = sn
    return lo + s * h


@njit(cache=True)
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


@njit(cache=True)
def _coord(r, i, tau, tau_s, hom, V, lam, cm, bph, bmh, bpT, bmT, zero, om_h, psi_h, om_T,
           psi_T, eta):  # fmt: skip
    """(u_i, u_i') at tau: the two rows of the closed form that a root search needs."""
    ns = eta.shape[0]
    n = ns // 2
    Eh = cmath.exp(1j * (om_h * tau + psi_h))
    ET = cmath.exp(1j * (om_T * tau + psi_T))
    _particular(r, tau, lam, cm, bph, bmh, bpT, bmT, zero, Eh, ET, eta)
    d = tau - tau_s
    u = 0.0
    ud = 0.0
    for k in range(ns):
        e = eta[k] + cmath.exp(lam[r, k] * d) * hom[k]
        u += (V[r, i, k] * e).real
        ud += (V[r, n + i, k] * e).real
    return u, ud


@njit(cache=True)
def _root_value(r, i, off, lo, hi, s0, t0, tau_s, hom, V, lam, cm, bph, bmh, bpT, bmT, zero,
                om_h, psi_h, om_T, psi_T, eta):  # fmt: skip
    """Root of g = u_i - off in (lo, hi] where g has sign s0 just after lo.

    Safeguarded Newton (rtsafe): Newton steps on the closed form (g' = u_i'), bisection
    whenever a step leaves the bracket. It stops when the step is below round-off, or when
    the quadratic-convergence estimate K dx^2 (K = |g''| / 2|g'| from the last two slopes)
    says the next step would be.
    """
    t = t0 if lo < t0 < hi else hi
    t_prev = t
    gd_prev = 0.0
    newton = False
    for _ in range(100):
        u, gd = _coord(r, i, t, tau_s, hom, V, lam, cm, bph, bmh, bpT, bmT, zero, om_h, psi_h,
                       om_T, psi_T, eta)  # fmt: skip
        g = u - off
        if abs(g) <= 2e-16 * (1.0 + abs(off)):  # at the round-off level of the closed form
            return t
        if g * s0 > 0.0:
            lo = t
        else:
            hi = t
        tn = t - g / gd if gd != 0.0 else 0.5 * (lo + hi)
        stepped = lo < tn < hi
        if not stepped:
            tn = 0.5 * (lo + hi)
        dx = abs(tn - t)
        tol = 2e-16 * max(abs(t), 1.0)
        if dx <= tol or hi - lo <= 2.0 * tol:
            return tn
        if stepped and newton and t != t_prev:
            K = abs((gd - gd_prev) / (t - t_prev)) / (2.0 * abs(gd))
            if K * dx * dx <= tol:
                return tn
        newton = stepped
        t_prev = t
        gd_prev = gd
        t = tn
    return t


@njit(cache=True)
def _root_rate(r, i, lo, hi, v0, t0, tau_s, hom, V, A, c, lam, cm, bph, bmh, bpT, bmT, zero, gh,
               gT, om_h, psi_h, om_T, psi_T, eta, xt, xd):  # fmt: skip
    """Root of u_i' in (lo, hi), where u_i' has sign of v0 at lo (an extremum of u_i)."""
    n = xt.shape[0] // 2
    t = t0 if lo < t0 < hi else 0.5 * (lo + hi)
    for _ in range(100):
        _state(r, t, tau_s, hom, V, lam, cm, bph, bmh, bpT, bmT, zero, om_h, psi_h, om_T,
               psi_T, eta, xt)  # fmt: skip
        v = xt[n + i]
        if v == 0.0:
            return t
        if v * v0 > 0.0:
            lo = t
        else:
            hi = t
        _rate(r, t, xt, A, c, gh, gT, om_h, psi_h, om_T, psi_T, xd)
        a = xd[n + i]
        tn = t - v / a if a != 0.0 else 0.5 * (lo + hi)
        if not (lo < tn < hi):
            tn = 0.5 * (lo + hi)
        if abs(tn - t) <= 2e-16 * max(abs(t), 1.0) or hi - lo <= 4e-16 * max(abs(hi), 1.0):
            return tn
        t = tn
    return t
