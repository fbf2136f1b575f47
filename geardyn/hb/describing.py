"""The paper's single-harmonic balance of the 2-DOF model (11), section 4.2, eqs. (12)-(14).

With no backlash (f_h(p) = p) and a dead-zone bearing of half clearance b, the ansatz (12)

    p(t) = p_m + Im(P e^{j theta}),  y_g2(t) = y_m + Im(Y e^{j theta}),  theta = Omega_h t + phi_h,

and the describing functions of eq. (13), f_b2(y_g2) ~ N_m y_m + N_a Im(Y e^{j theta}), turn
eq. (11) into one mean balance and one complex 2x2 linear system:

    mean:       p_m = F_m,     kappa22 N_m y_m = F_b2 + kappa23 p_m            (14e, 14g)
    harmonic:   [-Om^2 + 2j zeta22 Om + kappa22 N_a,  -2j zeta23 Om - kappa23] [Y]   [    0     ]
                [-Om^2,                     1 - Om^2 + 2j zeta33 Om       ] [P] = [F_ah Om^2]

Everything depends on the unknown alternating amplitude y_a = |Y| through N_a(y_m, y_a) and
on y_m(y_a) through the mean balance, so the frequency response reduces to one scalar
equation r(y_a) = |Y(N_a(y_m(y_a), y_a))| - y_a = 0. It is solved by scanning y_a over
[0, max over N_a in [0, 1] of |Y(N_a)|] (N_a of a dead zone lies in [0, 1], so no solution is
outside) and bracketing every sign change, which finds *all* coexisting solutions inside the
jump region. Eq. (14) as extracted is garbled (see ERRATA); this is the balance re-derived.

Describing functions of the dead zone (derived here; ref. [9] of the paper is not included)
----------------------------------------------------------------------------------------
For f(x) = (x - b)_+ - (-x - b)_+ and x = y_m + y_a sin(theta), write
s_1 = (b - y_m)/y_a and s_2 = (b + y_m)/y_a. With, for |s| < 1,

    M(s) = [sqrt(1 - s^2) - s (pi/2 - asin s)] / pi,
    A(s) = [pi/2 - asin s - s sqrt(1 - s^2)] / pi

(and M = 0, A = 0 for s >= 1; M = -s, A = 1 for s <= -1), the mean and first harmonic are

    <f> = y_a [M(s_1) - M(s_2)] = N_m y_m,        N_a = A(s_1) + A(s_2).

The regimes: no impact (permanent contact, |y_m| - y_a >= b: N_m = 1 - b/|y_m|, N_a = 1),
single-sided impact (one boundary crossed), double-sided impact (both crossed), and no
contact (|y_m| + y_a <= b: N_m = N_a = 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from .._enum import Status, status_flags
from .._result import Result, new_axes, result_attrs
from .._validate import ParameterError, check_array, check_int, check_omega, check_tol, limit
from ..model.elements import DEADZONE
from ..model.system import GearRotorSystem

__all__ = [
    "DFSolution",
    "DescribingFunctionResult",
    "deadzone_df",
    "describing_function",
    "impact_regime",
]

REGIMES = ("no-contact", "no-impact", "single-sided", "double-sided")


def _M(s):
    s = np.asarray(s, dtype=float)
    sc = np.clip(s, -1.0, 1.0)
    inner = (np.sqrt(1.0 - sc**2) - sc * (0.5 * np.pi - np.arcsin(sc))) / np.pi
    return np.where(s >= 1.0, 0.0, np.where(s <= -1.0, -s, inner))


def _A(s):
    s = np.asarray(s, dtype=float)
    sc = np.clip(s, -1.0, 1.0)
    inner = (0.5 * np.pi - np.arcsin(sc) - sc * np.sqrt(1.0 - sc**2)) / np.pi
    return np.where(s >= 1.0, 0.0, np.where(s <= -1.0, 1.0, inner))


def deadzone_df(ym, ya, b):
    """Mean output and first-harmonic gain of the dead zone for y_m + y_a sin(theta).

    Parameters
    ----------
    ym, ya : float or array_like
        Mean and alternating amplitude of the input (ya >= 0).
    b : float
        Half clearance (> 0).

    Returns
    -------
    mean : ndarray
        <f> = N_m y_m, the mean of the output (finite also where y_m = 0).
    Na : ndarray
        First-harmonic describing function N_a in [0, 1].

    See Also
    --------
    impact_regime : which side the input hits.
    describing_function : uses it.

    Notes
    -----
    Closed forms in the module docstring; with ya = 0 the static law f(ym) and its slope.

    Examples
    --------
    >>> from geardyn.hb import deadzone_df
    >>> [round(float(v), 4) for v in deadzone_df(0.0, 2.0, 1.0)]
    [0.0, 0.391]
    >>> [round(float(v), 4) for v in deadzone_df(0.5, 0.2, 1.0)]
    [0.0, 0.0]
    """
    ym = np.asarray(ym, dtype=float)
    ya = np.asarray(ya, dtype=float)
    tiny = ya <= 0.0
    yas = np.where(tiny, 1.0, ya)
    s1, s2 = (b - ym) / yas, (b + ym) / yas
    mean = yas * (_M(s1) - _M(s2))
    Na = _A(s1) + _A(s2)
    static = np.where(ym > b, ym - b, np.where(ym < -b, ym + b, 0.0))
    slope = np.where(np.abs(ym) > b, 1.0, 0.0)
    return np.where(tiny, static, mean), np.where(tiny, slope, Na)


def impact_regime(ym: float, ya: float, b: float) -> str:
    """Impact regime of the input y_m + y_a sin(theta) against the dead zone [-b, b].

    See Also
    --------
    deadzone_df : the describing function of the same input.

    Examples
    --------
    >>> from geardyn.hb import impact_regime
    >>> impact_regime(0.0, 0.5, 1.0), impact_regime(1.5, 1.0, 1.0), impact_regime(0.0, 2.0, 1.0)
    ('no-contact', 'single-sided', 'double-sided')
    """
    hi, lo = ym + ya, ym - ya
    if hi <= b and lo >= -b:
        return "no-contact"
    if lo >= b or hi <= -b:
        return "no-impact"
    if hi > b and lo < -b:
        return "double-sided"
    return "single-sided"


@dataclass(frozen=True)
class DFSolution:
    """One single-harmonic solution of eq. (11) at one frequency.

    ``Y``, ``P`` are complex amplitudes with q = q_m + Im(X exp(j(Omega t + phi_h))), so
    ``ya = |Y|`` and ``pa = |P|`` are the alternating amplitudes y_g2a, p_a of Fig. 4.

    See Also
    --------
    describing_function : makes them.
    impact_regime : the regime of each solution.

    Examples
    --------
    >>> import geardyn as gd
    >>> from geardyn.hb import describing_function
    >>> sol = describing_function(gd.preset("fig4"), [0.5]).solutions[0][0]
    >>> sol.regime, round(sol.ya, 4)
    ('no-impact', 0.4955)
    """

    omega: float
    ym: float
    ya: float
    pm: float
    pa: float
    Y: complex
    P: complex
    Nm: float
    Na: float
    regime: str


@dataclass
class DescribingFunctionResult(Result):
    """All single-harmonic solutions at each frequency (several inside the jump region).

    ``status`` is a :class:`geardyn.Status` code per frequency: ``SUCCESS`` where a
    solution was found, ``DIVERGED`` where the root search found none; ``ok`` the boolean
    array of ``SUCCESS``; ``stats`` counts the frequencies and solutions.

    See Also
    --------
    describing_function : makes it.
    DFSolution : one solution.

    Examples
    --------
    >>> import geardyn as gd
    >>> from geardyn.hb import describing_function
    >>> r = describing_function(gd.preset("fig4"), [0.5, 1.0])
    >>> sorted(r.points())
    ['Na', 'Nm', 'omega', 'pa', 'pm', 'regime', 'ya', 'ym']
    """

    omega: np.ndarray
    solutions: list  # list (per omega) of lists of DFSolution, ordered by ya
    system: GearRotorSystem
    settings: dict = field(default_factory=dict)

    def __len__(self):
        return len(self.omega)

    def __getitem__(self, k) -> list:
        return self.solutions[k]

    @property
    def status(self) -> np.ndarray:
        """Status code per frequency: SUCCESS where a solution was found, else DIVERGED."""
        return np.where(self.n_solutions > 0, int(Status.SUCCESS),
                        int(Status.DIVERGED)).astype(np.int64)  # fmt: skip

    @property
    def stats(self) -> dict:
        """``points`` (frequencies) and ``solutions`` (all of them)."""
        return {"points": len(self.omega), "solutions": int(self.n_solutions.sum())}

    def plot(self, ax=None):
        """Amplitudes y_g2a and p_a of every solution against Omega_h; the Figure."""
        ax = new_axes(ax)
        pts = self.points()
        ax.plot(pts["omega"], pts["ya"], ".", ms=3, label=r"$y_{g2a}$")
        ax.plot(pts["omega"], pts["pa"], ".", ms=3, label=r"$p_a$")
        ax.set_xlabel(r"$\Omega_h$")
        ax.set_ylabel("amplitude (describing function)")
        ax.legend(fontsize=8)
        return ax.figure

    @property
    def n_solutions(self) -> np.ndarray:
        return np.array([len(s) for s in self.solutions])

    def points(self) -> dict:
        """Flat arrays over every solution: omega, ya, pa, ym, Na, regime."""
        flat = [s for sols in self.solutions for s in sols]
        out = {k: np.array([getattr(s, k) for s in flat]) for k in
               ("omega", "ya", "pa", "ym", "pm", "Na", "Nm")}  # fmt: skip
        out["regime"] = np.array([s.regime for s in flat])
        return out

    def to_xarray(self):
        """Flat ``xarray.Dataset`` over the dimension ``solution``."""
        import xarray as xr

        pts = self.points()
        ds = xr.Dataset(
            {k: ("solution", v) for k, v in pts.items() if k != "omega"},
            coords={"omega": ("solution", pts["omega"])},
        )
        ds["status"] = ("omega_point", self.status, status_flags("outcome per frequency"))
        ds = ds.assign_coords(omega_point=("omega_point", np.asarray(self.omega, dtype=float)))
        ds.attrs.update(result_attrs("DescribingFunctionResult", self.system, self.status,
                                     extra=self.stats))
        ds.attrs["method"] = "describing-function harmonic balance (Kahraman & Singh 1991, 4.2)"
        from .._io import label_cf

        return label_cf(ds, {"omega": "dimensionless excitation frequency Omega_h",
                             "ya": "amplitude of y_g2 (units of b_c)",
                             "pa": "amplitude of p (units of b_c)",
                             "ym": "mean of y_g2 (units of b_c)", "pm": "mean of p",
                             "Na": "describing-function gain of the bearing, alternating part",
                             "Nm": "describing-function gain of the bearing, mean part",
                             "regime": "impact regime of the bearing"})  # fmt: skip


def _check_system(system):
    if not isinstance(system, GearRotorSystem):
        raise ParameterError(f"`system` must be a GearRotorSystem (got {type(system).__name__}).")
    if system.clamp != ("y_g1",):
        raise ParameterError(
            f"describing_function needs the 2-DOF model (11), clamp=('y_g1',) (got "
            f"clamp={system.clamp!r}); use geardyn.solve_hb for other clampings."
        )
    if system.bh != 0:
        raise ParameterError(
            f"describing_function needs no backlash, `bh` = 0 (got {system.bh}); the paper's "
            "section 4.2 balances the bearing dead zone only. Use geardyn.solve_hb."
        )
    if system.mesh is not None:
        raise ParameterError(
            f"describing_function needs the linear mesh of section 4.2 (got the custom mesh "
            f"law {system.mesh.describe()}); use geardyn.solve_hb."
        )
    el = system.elements[0]
    if el.kind != DEADZONE:
        raise ParameterError(
            f"describing_function needs a dead-zone bearing, `bb2` > 0 with bearing 'A' or 'B' "
            f"(got bb2={system.bb2}, bearing={system.bearing!r})."
        )
    if system.FaT != 0:
        raise ParameterError(
            f"describing_function balances the internal excitation only; `FaT` must be 0 "
            f"(got {system.FaT}). Use geardyn.solve_hb."
        )
    if system.time_varying_stiffness:
        raise ParameterError(
            "describing_function needs a constant mesh stiffness (got `mesh_stiffness` = "
            f"{system.mesh_stiffness.describe()}); a time-varying stiffness couples the "
            "harmonics, which the single-harmonic balance cannot hold. Use geardyn.solve_hb."
        )
    if system.multi_harmonic:
        raise ParameterError(
            f"describing_function balances one harmonic; `Fah` must be a scalar (got "
            f"{system.Fah}). Use geardyn.solve_hb."
        )
    return el.gap


def _harmonic(system, omega, Na):
    """Complex (Y, P) of the harmonic balance for gains Na (array), eq. (11)."""
    s, w = system, omega
    a11 = -(w**2) + 2j * s.zeta22 * w + s.kappa22 * np.asarray(Na, dtype=float)
    a12 = -2j * s.zeta23 * w - s.kappa23
    a21 = -(w**2)
    a22 = 1.0 - w**2 + 2j * s.zeta33 * w
    f2 = s.Fah * w**2
    det = a11 * a22 - a12 * a21
    return -a12 * f2 / det, a11 * f2 / det


def _mean_of(c, ya, b):
    """Vectorised y_m with <f>(y_m, y_a) = c (bisection; <f> is nondecreasing in y_m)."""
    ya = np.asarray(ya, dtype=float)
    if c == 0.0:
        return np.zeros_like(ya)  # odd law: the symmetric solution
    lo = np.full_like(ya, -(b + np.max(ya) + abs(c)) - 1.0)
    hi = -lo
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        m, _ = deadzone_df(mid, ya, b)
        up = m > c
        hi = np.where(up, mid, hi)
        lo = np.where(up, lo, mid)
        if np.all(hi - lo <= 4e-16 * np.maximum(1.0, np.abs(mid))):
            break
    return 0.5 * (lo + hi)


def _mean_scalar(c, ya, b):
    if c == 0.0:
        return 0.0
    if ya < abs(c):  # permanent contact: <f> = y_m - b sign(c)  (no-impact regime)
        return c + math.copysign(b, c)
    lim = b + ya + abs(c) + 1.0
    return brentq(lambda y: float(deadzone_df(y, ya, b)[0]) - c, -lim, lim, xtol=1e-15, rtol=1e-15)


def describing_function(
    system: GearRotorSystem, omega, *, n_scan: int = 2000, xtol: float = 1e-13
) -> DescribingFunctionResult:
    """Single-harmonic balance of the 2-DOF model (11) with a bearing dead zone, section 4.2.

    Parameters
    ----------
    system : GearRotorSystem
        The 2-DOF model: ``clamp=("y_g1",)``, ``bh = 0``, ``bb2 > 0`` (bearing law A or B),
        ``FaT = 0``.
    omega : float or array_like
        Excitation frequencies Omega_h.
    n_scan : int
        Grid points in y_a used to bracket the roots of the amplitude equation (50 to
        ``LIMITS["n_scan"]`` = 10**6).
    xtol : float
        Absolute tolerance of the root in y_a, in (0, 1e-2].

    Returns
    -------
    DescribingFunctionResult
        ``result[k]`` is the list of every solution at ``omega[k]`` (ordered by y_a), each a
        :class:`DFSolution` with its impact regime.

    Raises
    ------
    ParameterError
        If the system is not the paper's section 4.2 case.

    See Also
    --------
    DescribingFunctionResult : the result.
    deadzone_df : the describing function of the dead zone.
    geardyn.solve_hb : multi-harmonic balance of the full model.

    Notes
    -----
    Derivation in the module docstring (eqs. 12-14 re-derived; the mean balance is eq. 14g,
    p_m = F_m eq. 14e). The scan covers y_a in ``(0, 1.02 max_{N_a in [0,1]} |Y(N_a)|]``, which
    holds every solution since any solution has N_a in [0, 1].

    Examples
    --------
    >>> import geardyn as gd
    >>> from geardyn.hb import describing_function
    >>> r = describing_function(gd.preset("fig4"), [0.5, 1.0])
    >>> r.n_solutions.tolist()
    [1, 1]
    """
    b = _check_system(system)
    n_scan = check_int("n_scan", n_scan, minimum=50, cap="n_scan")
    xtol = check_tol("xtol", xtol)
    omegas = np.atleast_1d(check_array("omega", omega))
    if omegas.ndim != 1 or omegas.size > limit("max_points"):
        raise ParameterError(
            f"`omega` must be a number or a 1-D array of at most {limit('max_points'):,} "
            f"frequencies (got shape {np.shape(omega)})."
        )
    for w in omegas:
        check_omega("omega", w)
    c = (system.Fb2 + system.kappa23 * system.Fm) / system.kappa22
    sols = [_solve_one(system, w, b, c, n_scan, xtol) for w in omegas]
    return DescribingFunctionResult(
        omegas, sols, system, {"n_scan": n_scan, "xtol": xtol, "gap": b}
    )


def _solve_one(system, w, b, c, n_scan, xtol):
    Na_grid = np.linspace(0.0, 1.0, 401)
    ymax = 1.02 * float(np.max(np.abs(_harmonic(system, w, Na_grid)[0]))) + 1e-12
    # denser near 0 and everywhere: union of a linear and a geometric grid
    ya = np.unique(np.concatenate([
        np.linspace(0.0, ymax, n_scan), ymax * np.geomspace(1e-6, 1.0, n_scan // 4)
    ]))  # fmt: skip
    ym = _mean_of(c, ya, b)
    _, Na = deadzone_df(ym, ya, b)
    r = np.abs(_harmonic(system, w, Na)[0]) - ya

    def resid(a):
        m = _mean_scalar(c, a, b)
        n = float(deadzone_df(m, a, b)[1])
        return float(abs(_harmonic(system, w, n)[0])) - a

    out = []
    for k in np.nonzero(np.sign(r[:-1]) * np.sign(r[1:]) < 0)[0]:
        a = brentq(resid, ya[k], ya[k + 1], xtol=xtol, rtol=1e-15)
        out.append(_solution(system, w, a, c, b))
    for k in np.nonzero(r == 0)[0]:
        out.append(_solution(system, w, ya[k], c, b))
    out.sort(key=lambda s: s.ya)
    return out


def _solution(system, w, a, c, b):
    m = _mean_scalar(c, a, b)
    mean, Na = (float(v) for v in deadzone_df(m, a, b))
    Y, P = _harmonic(system, w, Na)
    Nm = mean / m if m != 0 else float("nan")
    return DFSolution(
        omega=float(w), ym=m, ya=float(abs(Y)), pm=system.Fm, pa=float(abs(P)),
        Y=complex(Y), P=complex(P), Nm=Nm, Na=Na, regime=impact_regime(m, a, b),
    )  # fmt: skip
