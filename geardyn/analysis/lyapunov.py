"""Lyapunov exponents of the stroboscopic map from the tangent dynamics (Benettin / QR).

The stroboscopic (Poincare) map P advances the state by one forcing period T = 2 pi / Omega_h.
:func:`geardyn.simulate` with ``tangent=True`` returns its Jacobians J_k = dP/dx along the
kept window. The Lyapunov exponents of the map are the growth rates of the products

    J_N ... J_2 J_1 Q_0 = Q_N R_N ... R_1        (QR, positive diagonals)

    lambda_i = (1/N) sum_k log (R_k)_ii           [per forcing period]

(Benettin, Galgani, Giorgilli, Strelcyn, Meccanica 15 (1980) 9-30; Eckmann & Ruelle,
Rev. Mod. Phys. 57 (1985) 617). Dividing by T gives the exponents of the flow per unit of
dimensionless time t = omega_n t_bar of eq. (3a). The clearance forces are continuous, so the
tangent flow needs no saltation at contact switches and the per-period Jacobians are exact
(the exact solver) or accurate to the RK tolerance.

The QR factorisation of a product is unique, so the result does not depend on how often one
re-orthonormalises (``renormalize``), except for overflow when the interval is too long; the
tests check this independence to round-off.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from .._enum import Status
from .._result import Result, new_axes, result_attrs
from .._validate import GeardynError, ParameterError, check_int

__all__ = ["LyapunovResult", "lyapunov", "lyapunov_from_jacobians"]


@dataclass(frozen=True)
class LyapunovResult(Result):
    """Lyapunov exponents of the stroboscopic map.

    Attributes
    ----------
    exponent : float
        Largest exponent per forcing period (natural log of the growth factor per period).
    exponents : ndarray, shape (k,)
        The ``k`` leading exponents per forcing period, descending (k = 1 unless the spectrum
        was requested).
    T : float
        Forcing period (dimensionless time); NaN for a map given without a period.
    stderr : float
        Convergence estimate of ``exponent``: standard error of the mean over 10 consecutive
        blocks of the window (NaN for fewer than 10 renormalisations).
    running : ndarray, shape (n_renorm,)
        Running estimate of the largest exponent after each renormalisation.
    periods : int
        Number of forcing periods (map iterations) used.
    renormalize : int
        Periods between re-orthonormalisations.
    trajectory : Trajectory or None
        The simulation behind it (from :func:`lyapunov`), for reuse by :func:`classify`.
    status : Status
        The simulation's status (``SUCCESS`` for exponents of given Jacobians).
    stats : dict
        ``periods``, ``renormalize``, ``renormalisations``.

    See Also
    --------
    lyapunov : makes it from a system.
    lyapunov_from_jacobians : makes it from Jacobians.

    Examples
    --------
    >>> import geardyn as gd
    >>> r = gd.lyapunov(gd.preset("fig17"), 1.58, periods=32, transient=100, spectrum=True)
    >>> r.exponents.shape, bool(r.exponents[0] >= r.exponents[-1])
    ((6,), True)
    """

    exponent: float
    exponents: np.ndarray
    T: float
    stderr: float
    running: np.ndarray
    periods: int
    renormalize: int
    trajectory: object = None

    @property
    def status(self) -> Status:
        """The status of the simulation behind it; ``SUCCESS`` for given Jacobians."""
        tr: Any = self.trajectory
        return Status.SUCCESS if tr is None else Status(int(tr.status))

    @property
    def stats(self) -> dict:
        """``periods`` (map iterations), ``renormalize`` and ``renormalisations``."""
        return {"periods": int(self.periods), "renormalize": int(self.renormalize),
                "renormalisations": len(self.running)}  # fmt: skip

    def to_xarray(self):
        """``exponents`` (exponent) and the ``running`` estimate (renormalisation, with
        coordinate ``iteration``), attributes ``exponent``, ``stderr``, ``T`` and the common
        schema (:func:`geardyn._result.result_attrs`)."""
        import xarray as xr

        n = len(self.running)
        it = np.minimum(np.arange(1, n + 1) * self.renormalize, self.periods)
        ds = xr.Dataset(
            {"exponents": ("exponent", np.asarray(self.exponents, dtype=float),
                           {"units": "1 (per forcing period)",
                            "long_name": "Lyapunov exponents of the stroboscopic map"}),
             "running": ("renormalisation", np.asarray(self.running, dtype=float),
                         {"units": "1 (per forcing period)",
                          "long_name": "running estimate of the largest exponent"})},
            coords={"exponent": np.arange(len(self.exponents)),
                    "iteration": ("renormalisation", it, {"units": "1",
                                  "long_name": "map iterations (forcing periods)"})},
        )  # fmt: skip
        system = None if self.trajectory is None else self.trajectory.system
        ds.attrs.update(result_attrs("LyapunovResult", system, self.status, extra={
            "exponent": self.exponent, "stderr": self.stderr, "T": self.T, **self.stats}))
        return ds

    def plot(self, ax=None):
        """Running estimate of the largest exponent against the map iterations; the Figure."""
        ax = new_axes(ax)
        n = len(self.running)
        it = np.minimum(np.arange(1, n + 1) * self.renormalize, self.periods)
        ax.plot(it, self.running, lw=1.0)
        ax.axhline(self.exponent, color="k", lw=0.7, ls="--",
                   label=f"lambda = {self.exponent:+.4g} +- {self.stderr:.2g}")
        ax.axhline(0.0, color="0.6", lw=0.5)
        ax.set_xlabel("forcing periods")
        ax.set_ylabel("largest exponent (per period)")
        ax.legend(fontsize=8)
        return ax.figure

    @property
    def per_time(self) -> float:
        """Largest exponent per unit of dimensionless time (``exponent / T``)."""
        return self.exponent / self.T

    @property
    def exponents_per_time(self) -> np.ndarray:
        """All computed exponents per unit of dimensionless time."""
        return self.exponents / self.T

    @property
    def drift(self) -> float:
        """``|whole-window estimate - first-half estimate|`` (convergence)."""
        n = len(self.running)
        if n < 2:
            return math.nan
        return float(abs(self.running[-1] - self.running[n // 2 - 1]))

    def __repr__(self):
        return (
            f"LyapunovResult(exponent={self.exponent:.6g}/period "
            f"({self.exponent / self.T:.6g}/time), stderr={self.stderr:.2g}, "
            f"periods={self.periods})"
        )


@njit(cache=True, nogil=True)
def _benettin(jac, Q0, r, logs):
    """QR iteration over ``jac`` (N, d, d) with ``k`` vectors; fills logs (n_blocks, k).

    Modified Gram-Schmidt, applied twice ("twice is enough", Giraud et al. 2005), gives an
    orthonormal Q to round-off for the small dimensions here, without a LAPACK call per step.
    """
    N, d = jac.shape[0], jac.shape[1]
    k = Q0.shape[1]
    Q = Q0.copy()
    Z = np.empty((d, k))
    W = np.empty((d, k))
    b = 0
    i = 0
    while i < N:
        m = min(r, N - i)
        Z[:, :] = Q
        for j in range(i, i + m):
            for a in range(d):
                for c in range(k):
                    s = 0.0
                    for e in range(d):
                        s += jac[j, a, e] * Z[e, c]
                    W[a, c] = s
            Z[:, :] = W
        for c in range(k):
            nrm_total = 0.0
            for rep in range(2):
                for p in range(c):
                    s = 0.0
                    for a in range(d):
                        s += Q[a, p] * Z[a, c]
                    for a in range(d):
                        Z[a, c] -= s * Q[a, p]
                s = 0.0
                for a in range(d):
                    s += Z[a, c] * Z[a, c]
                nrm = math.sqrt(s)
                if rep == 0:
                    nrm_total = nrm
                if nrm == 0.0 or not math.isfinite(nrm):
                    break
                for a in range(d):
                    Z[a, c] /= nrm
                if rep == 1:
                    nrm_total *= nrm  # second pass norm is 1 to round-off
            logs[b, c] = math.log(nrm_total) if nrm_total > 0.0 else -math.inf
            for a in range(d):
                Q[a, c] = Z[a, c]
        b += 1
        i += m
    return Q


def lyapunov_from_jacobians(
    jacobians,
    *,
    T: float = math.nan,
    renormalize: int = 1,
    spectrum: bool = False,
    k: int | None = None,
    seed: int = 0,
) -> LyapunovResult:
    """Lyapunov exponents of a map from its Jacobians along an orbit (Benettin / QR).

    Parameters
    ----------
    jacobians : array_like, shape (N, d, d)
        Jacobians J_k of the map at the successive points of the orbit (for a flow sampled
        every forcing period: ``trajectory.jacobians``).
    T : float
        Time per map iteration (the forcing period T), used only for the per-time values.
    renormalize : int
        Iterations between QR re-orthonormalisations (>= 1).
    spectrum : bool
        Return all d exponents (else only the largest, ``k = 1``).
    k : int, optional
        Number of leading exponents (overrides ``spectrum``).
    seed : int
        Seed of the random orthonormal initial frame (a coordinate axis may lie in an
        invariant subspace, e.g. the symmetric transverse mode of a 1:1 gear pair).

    Returns
    -------
    LyapunovResult
        Exponents per iteration; ``per_time`` divides by ``T``.

    Raises
    ------
    ParameterError
        Bad shapes, non-finite entries, ``renormalize`` < 1 or ``k`` out of range.

    See Also
    --------
    lyapunov : from a system.
    LyapunovResult : the result.

    Examples
    --------
    >>> import numpy as np
    >>> import geardyn as gd
    >>> J = np.tile(np.diag([2.0, 0.5]), (400, 1, 1))
    >>> r = gd.lyapunov_from_jacobians(J, spectrum=True)
    >>> np.round(r.exponents, 2).tolist(), round(float(np.log(2)), 2)
    ([0.69, -0.69], 0.69)
    """
    J = np.ascontiguousarray(np.asarray(jacobians, dtype=float))
    if J.ndim != 3 or J.shape[1] != J.shape[2] or J.shape[0] < 1:
        raise ParameterError(
            f"`jacobians` must have shape (N >= 1, d, d) (got {np.shape(jacobians)})."
        )
    if not np.all(np.isfinite(J)):
        raise ParameterError("`jacobians` must be finite (got NaN or infinite entries).")
    r = check_int("renormalize", renormalize, minimum=1)
    d = J.shape[1]
    if k is None:
        k = d if spectrum else 1
    k = check_int("k", k, minimum=1)
    if k > d:
        raise ParameterError(f"`k` must be <= the state dimension {d} (got {k}).")
    Q0 = _initial_frame(d, k, int(seed))
    n_blocks = -(-J.shape[0] // r)
    logs = np.zeros((n_blocks, k))
    _benettin(J, Q0, r, logs)
    N = J.shape[0]
    exps = logs.sum(axis=0) / N
    iters = np.minimum(np.arange(1, n_blocks + 1) * r, N)
    running = np.cumsum(logs[:, 0]) / iters
    return LyapunovResult(
        exponent=float(exps[0]), exponents=exps, T=float(T),
        stderr=_block_stderr(logs[:, 0], iters), running=running, periods=N, renormalize=r,
    )  # fmt: skip


@functools.lru_cache(maxsize=64)
def _initial_frame(d: int, k: int, seed: int) -> np.ndarray:
    """The random orthonormal frame of ``seed`` (d x k), computed once per (d, k, seed)."""
    rng = np.random.default_rng(seed)
    Q0, _ = np.linalg.qr(rng.standard_normal((d, d)))
    Q0 = np.ascontiguousarray(Q0[:, :k])
    Q0.flags.writeable = False  # shared by every call (the kernel copies it)
    return Q0


def _block_stderr(logs, iters, n_blocks=10) -> float:
    """Standard error of the exponent from the spread of 10 block estimates."""
    if len(logs) < n_blocks:
        return math.nan
    return float(_block_stderr_kernel(np.ascontiguousarray(logs, dtype=np.float64),
                                      np.ascontiguousarray(iters, dtype=np.int64), n_blocks))


@njit(cache=True, nogil=True)
def _block_stderr_kernel(logs, iters, n_blocks):
    """Block b covers logs[edges[b]:edges[b + 1]], edges = int(linspace(0, len, n + 1));
    its estimate is the sum of its logs over the iterations it spans; the result is the
    sample standard deviation of the estimates over sqrt(n_blocks)."""
    n = logs.shape[0]
    est = np.empty(n_blocks)
    step = n / n_blocks  # (as np.linspace: start + b * step, the last edge exactly n)
    for b in range(n_blocks):
        a = int(b * step)
        e = int((b + 1) * step) if b + 1 < n_blocks else n
        s = 0.0
        for j in range(a, e):
            s += logs[j]
        start = iters[a - 1] if a > 0 else 0
        est[b] = s / (iters[e - 1] - start)
    m = 0.0
    for b in range(n_blocks):
        m += est[b]
    m /= n_blocks
    q = 0.0
    for b in range(n_blocks):
        q += (est[b] - m) ** 2
    return math.sqrt(q / (n_blocks - 1)) / math.sqrt(n_blocks)


def lyapunov(
    system,
    omega: float,
    *,
    periods: int = 500,
    transient: int = 500,
    renormalize: int = 1,
    spectrum: bool = False,
    y0=None,
    method: str = "auto",
    **simulate_kwargs,
) -> LyapunovResult:
    """Lyapunov exponent(s) of the steady state of eq. (3a) at excitation frequency ``omega``.

    Runs ``simulate(system, omega, tangent=True, ...)`` and applies
    :func:`lyapunov_from_jacobians` to the per-period Jacobians of the kept window.

    Parameters
    ----------
    system : GearRotorSystem
    omega : float
        Excitation frequency Omega_h.
    periods, transient : int
        Forcing periods kept (averaged over) and discarded first.
    renormalize : int
        Periods between QR re-orthonormalisations.
    spectrum : bool
        All 2n exponents instead of the largest only.
    y0 : array_like, optional
        Initial state (zeros by default, as in the paper).
    method : {"auto", "exact", "rk"}
        Solver, see :func:`geardyn.simulate`.
    **simulate_kwargs
        Passed to :func:`geardyn.simulate` (``save``, ``rtol``, ``omega_T``, ...).

    Returns
    -------
    LyapunovResult
        ``exponent`` per forcing period (growth factor per period is exp(exponent)) and
        ``per_time`` per unit of dimensionless time t (divide by omega_n for seconds);
        ``stderr`` and ``drift`` estimate convergence; ``trajectory`` is the simulation.

    See Also
    --------
    LyapunovResult : the result.
    lyapunov_from_jacobians : the same from Jacobians.
    classify : uses the exponent.

    Notes
    -----
    A stable periodic motion of period n has exponent log|mu|/n < 0 (mu: largest Floquet
    multiplier of the n-period map); a quasi-periodic motion has exponent 0; a chaotic one a
    positive exponent. For a linear system all exponents are Re(lambda_i) T, the least
    negative being -``linear_modes(system).least_damped_rate`` * T.

    Examples
    --------
    >>> import geardyn as gd
    >>> r = gd.lyapunov(gd.preset("fig17"), 1.58, periods=32, transient=100)
    >>> r.exponent < 0, r.periods
    (True, 32)
    """
    from ..integrate import simulate

    if "tangent" in simulate_kwargs:
        raise ParameterError("`tangent` is always True for lyapunov(); do not pass it.")
    simulate_kwargs.setdefault("save", None)  # only the Jacobians are needed
    traj = simulate(
        system, omega, periods=periods, transient=transient, y0=y0, method=method,
        tangent=True, **simulate_kwargs,
    )  # fmt: skip
    if traj.jacobians is None or len(traj.jacobians) == 0:
        raise GeardynError("the simulation returned no Jacobians; cannot compute exponents.")
    res = lyapunov_from_jacobians(
        traj.jacobians, T=traj.T, renormalize=renormalize, spectrum=spectrum
    )
    return LyapunovResult(**{**res.__dict__, "trajectory": traj})
