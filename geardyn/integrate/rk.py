"""Compiled adaptive Dormand-Prince 8(5,3) back end with event location at every clearance.

Integrates the first-order form of eq. (3a) of Kahraman & Singh (1991), x = (q, q')::

    q'' = -Ci q' - Ki f(q) + F0i + Fhi Omega_h^2 sin(Omega_h t + phi_h) + FTi sin(Omega_T t + phi_T)

with the element laws (4)-(7) of :mod:`geardyn.model.elements`, for any law (the exact
rolling-element law (6) included, and any user law given as compiled functions, see
:class:`~geardyn.model.elements.CompiledLaw`), and optionally the variational equations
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
A custom law with ``gap`` > 0 has the same three zones; each zone's piece is the user's
function inside the zone and its tangent at the zone's boundary beyond it (the boundary
values and one-sided slopes are computed once, when the law is built).

Custom laws
-----------
The compiled functions of :class:`~geardyn.model.elements.CompiledLaw` elements reach the
kernel as a tuple ``cf`` of six first-class function values, typed
``FunctionType(float64(float64))`` whatever the law (forces of elements 0..2, then their
slopes; unused slots hold a placeholder), and are called through their C wrapper addresses:
no Python call per step, and a single compiled specialisation for every custom law, so it
caches to disk like the rest. Without a custom law ``cf`` is None and the branch is pruned
at compile time, as for ``hz``: the builtin laws keep their own specialisations.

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

Mesh stiffness and transmission-error harmonics (issue 15)
----------------------------------------------------------
The mesh element's force is multiplied by k(t) (:class:`~geardyn.MeshStiffness`), in the
state equation and in the tangent dynamics alike (the column of Ki it meets is the mesh
column). The Fourier form is a smooth function of time in the right-hand side. The
rectangular form is a piecewise-constant *state* of the kernel, like a zone: its switch
times (tau crossing 0 and cr - 1, in mesh cycles) are breakpoints: a step never crosses
one, the level switches when a step ends on it, and the integrator restarts there. The
jump is at a fixed time, so the flow is continuous in the state and no saltation matrix is
needed. The switch positions are counted in mesh cycles from the period's start (an integer
cycle index and which of the two switches is next), so no switch is found twice or lost to
round-off; a switch within ``_SW_SNAP`` mesh cycles of a period end is left to the period
start, where the level is set from the phase afresh. A multi-harmonic transmission error
adds sum_l Fhl[l] (l Omega_h)^2 sin(l Omega_h t + phi_l), with each harmonic's phase
l theta_k + phi_l set at the start of each period. With a constant stiffness and a scalar
``Fah`` the arithmetic is the one of before, bit for bit.

Statuses
--------
Every kernel function is compiled with ``error_model="numpy"``: a division by zero gives
inf or NaN (which the error control rejects) instead of raising from the kernel, so every
failure ends as a status. MAX_EVENTS when the switch count reaches ``max_events`` (the
state is the one at that switch, as in the exact solver); CHATTER at more than ``chatter``
switches within one forcing period; RUNAWAY for a non-finite state or one beyond
``RUNAWAY_LIMIT``; STEP_TOO_SMALL when the step falls below 10 ulp of T or is NaN;
MAX_STEPS when accepted plus rejected steps reach ``max_steps``. Rejected steps with a
non-finite error estimate shrink by 0.2.

References
----------
A. Kahraman, R. Singh, J. Sound Vib. 144(3) (1991) 469-506.
E. Hairer, S. P. Norsett, G. Wanner, Solving Ordinary Differential Equations I (1993).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit
from scipy.integrate._ivp import dop853_coefficients as _dop

from ..model.elements import (
    CUSTOM,
    DEADZONE,
    HERTZ,
    element_force,
    element_stiffness,
    placeholder_function,
    quiet_function_types,
)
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
# Every array argument of a compiled call that is not inlined costs a reference-count
# increment and decrement (atomic operations, ~10 ns each here), so the hot functions take
# two arrays: the model vector ``Mo`` (layout in :func:`_pack`) and the work array W. ``hz``
# is None when no element uses the Hertz law (6): Numba then prunes that branch at compile
# time, which makes the piecewise-linear right-hand side several times faster (the mere
# presence of the Hertz loop in the hot function slows it), at the price of a second
# compiled specialisation.
@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _o(n, k):
    """Offset of block k of Mo: 0 Ci, 1 Ki (n x n each), then n-vectors 2 F0i, 3 Fhi, 4 FTi,
    5 gap, 6 expo, 7 scale, 8 kind, 9 nelem, 10-15 the edge data of custom laws (f(-gap),
    f(+gap), inner slopes at -gap, +gap, outer slopes at -gap, +gap), then 16 (``_OS``) the
    ``_NSC`` scalars (``_S*`` below: Omega_h, Omega_T, the phases of the current period, the
    stiffness kind, table sizes, the current rectangular level), the TE table (L rows of
    l, phi_l, the phase of the current period, Fhl[l] (n)), the Fourier stiffness table
    (L_k rows of a_j, phi_j, the phase of the current period) and n (last)."""
    return k * n * n if k < 2 else 2 * n * n + (k - 2) * n


#: blocks of Mo (offsets by :func:`_o`): the matrices, the n-vectors of the model, the edge
#: data of custom laws (two blocks each: at -gap, at +gap) and the scalars
_CI, _KI, _F0, _FH, _FT, _GAP, _EXPO, _SCALE, _KIND, _NELEM = range(10)
_EDGE_F, _EDGE_IN, _EDGE_OUT = 10, 12, 14  # f(+-gap), inner and outer slopes at +-gap
_OS = 16
# offsets within the scalar block
_S_OMH, _S_OMT, _S_PH, _S_PT, _S_TH, _S_KTK, _S_LTE, _S_LK, _S_KLEV = range(9)
_S_CR, _S_A, _S_PH0 = 9, 10, 11
_NSC = 12
#: a rectangular stiffness switch this close (in mesh cycles) to a period end, or to a
#: period start, belongs to it (the level is set from the phase at each period start)
_SW_SNAP = 1e-12


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _o_te(n):
    """Offset of the TE table in Mo (after the scalars)."""
    return _o(n, _OS) + _NSC


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _o_kt(n, lte):
    """Offset of the Fourier stiffness table in Mo."""
    return _o_te(n) + lte * (3 + n)


@njit(cache=True, nogil=True, error_model="numpy")
def _switches(kind, gap):
    return kind == DEADZONE or ((kind == HERTZ or kind == CUSTOM) and gap > 0.0)


@njit(cache=True, nogil=True, error_model="numpy")
def _zone_of(kind, gap, u):
    if not _switches(kind, gap):
        return 0
    if u > gap:
        return 1
    if u < -gap:
        return -1
    return 0


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _custom(Mo, n, i, zone, u, cf, stiffness):
    """Custom law of element i: the user's function inside the current zone, its tangent at
    the zone's boundary beyond it."""
    gap = Mo[_o(n, _GAP) + i]
    if gap > 0.0:
        b = 0.0
        if zone == 0:
            if u > gap:
                b, j = gap, 1
            elif u < -gap:
                b, j = -gap, 0
            else:
                j = -1
            k = _EDGE_IN
        else:
            j = 1 if zone == 1 else 0
            b = gap if zone == 1 else -gap
            if zone * (u - b) >= 0.0:
                j = -1
            k = _EDGE_OUT
        if j >= 0:
            slope = Mo[_o(n, k + j) + i]
            if stiffness:
                return slope
            return Mo[_o(n, _EDGE_F + j) + i] + slope * (u - b)
    if stiffness:
        return cf[3 + i](u)
    return cf[i](u)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _force(Mo, n, i, zone, u, hz, cf, stiffness):
    """Force (or its slope) of element i under its zone's own smooth law, extended beyond
    the zone."""
    kind = int(Mo[_o(n, _KIND) + i])
    if kind == DEADZONE:
        if zone == 0:
            return 0.0
        return 1.0 if stiffness else u - zone * Mo[_o(n, _GAP) + i]
    if cf is not None:
        if kind == CUSTOM:
            return _custom(Mo, n, i, zone, u, cf, stiffness)
    if kind != HERTZ or hz is None:
        return 1.0 if stiffness else u
    gap = Mo[_o(n, _GAP) + i]
    if gap > 0.0 and zone == 0:
        return 0.0
    expo, scl, nel = Mo[_o(n, _EXPO) + i], Mo[_o(n, _SCALE) + i], int(Mo[_o(n, _NELEM) + i])
    if stiffness:
        return element_stiffness(kind, gap, expo, scl, nel, u)
    return element_force(kind, gap, expo, scl, nel, u)


# -- right-hand side -----------------------------------------------------------------------
# Work array W: rows 0.._NX-1 the stages, then f (derivative at the current point), y,
# y_new, the stage argument, the element-force scratch, the zones (as floats) and the
# excitation scratch of a multi-harmonic TE.
_RF, _RY, _RYN, _RYT, _RQ, _RZ = _NX, _NX + 1, _NX + 2, _NX + 3, _NX + 4, _NX + 5
_RE = _NX + 6
_NW = _NX + 7


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _stiffness(Mo, n, tau):
    """k(t) of the mesh element at local time tau (1.0 for a constant stiffness)."""
    oph = _o(n, _OS)
    kk = int(Mo[oph + _S_KTK])
    if kk == 0:
        return 1.0
    if kk == 2:
        return Mo[oph + _S_KLEV]
    wh = Mo[oph + _S_OMH]
    ok = _o_kt(n, int(Mo[oph + _S_LTE]))
    k = 1.0
    for j in range(int(Mo[oph + _S_LK])):
        k += Mo[ok + 3 * j] * math.cos((j + 1) * wh * tau + Mo[ok + 3 * j + 2])
    return k


@njit(cache=True, nogil=True, error_model="numpy")
def _te_forcing(Mo, n, tau, W):
    """W[_RE, :n] = sum_l Fhl[l] (l Omega_h)^2 sin(l Omega_h tau + phase_l)."""
    oph = _o(n, _OS)
    wh = Mo[oph + _S_OMH]
    ot = _o_te(n)
    for i in range(n):
        W[_RE, i] = 0.0
    for r in range(int(Mo[oph + _S_LTE])):
        row = ot + r * (3 + n)
        lw = Mo[row] * wh
        sl = lw * lw * math.sin(lw * tau + Mo[row + 2])
        for i in range(n):
            W[_RE, i] += Mo[row + 3 + i] * sl


@njit(cache=True, nogil=True, error_model="numpy")
def _rhs(tau, W, src, dst, m, Mo, hz, cf):
    """W[dst] = dy/dtau (W[src]) at local time tau; y = (q, q', X row-major), m = 2n or
    2n + (2n)^2. Mo holds the model and the phases of the current period."""
    n = _n_of(Mo)
    oci, oki, of0, ofh, oft = _o(n, _CI), _o(n, _KI), _o(n, _F0), _o(n, _FH), _o(n, _FT)
    oph = _o(n, _OS)
    wh = Mo[oph + _S_OMH]
    sh = wh * wh * math.sin(wh * tau + Mo[oph + _S_PH])
    sT = math.sin(Mo[oph + _S_OMT] * tau + Mo[oph + _S_PT])
    multi = Mo[oph + _S_LTE] > 1.0
    if multi:
        _te_forcing(Mo, n, tau, W)
    kt = _stiffness(Mo, n, tau)
    for i in range(n):
        W[_RQ, i] = _force(Mo, n, i, int(W[_RZ, i]), W[src, i], hz, cf, False)
    W[_RQ, n - 1] *= kt  # the mesh element (p, the last coordinate): k(t) f_h(p)
    for i in range(n):
        if multi:
            acc = Mo[of0 + i] + W[_RE, i] + Mo[oft + i] * sT
        else:
            acc = Mo[of0 + i] + Mo[ofh + i] * sh + Mo[oft + i] * sT
        for j in range(n):
            acc -= Mo[oci + i * n + j] * W[src, n + j] + Mo[oki + i * n + j] * W[_RQ, j]
        W[dst, i] = W[src, n + i]
        W[dst, n + i] = acc
    ns = 2 * n
    if m > ns:
        for i in range(n):
            W[_RQ, i] = _force(Mo, n, i, int(W[_RZ, i]), W[src, i], hz, cf, True)
        W[_RQ, n - 1] *= kt
        for c in range(ns):
            for r in range(n):
                W[dst, ns + r * ns + c] = W[src, ns + (n + r) * ns + c]
            for r in range(n):
                acc = 0.0
                for j in range(n):
                    acc -= (Mo[oki + r * n + j] * W[_RQ, j] * W[src, ns + j * ns + c]
                            + Mo[oci + r * n + j] * W[src, ns + (n + j) * ns + c])  # fmt: skip
                W[dst, ns + (n + r) * ns + c] = acc


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _n_of(Mo):
    return int(Mo[Mo.shape[0] - 1])


# -- dense output --------------------------------------------------------------------------
@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _interp1(F, c, x):
    """Component c of the DOP853 interpolant at x = (tau - tau_old) / h (SciPy's recursion
    over F[0..6]; F[7] holds y_old)."""
    v = 0.0
    for r in range(_NP - 1, -1, -1):
        v += F[r, c]
        if (_NP - 1 - r) % 2 == 0:
            v *= x
        else:
            v *= 1.0 - x
    return F[_NP, c] + v


@njit(cache=True, nogil=True, error_model="numpy")
def _root(F, c, s, off, lo, hi, flo, fhi, tol):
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
        g = s * _interp1(F, c, x) + off
        if g >= 0.0:
            if side == 1:
                fhi *= 0.5
            lo, flo, side = x, g, 1
        else:
            if side == -1:
                flo *= 0.5
            hi, fhi, side = x, g, -1
    return hi


@njit(cache=True, nogil=True, error_model="numpy")
def _crossing(F, n, i, s, off, best, tol):
    """Earliest x in (0, best) where g = s q_i + off becomes negative on the interpolant.

    Returns ``best`` when there is none. g >= 0 in the current zone.
    """
    xa = 0.0
    ga = s * F[_NP, i] + off
    da = s * _interp1(F, n + i, 0.0)
    for k in range(1, _NSUB + 1):
        xb = k / _NSUB
        if xa >= best:
            return best
        gb = s * _interp1(F, i, xb) + off
        db = s * _interp1(F, n + i, xb)
        if gb < 0.0:
            return min(best, _root(F, i, s, off, xa, xb, ga, gb, tol))
        if da < 0.0 and db > 0.0:
            # interior minimum of g: root of its derivative (the interpolated velocity)
            xm = _root(F, n + i, -s, 0.0, xa, xb, -da, -db, 1e-10)
            gm = s * _interp1(F, i, xm) + off
            if gm < 0.0:
                return min(best, _root(F, i, s, off, xa, xm, ga, gm, tol))
        xa, ga, da = xb, gb, db
    return best


@njit(cache=True, nogil=True, error_model="numpy")
def _boundary(zone, gap, side):
    """(s, off, to_zone) of boundary ``side`` (0 or 1) of ``zone``: g = s q + off."""
    if zone == 0:
        if side == 0:
            return -1.0, gap, 1
        return 1.0, gap, -1
    if zone == 1:
        return 1.0, -gap, 0
    return -1.0, -gap, 0


# -- rectangular stiffness switches ----------------------------------------------------------
# The switches of period kp are counted in mesh cycles u from u0 = frac(kp ch) + phase0 at
# tau = 0: two pairs for frac(u) < cr - 1, one pair after; switch (m, 0) at u = m + cr - 1
# (to one pair), switch (m, 1) at u = m + 1 (to two pairs).
@njit(cache=True, nogil=True, error_model="numpy")
def _rect_start(Mo, n, kp, ch):
    """Level at the start of period kp; returns (u0, m, which) of the next switch."""
    oph = _o(n, _OS)
    cr, a = Mo[oph + _S_CR], Mo[oph + _S_A]
    u0 = (kp * ch) % 1.0 + Mo[oph + _S_PH0]
    m = float(math.floor(u0))
    f = u0 - m
    if f > 1.0 - _SW_SNAP:
        m += 1.0
        f = 0.0
    if f < cr - 1.0 - _SW_SNAP:
        Mo[oph + _S_KLEV] = 1.0 + a * (2.0 - cr)
        return u0, m, 0
    Mo[oph + _S_KLEV] = 1.0 - a * (cr - 1.0)
    return u0, m, 1


@njit(cache=True, nogil=True, error_model="numpy")
def _rect_time(Mo, n, u0, m, which, T):
    """Local time of switch (m, which) of the period, or 2 T when it is past the period end
    (within ``_SW_SNAP`` mesh cycles of it included)."""
    oph = _o(n, _OS)
    u = m + (Mo[oph + _S_CR] - 1.0 if which == 0 else 1.0)
    tm = _TWO_PI / Mo[oph + _S_OMH]
    tau = (u - u0) * tm
    if tau >= T - _SW_SNAP * tm:
        return 2.0 * T
    return tau


@njit(cache=True, nogil=True, error_model="numpy")
def _rect_switch(Mo, n, m, which):
    """Apply switch (m, which); returns the next (m, which)."""
    oph = _o(n, _OS)
    cr, a = Mo[oph + _S_CR], Mo[oph + _S_A]
    if which == 0:
        Mo[oph + _S_KLEV] = 1.0 - a * (cr - 1.0)
        return m, 1
    Mo[oph + _S_KLEV] = 1.0 + a * (2.0 - cr)
    return m + 1.0, 0


# -- the kernel's tables -------------------------------------------------------------------
class _Forcing(NamedTuple):
    """The sampling period and the excitations' cycles per period and phases."""

    T: float  # sampling (forcing) period
    ch: float  # Omega_h cycles per period (an integer when it is one, see _cycles)
    cT: float  # Omega_T cycles per period
    phi_h: float  # phases of the excitations at t = 0
    phi_T: float


class _Control(NamedTuple):
    """The job's counts, budgets and tolerances, as the kernel reads them."""

    n_transient: int
    n_periods: int
    n_dense: int
    max_events: int
    max_log: int
    chatter: int
    tangent: bool
    rtol: float
    atol: float
    h0: float  # initial step (0: SciPy's select_initial_step)
    max_steps: int


class _Tableau(NamedTuple):
    """The DOP853 coefficients (SciPy's)."""

    A: np.ndarray  # (16, 16) stages, the 3 extra dense-output stages included
    B: np.ndarray  # (12,) weights of the 8th-order solution
    C: np.ndarray  # (16,) nodes
    E3: np.ndarray  # (13,) error estimators of order 3 and 5
    E5: np.ndarray
    D: np.ndarray  # (4, 16) dense-output coefficients


_TABLEAU = _Tableau(A=_A, B=_B, C=_C, E3=_E3, E5=_E5, D=_D)


class _Out(NamedTuple):
    """Preallocated outputs the kernel writes (the fields of KernelOutput)."""

    poincare: np.ndarray  # (n_periods, ns)
    dense: np.ndarray  # (n_periods n_dense, ns)
    final: np.ndarray  # (ns,)
    ev_t: np.ndarray  # (max_log,)
    ev_el: np.ndarray  # (max_log,) int64
    ev_from: np.ndarray  # (max_log,) int64
    ev_to: np.ndarray  # (max_log,) int64
    counters: np.ndarray  # (5,) int64 steps, rejected, events, 0, events kept
    jac: np.ndarray  # (n_periods or 0, ns, ns)


# -- the kernel ----------------------------------------------------------------------------
@njit(cache=True, nogil=True, error_model="numpy")
def _error_norm(W, h, lo, hi, rtol, atol, E3, E5):
    """SciPy's DOP853 error norm over components lo..hi-1 (stages in W[0..12])."""
    e5 = 0.0
    e3 = 0.0
    for c in range(lo, hi):
        sc = atol + max(abs(W[_RY, c]), abs(W[_RYN, c])) * rtol
        a5 = 0.0
        a3 = 0.0
        for j in range(E5.shape[0]):
            a5 += W[j, c] * E5[j]
            a3 += W[j, c] * E3[j]
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    if e5 == 0.0:  # (also when e3 underflows: 0.01 e3 may be 0, and 0 / 0 is no norm)
        return 0.0
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * (hi - lo))


@njit(cache=True, nogil=True, error_model="numpy")
def _stages(W, tau, h, m, Mo, hz, cf, A, C, s0, s1):
    """Stages s0..s1-1 of the step of size h from W[_RY] (stage 0 = W[_RF] already in W[0])."""
    for s in range(s0, s1):
        for c in range(m):
            acc = 0.0
            for j in range(s):
                acc += A[s, j] * W[j, c]
            W[_RYT, c] = W[_RY, c] + h * acc
        _rhs(tau + C[s] * h, W, _RYT, s, m, Mo, hz, cf)


@njit(cache=True, nogil=True, error_model="numpy")
def _dense_coeffs(W, F, h, m, nst, D):
    """SciPy's Dop853DenseOutput coefficients F[0..6] from the 16 stages; F[7] = y_old."""
    for c in range(m):
        F[_NP, c] = W[_RY, c]
        dy = W[_RYN, c] - W[_RY, c]
        F[0, c] = dy
        F[1, c] = h * W[0, c] - dy
        F[2, c] = 2.0 * dy - h * (W[nst, c] + W[0, c])
        for r in range(D.shape[0]):
            acc = 0.0
            for j in range(D.shape[1]):
                acc += D[r, j] * W[j, c]
            F[3 + r, c] = h * acc


@njit(cache=True, nogil=True, error_model="numpy")
def _first_event(W, F, h, tau, Mo):
    """Earliest boundary crossing of any clearance element on the interpolant of the step:
    (x in (0, 1] or 2.0 when none, element, zone after)."""
    n = _n_of(Mo)
    x_ev = 2.0
    el = -1
    to = 0
    tol = 4.0 * _EPS * (tau + h) / h
    for i in range(n):
        gap = Mo[_o(n, _GAP) + i]
        if not _switches(int(Mo[_o(n, _KIND) + i]), gap):
            continue
        zi = int(W[_RZ, i])
        for side in range(2 if zi == 0 else 1):
            s, off, tz = _boundary(zi, gap, side)
            xc = _crossing(F, n, i, s, off, x_ev, tol)
            if xc < x_ev:
                x_ev, el, to = xc, i, tz
    return x_ev, el, to


@njit(cache=True, nogil=True, error_model="numpy")
def _initial_step(W, m, ns, T, Mo, hz, cf, rtol, atol):
    """SciPy's select_initial_step on the state part; W[_RF] holds f(0, y)."""
    d0 = 0.0
    d1 = 0.0
    for c in range(ns):
        sc = atol + abs(W[_RY, c]) * rtol
        d0 += (W[_RY, c] / sc) ** 2
        d1 += (W[_RF, c] / sc) ** 2
    d0 = math.sqrt(d0 / ns)
    d1 = math.sqrt(d1 / ns)
    hh = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    hh = min(hh, T)
    for c in range(m):
        W[_RYT, c] = W[_RY, c] + hh * W[_RF, c]
    _rhs(hh, W, _RYT, _RYN, m, Mo, hz, cf)
    d2 = 0.0
    for c in range(ns):
        sc = atol + abs(W[_RY, c]) * rtol
        d2 += ((W[_RYN, c] - W[_RF, c]) / sc) ** 2
    d2 = math.sqrt(d2 / ns) / hh
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, hh * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (_ERR_ORDER + 1))
    return min(100.0 * hh, h1, T)


@njit(cache=True, nogil=True, error_model="numpy")
def _start_period(W, Mo, kp, ch, cT, phi_h, phi_T, ns, tangent_on):
    """Phases of period kp (2 pi frac(k cycles) + phi), and X = I when the tangent starts."""
    n = ns // 2
    oph = _o(n, _OS)
    Mo[oph + _S_PH] = _TWO_PI * ((kp * ch) % 1.0) + phi_h
    Mo[oph + _S_PT] = _TWO_PI * ((kp * cT) % 1.0) + phi_T
    theta = _TWO_PI * ((kp * ch) % 1.0)
    Mo[oph + _S_TH] = theta
    lte = int(Mo[oph + _S_LTE])
    if lte > 1:
        ot = _o_te(n)
        for r in range(lte):
            row = ot + r * (3 + n)
            Mo[row + 2] = (Mo[row] * theta) % _TWO_PI + Mo[row + 1]
    if int(Mo[oph + _S_KTK]) == 1:
        ok = _o_kt(n, lte)
        for j in range(int(Mo[oph + _S_LK])):
            Mo[ok + 3 * j + 2] = ((j + 1) * theta) % _TWO_PI + Mo[ok + 3 * j + 1]
    if tangent_on:
        for r in range(ns):
            for c in range(ns):
                W[_RY, ns + r * ns + c] = 1.0 if r == c else 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def _kernel(Mo, hz, cf, frc, ctl, tb, out, x0):
    """DOP853 with event location over ``n_transient + n_periods`` forcing periods.

    Each iteration is one attempted step from tau, in named steps: its size
    (:func:`_step_size`), the step and its error (:func:`_attempt`), rejected
    (:func:`_shrunk_step`) or accepted (:func:`_next_step`); then the dense output, the
    earliest boundary crossing and the truncation there (:func:`_truncate_at_event`), the
    dense samples (:func:`_dense_samples`), the new state (:func:`_accept`), a switch
    (:func:`_log_event`), and at the period end its Jacobian and the next period
    (:func:`_begin_period`). The steps are inlined: one loop in machine code.
    """
    n = _n_of(Mo)
    ns = 2 * n
    T = frc.T
    mmax = ns + ns * ns if ctl.tangent else ns
    n_total = ctl.n_transient + ctl.n_periods
    nst = tb.B.shape[0]
    W = np.zeros((_NW, mmax))
    F = np.zeros((_NP + 1, mmax))
    any_switch = _initial_zones(W, Mo, n, x0)
    status = SUCCESS
    kp = 0  # global period index
    tau = 0.0  # local time in the period
    n_ev = 0
    n_ev_period = 0
    n_log = 0
    n_kept_ev = 0
    steps = 0
    rejected = 0
    min_step = 10.0 * _EPS * T
    expo_err = -1.0 / (_ERR_ORDER + 1)
    rect = int(Mo[_o(n, _OS) + _S_KTK]) == 2
    # m: components integrated (the tangent in the kept periods); next_j: next dense sample
    # of the current period (n_dense: none wanted); the next rectangular stiffness switch
    m, next_j, sw_u0, sw_m, sw_w, tau_sw = _begin_period(W, Mo, hz, cf, frc, ctl, out, 0,
                                                         ns, ns, mmax, rect)  # fmt: skip
    if ctl.h0 > 0.0:
        h_abs = min(ctl.h0, T)
    else:
        h_abs = _initial_step(W, m, ns, T, Mo, hz, cf, ctl.rtol, ctl.atol)
    rejected_last = False
    while kp < n_total:
        # ---- one attempted step from tau ----
        if steps + rejected >= ctl.max_steps:
            status = MAX_STEPS
            break
        if rect and tau_sw - tau <= min_step:
            # a stiffness switch closer than the shortest step (after an event just short
            # of it): switch here, a shift of < 10 ulp of T
            sw_m, sw_w = _rect_switch(Mo, n, sw_m, sw_w)
            tau_sw = _rect_time(Mo, n, sw_u0, sw_m, sw_w, T)
            _rhs(tau, W, _RY, _RF, m, Mo, hz, cf)
        h, at_end, at_sw, long_enough = _step_size(tau, h_abs, T, rect, tau_sw, min_step)
        if not long_enough:
            status = STEP_TOO_SMALL
            break
        tau_end = T if at_end else (tau_sw if at_sw else tau + h)
        err = _attempt(W, tau, h, tau_end, m, ns, nst, Mo, hz, cf, ctl, tb)
        if not err < 1.0:
            h_abs = _shrunk_step(h, err, expo_err)
            rejected += 1
            rejected_last = True
            continue
        h_abs = _next_step(h, h_abs, err, expo_err, rejected_last, at_end or at_sw)
        rejected_last = False
        steps += 1
        # ---- dense output, needed for events and samples; the earliest crossing ----
        el, to, tau_end, at_end, at_sw = _truncate_at_event(
            W, F, tau, h, tau_end, at_end, at_sw, m, nst, next_j, any_switch, Mo, hz, cf,
            frc, ctl, tb)  # fmt: skip
        next_j = _dense_samples(F, out.dense, next_j, ctl.n_dense, T, tau, tau_end, h,
                                (kp - ctl.n_transient) * ctl.n_dense, ns)  # fmt: skip
        bad = _accept(W, m, ns)
        tau = tau_end
        if bad:
            status = RUNAWAY
            break
        if at_sw:  # the step ended on the stiffness switch: the level jumps here
            sw_m, sw_w = _rect_switch(Mo, n, sw_m, sw_w)
            tau_sw = _rect_time(Mo, n, sw_u0, sw_m, sw_w, T)
        if el >= 0:
            n_ev += 1
            n_ev_period += 1
            if kp >= ctl.n_transient:
                n_kept_ev += 1
                n_log = _log_event(W, out, ctl, el, to, kp * T + tau, n_log)
            W[_RZ, el] = to
            if n_ev >= ctl.max_events:
                status = MAX_EVENTS
                break
            if n_ev_period > ctl.chatter:
                status = CHATTER
                break
            if not at_end:
                _rhs(tau, W, _RY, _RF, m, Mo, hz, cf)
        elif at_sw:
            _rhs(tau, W, _RY, _RF, m, Mo, hz, cf)
        else:
            for c in range(m):
                W[_RF, c] = W[nst, c]
        if not at_end:
            continue
        # ---- end of period kp ----
        if ctl.tangent:
            _store_jacobian(W, out.jac, kp - ctl.n_transient, ns)
        kp += 1
        tau = 0.0
        n_ev_period = 0
        if kp == n_total:
            break
        m, next_j, sw_u0, sw_m, sw_w, tau_sw = _begin_period(W, Mo, hz, cf, frc, ctl, out, kp,
                                                             ns, m, mmax, rect)  # fmt: skip
    out.final[:] = W[_RY, :ns]
    counters = out.counters
    counters[0] = steps
    counters[1] = rejected
    counters[2] = n_ev
    counters[3] = 0
    counters[4] = n_kept_ev
    return status, max(0, kp - ctl.n_transient), n_log


# -- the kernel's steps (inlined) ------------------------------------------------------------
_step = njit(cache=True, nogil=True, error_model="numpy", inline="always")


@_step
def _initial_zones(W, Mo, n, x0):
    """W[_RY] = x0 and the zones there; whether any element switches."""
    any_switch = False
    for i in range(n):
        W[_RY, i] = x0[i]
        W[_RY, n + i] = x0[n + i]
        kind, gap = int(Mo[_o(n, _KIND) + i]), Mo[_o(n, _GAP) + i]
        W[_RZ, i] = _zone_of(kind, gap, x0[i])
        any_switch = any_switch or _switches(kind, gap)
    return any_switch


@_step
def _begin_period(W, Mo, hz, cf, frc, ctl, out, kp, ns, m, mmax, rect):
    """Start period kp: the Poincare sample and dense sample 0 of a kept period (whose
    tangent is integrated: m = mmax), its phases, its first stiffness switch and f(0, y).

    Returns (m, next_j, sw_u0, sw_m, sw_w, tau_sw) (the switch (sw_m, sw_w) of phase sw_u0
    at tau_sw, 2T when none)."""
    n_dense = ctl.n_dense
    next_j = n_dense
    k = kp - ctl.n_transient
    if k >= 0:
        m = mmax
        out.poincare[k, :] = W[_RY, :ns]
        if n_dense > 0:
            out.dense[k * n_dense, :] = W[_RY, :ns]
            next_j = 1
    _start_period(W, Mo, kp, frc.ch, frc.cT, frc.phi_h, frc.phi_T, ns, k >= 0 and ctl.tangent)
    sw_u0, sw_m, sw_w, tau_sw = 0.0, 0.0, 0, 2.0 * frc.T
    if rect:
        n = ns // 2
        sw_u0, sw_m, sw_w = _rect_start(Mo, n, kp, frc.ch)
        tau_sw = _rect_time(Mo, n, sw_u0, sw_m, sw_w, frc.T)
    _rhs(0.0, W, _RY, _RF, m, Mo, hz, cf)
    return m, next_j, sw_u0, sw_m, sw_w, tau_sw


@_step
def _step_size(tau, h_abs, T, rect, tau_sw, min_step):
    """(h, at_end, at_sw, long_enough): the step from tau, clamped to the period end and,
    never past it, to the next stiffness switch; long_enough is False for a step below
    min_step that does not end the period (or a NaN step: it would loop forever)."""
    at_end = h_abs >= T - tau
    h = T - tau if at_end else h_abs
    at_sw = False
    if rect and tau + h > tau_sw:  # a step ends on a stiffness switch, never past it
        h = tau_sw - tau
        at_end = False
        at_sw = True
    long_enough = at_end or h >= min_step
    if not at_sw and tau + h >= T:  # rounding: a step reaching the period end ends it
        at_end = True
    return h, at_end, at_sw, long_enough


@_step
def _attempt(W, tau, h, tau_end, m, ns, nst, Mo, hz, cf, ctl, tb):
    """One DOP853 step of size h from W[_RY] (f there in W[_RF]): its stages, the new state
    W[_RYN], f there (stage nst) and the error norm (the larger of the state's and the
    tangent's)."""
    for c in range(m):
        W[0, c] = W[_RF, c]
    _stages(W, tau, h, m, Mo, hz, cf, tb.A, tb.C, 1, nst)
    for c in range(m):
        acc = 0.0
        for j in range(nst):
            acc += tb.B[j] * W[j, c]
        W[_RYN, c] = W[_RY, c] + h * acc
    _rhs(tau_end, W, _RYN, nst, m, Mo, hz, cf)
    err = _error_norm(W, h, 0, ns, ctl.rtol, ctl.atol, tb.E3, tb.E5)
    if m > ns:
        err = max(err, _error_norm(W, h, ns, m, ctl.rtol, ctl.atol, tb.E3, tb.E5))
    return err


@_step
def _shrunk_step(h, err, expo_err):
    """The next try after a rejected step (by 0.2 when the error is not finite)."""
    fac = MIN_FACTOR
    if err == err:  # not NaN
        fac = max(MIN_FACTOR, SAFETY * err**expo_err)
    return h * fac


@_step
def _next_step(h, h_abs, err, expo_err, rejected_last, cut):
    """The step proposed after an accepted step of size h (SciPy's controller).

    A step ``cut`` short by the period end (or a stiffness switch) keeps the proposal
    ``h_abs`` unless the error of the short step says it is too long (its growth factor is
    no guide)."""
    fac_raw = math.inf if err == 0.0 else SAFETY * err**expo_err
    fac = min(MAX_FACTOR, fac_raw)
    if rejected_last:
        fac = min(1.0, fac)
    if cut:
        return min(h_abs, h * fac_raw)
    return h * fac


@_step
def _truncate_at_event(W, F, tau, h, tau_end, at_end, at_sw, m, nst, next_j, any_switch, Mo,
                       hz, cf, frc, ctl, tb):  # fmt: skip
    """The dense output of the accepted step (when events or samples need it), and the
    earliest boundary crossing on it: (element or -1, zone after, tau_end, at_end, at_sw),
    the step truncated there and W[_RYN] the interpolant at the crossing.

    The interpolant there is past the boundary (g < 0, by the bracket), so the new zone's
    switching function starts >= 0: no spurious re-trigger."""
    T = frc.T
    n_dense = ctl.n_dense
    if any_switch or (next_j < n_dense and next_j * T / n_dense <= tau_end):
        _stages(W, tau, h, m, Mo, hz, cf, tb.A, tb.C, nst + 1, tb.A.shape[0])
        _dense_coeffs(W, F, h, m, nst, tb.D)
    el = -1
    to = 0
    x_ev = 1.0
    if any_switch:
        x_ev, el, to = _first_event(W, F, h, tau, Mo)
    if el >= 0:
        if x_ev < 1.0:
            tau_end = tau + x_ev * h
            at_sw = False
            at_end = tau_end >= T
            if at_end:
                tau_end = T
        for c in range(m):
            W[_RYN, c] = _interp1(F, c, x_ev)
    return el, to, tau_end, at_end, at_sw


@_step
def _dense_samples(F, dense, next_j, n_dense, T, tau, tau_end, h, row0, ns):
    """The dense samples j T / n_dense in (tau, tau_end] of the step (rows row0 + j);
    returns the next sample."""
    while next_j < n_dense:
        tj = next_j * T / n_dense
        if tj > tau_end:
            break
        row = row0 + next_j
        for c in range(ns):
            dense[row, c] = _interp1(F, c, (tj - tau) / h)
        next_j += 1
    return next_j


@_step
def _accept(W, m, ns):
    """W[_RY] = W[_RYN]; True when the new state is a runaway (or not finite)."""
    bad = False
    for c in range(ns):
        if not (abs(W[_RYN, c]) <= RUNAWAY_LIMIT):
            bad = True
    for c in range(m):
        W[_RY, c] = W[_RYN, c]
    return bad


@_step
def _log_event(W, out, ctl, el, to, t, n_log):
    """Log the switch of element el to zone ``to`` at time t (while the log has room)."""
    if n_log < ctl.max_log:
        out.ev_t[n_log] = t
        out.ev_el[n_log] = el
        out.ev_from[n_log] = int(W[_RZ, el])
        out.ev_to[n_log] = to
        n_log += 1
    return n_log


@_step
def _store_jacobian(W, jac, k, ns):
    """jac[k] = the tangent X at the end of kept period k (none in the transient)."""
    if k >= 0:
        for r in range(ns):
            for c in range(ns):
                jac[k, r, c] = W[_RY, ns + r * ns + c]


# -- Python wrapper ------------------------------------------------------------------------
def _cycles(omega: float, T: float) -> float:
    """Forcing cycles per sampling period, snapped to an integer when it is one."""
    c = omega * T / (2.0 * math.pi)
    r = round(c)
    return float(r) if abs(c - r) <= 1e-12 * max(1.0, abs(c)) else c


def _pack(core: CoreArrays, job: Job) -> np.ndarray:
    """The model vector Mo (layout in :func:`_o`)."""
    n = int(core.n)
    edges = np.zeros((6, n))
    for i, law in enumerate(core.laws):
        if law is not None:
            edges[:, i] = law.edges
    te_l = np.ones(1) if core.te_l is None else np.asarray(core.te_l, dtype=float)
    Fhl = (np.asarray(core.Fhi, dtype=float)[None, :] if core.Fhl is None
           else np.asarray(core.Fhl, dtype=float))  # fmt: skip
    phl = np.full(1, float(core.phi_h)) if core.phi_hl is None else np.asarray(core.phi_hl)
    kt_amp = np.zeros(0) if core.kt_amp is None else np.asarray(core.kt_amp, dtype=float)
    kt_ph = np.zeros(0) if core.kt_phase is None else np.asarray(core.kt_phase, dtype=float)
    lte, lk = len(te_l), len(kt_amp) if core.kt_kind == 1 else 0
    scalars = np.zeros(_NSC)
    scalars[_S_OMH], scalars[_S_OMT] = job.omega_h, job.omega_T
    scalars[_S_KTK], scalars[_S_LTE], scalars[_S_LK] = core.kt_kind, lte, lk
    scalars[_S_KLEV] = 1.0
    scalars[_S_CR], scalars[_S_A], scalars[_S_PH0] = core.kt_cr, core.kt_a, core.kt_phase0
    te = np.column_stack([te_l, phl, np.zeros(lte), Fhl]).reshape(-1)
    kt = np.column_stack([kt_amp[:lk], kt_ph[:lk], np.zeros(lk)]).reshape(-1)
    return np.concatenate([
        np.asarray(core.Ci, dtype=float).reshape(-1), np.asarray(core.Ki, dtype=float).reshape(-1),
        core.F0i, core.Fhi, core.FTi, core.gap, core.expo, core.scale, core.kind, core.nelem,
        edges.reshape(-1), scalars, te, kt, [core.n],
    ]).astype(np.float64)  # fmt: skip


#: most elements a model has (one per coordinate); the size of the function tuple is 2x this
_MAX_ELEMENTS = 3


def _functions(core: CoreArrays):
    """The tuple of compiled functions of the custom laws (forces, then slopes; the
    placeholder in unused slots), or None when the model has no custom law."""
    laws = tuple(core.laws)
    if not any(law is not None for law in laws):
        return None
    ph = placeholder_function()
    f = [ph] * (2 * _MAX_ELEMENTS)
    for i, law in enumerate(laws):
        if law is not None:
            fv, sv = law.functions
            f[i] = fv
            f[_MAX_ELEMENTS + i] = ph if sv is None else sv
    return tuple(f)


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
    ev_t = np.empty(nlog)  # (only the entries the kernel writes are read)
    ev_el = np.empty(nlog, dtype=np.int64)
    ev_from = np.empty(nlog, dtype=np.int64)
    ev_to = np.empty(nlog, dtype=np.int64)
    counters = np.zeros(5, dtype=np.int64)
    jac = np.zeros((npk if job.tangent else 0, ns, ns))
    T = float(job.T)
    Mo = _pack(core, job)
    hz = np.zeros(1) if np.any(np.asarray(core.kind) == HERTZ) else None
    cf = _functions(core)
    frc = _Forcing(T=T, ch=_cycles(job.omega_h, T), cT=_cycles(job.omega_T, T),
                   phi_h=float(core.phi_h), phi_T=float(core.phi_T))  # fmt: skip
    ctl = _Control(
        n_transient=int(job.n_transient), n_periods=npk, n_dense=int(job.n_dense),
        max_events=int(job.max_events), max_log=nlog, chatter=int(job.chatter),
        tangent=bool(job.tangent), rtol=float(job.rtol), atol=float(job.atol),
        h0=float(job.h0), max_steps=int(job.max_steps),
    )  # fmt: skip
    out = _Out(poincare=poincare, dense=dense, final=final, ev_t=ev_t, ev_el=ev_el,
               ev_from=ev_from, ev_to=ev_to, counters=counters, jac=jac)  # fmt: skip
    args = (Mo, hz, cf, frc, ctl, _TABLEAU, out, np.ascontiguousarray(job.x0, dtype=np.float64))
    if cf is None:
        status, done, n_log = _kernel(*args)
    else:
        with quiet_function_types():
            status, done, n_log = _kernel(*args)
    return KernelOutput(
        status=int(status), poincare=poincare, dense=dense, final=final,
        ev_t=ev_t[:n_log].copy(), ev_el=ev_el[:n_log].copy(), ev_from=ev_from[:n_log].copy(),
        ev_to=ev_to[:n_log].copy(), counters=counters, jac=jac, periods_done=int(done),
    )  # fmt: skip
