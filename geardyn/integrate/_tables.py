"""Compiled builders of the exact solver's per-frequency tables (GIL released).

A sweep point or map cell has its own excitation frequency, so the tables the exact kernel
reads (:func:`geardyn.integrate.exact.tables._kernel_tables`: particular-solution amplitudes,
range bounds, exponentials at the bracketing grid and at the dense sample times) are built
once per point. Written with NumPy calls over all 3^n regimes, that was ~60 small array
operations per point, a third of the point's Python time, with the GIL held, so study
threads queued behind it. These loops do the same arithmetic over the regimes that exist
(the others keep the neutral values the kernel never reads: zeros, and exponentials 1),
with the GIL released. The layout of every array is documented in :mod:`.exact.tables`.

The two helpers at the end serve :func:`geardyn.simulate` for both solvers: the monodromy
product of the per-period Jacobians and the dense sample times.
"""

from __future__ import annotations

import cmath

import numpy as np
from numba import njit

__all__ = ["forced_amplitudes", "exp_table", "phasor_table", "period_tables", "chain",
           "sample_times"]

# rows of the modal table Mt[r, q, k] and the bounds Bt[r, q, i] the exact kernel reads (their
# meaning is documented in .exact.tables): per mode k, lambda, the constant of the particular
# solution, the sinusoid amplitudes b+-h, b+-T and the zero-mode flag; per element i, the
# physical amplitudes of the particular solution in u_i, u_i', u_i'' for Omega_h and Omega_T
_LAM, _CM, _BPH, _BMH, _BPT, _BMT, _ZERO, _PUH, _PVH, _PAH, _PUT, _PVT, _PAT = range(13)
_NMT = 13  # then 5 rows per TE harmonic x beyond the first, at _NMT + 5 x + offset:
_XBP, _XBM, _XPU, _XPV, _XPA = range(5)  # modal b+-, physical u_i, u_i', u_i''
_B_RU, _B_CV, _B_RV, _B_VL = 5, 6, 7, 8  # Bt: zero-mode ramp of u_i, constant and ramp of u_i',
#                                          then |V lambda^2| per mode


@njit(cache=True, nogil=True)
def forced_amplitudes(W, lam, valid, g, w, resonance):
    """Modal amplitudes b+-_k of the particular solution of x' = ... + g sin(w t + psi).

    With gm = W_r g (modal forcing), b+ = gm / (2i (i w - lambda)), b- = -gm / (2i (-i w -
    lambda)), 0 where the regime does not exist or gm = 0. Returns (bp, bm, resonant):
    ``resonant`` when some forced mode has |i w - lambda_k| < resonance * max(1, max |lambda|)
    (an undamped natural frequency at the excitation: no closed form).
    """
    R, ns = lam.shape
    bp = np.zeros((R, ns), np.complex128)
    bm = np.zeros((R, ns), np.complex128)
    resonant = False
    for r in range(R):
        if not valid[r]:
            continue
        scale = 1.0
        for k in range(ns):
            scale = max(scale, abs(lam[r, k]))
        for k in range(ns):
            gm = 0j
            for j in range(ns):
                gm += W[r, k, j] * g[j]
            if gm == 0:
                continue
            if abs(1j * w - lam[r, k]) < resonance * scale:
                resonant = True
            dp = 2j * (1j * w - lam[r, k])
            dm = 2j * (-1j * w - lam[r, k])
            if dp == 0 or dm == 0:  # (exact resonance: no closed form, and no division)
                resonant = True
                continue
            bp[r, k] = gm / dp
            bm[r, k] = -gm / dm
    return bp, bm, resonant


@njit(cache=True, nogil=True)
def exp_table(lam, valid, t):
    """exp(lambda_k t_j) per regime, time and mode (1 for the regimes that do not exist)."""
    R, ns = lam.shape
    out = np.ones((R, t.shape[0], ns), np.complex128)
    for r in range(R):
        if valid[r]:
            for j in range(t.shape[0]):
                for k in range(ns):
                    out[r, j, k] = cmath.exp(lam[r, k] * t[j])
    return out


@njit(cache=True, nogil=True)
def phasor_table(omega_h, omega_T, t):
    """exp(i Omega_h t_j) and exp(i Omega_T t_j), shape (2, len(t))."""
    out = np.empty((2, t.shape[0]), np.complex128)
    for j in range(t.shape[0]):
        out[0, j] = cmath.exp(1j * (omega_h * t[j]))
        out[1, j] = out[0, j] if omega_T == omega_h else cmath.exp(1j * (omega_T * t[j]))
    return out


@njit(inline="always")
def _row(V, r, i, b):
    """sum_k V[r, i, k] b[k]."""
    s = 0j
    for k in range(V.shape[2]):
        s += V[r, i, k] * b[k]
    return s


@njit(cache=True, nogil=True)
def period_tables(lam, V, cm, zero, valid, bph, bmh, bpT, bmT, bpx, bmx, wx, omega_h,
                  omega_T, n):  # fmt: skip
    """The per-frequency modal table Mt and bounds Bt of the exact kernel (rows above)."""
    R, ns = lam.shape
    Lx = wx.shape[0]
    Mt = np.zeros((R, _NMT + 5 * Lx, ns), np.complex128)
    Bt = np.zeros((R, _B_VL + ns, n))
    pc = np.zeros(ns, np.complex128)
    nz = np.zeros(ns, np.complex128)  # pc where not a zero mode
    zr = np.zeros(ns, np.complex128)  # pc where a zero mode
    amp = np.zeros(ns)
    for r in range(R):
        if not valid[r]:
            continue
        decaying = True
        stuck = False  # a zero mode with a ramp
        for k in range(ns):
            lk = lam[r, k]
            if lk.real > 0.0:
                decaying = False
            # constant of the particular solution -c_k / lambda_k (the ramp rate c_k itself
            # for a zero mode), so the kernel divides nothing
            if zero[r, k]:
                pc[k] = cm[r, k]
            else:
                pc[k] = -cm[r, k] / (1.0 if lk == 0 else lk)
            nz[k] = 0j if zero[r, k] else pc[k]
            zr[k] = pc[k] if zero[r, k] else 0j
            if zero[r, k] and pc[k] != 0:
                stuck = True
            a = abs(bph[r, k]) + abs(bmh[r, k]) + abs(bpT[r, k]) + abs(bmT[r, k])
            for x in range(Lx):
                a = a + abs(bpx[x, r, k]) + abs(bmx[x, r, k])
            amp[k] = a
            Mt[r, _LAM, k] = lk
            Mt[r, _CM, k] = pc[k]
            Mt[r, _BPH, k] = bph[r, k]
            Mt[r, _BMH, k] = bmh[r, k]
            Mt[r, _BPT, k] = bpT[r, k]
            Mt[r, _BMT, k] = bmT[r, k]
            Mt[r, _ZERO, k] = 1.0 if zero[r, k] else 0.0
        for i in range(n):
            # physical rows of the particular solution: u_i (row i), u_i' (row n + i)
            ph = _row(V, r, i, bph[r]) + _row(V, r, i, bmh[r]).conjugate()
            vh = _row(V, r, n + i, bph[r]) + _row(V, r, n + i, bmh[r]).conjugate()
            pt = _row(V, r, i, bpT[r]) + _row(V, r, i, bmT[r]).conjugate()
            vt = _row(V, r, n + i, bpT[r]) + _row(V, r, n + i, bmT[r]).conjugate()
            Mt[r, _PUH, i] = ph
            Mt[r, _PVH, i] = vh
            Mt[r, _PAH, i] = 1j * omega_h * vh
            Mt[r, _PUT, i] = pt
            Mt[r, _PVT, i] = vt
            Mt[r, _PAT, i] = 1j * omega_T * vt
            forced = omega_h**2 * abs(vh) + omega_T**2 * abs(vt)
            for x in range(Lx):
                px = _row(V, r, i, bpx[x, r]) + _row(V, r, i, bmx[x, r]).conjugate()
                vx = _row(V, r, n + i, bpx[x, r]) + _row(V, r, n + i, bmx[x, r]).conjugate()
                Mt[r, _NMT + 5 * x + _XPU, i] = px
                Mt[r, _NMT + 5 * x + _XPV, i] = vx
                Mt[r, _NMT + 5 * x + _XPA, i] = 1j * wx[x] * vx
                forced += wx[x] ** 2 * abs(vx)
            b1 = 0.0
            for k in range(ns):
                b1 += abs(V[r, i, k]) * amp[k]
            Bt[r, 0, i] = _row(V, r, i, nz).real
            Bt[r, 1, i] = b1
            Bt[r, 2, i] = 1.0 if decaying and not stuck else 0.0
            Bt[r, 3, i] = 1.0 if decaying else 0.0
            Bt[r, 4, i] = forced
            Bt[r, _B_RU, i] = _row(V, r, i, zr).real
            Bt[r, _B_CV, i] = _row(V, r, n + i, nz).real
            Bt[r, _B_RV, i] = _row(V, r, n + i, zr).real
            for k in range(ns):
                lk = lam[r, k]
                Bt[r, _B_VL + k, i] = abs(V[r, n + i, k] * (lk * lk))
        for x in range(Lx):
            for k in range(ns):
                Mt[r, _NMT + 5 * x + _XBP, k] = bpx[x, r, k]
                Mt[r, _NMT + 5 * x + _XBM, k] = bmx[x, r, k]
    return Mt, Bt


@njit(cache=True, nogil=True)
def chain(jac):
    """J_{N-1} ... J_1 J_0 (the identity for N = 0): the monodromy of the kept window."""
    N, d, _ = jac.shape
    out = np.eye(d)
    tmp = np.empty((d, d))
    for q in range(N):
        for a in range(d):
            for b in range(d):
                s = 0.0
                for c in range(d):
                    s += jac[q, a, c] * out[c, b]
                tmp[a, b] = s
        out[:, :] = tmp
    return out


@njit(cache=True, nogil=True)
def sample_times(t0, T, periods, per_period):
    """t0 + T (k + j / per_period) for k < periods, j < per_period, in order."""
    out = np.empty(periods * per_period)
    for k in range(periods):
        for j in range(per_period):
            out[k * per_period + j] = t0 + T * (k + j / per_period)
    return out
