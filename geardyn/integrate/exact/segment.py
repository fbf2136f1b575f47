"""The closed form of one segment: a contact regime from its start time on.

Within regime r (contact zones and stiffness level) eq. (3a) is linear time-invariant, so
from the segment start tau_s every mode is, in closed form,

    eta_k(tau) = exp(lambda_k (tau - tau_s)) hom_k + P_k(tau),   x(tau) = Re(V_r eta(tau)),

with the particular solution P_k(tau) = -c_k / lambda_k (c_k tau for a zero mode)
+ b+h_k Eh + b-h_k conj(Eh) + b+T_k ET + b-T_k conj(ET) (+ the TE harmonics beyond the
first), Eh = exp(i(Omega_h tau + psi_h)), ET = exp(i(Omega_T tau + psi_T)). Everything the
evaluation needs travels as one :class:`Segment`; the homogeneous amplitudes hom_k are the
work row ``Z[_HOM]`` (fixed by :func:`_start_segment`), and ``Z[_HOMG]`` holds
hom_k exp(-lambda_k tau_s) where the grid tables are used.

Here: the state, the rate and the jet (the state and four time derivatives) of the closed
form, the tangent propagator V exp(lambda d) W, the carry of a segment across a period end,
and the dense samples of a segment.
"""

from __future__ import annotations

import cmath
import math
from typing import NamedTuple

import numpy as np

from .._tables import (
    _B_CV,
    _B_RU,
    _B_RV,
    _BMH,
    _BMT,
    _BPH,
    _BPT,
    _CM,
    _LAM,
    _NMT,
    _PUH,
    _PUT,
    _PVH,
    _PVT,
    _XBM,
    _XBP,
    _XPA,
    _XPU,
    _XPV,
    _ZERO,
)
from ._jit import compiled, compiled_inline, inlined
from .tables import _EPH, _ETA, _EXPK, _HOM, _HOMG, _JET, _JT


class Segment(NamedTuple):
    """The closed form of the current segment, as every compiled evaluation reads it.

    Regime ``r`` from time ``tau_s`` (local time in the forcing period) on; the homogeneous
    amplitudes are ``Z[_HOM, :m]`` (see the module docstring). ``Mt``, ``VW`` and ``xh`` are
    the kernel's tables (:class:`~.tables._Tables`) and work row, shared, not copied: a
    Segment is a handful of scalars and array views, rebuilt by :func:`_at` whenever the
    regime or the start changes, and by the kernel loop at each period start (the phases).
    """

    r: int  # regime: contact regime + n_reg stiffness level
    m: int  # modes kept in regime r (one of each conjugate pair)
    tau_s: float  # start of the segment, where Z[_HOM] is fixed
    Mt: np.ndarray  # (R, rows, ns) complex modal table
    VW: np.ndarray  # (R, 2 ns, ns) complex V_r over W_r
    Z: np.ndarray  # (_NZ, ns) complex modal work rows (Z[_HOM]: the amplitudes)
    om_h: float  # Omega_h
    psi_h: float  # phase of the internal excitation in this period (theta_h + phi_h)
    om_T: float  # Omega_T
    psi_T: float  # phase of the external excitation in this period
    xh: np.ndarray  # (2, L - 1) frequency and phase (this period) of TE harmonics 2 .. L


@inlined
def _at(seg, r, m, tau_s):
    """The segment of regime r (m modes) starting at tau_s, same tables and phases."""
    return Segment(r, m, tau_s, seg.Mt, seg.VW, seg.Z, seg.om_h, seg.psi_h, seg.om_T,
                   seg.psi_T, seg.xh)  # fmt: skip


@compiled_inline
def _phasors(seg, tau):
    """exp(i(Omega_h tau + psi_h)) and exp(i(Omega_T tau + psi_T))."""
    return (cmath.exp(1j * (seg.om_h * tau + seg.psi_h)),
            cmath.exp(1j * (seg.om_T * tau + seg.psi_T)))  # fmt: skip


@compiled_inline
def _particular(seg, tau, Eh, ET, row):
    """Z[row] = modal particular solution P(tau) of regime r; Eh = exp(i(Om_h tau + psi_h))."""
    r, m, Mt, Z, xh = seg.r, seg.m, seg.Mt, seg.Z, seg.xh
    Ehc = Eh.conjugate()  # |Eh| = |ET| = 1 (real frequencies)
    ETc = ET.conjugate()
    for k in range(m):
        p = Mt[r, _CM, k] * tau if Mt[r, _ZERO, k].real != 0.0 else Mt[r, _CM, k]
        Z[row, k] = (p + Mt[r, _BPH, k] * Eh + Mt[r, _BMH, k] * Ehc + Mt[r, _BPT, k] * ET
                     + Mt[r, _BMT, k] * ETc)  # fmt: skip
    for x in range(xh.shape[1]):  # the TE harmonics beyond the first
        E = cmath.exp(1j * (xh[0, x] * tau + xh[1, x]))
        Ec = E.conjugate()
        base = _NMT + 5 * x
        for k in range(m):
            Z[row, k] += Mt[r, base + _XBP, k] * E + Mt[r, base + _XBM, k] * Ec


@inlined
def _extra_uva(seg, i, t):
    """(u_i, u_i', u_i'') of the particular solution of the TE harmonics beyond the first at
    t, from their physical rows (E_x = exp(i(w_x t + psi_x)), w_x, psi_x = xh[:, x])."""
    r, Mt, xh = seg.r, seg.Mt, seg.xh
    du = 0.0
    dv = 0.0
    da = 0.0
    for x in range(xh.shape[1]):
        E = cmath.exp(1j * (xh[0, x] * t + xh[1, x]))
        base = _NMT + 5 * x
        du += (Mt[r, base + _XPU, i] * E).real
        dv += (Mt[r, base + _XPV, i] * E).real
        da += (Mt[r, base + _XPA, i] * E).real
    return du, dv, da


@compiled_inline
def _to_state(seg, row, x):
    """x = Re(V_r Z[row]): modal to physical state."""
    r, m, VW, Z = seg.r, seg.m, seg.VW, seg.Z
    ns = x.shape[0]
    for i in range(ns):
        s = 0.0
        for k in range(m):
            s += (VW[r, i, k] * Z[row, k]).real
        x[i] = s


@compiled
def _state(seg, tau, x):
    """x(tau) of the segment from its homogeneous amplitudes Z[_HOM] fixed at tau_s."""
    r, m, Mt, Z = seg.r, seg.m, seg.Mt, seg.Z
    Eh, ET = _phasors(seg, tau)
    _particular(seg, tau, Eh, ET, _ETA)
    d = tau - seg.tau_s
    for k in range(m):
        Z[_ETA, k] += cmath.exp(Mt[r, _LAM, k] * d) * Z[_HOM, k]
    _to_state(seg, _ETA, x)


@compiled
def _state_carry(seg, T, grid_ok, Lg, Pg, eph, epT, x):
    """x(T) at the period end, and Z[_HOM] carried over to a segment restarting at tau = 0.

    The particular solution depends on the absolute phase only (continuous across the period
    boundary), so the new amplitudes are the old ones propagated to T: hom_k e^{lambda_k
    (T - tau_s)}, or hom_k + c_k T for a zero mode, whose ramp c_k tau restarts at tau = 0.
    Continuing the segment saves the restart W x - P(0) of every period. With the grid
    tables the propagation is exp(lambda T) homg and the phasors are tabulated too (no
    exponential); without them it is the closed form.
    """
    r, m, Mt, Z = seg.r, seg.m, seg.Mt, seg.Z
    n_sub = Lg.shape[1] - 1
    if grid_ok:
        Eh = Pg[0, n_sub] * eph
        ET = Pg[1, n_sub] * epT
    else:
        Eh, ET = _phasors(seg, T)
    _particular(seg, T, Eh, ET, _ETA)
    d = T - seg.tau_s
    for k in range(m):
        if Mt[r, _ZERO, k].real != 0.0:
            Z[_ETA, k] += Z[_HOM, k]
            Z[_HOM, k] += Mt[r, _CM, k] * T
        else:
            if grid_ok:
                hk = Lg[r, n_sub, k] * Z[_HOMG, k]
            else:
                hk = cmath.exp(Mt[r, _LAM, k] * d) * Z[_HOM, k]
            Z[_ETA, k] += hk
            Z[_HOM, k] = hk
    _to_state(seg, _ETA, x)


@compiled
def _rate(seg, x, Ac, G, sh, sT, xd, tau):
    """x' = A_r x + c_r + gh sh + gT sT (real arithmetic; sh, sT the excitation sines), plus
    the TE harmonics beyond the first at tau (rows 2 .. of G)."""
    r, xh = seg.r, seg.xh
    ns = x.shape[0]
    for i in range(ns):
        s = Ac[r, i, ns] + G[0, i] * sh + G[1, i] * sT
        for q in range(xh.shape[1]):
            s += G[2 + q, i] * math.sin(xh[0, q] * tau + xh[1, q])
        for j in range(ns):
            s += Ac[r, i, j] * x[j]
        xd[i] = s


@compiled
def _start_segment(seg, x, Eh, ET):
    """Homogeneous amplitudes Z[_HOM] = W x - P(tau_s) for the segment starting at tau_s
    from the state x there (Eh, ET the phasors at tau_s)."""
    r, m, VW, Z = seg.r, seg.m, seg.VW, seg.Z
    ns = x.shape[0]
    _particular(seg, seg.tau_s, Eh, ET, _ETA)
    for k in range(m):
        s = 0j
        for j in range(ns):
            s += VW[r, ns + k, j] * x[j]
        Z[_HOM, k] = s - Z[_ETA, k]


@compiled
def _propagate_tangent(seg, d, J, tmpc, tmpr):
    """J <- Re(V exp(lambda d) W) J."""
    r, m, Mt, VW, Z = seg.r, seg.m, seg.Mt, seg.VW, seg.Z
    ns = J.shape[0]
    for k in range(m):
        Z[_EXPK, k] = cmath.exp(Mt[r, _LAM, k] * d)
    for i in range(ns):
        for j in range(ns):
            s = 0j
            for k in range(m):
                s += VW[r, i, k] * Z[_EXPK, k] * VW[r, ns + k, j]
            tmpc[i, j] = s
    for i in range(ns):
        for j in range(ns):
            s = 0.0
            for k in range(ns):
                s += tmpc[i, k].real * J[k, j]
            tmpr[i, j] = s
    for i in range(ns):
        for j in range(ns):
            J[i, j] = tmpr[i, j]


@compiled
def _dense_until(seg, t_end, nd, n_dense, T, kept, Bt, Ld, Pd, eph, epT, grid_ok, xt, dense):
    """Store the dense samples j T / n_dense <= t_end (j >= nd) of the segment.

    From the tables of exp(lambda t_j), exp(i Omega t_j) at the sample times (``Ld``, ``Pd``)
    and the physical rows of the particular solution, like a grid step: no exponential.
    """
    r, m, Mt, VW, Z, xh = seg.r, seg.m, seg.Mt, seg.VW, seg.Z, seg.xh
    n = xt.shape[0] // 2
    while nd < n_dense and nd * T / n_dense <= t_end:
        row = kept * n_dense + nd
        t = nd * T / n_dense
        if grid_ok:
            Eh = Pd[0, nd] * eph
            ET = Pd[1, nd] * epT
            for i in range(n):
                u = (Bt[r, 0, i] + Bt[r, _B_RU, i] * t + (Mt[r, _PUH, i] * Eh).real
                     + (Mt[r, _PUT, i] * ET).real)  # fmt: skip
                v = (Bt[r, _B_CV, i] + Bt[r, _B_RV, i] * t + (Mt[r, _PVH, i] * Eh).real
                     + (Mt[r, _PVT, i] * ET).real)  # fmt: skip
                for k in range(m):
                    L = Ld[r, nd, k] * Z[_HOMG, k]
                    u += (VW[r, i, k] * L).real
                    v += (VW[r, n + i, k] * L).real
                if xh.shape[1] > 0:
                    du, dv, _ = _extra_uva(seg, i, t)
                    u += du
                    v += dv
                dense[row, i] = u
                dense[row, n + i] = v
        else:
            _state(seg, t, xt)
            for i in range(xt.shape[0]):
                dense[row, i] = xt[i]
        nd += 1
    return nd


@compiled
def _jet(seg, tau):
    """Z[_JET + q, k] = d^q eta_k / dtau^q at tau, q = 0 .. 4, from the closed form.

    Every term of the modal solution is an exponential, so each derivative multiplies it by
    its rate (lambda_k, +-i Omega): one exponential per mode for the whole jet.
    """
    r, m, Mt, Z, xh = seg.r, seg.m, seg.Mt, seg.Z, seg.xh
    Eh, ET = _phasors(seg, tau)
    Z[_EPH, 0] = Eh
    Z[_EPH, 1] = ET
    Z[_JT, 0] = tau
    Ehc = Eh.conjugate()
    ETc = ET.conjugate()
    wh = 1j * seg.om_h
    wT = 1j * seg.om_T
    d = tau - seg.tau_s
    for k in range(m):
        lk = Mt[r, _LAM, k]
        hk = cmath.exp(lk * d) * Z[_HOM, k]
        ah = Mt[r, _BPH, k] * Eh
        bh = Mt[r, _BMH, k] * Ehc
        aT = Mt[r, _BPT, k] * ET
        bT = Mt[r, _BMT, k] * ETc
        if Mt[r, _ZERO, k].real != 0.0:
            Z[_JET, k] = Mt[r, _CM, k] * tau + ah + bh + aT + bT + hk
            p1 = Mt[r, _CM, k]
        else:
            Z[_JET, k] = Mt[r, _CM, k] + ah + bh + aT + bT + hk
            p1 = 0j
        for q in range(1, 5):
            ah *= wh
            bh *= -wh
            aT *= wT
            bT *= -wT
            hk *= lk
            Z[_JET + q, k] = ah + bh + aT + bT + hk
        Z[_JET + 1, k] += p1
    for x in range(xh.shape[1]):  # the TE harmonics beyond the first
        E = cmath.exp(1j * (xh[0, x] * tau + xh[1, x]))
        Ec = E.conjugate()
        wx = 1j * xh[0, x]
        base = _NMT + 5 * x
        for k in range(m):
            a = Mt[r, base + _XBP, k] * E
            b = Mt[r, base + _XBM, k] * Ec
            Z[_JET, k] += a + b
            for q in range(1, 5):
                a *= wx
                b *= -wx
                Z[_JET + q, k] += a + b


@compiled_inline
def _jet_row(seg, i, q):
    """d^q u_i / dtau^q at the jet's time: Re sum_k V_ik Z[_JET + q, k] (u_i = row i)."""
    r, m, VW, Z = seg.r, seg.m, seg.VW, seg.Z
    s = 0.0
    for k in range(m):
        s += (VW[r, i, k] * Z[_JET + q, k]).real
    return s
