"""Python side of the exact solver: the regime tables, what the kernel reads, and its layout.

Per system (cached): the eigen-decomposition of every contact regime (and stiffness level).
Per frequency (cached): the particular-solution amplitudes (:func:`regimes`). Per period
and dense grid (cached): the packed arrays of :class:`_Tables` the compiled kernel reads,
built with the GIL released by :mod:`geardyn.integrate._tables`. Also here: whether the
closed form applies (:func:`prepare`, :func:`applicable`), the mirror-symmetry decision, the
kernel's other argument types (:class:`_Control`, :class:`_Out`), and the layout of every
packed array and work row, with the kernel's tolerances.
"""

from __future__ import annotations

import itertools
import math
from typing import NamedTuple

import numpy as np

from ...model.core import KT_FOURIER, KT_RECTANGULAR, CoreArrays
from ...model.elements import DEADZONE, HERTZ, LINEAR
from .._common import Job
from .._tables import exp_table, forced_amplitudes, period_tables, phasor_table

__all__ = ["prepare", "applicable", "regimes"]


_COND_LIMIT = 1e8  # eigenbasis condition number above which the closed form is refused
_SUBDIVISION = 16  # sub-intervals per fastest period
_ZERO_MODE = 1e-13  # |lambda| below this (times the largest, at least 1): a zero mode
_RESONANCE = 1e-10  # |i Omega - lambda| below this (times the scale): a resonance, refused
_GRID_EXP_LIMIT = 600.0  # |Re lambda| T above which exp(-lambda t_s) could overflow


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


def _conjugate_halves(lam):
    """Indices of the modes the kernel keeps, and their weights.

    A real regime matrix has real eigenvalues and complex-conjugate pairs whose
    eigenvectors (LAPACK returns them exactly conjugate) and modal coordinates are
    conjugate too, so the pair contributes 2 Re(V_k eta_k) to the state: the kernel keeps
    the member with Im lambda > 0 at weight 2 and every real mode at weight 1, which halves
    its complex arithmetic.
    """
    keep = [k for k in range(len(lam)) if lam[k].imag >= 0.0]
    n_pos = sum(1 for x in lam if x.imag > 0.0)
    if n_pos != sum(1 for x in lam if x.imag < 0.0):  # cannot happen for a real matrix
        keep = list(range(len(lam)))
        return keep, np.ones(len(keep))
    return keep, np.array([2.0 if lam[k].imag > 0.0 else 1.0 for k in keep])


_EIG_CACHE: dict = {}  # eigen-decompositions per system (a sweep reuses them)
_REG_CACHE: dict = {}  # regime tables per system and frequency (shooting, restarts reuse them)
_CACHE_SIZE = 128


def _core_key(core: CoreArrays) -> tuple:
    return tuple(np.ascontiguousarray(a).tobytes() for a in (core.Ci, core.Ki, core.F0i,
                                                             core.gap, core.kind)) + (
        _stiffness_levels(core),)  # fmt: skip


def _stiffness_levels(core: CoreArrays) -> tuple:
    """The mesh stiffness levels over the mean the regime tables are formed for: (1.0,) for a
    constant stiffness, (k_two_pairs, k_one_pair) for the rectangular form (issue 15), level
    index s = 0 while two tooth pairs are in contact, 1 while one is."""
    if core.kt_kind != KT_RECTANGULAR:
        return (1.0,)
    a, cr = float(core.kt_a), float(core.kt_cr)
    return (1.0 + a * (2.0 - cr), 1.0 - a * (cr - 1.0))


def _level_matrices(core: CoreArrays, levels: tuple) -> list:
    """M^-1 K with the mesh element's column (the last coordinate, ``core.kt_col``) times
    each stiffness level: k(t) multiplies the mesh force of eq. (3a)."""
    if levels == (1.0,):
        return [core.Ki]
    out = []
    for k in levels:
        Ks = np.array(core.Ki, dtype=float)
        Ks[:, core.n - 1] = k * np.asarray(core.kt_col)
        out.append(Ks)
    return out


def _remember(cache: dict, key, value, size: int = _CACHE_SIZE):
    """cache[key] = value, evicting the oldest entry beyond ``size`` (safe under threads)."""
    if len(cache) >= size:
        try:
            cache.pop(next(iter(cache)), None)
        except (RuntimeError, StopIteration):  # another thread changed it meanwhile
            pass
    cache[key] = value
    return value


def _eigen_tables(core: CoreArrays, key: tuple):
    """Frequency-independent part of the regime tables (cached under ``key``, the
    :func:`_core_key` of ``core``: a sweep reuses it)."""
    hit = _EIG_CACHE.get(key)
    if hit is not None:
        return hit
    n = core.n
    ns = 2 * n
    levels = _stiffness_levels(core)
    R = 3**n * len(levels)  # regimes: contact regime r + 3^n s for stiffness level s
    V = np.zeros((R, ns, ns), complex)
    W = np.zeros((R, ns, ns), complex)
    A = np.zeros((R, ns, ns))
    c = np.zeros((R, ns))
    lam = np.zeros((R, ns), complex)
    cm = np.zeros((R, ns), complex)
    zero = np.zeros((R, ns), np.bool_)
    valid = np.zeros(R, np.bool_)
    nm = np.zeros(R, np.int64)  # modes kept per regime (one of each conjugate pair)
    problem = ""
    w_max = 0.0
    for (s, Ks), zones in itertools.product(enumerate(_level_matrices(core, levels)),
                                           _zone_sets(core)):  # fmt: skip
        r = _regime_index(zones) + 3**n * s
        z = np.array(zones, float)
        Ar = np.zeros((ns, ns))
        Ar[:n, n:] = np.eye(n)
        Ar[n:, :n] = -Ks * np.abs(z)[None, :]
        Ar[n:, n:] = -core.Ci
        cr = np.zeros(ns)
        cr[n:] = core.F0i + Ks @ (z * core.gap)
        lr, Vr = np.linalg.eig(Ar)
        cond = np.linalg.cond(Vr)
        if not np.isfinite(cond) or cond > _COND_LIMIT:
            where = "" if len(levels) == 1 else f" at mesh stiffness {levels[s]:.6g}"
            problem = problem or (
                f"regime {zones}{where} is (nearly) defective (eigenbasis condition "
                f"{cond:.3g}); typically an undamped free flight inside a clearance"
            )
            continue
        Wr = np.linalg.inv(Vr)
        w_max = max(w_max, float(np.max(np.abs(lr.imag))))
        keep, weight = _conjugate_halves(lr)
        m = len(keep)
        V[r, :, :m] = Vr[:, keep] * weight[None, :]
        W[r, :m, :] = Wr[keep, :]
        lam[r, :m] = lr[keep]
        A[r], c[r], valid[r], nm[r] = Ar, cr, True, m
        cm[r, :m] = Wr[keep, :] @ cr
        zero[r, :m] = np.abs(lr[keep]) < _ZERO_MODE * max(1.0, float(np.max(np.abs(lr))))
    tables = dict(V=V, W=W, A=A, c=c, lam=lam, cm=cm, zero=zero, valid=valid, w_max=w_max,
                  nm=nm,
                  # the kernel's frequency-independent arrays (see _Tables)
                  VW=np.concatenate([V, W], axis=1),
                  Ac=np.concatenate([A, c[:, :, None]], axis=2),
                  Vabs=np.abs(V[:, :n, :]))  # fmt: skip
    return _remember(_EIG_CACHE, key, (tables, problem))


def regimes(core: CoreArrays, omega_h: float, omega_T: float):
    """Tables of every contact regime: eigen-decomposition and particular-solution terms.

    Returns a dict of arrays indexed by regime number sum_i (z_i + 1) 3^i, and ``problem``,
    a message when the closed form does not apply (else ``""``). Cached per system and
    frequency; the arrays are shared, not to be modified.
    """
    ckey = _core_key(core)
    xs = _extra_harmonics(core)
    key = (ckey, core.Fhi.tobytes(), core.FTi.tobytes(), float(omega_h), float(omega_T),
           tuple((ell, g.tobytes()) for ell, g, _ in xs))  # fmt: skip
    hit = _REG_CACHE.get(key)
    if hit is not None:
        return hit
    eig, problem = _eigen_tables(core, ckey)
    n = core.n
    ns = 2 * n
    lam, W, valid = eig["lam"], eig["W"], eig["valid"]
    gh = np.zeros(ns)
    gT = np.zeros(ns)
    gh[n:] = core.Fhi * omega_h**2
    gT[n:] = core.FTi
    tables = dict(eig, gh=gh, gT=gT)
    w_max = eig["w_max"]
    for w, g, name in ((omega_h, gh, "h"), (omega_T, gT, "T")):
        bp, bm, resonant = forced_amplitudes(W, lam, valid, g, float(w), _RESONANCE)
        if resonant and not problem:
            problem = (
                f"excitation frequency {w} coincides with an undamped natural frequency of a "
                "contact regime"
            )
        tables["bp" + name], tables["bm" + name] = bp, bm
        if np.any(g != 0):
            w_max = max(w_max, w)
    # TE harmonics beyond the first (issue 15): the same sinusoidal particular solution at
    # te_l Omega_h for each, summed (the equations are linear within a regime)
    Lx = len(xs)
    tables["wx"] = np.array([ell * omega_h for ell, _, _ in xs], dtype=float)
    tables["bpx"] = np.zeros((Lx,) + lam.shape, complex)
    tables["bmx"] = np.zeros((Lx,) + lam.shape, complex)
    tables["gx"] = np.zeros((Lx, ns))
    for x, (ell, fh, _) in enumerate(xs):
        w = ell * omega_h
        g = np.zeros(ns)
        g[n:] = fh * w**2
        bp, bm, resonant = forced_amplitudes(W, lam, valid, g, float(w), _RESONANCE)
        if resonant and not problem:
            problem = (
                f"excitation frequency {w} (TE harmonic {ell}) coincides with an undamped "
                "natural frequency of a contact regime"
            )
        tables["bpx"][x], tables["bmx"][x] = bp, bm
        tables["gx"][x] = g
        if np.any(g != 0):
            w_max = max(w_max, w)
    tables["w_max"] = max(w_max, 1e-3)
    return _remember(_REG_CACHE, key, (tables, problem))


def _extra_harmonics(core: CoreArrays) -> list:
    """[(te_l, M^-1 Fh_l, phi_l)] of the TE harmonics beyond the first (issue 15; empty for
    a scalar ``Fah``). Harmonic 1 is the paper's and stays in ``Fhi``, ``phi_h``."""
    Fhl, te_l, phi_hl = core.Fhl, core.te_l, core.phi_hl
    if Fhl is None or len(Fhl) <= 1:
        return []
    if te_l is None or phi_hl is None:  # (core_arrays sets the three together)
        raise ValueError("the TE harmonics need te_l and phi_hl with Fhl")
    if int(te_l[0]) != 1:
        raise ValueError(f"the first TE harmonic must be harmonic 1 (got {te_l[0]})")
    return [(int(te_l[q]), np.asarray(Fhl[q], dtype=float), float(phi_hl[q]))
            for q in range(1, len(Fhl))]  # fmt: skip


def applicable(core: CoreArrays, omega_h: float, omega_T: float) -> str:
    """``""`` when the exact solver applies to this system and frequency, else the reason."""
    return prepare(core, omega_h, omega_T)[1]


def prepare(core: CoreArrays, omega_h: float, omega_T: float):
    """(tables, problem): the regime tables, or the reason the exact solver does not apply."""
    other = (core.kind != LINEAR) & (core.kind != DEADZONE)
    if np.any(other):
        what = ("the exact rolling-element bearing law" if np.any(core.kind[other] == HERTZ)
                else "a user-supplied compiled law")  # fmt: skip
        return None, f"{what} is not piecewise linear"
    if core.kt_kind == KT_FOURIER:
        return None, ("the Fourier mesh stiffness varies smoothly in time (no closed form "
                      "between events)")  # fmt: skip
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
    x0 = np.asarray(x0)
    if not (x0[0] == -x0[1] and x0[3] == -x0[4]):
        return False
    hit = _SYM_CACHE.get(id(core))
    if hit is None or hit[0] is not core:  # (the entry holds the core, so ids are not reused)
        hit = _remember(_SYM_CACHE, id(core), (core, _mirror_symmetric(core)))
    return hit[1]


_SYM_CACHE: dict = {}  # mirror symmetry per core (systems keep their core: a sweep reuses it)


def _mirror_symmetric(core: CoreArrays) -> bool:
    """Whether the 3-DOF eq. (3a) is equivariant under the mirror S (see above)."""
    if core.kind[0] != core.kind[1] or core.gap[0] != core.gap[1]:
        return False
    S = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    for a, b in ((S @ core.Ci, core.Ci @ S), (S @ core.Ki, core.Ki @ S), (S @ core.F0i, core.F0i),
                 (S @ core.Fhi, core.Fhi), (S @ core.FTi, core.FTi)) + tuple(
                     (S @ g, g) for _, g, _ in _extra_harmonics(core)):  # fmt: skip
        if np.abs(a - b).max() > 1e-14 * (1.0 + np.abs(b).max()):
            return False
    return True


def _kernel_tables(core: CoreArrays, job: Job, tab: dict):
    """Arrays the kernel reads, derived from the regime tables for this period (cached).

    The per-frequency arithmetic runs compiled with the GIL released
    (:mod:`geardyn.integrate._tables`)."""
    memo = tab.setdefault("_kernel", {})
    # (the regime tables are shared by systems that differ in the stiffness phase only)
    mkey = (job.T, job.n_dense, int(core.kt_kind), float(core.kt_cr), float(core.kt_a),
            float(core.kt_phase0))  # fmt: skip
    hit = memo.get(mkey)
    if hit is not None:
        return hit
    n = core.n
    h_max = 2.0 * math.pi / tab["w_max"] / _SUBDIVISION
    n_sub = max(8, math.ceil(job.T / h_max))
    lam, zero, valid = tab["lam"], tab["zero"], tab["valid"]
    # grid tables: exp(lambda t_j) and exp(i Omega t_j) at the bracketing grid t_j = j T / n_sub,
    # so that a grid evaluation needs no exponential (segments fold exp(-lambda t_s) into
    # their amplitudes); refused when exp(-lambda t_s) could overflow (|Re lambda| T > 600)
    tj = np.arange(n_sub + 1) * (job.T / n_sub)
    tj[-1] = job.T
    grid_ok = bool(np.max(np.abs(lam.real)) * job.T < _GRID_EXP_LIMIT)
    Lg = exp_table(lam, valid, tj) if grid_ok else np.ones((1, 1, 1), complex)
    Pg = phasor_table(float(job.omega_h), float(job.omega_T), tj)
    wx = np.ascontiguousarray(tab["wx"], dtype=float)
    Lx = len(wx)
    # the modal table (constants -c_k / lambda_k, sinusoid amplitudes, their physical rows
    # u_i, u_i', u_i'') and the per-regime bounds of _no_crossing and the grid skip
    Mt, Bt = period_tables(
        lam, tab["V"], tab["cm"], zero, valid, tab["bph"], tab["bmh"], tab["bpT"],
        tab["bmT"], tab["bpx"], tab["bmx"], wx, float(job.omega_h), float(job.omega_T), n,
    )  # fmt: skip
    G = np.concatenate([np.stack([tab["gh"], tab["gT"]]), tab["gx"]])
    # Taylor expansions of the closed form over |s| <= 1e-3 / wjet are exact to round-off
    wjet = max(float(np.max(np.abs(lam))), job.omega_h, job.omega_T, 1e-300)
    if Lx:
        wjet = max(wjet, float(np.max(wx)))
    # the same at the dense sample times j T / n_dense
    td = np.arange(job.n_dense) * (job.T / max(job.n_dense, 1))
    Ld = exp_table(lam, valid, td) if grid_ok and job.n_dense else np.ones((1, 1, 1), complex)
    Pd = phasor_table(float(job.omega_h), float(job.omega_T), td)
    xs = _extra_harmonics(core)
    out = _Tables(
        Mt=Mt, VW=tab["VW"], nm=tab["nm"], Ac=tab["Ac"], G=G, Vabs=tab["Vabs"], Bt=Bt,
        Lg=Lg, Lga=np.abs(Lg), Pg=Pg, Ld=Ld, Pd=Pd,
        switching=(core.kind == DEADZONE).astype(np.int64),
        sw=np.flatnonzero(core.kind == DEADZONE).astype(np.int64),
        # (a writable copy: the core's array is read-only on some paths, and a read-only
        # array is another Numba type, hence a second compile of the whole kernel)
        gap=np.array(core.gap, dtype=float), wjet=wjet,
        n_sub=int(n_sub), grid_ok=grid_ok, om_h=float(job.omega_h), om_T=float(job.omega_T),
        T=float(job.T), phi_h=float(core.phi_h), phi_T=float(core.phi_T), n_reg=3**n,
        **_stiffness_schedule(core, job), wx=wx,
        tex=np.array([ell for ell, _, _ in xs], dtype=float),
        phx=np.array([ph for _, _, ph in xs], dtype=float),
    )  # fmt: skip
    return _remember(memo, mkey, out, 8)


def _stiffness_schedule(core: CoreArrays, job: Job) -> dict:
    """The kernel's fields of the rectangular stiffness: the switch times are where the mesh
    phase u = Omega_h t / 2 pi + phase (in mesh cycles) crosses an integer (to two pairs,
    level 0) or an integer + cr - 1 (to one pair, level 1). The kernel carries
    u at the period start in [0, 1), advanced by rho = Omega_h T / 2 pi each period (exactly
    1 when the forcing period is the mesh period, so the switch times repeat bit for bit)."""
    if core.kt_kind != KT_RECTANGULAR:
        return dict(kt_rect=False, kt_cr1=0.0, kt_c=1.0, kt_rho=0.0, kt_u0=0.0)
    rho = job.omega_h * job.T / (2.0 * math.pi)
    if abs(rho - round(rho)) <= 1e-12 * max(1.0, rho):
        rho = float(round(rho))
    u0 = float(core.kt_phase0) % 1.0
    return dict(kt_rect=True, kt_cr1=float(core.kt_cr) - 1.0,
                kt_c=2.0 * math.pi / job.omega_h, kt_rho=float(rho),
                kt_u0=u0 if u0 < 1.0 else 0.0)  # fmt: skip


# ---------------------------------------------------------------------------------------------
# What the compiled kernel reads, and the layout of its packed arrays
# ---------------------------------------------------------------------------------------------
# Regime r keeps m = nm[r] modes, one of each conjugate pair with its weight folded into V
# (see _conjugate_halves), so every modal loop runs over k < m and the state is
# x = Re(V_r eta).
#
# The tables travel packed in few arrays, named by the NamedTuples below (_Tables, _Control,
# _Out; the work arrays _Work of .loop, and the closed form of the current segment,
# .segment.Segment): every array handed to a compiled helper compiled with reference counting
# costs a pair of atomic updates per call (measured: half the kernel time with one array
# per quantity), so the kernel and its helpers run with _nrt=False, and the per-interval
# steps of the main loop are inlined (._jit):
#   Mt[r, q, k]  complex modal table: q = _LAM lambda_k, _CM the constant of the particular
#                solution (-c_k / lambda_k; the ramp rate c_k for a zero mode), _BPH/_BMH/
#                _BPT/_BMT the sinusoid amplitudes b+-h, b+-T, _ZERO 1 for a zero mode;
#                and, indexed by element i instead of mode k, the physical amplitudes of the
#                particular solution in u_i, u_i', u_i'' (_PUH, _PVH, _PAH for Omega_h,
#                _PUT, _PVT, _PAT for Omega_T); then, per TE harmonic beyond the first
#                (issue 15), 5 rows from _NMT + 5 x: b+-, and its u_i, u_i', u_i'' rows;
#                r = contact regime + 3^n stiffness level (rectangular mesh stiffness);
#   VW[r]        V_r (rows 0 .. ns-1, weights folded in) over W_r = V_r^-1 (rows ns .. 2ns-1);
#   Z[q, k]      complex work rows: _ETA modal state, _HOM homogeneous
#                amplitudes of the segment, _HOMG the same times exp(-lambda t_s), _EROOT and
#                _EHIT modal states at roots, _JET .. _JET+4 derivatives at a root iterate,
#                _EPH the excitation phasors there;
#   U[q, i]      real work rows per element: _UA, _VA, _AA, _MA (u, u', u'' and a bound on
#                |u'''| for all later times of the segment, at the interval start), _UB, _VB,
#                _AB, _MB (the same at its end);
#   Bt[r, q, i]  real per-regime bounds: q = 0, 1 the hom-free parts of _no_crossing's range
#                bound, 2 (1 where that bound applies), 3 (1 where the |u'''| bound of the
#                grid skip applies), 4 the hom-free part of that bound, _B_RU the zero-mode
#                ramp rate of u_i, _B_CV, _B_RV the constant and ramp rate of u_i', and
#                _B_VL + k the factor of |hom_k| in the |u'''| bound.
# (the row numbers are defined with the compiled builders of these tables, ._tables: rows
# of TE harmonic x, the (x + 2)-th, issue 15, at _NMT + 5 x + offset: modal b+-, and the
# physical amplitudes in u_i, u_i', u_i'')
_ETA, _HOM, _HOMG, _EROOT, _EHIT, _JET = range(6)
_EPH = _JET + 5  # excitation phasors Eh, ET at the jet's time (entries 0, 1)
_EXPK = _EPH + 1  # exp(lambda_k d) of the tangent propagator
_JT = _EXPK + 1  # the time of the jet (entry 0)
_NZ = _JT + 1
_UA, _VA, _AA, _MA, _UB, _VB, _AB, _MB = range(8)

# tolerances of the kernel (relative to 1 + the scale named)
_MARGIN = 1e-12  # margin of a range or Taylor bound against a boundary (1 + b)
_ON_BOUNDARY = 1e-15  # |u - b| below this (1 + b): on the boundary (just switched)
_TIME_ROUNDOFF = 1e-13  # (1 + T): switches this close happen together; a piece this short
#                         shrank to round-off in _hidden_crossing (a touch)
_SAME_TIME = 1e-12  # (1 + T): a root this close to the interval start is at it
_ROUNDOFF = 2e-16  # round-off of the closed form (relative) in the root finders
_TAYLOR_SHORT = 1e-3  # |s| wjet below which the jet's Taylor sum is exact to round-off
_HERMITE_TOL = 1e-9  # convergence of the Hermite-cubic root guess (unit interval)


class _Tables(NamedTuple):
    """What the kernel reads, per system, frequency, period and dense grid (cached by
    :func:`_kernel_tables`; the layout of the packed arrays is above)."""

    Mt: np.ndarray  # (R, 13, ns) complex modal table
    VW: np.ndarray  # (R, 2 ns, ns) complex V_r over W_r
    nm: np.ndarray  # (R,) int64 modes kept per regime
    Ac: np.ndarray  # (R, ns, ns + 1) the regime matrix A_r and its constant c_r
    G: np.ndarray  # (2, ns) forcing columns gh, gT (real arithmetic of _rate)
    Vabs: np.ndarray  # (R, n, ns) |V_r| of the switching rows
    Bt: np.ndarray  # (R, _B_VL + ns, n) per-regime bounds
    Lg: np.ndarray  # (R, n_sub + 1, ns) exp(lambda_k t_j) at the grid, or (1, 1, 1)
    Lga: np.ndarray  # |Lg|
    Pg: np.ndarray  # (2, n_sub + 1) exp(i Omega t_j) at the grid
    Ld: np.ndarray  # (R, n_dense, ns) exp(lambda_k t_j) at the dense samples, or (1, 1, 1)
    Pd: np.ndarray  # (2, n_dense) exp(i Omega t_j) at the dense samples
    switching: np.ndarray  # (n,) int64 1 for a dead-zone element
    sw: np.ndarray  # (n_sw,) int64 indices of the switching elements
    gap: np.ndarray  # (n,) clearance half-widths
    wjet: float  # fastest rate present (scale of the Taylor expansions)
    n_sub: int  # bracketing sub-intervals per period
    grid_ok: bool  # the grid tables exist (no overflow of exp(-lambda t_s))
    om_h: float  # Omega_h
    om_T: float  # Omega_T
    T: float  # forcing period
    phi_h: float  # phases of the excitations
    phi_T: float
    n_reg: int  # contact regimes 3^n (regime r + n_reg s at stiffness level s)
    kt_rect: bool  # rectangular mesh stiffness (issue 15): time events at its switches
    kt_cr1: float  # contact ratio - 1: mesh phase (cycles) of the switch to one pair
    kt_c: float  # mesh period 2 pi / Omega_h
    kt_rho: float  # mesh cycles per forcing period
    kt_u0: float  # mesh phase at t = 0 (cycles, in [0, 1))
    wx: np.ndarray  # (L - 1,) frequencies te_l Omega_h of the TE harmonics beyond the first
    tex: np.ndarray  # (L - 1,) their harmonic numbers te_l (float)
    phx: np.ndarray  # (L - 1,) their phases phi_l


class _Control(NamedTuple):
    """The job's counts and switches, as the kernel reads them."""

    n_transient: int
    n_periods: int
    n_dense: int
    max_events: int
    chatter: int
    tangent: bool
    mirror: bool  # project on the mirror-invariant subspace (see _mirror_invariant)


class _Out(NamedTuple):
    """Preallocated outputs the kernel writes (the fields of KernelOutput)."""

    poincare: np.ndarray  # (n_periods, ns)
    dense: np.ndarray  # (n_periods n_dense, ns)
    final: np.ndarray  # (ns,)
    ev_t: np.ndarray  # (max_log,)
    ev_i: np.ndarray  # (max_log, 3) int64 element, zone before, zone after
    counters: np.ndarray  # (5,) int64 steps, rejected, events, grazings, events kept
    jac: np.ndarray  # (n_periods or 0, ns, ns)
