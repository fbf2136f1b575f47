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
switching function. An interval whose ends lie on one side is tested rigorously for a
hidden double crossing or a touch: with M >= |u'''| for the rest of the segment (from the
modal amplitudes, which only decay), Taylor bounds from both ends either keep u on its side
or the interval is split at its midpoint, in order, until it is cleared or a sign change is
bracketed; a root is accepted as the earliest when u is provably monotone on its bracket,
else after the same test on the part before it. (Regimes with |Re lambda| T > 600 fall back
to locating an extremum where u' changes sign.) Roots are refined to round-off on the
closed form: from a Hermite-cubic guess, each iterate evaluates the jet (the function and
four derivatives, one exponential per mode) and steps to the root of its Taylor cubic; the
state at the root is the jet's Taylor sum. The vector field is continuous across every
boundary (the element forces are continuous), so the state and the tangent flow pass
through a switch unchanged (no saltation); the per-period Jacobian is the product of the
regime propagators V exp(lambda d) V^-1.

Cost (what makes it ~1000x faster than SciPy with events): one mode per conjugate pair; grid
points evaluated from tabulated exp(lambda t_j), exp(i Omega t_j) and per-segment
coefficients of the switching rows only (no exponential, no full state); grid points skipped
while the same Taylor bounds prove no boundary reachable; a rigorous range bound that
ends the search for a period without switches; segments carried across period ends;
tables packed in few arrays and the loop compiled without reference counting, which cost
two atomic updates for every array handed to a compiled helper.

Beyond the paper (issue 15): with the rectangular mesh stiffness k(t) (single / double
tooth contact, :class:`~geardyn.MeshStiffness`) the system is still linear time-invariant
between its switches in each contact regime, so the switches are time events: the regime
tables are formed per contact regime and stiffness level (regime r + 3^n s), the kernel
carries the mesh phase and, at each switch, restarts the segment from the state there (the
state and the tangent flow pass unchanged: the switch time does not depend on the state, so
the saltation matrix is the identity). A multi-harmonic transmission error adds one
sinusoidal particular solution per harmonic l Omega_h, summed. The Fourier stiffness is not
piecewise constant: :func:`prepare` refuses it (``method="auto"`` runs RK).

There is no truncation error: the result is the accuracy reference for the RK solver.
Limits (checked before the kernel runs, see :func:`applicable`): each regime matrix must be
diagonalisable with a well-conditioned eigenbasis (an undamped free flight, zero stiffness and
zero damping on one coordinate, is a Jordan block), and no excitation frequency may coincide
with an undamped natural frequency of a regime. ``method="auto"`` falls back to RK there.
"""

from __future__ import annotations

import cmath
import itertools
import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..model.core import KT_FOURIER, KT_RECTANGULAR, CoreArrays
from ..model.elements import DEADZONE, HERTZ, LINEAR
from ._common import (
    CHATTER,
    MAX_EVENTS,
    RUNAWAY,
    RUNAWAY_LIMIT,
    SUCCESS,
    Job,
    KernelOutput,
)
from ._tables import (
    _B_CV,
    _B_RU,
    _B_RV,
    _B_VL,
    _BMH,
    _BMT,
    _BPH,
    _BPT,
    _CM,
    _LAM,
    _NMT,
    _PAH,
    _PAT,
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
    exp_table,
    forced_amplitudes,
    period_tables,
    phasor_table,
)

__all__ = ["run", "applicable", "regimes", "compiled_inputs", "kernel", "Control", "Outputs"]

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
    if core.Fhl is None or len(core.Fhl) <= 1:
        return []
    if int(core.te_l[0]) != 1:
        raise ValueError(f"the first TE harmonic must be harmonic 1 (got {core.te_l[0]})")
    return [(int(core.te_l[q]), np.asarray(core.Fhl[q], dtype=float), float(core.phi_hl[q]))
            for q in range(1, len(core.Fhl))]  # fmt: skip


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


@njit(cache=True, nogil=True, _nrt=False)
def _project_mirror(x):
    """x <- (x + S x) / 2 on the mirror-invariant subspace y_g1 = -y_g2."""
    y = 0.5 * (x[0] - x[1])
    x[0] = y
    x[1] = -y
    v = 0.5 * (x[3] - x[4])
    x[3] = v
    x[4] = -v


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


def compiled_inputs(core: CoreArrays, job: Job, tables) -> tuple:
    """(per-period tables, mirror symmetric) for a caller that runs the compiled kernel from
    its own compiled loop (the basin engine's early-stop driver) as
    ``kernel(tables, Control(...), Outputs(...), x0) -> (status, periods done, events
    logged)``, with the fields :func:`run` fills. ``Control.mirror`` is the second value and
    a start on the invariant subspace y_g1 = -y_g2 (see :func:`_mirror_invariant`)."""
    tab, problem = tables
    if problem:
        raise ValueError(f"the exact solver does not apply: {problem}; use method='rk'.")
    sym = bool(core.n == 3 and _mirror_invariant(core, np.zeros(6)))
    return _kernel_tables(core, job, tab), sym


def run(core: CoreArrays, job: Job, tables=None) -> KernelOutput:
    """Integrate ``job`` with the closed-form event-driven kernel.

    ``tables`` is the result of :func:`regimes` for this core and frequency, if the caller
    has it already (``simulate`` checks applicability with it).
    """
    tab, problem = tables if tables is not None else regimes(core, job.omega_h, job.omega_T)
    if problem:
        raise ValueError(f"the exact solver does not apply: {problem}; use method='rk'.")
    ns = 2 * core.n
    n_log = job.max_log
    poincare = np.zeros((job.n_periods, ns))
    dense = np.zeros((job.n_periods * job.n_dense, ns))
    final = np.zeros(ns)
    ev_t = np.empty(n_log)  # (only the entries the kernel writes are read)
    ev_i = np.empty((n_log, 3), np.int64)
    counters = np.zeros(5, np.int64)
    jac = np.zeros((job.n_periods if job.tangent else 0, ns, ns))
    tabs = _kernel_tables(core, job, tab)
    ctl = _Control(
        n_transient=int(job.n_transient), n_periods=int(job.n_periods),
        n_dense=int(job.n_dense), max_events=int(job.max_events), chatter=int(job.chatter),
        tangent=bool(job.tangent), mirror=_mirror_invariant(core, job.x0),
    )  # fmt: skip
    out = _Out(poincare=poincare, dense=dense, final=final, ev_t=ev_t, ev_i=ev_i,
               counters=counters, jac=jac)  # fmt: skip
    x0 = np.ascontiguousarray(job.x0, dtype=np.float64)
    status, done, n_logged = _kernel(tabs, ctl, out, x0)
    return KernelOutput(
        status=status, poincare=poincare, dense=dense, final=final,
        ev_t=ev_t[:n_logged], ev_el=ev_i[:n_logged, 0], ev_from=ev_i[:n_logged, 1],
        ev_to=ev_i[:n_logged, 2], counters=counters, jac=jac, periods_done=done,
    )  # fmt: skip


# ---------------------------------------------------------------------------------------------
# Compiled kernel
# ---------------------------------------------------------------------------------------------
# Regime r keeps m = nm[r] modes, one of each conjugate pair with its weight folded into V
# (see _conjugate_halves), so every modal loop runs over k < m and the state is
# x = Re(V_r eta).
#
# The tables travel packed in few arrays, named by the NamedTuples below (_Tables, _Control,
# _Out, _Work): every array handed to a compiled helper compiled with reference counting
# costs a pair of atomic updates per call (measured: half the kernel time with one array
# per quantity), so the kernel and its helpers run with _nrt=False, and the per-interval
# helpers of the main loop are inlined:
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


@njit(cache=True, nogil=True, _nrt=False)
def _phasors(tau, om_h, psi_h, om_T, psi_T):
    """exp(i(Omega_h tau + psi_h)) and exp(i(Omega_T tau + psi_T))."""
    return cmath.exp(1j * (om_h * tau + psi_h)), cmath.exp(1j * (om_T * tau + psi_T))


@njit(cache=True, nogil=True, _nrt=False)
def _particular(r, m, tau, Mt, Eh, ET, Z, row, xh):
    """Z[row] = modal particular solution P(tau) of regime r; Eh = exp(i(Om_h tau + psi_h))."""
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


@njit(inline="always", nogil=True, _nrt=False)
def _extra_uva(r, i, t, Mt, xh):
    """(u_i, u_i', u_i'') of the particular solution of the TE harmonics beyond the first at
    t, from their physical rows (E_x = exp(i(w_x t + psi_x)), w_x, psi_x = xh[:, x])."""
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


@njit(cache=True, nogil=True, _nrt=False)
def _to_state(r, m, VW, Z, row, x):
    """x = Re(V_r Z[row]): modal to physical state."""
    ns = x.shape[0]
    for i in range(ns):
        s = 0.0
        for k in range(m):
            s += (VW[r, i, k] * Z[row, k]).real
        x[i] = s


@njit(cache=True, nogil=True, _nrt=False)
def _state(r, m, tau, tau_s, Mt, VW, Z, om_h, psi_h, om_T, psi_T, x, xh):
    """x(tau) of regime r from the homogeneous amplitudes Z[_HOM] fixed at tau_s."""
    Eh, ET = _phasors(tau, om_h, psi_h, om_T, psi_T)
    _particular(r, m, tau, Mt, Eh, ET, Z, _ETA, xh)
    d = tau - tau_s
    for k in range(m):
        Z[_ETA, k] += cmath.exp(Mt[r, _LAM, k] * d) * Z[_HOM, k]
    _to_state(r, m, VW, Z, _ETA, x)


@njit(cache=True, nogil=True, _nrt=False)
def _state_carry(r, m, T, tau_s, Mt, VW, Z, om_h, psi_h, om_T, psi_T, grid_ok, Lg, Pg, eph,
                 epT, x, xh):  # fmt: skip
    """x(T) at the period end, and Z[_HOM] carried over to a segment restarting at tau = 0.

    The particular solution depends on the absolute phase only (continuous across the period
    boundary), so the new amplitudes are the old ones propagated to T: hom_k e^{lambda_k
    (T - tau_s)}, or hom_k + c_k T for a zero mode, whose ramp c_k tau restarts at tau = 0.
    Continuing the segment saves the restart W x - P(0) of every period. With the grid
    tables the propagation is exp(lambda T) homg and the phasors are tabulated too (no
    exponential); without them it is the closed form.
    """
    n_sub = Lg.shape[1] - 1
    if grid_ok:
        Eh = Pg[0, n_sub] * eph
        ET = Pg[1, n_sub] * epT
    else:
        Eh, ET = _phasors(T, om_h, psi_h, om_T, psi_T)
    _particular(r, m, T, Mt, Eh, ET, Z, _ETA, xh)
    d = T - tau_s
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
    _to_state(r, m, VW, Z, _ETA, x)


@njit(cache=True, nogil=True, _nrt=False)
def _rate(r, x, Ac, G, sh, sT, xd, tau, xh):
    """x' = A_r x + c_r + gh sh + gT sT (real arithmetic; sh, sT the excitation sines), plus
    the TE harmonics beyond the first at tau (rows 2 .. of G)."""
    ns = x.shape[0]
    for i in range(ns):
        s = Ac[r, i, ns] + G[0, i] * sh + G[1, i] * sT
        for q in range(xh.shape[1]):
            s += G[2 + q, i] * math.sin(xh[0, q] * tau + xh[1, q])
        for j in range(ns):
            s += Ac[r, i, j] * x[j]
        xd[i] = s


@njit(cache=True, nogil=True, _nrt=False)
def _start_segment(r, m, tau, x, Mt, VW, Z, Eh, ET, xh):
    """Homogeneous amplitudes Z[_HOM] = W x - P(tau) for a segment starting at tau."""
    ns = x.shape[0]
    _particular(r, m, tau, Mt, Eh, ET, Z, _ETA, xh)
    for k in range(m):
        s = 0j
        for j in range(ns):
            s += VW[r, ns + k, j] * x[j]
        Z[_HOM, k] = s - Z[_ETA, k]


@njit(cache=True, nogil=True, _nrt=False)
def _no_crossing(r, m, Z, Mt, VW, Vabs, Bt, switching, zone, gap):
    """True if no switching function of regime r can reach a boundary, ever.

    Rigorous range bound of the closed form: u_i(t) = ubar_i + sum_k Re(V_ik (e^{lambda_k d}
    hom_k + periodic_k(t))) with |e^{lambda d}| <= 1 (Re lambda <= 0), so
    |u_i - ubar_i| <= sum_k |V_ik| (|hom_k| + |b+h_k| + |b-h_k| + |b+T_k| + |b-T_k|); the
    hom-free parts (Bt[r, 0] ubar, Bt[r, 1] bound) are tabulated per regime in run(). A
    drifting zero mode (constant forcing on lambda = 0) or a growing mode defeats the bound
    (Bt[r, 2] = 0). This is what makes no-impact responses cost one evaluation per period.
    """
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


@njit(cache=True, nogil=True, _nrt=False)
def _propagate_tangent(r, m, d, Mt, VW, Z, J, tmpc, tmpr):
    """J <- Re(V exp(lambda d) W) J."""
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


@njit(cache=True, nogil=True, _nrt=False)
def _sign_with_rate(g, gd, gdd):
    """Sign of g just after a point where g may be exactly zero (use the rates then)."""
    if g != 0.0:
        return 1.0 if g > 0.0 else -1.0
    if gd != 0.0:
        return 1.0 if gd > 0.0 else -1.0
    return 1.0 if gdd >= 0.0 else -1.0


@njit(cache=True, nogil=True, _nrt=False)
def _dense_until(t_end, nd, n_dense, T, kept, r, m, tau_s, Mt, VW, Z, Bt, Ld, Pd, eph, epT,
                 grid_ok, om_h, psi_h, om_T, psi_T, xt, dense, xh):  # fmt: skip
    """Store the dense samples j T / n_dense <= t_end (j >= nd) of the current segment.

    From the tables of exp(lambda t_j), exp(i Omega t_j) at the sample times (``Ld``, ``Pd``)
    and the physical rows of the particular solution, like a grid step: no exponential.
    """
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
                    du, dv, _ = _extra_uva(r, i, t, Mt, xh)
                    u += du
                    v += dv
                dense[row, i] = u
                dense[row, n + i] = v
        else:
            _state(r, m, t, tau_s, Mt, VW, Z, om_h, psi_h, om_T, psi_T, xt, xh)
            for i in range(xt.shape[0]):
                dense[row, i] = xt[i]
        nd += 1
    return nd


@njit(cache=True, nogil=True, _nrt=False)
def _copy(dst, src):
    """dst[:] = src without a slice (see _integrate)."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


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


@njit(cache=True, nogil=True, _nrt=False)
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
        m = tab.nm[r]
        tau_s = 0.0
        eph = cmath.exp(1j * psi_h)
        epT = cmath.exp(1j * psi_T)
        if restart:
            _start_segment(r, m, 0.0, wk.x, tab.Mt, tab.VW, Z, eph, epT, wk.xh)
            safe = False
            ev_period = 0
        if not safe and ev_period == 0:
            # (a safe segment carried over stays safe, as its bound only shrinks; after a
            # period with switches the bound of the last switch is recent enough)
            safe = _no_crossing(r, m, Z, tab.Mt, tab.VW, tab.Vabs, tab.Bt, tab.switching,
                                wk.zone, tab.gap)  # fmt: skip
        if tab.grid_ok:
            for k in range(m):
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
                nd = _dense_until(t_end, nd, n_dense, T, kept, r, m, tau_s, tab.Mt, tab.VW, Z,
                                  tab.Bt, tab.Ld, tab.Pd, eph, epT, tab.grid_ok, tab.om_h,
                                  psi_h, tab.om_T, psi_T, wk.xt, out.dense, wk.xh)  # fmt: skip
                counters[0] += 1
                if t_k >= T:
                    break
                for q in range(tab.sw.shape[0]):
                    wk.th_el[tab.sw[q]] = 2.0 * T  # (no contact switch at t_k)
                status, r, n_events, ev_period, n_log, Eh_a, ET_a = _switches(
                    tab, ctl, out, wk, kp, kept, r, m, t_k, 3.0 * T, tau_s, psi_h, psi_T,
                    Eh_hit, ET_hit, n_events, ev_period, n_log, lev_k,
                )  # fmt: skip
                j = max(j, min(n_sub - 1, int(t_k / dt_sub)))
                lev, e_k, lev_k, t_k, m, ta, tau_s, a_valid, seg_new, safe = _after_stiffness(
                    tab, wk, r, lev_k, e_k, u_start, t_k, True)  # fmt: skip
                if status != SUCCESS:  # (no contact switch here: a budget spent before)
                    return status, max(kept, 0), n_log
                continue
            if not a_valid:  # values at ta (kept from the previous interval otherwise)
                _interval_start(tab, wk, r, m, Eh_a, ET_a, seg_new, ta)
                if tab.grid_ok:
                    seg_new = False
                a_valid = True
            # next grid point: j + 1, or further when no boundary can be reached before it
            jt, skipping = _grid_skip(tab, wk, r, j, ta, dt_sub)
            tb = jt * dt_sub
            if jt == n_sub:
                tb = T
            _interval_end(tab, wk, r, m, jt, tb, tau_s, eph, epT, psi_h, psi_T)
            t_hit, t_eta, Eh_hit, ET_hit = _earliest_crossing(
                tab, wk, counters, r, m, ta, tb, skipping, tau_s, psi_h, psi_T, Eh_hit, ET_hit
            )
            # a stiffness switch first (or together with a contact switch, within round-off)
            stiff = t_k <= tb and t_k <= t_hit + _TIME_ROUNDOFF * (1.0 + T)
            pure = stiff and t_k < t_hit - _TIME_ROUNDOFF * (1.0 + T)
            if pure:
                t_hit = t_k  # (every th_el is later: no contact switch at t_k)
            # dense samples of the current segment up to the switch (or the grid point)
            if nd < n_dense:
                nd = _dense_until(min(t_hit, tb), nd, n_dense, T, kept, r, m, tau_s, tab.Mt,
                                  tab.VW, Z, tab.Bt, tab.Ld, tab.Pd, eph, epT, tab.grid_ok,
                                  tab.om_h, psi_h, tab.om_T, psi_T, wk.xt,
                                  out.dense, wk.xh)  # fmt: skip
            if t_hit > T and not stiff:
                # no switch: advance to the next grid point
                if not _advance(tab, wk, r, m, tb, tau_s, psi_h, psi_T, out.final):
                    return RUNAWAY, max(kept, 0), n_log
                a_valid = True
                counters[0] += 1
                ta = tb
                j = jt
                continue
            status, r, n_events, ev_period, n_log, Eh_a, ET_a = _switches(
                tab, ctl, out, wk, kp, kept, r, m, t_hit, t_eta, tau_s, psi_h, psi_T, Eh_hit,
                ET_hit, n_events, ev_period, n_log, lev_k if stiff else lev,
            )  # fmt: skip
            if stiff:
                j = max(j, min(jt - 1, int(t_hit / dt_sub)))
                lev, e_k, lev_k, t_k, m, ta, tau_s, a_valid, seg_new, safe = _after_stiffness(
                    tab, wk, r, lev_k, e_k, u_start, t_hit, pure)  # fmt: skip
                if status != SUCCESS:
                    return status, max(kept, 0), n_log
                continue
            m = tab.nm[r]
            ta = t_hit
            tau_s = t_hit
            a_valid = False
            seg_new = True
            # the range bound is checked at the start of the next period without switches
            # (a period late at worst): right after a switch it holds hardly ever
            safe = False
            if status != SUCCESS:
                return status, max(kept, 0), n_log
        if not _period_end(tab, ctl, out, wk, kept, r, m, tau_s, eph, epT, psi_h, psi_T):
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
@njit(inline="always", nogil=True, _nrt=False)
def _regime(zone, n_reg, lev):
    """Regime number sum_i (z_i + 1) 3^i of the zones, + n_reg lev at stiffness level lev."""
    r = 0
    for i in range(zone.shape[0]):
        r += (zone[i] + 1) * 3**i
    return r + n_reg * lev


# --- rectangular mesh stiffness: time events -------------------------------------------------
@njit(inline="always", nogil=True, _nrt=False)
def _stiffness_time(tab, e, u_start):
    """Time in the period of the switch at mesh phase e (cycles from the period start phase
    u_start), or 4T when it is not before the period end (the next period starts at the
    level after it)."""
    t = (e - u_start) * tab.kt_c
    return t if t < tab.T else 4.0 * tab.T


@njit(inline="always", nogil=True, _nrt=False)
def _after_stiffness(tab, wk, r, lev_new, e_k, u_start, t_s, pure):
    """State of the loop after a stiffness switch at t_s (the new segment formed by
    :func:`_switches`): (lev, e_k, lev_k, t_k, m, ta, tau_s, a_valid, seg_new, safe).

    The next switch alternates: from phase m + cr - 1 (to one pair) to m + 1 (to two pairs),
    from an integer m to m + cr - 1. After a switch with no contact switch at the same
    instant, the range bound of the new segment is checked at once (a no-impact motion then
    costs one evaluation per stiffness interval).
    """
    if lev_new == 1:
        e_next = math.floor(e_k) + 1.0
    else:
        e_next = e_k + tab.kt_cr1
    m = tab.nm[r]
    safe = False
    if pure:
        safe = _no_crossing(r, m, wk.Z, tab.Mt, tab.VW, tab.Vabs, tab.Bt, tab.switching,
                            wk.zone, tab.gap)  # fmt: skip
    return (lev_new, e_next, 1 - lev_new, _stiffness_time(tab, e_next, u_start), m, t_s, t_s,
            False, True, safe)  # fmt: skip


@njit(inline="always", nogil=True, _nrt=False)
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


@njit(inline="always", nogil=True, _nrt=False)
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


# --- values at the interval start ------------------------------------------------------------
@njit(inline="always", nogil=True, _nrt=False)
def _interval_start(tab, wk, r, m, Eh_a, ET_a, seg_new, ta):
    """U[_UA.._MA] at ta from the state xa (and, for a new segment, its coefficients C)."""
    xa, xd, U, Z, Mt, VW, Bt = wk.xa, wk.xd, wk.U, wk.Z, tab.Mt, tab.VW, tab.Bt
    n = U.shape[1]
    if not tab.grid_ok:
        _rate(r, xa, tab.Ac, tab.G, Eh_a.imag, ET_a.imag, xd, ta, wk.xh)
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
                a += _extra_uva(r, i, ta, Mt, wk.xh)[2]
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
@njit(inline="always", nogil=True, _nrt=False)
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
@njit(inline="always", nogil=True, _nrt=False)
def _interval_end(tab, wk, r, m, jt, tb, tau_s, eph, epT, psi_h, psi_T):
    """U[_UB.._MB] at grid point jt (time tb).

    (u, u', u'') of the switching coordinates and the bound on |u'''| after it: physical
    rows of the particular solution plus the segment's coefficients C times the tabulated
    exp(lambda t_j), no exponential and no modal state. Without the grid tables: the state
    from the closed form.
    """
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
                du, dv, da = _extra_uva(r, i, tb, Mt, wk.xh)
                u += du
                v += dv
                a += da
            U[_UB, i] = u
            U[_VB, i] = v
            U[_AB, i] = a
            U[_MB, i] = b
    else:
        xt, xd = wk.xt, wk.xd
        om_h, om_T = tab.om_h, tab.om_T
        _state(r, m, tb, tau_s, Mt, tab.VW, wk.Z, om_h, psi_h, om_T, psi_T, xt, wk.xh)
        _rate(r, xt, tab.Ac, tab.G, math.sin(om_h * tb + psi_h), math.sin(om_T * tb + psi_T),
              xd, tb, wk.xh)  # fmt: skip
        n = U.shape[1]
        for i in range(n):
            U[_UB, i] = xt[i]
            U[_VB, i] = xt[n + i]
            U[_AB, i] = xd[n + i]


_NONE, _LEAVING, _ROOT = 0, 1, 2  # outcomes of _crossing


# --- brackets: earliest crossing of every element in (ta, tb] --------------------------------
@njit(inline="always", nogil=True, _nrt=False)
def _earliest_crossing(tab, wk, counters, r, m, ta, tb, skipping, tau_s, psi_h, psi_T, Eh_hit,
                       ET_hit):  # fmt: skip
    """(t_hit, t_eta, Eh_hit, ET_hit): the earliest switch in (ta, tb] (2T when none).

    Per switching element, th_el / side_el get its earliest crossing and the boundary
    crossed; t_eta is the time at which Z[_EHIT] holds the modal state from the root
    finder's Taylor sum (3T when none), Eh_hit, ET_hit the phasors there.
    """
    T = tab.T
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
            what, th, have_eta = _crossing(tab, wk, counters, r, m, i, side, ta, tb, tau_s,
                                           psi_h, psi_T)  # fmt: skip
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


@njit(inline="always", nogil=True, _nrt=False)
def _crossing(tab, wk, counters, r, m, i, side, ta, tb, tau_s, psi_h, psi_T):
    """(what, th, have_eta): the earliest crossing of boundary ``side`` by element i.

    ``what`` is _NONE (no crossing in (ta, tb]), _LEAVING (leaving its zone at ta) or _ROOT
    (a crossing at th; have_eta when the root finder left the modal state in Z[_EROOT]).
    """
    U, gap, Mt, VW, Z, stk = wk.U, tab.gap, tab.Mt, tab.VW, wk.Z, wk.stk
    T, wjet, om_h, om_T = tab.T, tab.wjet, tab.om_h, tab.om_T
    rigorous = tab.grid_ok and tab.Bt[r, 3, 0] != 0.0  # the |u'''| bound holds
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
        st = _hidden_crossing(r, m, i, off, s0, ta, gh0, v0, U[_AA, i], tb, g1,
                              v1, U[_AB, i], U[_MA, i], T, tau_s, Mt, VW, Z,
                              om_h, psi_h, om_T, psi_T, stk, wk.xh)  # fmt: skip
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
            te = _root_rate(r, m, i, ta, tb, v0, t0, tau_s, Mt, VW, Z, om_h,
                            psi_h, om_T, psi_T, wk.xh)  # fmt: skip
            xt = wk.xt
            _state(r, m, te, tau_s, Mt, VW, Z, om_h, psi_h, om_T, psi_T, xt, wk.xh)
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
        th, have_eta = _root_value(r, m, i, off, lo, hi, s0, t0, tau_s, Mt, VW,
                                   Z, om_h, psi_h, om_T, psi_T, wjet, wk.xh)  # fmt: skip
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
        vt, at_ = _rates_at(r, m, i, th, Z, VW)
        st = _hidden_crossing(r, m, i, off, s0, lo, g0, v0, a_lo, th, 0.0, vt,
                              at_, M3, T, tau_s, Mt, VW, Z, om_h, psi_h, om_T,
                              psi_T, stk, wk.xh)  # fmt: skip
        if st != 1:
            if st == 2:
                counters[3] += 1  # a touch before the crossing: no switch
            # (the root's jet in Z was overwritten: recompute the state)
            th, have_eta = _root_value(r, m, i, off, lo, hi, s0, th, tau_s, Mt,
                                       VW, Z, om_h, psi_h, om_T, psi_T,
                                       wjet, wk.xh)  # fmt: skip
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


# --- no switch: advance to the next grid point -----------------------------------------------
@njit(inline="always", nogil=True, _nrt=False)
def _advance(tab, wk, r, m, tb, tau_s, psi_h, psi_T, final):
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
            _state(r, m, tb, tau_s, tab.Mt, tab.VW, wk.Z, tab.om_h, psi_h, tab.om_T, psi_T,
                   final, wk.xh)  # fmt: skip
            return False
    return True


# --- switches at t_hit (all elements crossing within round-off of it) ------------------------
@njit(inline="always", nogil=True, _nrt=False)
def _switches(tab, ctl, out, wk, kp, kept, r, m, t_hit, t_eta, tau_s, psi_h, psi_T, Eh_hit,
              ET_hit, n_events, ev_period, n_log, lev):  # fmt: skip
    """Switch every element crossing at t_hit and start the new regime's segment there, at
    stiffness level ``lev`` (a stiffness switch at t_hit changes it; none crossing then: a
    time event only, the state passes unchanged).

    Returns (status, r, n_events, ev_period, n_log, Eh_a, ET_a): SUCCESS, or MAX_EVENTS /
    CHATTER (state in out.final) when a budget is spent; the new regime and the phasors at
    t_hit.
    """
    T, Mt, VW, gap, om_h, om_T = tab.T, tab.Mt, tab.VW, tab.gap, tab.om_h, tab.om_T
    xa, Z, zone, th_el, side_el, fresh = wk.xa, wk.Z, wk.zone, wk.th_el, wk.side_el, wk.fresh
    counters, ev_t, ev_i = out.counters, out.ev_t, out.ev_i
    at_root = t_eta == t_hit
    if at_root:  # the root finder's Taylor sum gave the modal state there
        _to_state(r, m, VW, Z, _EHIT, xa)
    else:
        _state(r, m, t_hit, tau_s, Mt, VW, Z, om_h, psi_h, om_T, psi_T, xa, wk.xh)
    if ctl.tangent and kept >= 0:
        _propagate_tangent(r, m, t_hit - tau_s, Mt, VW, Z, wk.J, wk.tmpc, wk.tmpr)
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
    if at_root:  # (and the phasors)
        Eh_a = Eh_hit
        ET_a = ET_hit
    else:
        Eh_a, ET_a = _phasors(t_hit, om_h, psi_h, om_T, psi_T)
    _start_segment(r, m, t_hit, xa, Mt, VW, Z, Eh_a, ET_a, wk.xh)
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
    return status, r, n_events, ev_period, n_log, Eh_a, ET_a


# --- end of period: state at T, and the segment carried into the next period -----------------
@njit(inline="always", nogil=True, _nrt=False)
def _period_end(tab, ctl, out, wk, kept, r, m, tau_s, eph, epT, psi_h, psi_T):
    """x <- x(T) (projected on the mirror subspace), the per-period Jacobian of a kept
    period; False (state in out.final) on a runaway."""
    T, xa, x = tab.T, wk.xa, wk.x
    _state_carry(r, m, T, tau_s, tab.Mt, tab.VW, wk.Z, tab.om_h, psi_h, tab.om_T, psi_T,
                 tab.grid_ok, tab.Lg, tab.Pg, eph, epT, xa, wk.xh)  # fmt: skip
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
        _propagate_tangent(r, m, T - tau_s, tab.Mt, tab.VW, wk.Z, J, wk.tmpc, wk.tmpr)
        for i in range(ns):
            for jj in range(ns):
                out.jac[kept, i, jj] = J[i, jj]
    return True


@njit(cache=True, nogil=True, _nrt=False)
def _hermite(s, g0, d0, g1, d1):
    """Cubic Hermite interpolant on [0, 1] (d0, d1 = slopes times the interval) and slope."""
    s2 = s * s
    s3 = s2 * s
    H = (2 * s3 - 3 * s2 + 1) * g0 + (s3 - 2 * s2 + s) * d0
    H += (3 * s2 - 2 * s3) * g1 + (s3 - s2) * d1
    dH = (6 * s2 - 6 * s) * (g0 - g1) + (3 * s2 - 4 * s + 1) * d0 + (3 * s2 - 2 * s) * d1
    return H, dH


@njit(cache=True, nogil=True, _nrt=False)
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


@njit(cache=True, nogil=True, _nrt=False)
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


@njit(cache=True, nogil=True, _nrt=False)
def _jet(r, m, tau, tau_s, Mt, Z, om_h, psi_h, om_T, psi_T, xh):
    """Z[_JET + q, k] = d^q eta_k / dtau^q at tau, q = 0 .. 4, from the closed form.

    Every term of the modal solution is an exponential, so each derivative multiplies it by
    its rate (lambda_k, +-i Omega): one exponential per mode for the whole jet.
    """
    Eh, ET = _phasors(tau, om_h, psi_h, om_T, psi_T)
    Z[_EPH, 0] = Eh
    Z[_EPH, 1] = ET
    Z[_JT, 0] = tau
    Ehc = Eh.conjugate()
    ETc = ET.conjugate()
    wh = 1j * om_h
    wT = 1j * om_T
    d = tau - tau_s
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


@njit(cache=True, nogil=True, _nrt=False)
def _jet_row(r, m, i, q, VW, Z):
    """d^q u_i / dtau^q at the jet's time: Re sum_k V_ik Z[_JET + q, k] (u_i = row i)."""
    s = 0.0
    for k in range(m):
        s += (VW[r, i, k] * Z[_JET + q, k]).real
    return s


@njit(cache=True, nogil=True, _nrt=False)
def _expi_small(x):
    """exp(i x) for |x| <= 1e-3 by its Taylor series (remainder below x^6 / 720 < 2e-21)."""
    x2 = x * x
    return complex(1.0 - x2 / 2.0 + x2 * x2 / 24.0, x * (1.0 - x2 / 6.0 + x2 * x2 / 120.0))


@njit(cache=True, nogil=True, _nrt=False)
def _root_value(r, m, i, off, lo, hi, s0, t0, tau_s, Mt, VW, Z, om_h, psi_h, om_T, psi_T, wjet,
                xh):  # fmt: skip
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
    t = t0 if lo < t0 < hi else hi
    for _ in range(100):
        _jet(r, m, t, tau_s, Mt, Z, om_h, psi_h, om_T, psi_T, xh)
        u1 = _jet_row(r, m, i, 1, VW, Z)
        u2 = _jet_row(r, m, i, 2, VW, Z)
        u3 = _jet_row(r, m, i, 3, VW, Z)
        u4 = _jet_row(r, m, i, 4, VW, Z)
        g = _jet_row(r, m, i, 0, VW, Z) - off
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
                Z[_EPH, 0] *= _expi_small(om_h * s)
                Z[_EPH, 1] *= _expi_small(om_T * s)
                return tn, True
            return tn, False
        if hi - lo <= 2.0 * tol:
            return tn, False
        t = tn
    return t, False


@njit(cache=True, nogil=True, _nrt=False)
def _side_bound(sg, sv, sa, M, D):
    """Lower bound of s g on (0, D] from s g, s g', s g'' at the start and M >= |g'''|.

    s g(t + x) >= s g + x c(x) with c(x) = s g' + min(0, s g'') x / 2 - M x^2 / 6, and c
    decreases in x; returns (bound, c(D)): the bound holds for every x in (0, D].
    """
    c = sv + min(0.0, sa) * D * 0.5 - M * D * D / 6.0
    return sg + min(0.0, c) * D, c


@njit(cache=True, nogil=True, _nrt=False)
def _hidden_crossing(r, m, i, off, s0, ta, g0, v0, a0, tb, g1, v1, a1, M, T, tau_s, Mt, VW, Z,
                     om_h, psi_h, om_T, psi_T, stk, xh):  # fmt: skip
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
        _jet(r, m, tm, tau_s, Mt, Z, om_h, psi_h, om_T, psi_T, xh)
        gm = _jet_row(r, m, i, 0, VW, Z) - off
        vm = _jet_row(r, m, i, 1, VW, Z)
        am = _jet_row(r, m, i, 2, VW, Z)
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


@njit(cache=True, nogil=True, _nrt=False)
def _rates_at(r, m, i, t, Z, VW):
    """(u_i', u_i'') at t from the jet of the root finder's last iterate (Z[_JET ..], taken
    at the time Z[_JT, 0]): Taylor shift by s = t - t_iterate, which the
    root finder keeps below 1e-3 / wjet, so the terms left out are far below the margins of
    the bounds that use these rates."""
    u1 = _jet_row(r, m, i, 1, VW, Z)
    u2 = _jet_row(r, m, i, 2, VW, Z)
    u3 = _jet_row(r, m, i, 3, VW, Z)
    u4 = _jet_row(r, m, i, 4, VW, Z)
    s = t - Z[_JT, 0].real
    return u1 + s * (u2 + 0.5 * s * u3), u2 + s * (u3 + 0.5 * s * u4)


@njit(cache=True, nogil=True, _nrt=False)
def _root_rate(r, m, i, lo, hi, v0, t0, tau_s, Mt, VW, Z, om_h, psi_h, om_T, psi_T, xh):
    """Root of u_i' in (lo, hi), where u_i' has sign of v0 at lo (an extremum of u_i).

    Safeguarded Newton, u_i' and u_i'' from the jet of the closed form.
    """
    t = t0 if lo < t0 < hi else 0.5 * (lo + hi)
    for _ in range(100):
        _jet(r, m, t, tau_s, Mt, Z, om_h, psi_h, om_T, psi_T, xh)
        v = _jet_row(r, m, i, 1, VW, Z)
        a = _jet_row(r, m, i, 2, VW, Z)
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


#: the compiled kernel and its argument types, for compiled callers (see compiled_inputs)
kernel, Control, Outputs = _kernel, _Control, _Out
