"""Pseudo-arclength continuation with stability and bifurcation location: :func:`continue_branch`.

The engine follows the zero set of R(u, lambda) (harmonic balance or shooting, see
:mod:`.problems` and :mod:`.shooting`) with Keller's pseudo-arclength method:

* predictor  z_p = z_i + h t_i along the unit tangent t_i, the null vector of [R_u, R_lambda];
* corrector  Newton on  R(z) = 0,  t_i . (z - z_p) = 0  (the bordered Jacobian
  [[R_u, R_lambda], [t_i^T]] is regular at folds, so the branch passes them);
* step size adapted to the corrector's iteration count, halved on failure.

Test functions, evaluated at every accepted point, change sign at special points:

    fold              t_lambda (the parameter component of the tangent)
    branch point      sign det [[R_u, R_lambda], [t^T]] (with no fold in the interval)
    period doubling   det(Phi + I) = prod (mu_k + 1)          (a real multiplier through -1)
    Neimark-Sacker    prod_{k<l} (mu_k mu_l - 1)                (a complex pair through |mu| = 1;
                      a real pair with mu_k mu_l = 1, a neutral saddle, is discarded)

A sign change between points i and i+1 is located by the Illinois variant of regula falsi
on the arclength h of the predictor from z_i (each trial point corrected onto the branch),
to ``locate_tol`` relative in h, which puts the parameter value at round-off level.
"""

from __future__ import annotations

import math

import numpy as np

from .._enum import Status
from .._validate import (
    ParameterError,
    check_bool,
    check_finite,
    check_int,
    check_omega,
    check_positive,
    check_tol,
)
from ..hb.aft import HBSolution
from .branch import Bifurcation, Branch
from .problems import HBProblem, check_parameter
from .shooting import PeriodicOrbit, ShootingProblem

__all__ = ["continue_branch"]


# ---------------------------------------------------------------------------------------------
# linear algebra of one point
# ---------------------------------------------------------------------------------------------
def _bordered(problem, z):
    u, lam = z[:-1], z[-1]
    R, J = problem.residual(u, lam)
    Rl = problem.dlam(u, lam)
    return R, np.hstack([J, Rl[:, None]])


def _tangent(A, t_prev):
    """Unit null vector of A (N, N+1), oriented along ``t_prev``."""
    B = np.vstack([A, t_prev[None, :]])
    rhs = np.zeros(B.shape[0])
    rhs[-1] = 1.0
    try:
        t = np.linalg.solve(B, rhs)
    except np.linalg.LinAlgError:
        return None, 0.0
    t /= np.linalg.norm(t)
    sign, _ = np.linalg.slogdet(np.vstack([A, t[None, :]]))
    return t, sign


def _correct(problem, z_pred, t, *, tol, max_iter):
    """Newton on R = 0, t.(z - z_pred) = 0; returns (z, A, iterations) or None."""
    z = z_pred.copy()
    prev = math.inf
    for it in range(1, max_iter + 1):
        R, A = _bordered(problem, z)
        nr = float(np.linalg.norm(R))
        if not np.isfinite(nr) or (nr > 10 * prev and it > 2):
            return None
        G = np.concatenate([R, [t @ (z - z_pred)]])
        try:
            dz = np.linalg.solve(np.vstack([A, t[None, :]]), -G)
        except np.linalg.LinAlgError:
            return None
        z = z + dz
        prev = nr
        if float(np.linalg.norm(dz)) <= 1e-10 * (1.0 + float(np.linalg.norm(z))):
            R, A = _bordered(problem, z)
            if float(np.linalg.norm(R)) <= tol * (1.0 + float(np.linalg.norm(z[:-1]))):
                return z, A, it
    R, A = _bordered(problem, z)
    if float(np.linalg.norm(R)) <= tol * (1.0 + float(np.linalg.norm(z[:-1]))):
        return z, A, max_iter
    return None


def _multipliers(problem, z):
    Phi = problem.monodromy(z[:-1], z[-1])
    if Phi is None or not np.all(np.isfinite(Phi)):
        return None, None
    mu = np.linalg.eigvals(Phi)
    return mu[np.argsort(-np.abs(mu))], Phi


def _tests(t, bp_sign, mu):
    """Values of the test functions (fold, branch-point, pd, ns) at one point."""
    out = {"fold": t[-1], "branch-point": bp_sign}
    if mu is not None:
        out["period-doubling"] = float(np.prod(mu + 1.0).real)
        prods = [mu[k] * mu[l] - 1.0 for k in range(len(mu)) for l in range(k + 1, len(mu))]
        out["neimark-sacker"] = float(np.prod(prods).real)
    return out


# ---------------------------------------------------------------------------------------------
# public verb
# ---------------------------------------------------------------------------------------------
def continue_branch(
    start,
    parameter: str = "omega",
    stop: float | None = None,
    *,
    step: float = 0.01,
    min_step: float = 1e-7,
    max_step: float = 0.05,
    max_points: int = 2000,
    tol: float = 1e-9,
    max_iter: int = 8,
    stability: bool = True,
    detect: bool = True,
    locate_tol: float = 1e-11,
    measures: bool = True,
    bounds: tuple | None = None,
) -> Branch:
    """Follow a branch of periodic solutions in ``parameter`` by pseudo-arclength continuation.

    Parameters
    ----------
    start : HBSolution, PeriodicOrbit or Bifurcation
        A converged harmonic-balance solution (:func:`geardyn.solve_hb`), a shooting orbit
        (:func:`geardyn.shoot`), or a period-doubling point of a shooting branch: then the
        period-2n branch born there is followed (branch switching along the critical
        eigenvector, orthogonal to the period-n branch).
    parameter : str
        Any continuable name of the parameter registry, the names a sweep varies
        (:func:`geardyn.model.parameters.continuable_parameters`): "omega", a dimensionless
        field ("Fm", "Fah", "zeta33", ...), a derived name ("k_hat", "bb", "Fah_ratio",
        "stiffness_amplitude", "contact_ratio", "stiffness_phase", "Fah2", "Fah3") or an SI
        input of a system built with from_physical ("T_mean", "backlash", ...).
    stop : float
        The branch is followed while the parameter stays between its start value and
        ``stop`` (folds included); the last point is put exactly on the boundary. Finite
        (for "omega": in [1e-4, 1e4]).
    step, min_step, max_step : float
        Initial, smallest and largest arclength steps (unknowns and parameter together).
    max_points : int
        At most ``LIMITS["max_points"]`` = 10**5.
    tol : float
        Corrector tolerance on ||R|| (relative to 1 + ||u||), in (0, 1e-2].
    max_iter : int
        Corrector iterations per point, 1 to ``LIMITS["max_iter"]``.
    stability : bool
        Floquet multipliers at every point (needed for period-doubling/Neimark-Sacker).
    detect : bool
        Detect and locate folds, branch points, period doublings and Neimark-Sacker points.
    locate_tol : float
        Relative tolerance in arclength of the located points.
    measures : bool
        Response measures (amplitudes) at each point.
    bounds : (float, float), optional
        Interval of the parameter the branch may visit; default from the start value to
        ``stop`` (from a period doubling: 25 % of that range more behind the point).

    Returns
    -------
    Branch
        ``.values``, ``.states``, ``.stable``, ``.multipliers``, ``.measures``,
        ``.bifurcations`` (each with ``.kind`` and ``.value``); ``.to_xarray()``.

    See Also
    --------
    Branch : the result.
    shoot : a starting orbit.
    solve_hb : a starting harmonic-balance solution.

    Examples
    --------
    >>> import geardyn as gd
    >>> orb = gd.shoot(gd.preset("fig17"), 1.58)
    >>> br = gd.continue_branch(orb, "omega", 1.6, max_points=20)
    >>> br.kind, br.status.name, round(float(br.values[-1]), 4)
    ('shooting', 'SUCCESS', 1.6)
    """
    if not isinstance(start, (HBSolution, PeriodicOrbit, Bifurcation)):
        raise ParameterError(
            "`start` must be an HBSolution, a PeriodicOrbit or a Bifurcation "
            f"(got {type(start).__name__})."
        )
    if stop is None:
        raise ParameterError("`stop` (the end value of the parameter) is required.")
    check_parameter(parameter, getattr(start, "system", None))
    stop = check_omega("stop", stop) if parameter == "omega" else check_finite("stop", stop)
    step = check_positive("step", step)
    min_step = check_positive("min_step", min_step)
    max_step = check_positive("max_step", max_step)
    if not min_step <= max_step:
        raise ParameterError(
            f"`min_step` must be <= `max_step` (got min_step={min_step:g}, max_step={max_step:g})."
        )
    max_points = check_int("max_points", max_points, minimum=2, cap="max_points")
    tol = check_tol("tol", tol)
    max_iter = check_int("max_iter", max_iter, minimum=1, cap="max_iter")
    locate_tol = check_tol("locate_tol", locate_tol)
    stability, detect = check_bool("stability", stability), check_bool("detect", detect)
    measures = check_bool("measures", measures)
    if bounds is not None:
        if isinstance(bounds, (str, bytes)) or np.shape(bounds) != (2,):
            raise ParameterError(f"`bounds` must be a pair (low, high) (got {bounds!r}).")
        bounds = tuple(check_finite("bounds", b) for b in bounds)
    problem, z0, t0 = _setup(start, parameter, stop, tol, max_iter)
    if bounds is None:
        lo, hi = sorted((float(z0[-1]), stop))
        if isinstance(start, Bifurcation):
            # the doubled branch may leave a period doubling backwards and fold (subcritical)
            margin = 0.25 * (hi - lo)
            lo, hi = (lo - margin, hi) if stop > z0[-1] else (lo, hi + margin)
    else:
        lo, hi = sorted(float(b) for b in bounds)
    return _run(problem, z0, t0, lo, hi, step, min_step, max_step, max_points, tol, max_iter,
                stability, detect, locate_tol, measures)  # fmt: skip


def _setup(start, parameter, stop, tol, max_iter):
    if isinstance(start, HBSolution):
        problem = HBProblem(start, parameter)
        z0 = np.append(problem.u0, problem.lam0)
    elif isinstance(start, PeriodicOrbit):
        problem = ShootingProblem.from_orbit(start, parameter)
        z0 = np.append(problem.u0, problem.lam0)
    elif isinstance(start, Bifurcation):
        return _switch(start, parameter, stop, tol, max_iter)
    else:
        raise ParameterError(
            "`start` must be an HBSolution, a PeriodicOrbit or a Bifurcation "
            f"(got {type(start).__name__})."
        )
    _, A = _bordered(problem, z0)
    guess = np.zeros(len(z0))
    guess[-1] = 1.0 if stop is None or stop >= z0[-1] else -1.0
    t0, _ = _tangent(A, guess)
    if t0 is None:
        raise ParameterError("the start point is singular; start the branch elsewhere.")
    if t0[-1] * guess[-1] < 0:
        t0 = -t0
    return problem, z0, t0


def _switch(bif, parameter, stop, tol, max_iter):
    """Start of the period-2n shooting branch born at a period doubling."""
    if bif.kind != "period-doubling":
        raise ParameterError(f"branch switching needs a period-doubling point (got {bif.kind!r}).")
    old = bif.problem
    if not isinstance(old, ShootingProblem):
        raise ParameterError(
            "branch switching at a period doubling is implemented for shooting branches; "
            "continue a geardyn.shoot() orbit through the period doubling first."
        )
    if parameter != old.parameter:
        raise ParameterError(
            f"continue the doubled branch in the same parameter {old.parameter!r} "
            f"(got {parameter!r})."
        )
    new = ShootingProblem(
        old.base,
        old.omega0,
        2 * old.period,
        parameter,
        method=old.method,
        omega_T=None if old.ratio_T is None else old.ratio_T * old.omega0,
    )
    zs = np.append(bif.state, bif.value)
    d = np.append(bif.eigenvector, 0.0)
    tb = bif.tangent / np.linalg.norm(bif.tangent)
    d = d - (d @ tb) * tb  # orthogonal to the period-n branch: the hyperplane misses it
    d /= np.linalg.norm(d)
    new.u0 = bif.state.copy()
    new.switch_from = (zs, d)
    new.sub_period = old.period
    return new, zs, d


def _first_step(problem, z, d, h, tol, max_iter, min_step):
    """First point off the branch point along d (corrected on the hyperplane d.(z - z*) = h)."""
    while h >= min_step:
        got = _correct(problem, z + h * d, d, tol=tol, max_iter=3 * max_iter)
        if (
            got is not None
            and abs((got[0] - z) @ d) > 0.5 * h
            and not (hasattr(problem, "collapsed") and problem.collapsed(got[0][:-1], got[0][-1]))
        ):
            z1, A, its = got
            t1, sgn = _tangent(A, d)
            if t1 is not None:
                return z1, t1, sgn, its
        h *= 0.5
    return None


# ---------------------------------------------------------------------------------------------
# the loop
# ---------------------------------------------------------------------------------------------
def _run(problem, z, t, lo, hi, h, min_step, max_step, max_points, tol, max_iter,
         stability, detect, locate_tol, want_measures):  # fmt: skip
    pts, tans, mus, meas, tests, steps = [], [], [], [], [], []
    bifs = []
    status = Status.MAX_POINTS
    stats = {"rejected": 0, "corrector_iterations": 0}

    def accept(z, t, A_sign):
        mu = _multipliers(problem, z)[0] if stability else None
        pts.append(z.copy())
        tans.append(t.copy())
        mus.append(mu)
        tests.append(_tests(t, A_sign, mu))
        meas.append(problem.measures(z[:-1], z[-1]) if want_measures else {})

    switch = getattr(problem, "switch_from", None)
    if switch is not None:  # branch switching: z is the branch point, t the direction d
        accept(z, t, 0.0)
        got = _first_step(problem, z, t, min(h, 1e-3), tol, max_iter, min_step)
        if got is None:
            return _result(problem, pts, mus, meas, bifs, Status.START_FAILED, stats)
        zn, tn, sgn, its = got
        steps.append(float(t @ (zn - z)))
        accept(zn, tn, sgn)
        z, t = zn, tn
    else:
        _, A = _bordered(problem, z)
        _, sgn = _tangent(A, t)
        accept(z, t, sgn)
    while len(pts) < max_points:
        h = min(h, max_step)
        got = _correct(problem, z + h * t, t, tol=tol, max_iter=max_iter)
        tn = None
        if got is not None:
            zn, A, its = got
            tn, sgn = _tangent(A, t)
        if got is not None and tn is not None and hasattr(problem, "collapsed"):
            if problem.collapsed(zn[:-1], zn[-1]):
                tn = None
        if got is None or tn is None or (tn @ t < 0.7 and h > 4 * min_step):
            stats["rejected"] += 1
            h *= 0.5
            if h < min_step:
                status = Status.STEP_TOO_SMALL
                break
            continue
        stats["corrector_iterations"] += its
        crossed = zn[-1] > hi or zn[-1] < lo
        if crossed:
            zn, tn, sgn = _clip(problem, z, t, zn, lo, hi, tol, max_iter)
            if zn is None:
                status = Status.STEP_TOO_SMALL
                break
        steps.append(float(t @ (zn - z)))
        accept(zn, tn, sgn)
        if detect:
            bifs += _detect(problem, pts, tans, tests, steps, mus, tol, max_iter, locate_tol)
        z, t = zn, tn
        if crossed:
            status = Status.SUCCESS
            break
        h = min(max_step, h * min(2.0, max(0.5, math.sqrt(4.0 / max(its, 1)))))
    return _result(problem, pts, mus, meas, bifs, status, stats)


def _clip(problem, z, t, zn, lo, hi, tol, max_iter):
    """Point on the branch exactly at the boundary lo or hi crossed between z and zn."""
    target = hi if zn[-1] > hi else lo
    frac = (target - z[-1]) / (zn[-1] - z[-1])
    guess = z + frac * (zn - z)
    e = np.zeros(len(z))
    e[-1] = 1.0
    guess[-1] = target
    got = _correct(problem, guess, e, tol=tol, max_iter=2 * max_iter)
    if got is None:
        return None, None, None
    zc, A, _ = got
    tc, sgn = _tangent(A, t)
    return zc, tc, sgn


def _detect(problem, pts, tans, tests, steps, mus, tol, max_iter, locate_tol):
    """Locate every test function that changed sign between the last two points."""
    a, b = tests[-2], tests[-1]
    found = []
    fold_here = a["fold"] * b["fold"] < 0
    for kind in ("fold", "branch-point", "period-doubling", "neimark-sacker"):
        if kind not in a or kind not in b or not (a[kind] * b[kind] < 0):
            continue
        if kind == "branch-point" and fold_here:
            continue
        bif = _locate(problem, kind, pts[-2], tans[-2], steps[-1], a[kind], tol, max_iter,
                      locate_tol, len(pts) - 2)  # fmt: skip
        if bif is not None:
            found.append(bif)
    return found


def _evaluate(problem, kind, z0, t0, h, tol, max_iter):
    got = _correct(problem, z0 + h * t0, t0, tol=tol, max_iter=2 * max_iter)
    if got is None:
        return None
    z, A, _ = got
    t, sgn = _tangent(A, t0)
    floquet = kind in ("period-doubling", "neimark-sacker")
    mu, Phi = _multipliers(problem, z) if floquet else (None, None)
    return z, t, mu, Phi, _tests(t, sgn, mu)[kind]


def _locate(problem, kind, z0, t0, h_end, g0, tol, max_iter, locate_tol, index):
    """Illinois regula falsi on the arclength between two points."""
    end = _evaluate(problem, kind, z0, t0, h_end, tol, max_iter)
    if end is None:
        return None
    ha, ga, hb, gb = 0.0, g0, h_end, end[-1]
    if ga * gb > 0:
        return None
    best, side = end, 0
    for _ in range(80):
        hc = hb - gb * (hb - ha) / (gb - ga)
        if not (min(ha, hb) < hc < max(ha, hb)):
            hc = 0.5 * (ha + hb)
        got = _evaluate(problem, kind, z0, t0, hc, tol, max_iter)
        if got is None:
            break
        gc = got[-1]
        best = got
        if gc == 0 or abs(hb - ha) <= locate_tol * abs(h_end):
            break
        if gc * gb < 0:
            ha, ga = hb, gb
            side = 0
        else:
            ga = ga * 0.5 if side == 1 else ga
            side = 1
        hb, gb = hc, gc
    z, t, mu, Phi, _ = best
    if mu is None:
        mu, Phi = _multipliers(problem, z)
    eigvec = None
    if kind == "neimark-sacker":
        if mu is None or not np.any((np.abs(mu.imag) > 1e-8) & (np.abs(np.abs(mu) - 1) < 1e-3)):
            return None  # neutral saddle: not a bifurcation
    if kind == "period-doubling" and Phi is not None:
        w, V = np.linalg.eig(Phi)
        k = int(np.argmin(np.abs(w + 1.0)))
        eigvec = np.real(V[:, k])
        eigvec /= np.linalg.norm(eigvec)
    return Bifurcation(
        kind=kind, parameter=problem.parameter, value=float(z[-1]),
        omega=problem.omega(z[-1]), state=z[:-1].copy(),
        multipliers=mu if mu is not None else np.empty(0, complex), index=index,
        eigenvector=eigvec, tangent=t.copy(), problem=problem,
    )  # fmt: skip


def _result(problem, pts, mus, meas, bifs, status, stats):
    P = np.array(pts)
    n_state = 2 * problem.base.n_dof
    M = np.array([m if m is not None else np.full(n_state, np.nan + 0j) for m in mus])
    stable = np.array([bool(np.all(np.abs(m) < 1.0)) if np.all(np.isfinite(m)) else False
                       for m in M])  # fmt: skip
    keys = meas[0].keys() if meas and meas[0] else []
    measures = {k: np.array([m.get(k, np.nan) for m in meas]) for k in keys}
    return Branch(
        parameter=problem.parameter, values=P[:, -1].copy(), states=P[:, :-1].copy(),
        stable=stable, multipliers=M, measures=measures, bifurcations=bifs, kind=problem.kind,
        period=problem.period, system=problem.base,
        omega=np.array([problem.omega(v) for v in P[:, -1]]), status=status, stats=stats,
        problem=problem,
    )  # fmt: skip
