"""The unit of work of every study: a *task* is a short list of points simulated in order.

A zero-initial-condition sweep point or a map cell is a task of one point; a warm-started
branch (one direction of an up/down sweep, a warm map row) is one task whose points are run in
sequence, each from the final state of the previous one. A task is a pure function of its
content (systems, frequencies, settings, start state), so its result does not depend on which
process, thread or machine runs it, nor on how many run beside it: this is what makes a study
give the same numbers for 1, 2 or N workers, locally or on Dask.

Per point the task keeps plain arrays only (measures, class code and evidence, contact regime
codes, status, the last ``n_keep`` Poincare samples and the final state), so a result pickles
and saves cheaply (:mod:`geardyn.study.storage`).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .._defaults import STEADY_TRANSIENT, SWEEP_PERIODS
from .._validate import ParameterError, check_choice, check_int, check_positive
from ..analysis import (
    CLASSES,
    MEASURE_NAMES,
    REGIMES,
    classify,
    contact_regimes,
    lyapunov_from_jacobians,
    measures,
)
from ..analysis._kernels import column_ranges, recurrence
from ..integrate import SaveAt, Status, simulate
from ..model.system import COORDINATES, GearRotorSystem

__all__ = ["Settings", "Task", "TaskResult", "Cancelled", "run_task", "settle_simulate",
           "STATE_NAMES", "system_identity"]  # fmt: skip

#: full 3-DOF state (clamped coordinates are stored as zeros)
STATE_NAMES = COORDINATES + tuple(f"{c}_dot" for c in COORDINATES)


@dataclass(frozen=True)
class Settings:
    """Solver and analysis settings shared by every point of a study.

    Parameters
    ----------
    transient, periods : int
        Forcing periods discarded, then kept and analysed, per point.
    per_period : int
        Dense samples per period for the measures and the class (>= 4).
    n_keep : int, optional
        Poincare samples kept per point (bifurcation diagrams); default ``min(periods, 64)``.
    method : {"auto", "exact", "rk"}
    tangent : bool
        Integrate the tangent dynamics so the class has the largest Lyapunov exponent
        (quasi-periodic vs chaotic). Off: the spectrum decides alone.
    classify : bool
        Classify each point (:func:`geardyn.analysis.classify`); off, the class is
        "undetermined" and only measures, regimes and Poincare samples are kept.
    rtol, atol, max_events, chatter
        As in :func:`geardyn.simulate`.
    settle : int
        Adaptive settling: up to this many forcing periods integrated beyond ``transient``
        while the kept window shows a motion that is still converging
        (:func:`settle_simulate`); 0 (default) keeps the fixed ``transient``.
    """

    transient: int = STEADY_TRANSIENT
    periods: int = SWEEP_PERIODS
    per_period: int = 64
    n_keep: int | None = None
    method: str = "auto"
    tangent: bool = True
    classify: bool = True
    rtol: float = 1e-9
    atol: float = 1e-12
    max_events: int = 10_000_000
    chatter: int = 10_000
    settle: int = 0

    def __post_init__(self):
        check_int("transient", self.transient, minimum=0)
        check_int("periods", self.periods, minimum=1)
        check_int("per_period", self.per_period, minimum=4)
        if self.n_keep is None:
            object.__setattr__(self, "n_keep", min(self.periods, 64))
        check_int("n_keep", self.n_keep, minimum=1)
        if self.n_keep > self.periods:
            raise ParameterError(
                f"`n_keep` must be <= `periods` = {self.periods} (got {self.n_keep})."
            )
        check_choice("method", self.method, ("auto", "exact", "rk"))
        for name in ("tangent", "classify"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(
                    f"`{name}` must be True or False (got {getattr(self, name)!r})."
                )
        check_positive("rtol", self.rtol)
        check_positive("atol", self.atol)
        check_int("max_events", self.max_events, minimum=1)
        check_int("chatter", self.chatter, minimum=1)
        check_int("settle", self.settle, minimum=0)
        from .params import check_settings_caps  # (params imports the model, not this)

        check_settings_caps(self.to_dict())

    def to_dict(self) -> dict:
        hit = self.__dict__.get("_dict")  # frozen: computed once (fingerprints ask per task)
        if hit is None:
            hit = asdict(self)
            self.__dict__["_dict"] = hit
        return dict(hit)


@dataclass(frozen=True)
class Task:
    """Points run in order; ``warm`` carries each final state into the next point.

    ``points`` holds ``(system, omega, omega_T)`` triples (``omega_T`` None = omega).
    """

    key: str
    points: tuple
    settings: Settings
    warm: bool = False
    y0: tuple | None = None
    meta: dict = field(default_factory=dict, compare=False)

    def fingerprint(self) -> str:
        """SHA-256 of everything the result depends on (floats by their exact repr).

        Parameters, bearing law, clamping, physical scale, frequencies, settings, start.
        Computed once per task (a task is immutable).
        """
        hit = self.__dict__.get("_fingerprint")
        if hit is None:
            hit = self.__dict__["_fingerprint"] = self._fingerprint()
        return hit

    def _fingerprint(self) -> str:
        pts = [
            {**system_identity(s), "omega": repr(float(w)),
             "omega_T": repr(None if wT is None else float(wT))}
            for s, w, wT in self.points
        ]  # fmt: skip
        settings = self.settings.to_dict()
        if not settings["settle"]:
            del settings["settle"]  # results stored before the option existed stay valid
        doc = {
            "points": pts,
            "settings": {k: repr(v) for k, v in settings.items()},
            "warm": self.warm,
            **({"first_settle": FIRST_SETTLE} if self.warm and len(self.points) > 1 else {}),
            "y0": None if self.y0 is None else [repr(v) for v in self.y0],
        }
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()

    def run(self, callback=None, cancel=None, on_row=None) -> TaskResult:
        """Run the points in order (:func:`run_task`); the job protocol's ``run``."""
        return run_task(self, callback, cancel, on_row)

    def estimate(self) -> tuple[float, float]:
        """Estimated single-core seconds: (in the kernels, GIL released; in Python, GIL
        held), from the periods integrated per point (:data:`PERIOD_S`, :data:`POINT_S`)."""
        s, free, held = self.settings, 0.0, 0.0
        for system, _, _ in self.points:
            exact = s.method == "exact" or (s.method == "auto" and system.is_piecewise_linear)
            per = PERIOD_S["exact" if exact else "rk"] * (2.0 if s.tangent else 1.0)
            free += (s.transient + s.periods) * per
            held += POINT_S
        return free, held


#: estimated cost of one forcing period in the kernels (exact solver, RK solver; GIL
#: released), and the part of one point that two threads do not overlap, in seconds on one
#: core. The second was the GIL-held Python part (about 2 ms before the per-frequency
#: tables and the analysis passes were compiled); since then it is about 0.5 ms of Python
#: plus about 0.5 ms of compiled analysis passes that stream the dense samples and gain
#: little from a second thread on the 2-core test machine: fig17 at the default settings
#: (300 + 64 periods) runs 1.0-1.1x faster on two threads, at 3000 + 64 periods 1.75-1.9x
#: (see benchmarks/bench_sweep.py), so 2 ms still draws the line where threads pay
PERIOD_S = {"exact": 2.5e-6, "rk": 3e-5}
POINT_S = 2e-3

#: scalar per-point fields of a TaskResult (name -> dtype, fill)
_SCALARS = {
    "status": (np.int64, int(Status.ERROR)), "kind": (np.int64, CLASSES.index("undetermined")),
    "period": (np.int64, -1), "lyapunov": (np.float64, math.nan),
    "lyapunov_stderr": (np.float64, math.nan), "stable": (np.int64, -1),
    "poincare_points": (np.int64, 0), "distortion": (np.float64, math.nan),
    "broadband": (np.float64, math.nan), "switches": (np.int64, -1),
    "events": (np.int64, -1), "settle_periods": (np.int64, 0),
}  # fmt: skip


def blank_arrays(shape: tuple, like: dict) -> dict:
    """Arrays of ``shape`` (plus each array's own trailing axes) for every per-point field of
    ``like`` (a result's ``arrays``) and every known scalar field, filled with its missing
    value, so that results stored before a field existed (``settle_periods``) assemble."""
    out = {}
    for a, v in like.items():
        fill = _SCALARS[a][1] if a in _SCALARS else (math.nan if v.dtype.kind in "fc" else 0)
        out[a] = np.full(shape + v.shape[1:], fill, dtype=v.dtype)
    for a, (dt, fill) in _SCALARS.items():
        out.setdefault(a, np.full(shape, fill, dtype=dt))
    return out


@dataclass
class TaskResult:
    """Per-point arrays of one task (first axis: the task's points, in run order)."""

    key: str
    fingerprint: str
    arrays: dict
    reason: list

    @property
    def n_points(self) -> int:
        return len(self.reason)


def _empty(n: int, settings: Settings) -> dict:
    a = {k: np.full(n, fill, dtype=dt) for k, (dt, fill) in _SCALARS.items()}
    a["measures"] = np.full((n, len(MEASURE_NAMES)), math.nan)
    a["regime"] = np.full((n, len(COORDINATES)), -1, dtype=np.int64)
    a["impacts_per_period"] = np.full((n, len(COORDINATES)), math.nan)
    a["back_impacts_per_period"] = np.full((n, len(COORDINATES)), math.nan)
    a["poincare"] = np.full((n, int(settings.n_keep or 0), len(STATE_NAMES)), math.nan)
    a["final_state"] = np.full((n, len(STATE_NAMES)), math.nan)
    return a


def _full_state(system: GearRotorSystem, x: np.ndarray) -> np.ndarray:
    """Map active-state columns to the full 3-DOF state (clamped coordinates -> 0)."""
    out = np.zeros(x.shape[:-1] + (len(STATE_NAMES),))
    for j, name in enumerate(system.state_names):
        out[..., STATE_NAMES.index(name)] = x[..., j]
    return out


def _simulate(system, omega, omega_T, y0, s: Settings, transient=None):
    return simulate(
        system, omega, periods=s.periods, transient=s.transient if transient is None else
        transient, y0=y0, omega_T=omega_T, method=s.method,
        save=SaveAt(per_period=s.per_period), tangent=s.tangent, max_events=s.max_events,
        chatter=s.chatter, rtol=s.rtol, atol=s.atol, throw=False,
    )  # fmt: skip


#: a window counts as converged when some period n recurs to this fraction of the
#: classification tolerance (1e-5 of the motion's size): 100x below it, so the class seen
#: by :func:`geardyn.classify` is not decided by a transient sitting at its tolerance
SETTLE_MARGIN = 1e-2
#: a window whose recurrence residual did not fall to this fraction of the previous
#: window's is not converging (quasi-periodic, chaotic, or a period above the search)
SETTLE_RATE = 0.5


def recurrence_residual(tr, max_period: int = 64, enough: float = 0.0) -> float:
    """min over n <= min(max_period, N // 3) of max_k |x_{k+n} - x_k| / s (Poincare samples).

    ``s`` is the per-component size of the motion as :func:`geardyn.classify` measures it
    (range of the dense samples, floored at 1e-3 of the largest), so the residual is in the
    units of the classification tolerance. The search stops at the first n whose residual
    is <= ``enough``.
    """
    x = np.asarray(tr.poincare, dtype=float)
    N = x.shape[0]
    dense = tr.dense if tr.dense is not None and len(tr.dense) else x
    s = column_ranges(np.ascontiguousarray(dense, dtype=float))
    top = float(s.max()) if s.size else 0.0
    if N < 2 or top == 0.0:
        return 0.0
    s = np.maximum(s, 1e-3 * top)
    nmax = max(1, min(max_period, N // 3))  # (compiled: one pass per n, no temporaries)
    # (the one periodicity test, :func:`geardyn.analysis._kernels.recurrence`: every pair,
    # the smallest residual, stopping at the first n whose residual is <= ``enough``)
    return float(recurrence(np.ascontiguousarray(x), s, nmax, float(enough), 0, 0, True)[1])


def _chaotic(tr) -> bool:
    """Largest exponent above the zero band of :func:`geardyn.classify` (nothing settles)."""
    if tr.jacobians is None or not len(tr.jacobians):
        return False
    from ..analysis.classify import _zero_band

    r = lyapunov_from_jacobians(tr.jacobians)
    return r.exponent > _zero_band(tr.n_periods, r.stderr, 0.01)


def settle_simulate(system, omega, settings: Settings, y0=None, omega_T=None, tol=1e-5):
    """Simulate a steady state, integrating longer while its window is still converging.

    The first run is ``simulate(transient=settings.transient, periods=settings.periods)``.
    Its window is *settled* when (a) some period n <= 64 recurs in the Poincare samples to
    ``SETTLE_MARGIN * tol`` (:func:`recurrence_residual`): a converged periodic motion; or
    (b) the largest Lyapunov exponent is above the zero band (chaos: nothing converges);
    or (c) the residual has not fallen below ``SETTLE_RATE`` x that of the previous window:
    no convergence (quasi-periodic motion, chaos, or a period above the search). Otherwise
    the integration goes on from the final state, with a transient that doubles each time
    (the kept window's length first), until settled or ``settings.settle`` periods were
    added. The procedure is a pure function of its input (deterministic, so a study gives
    the same numbers for any number of workers).

    Why: with a fixed window a slowly contracting motion (largest exponent -0.005 to -0.05
    per period near an impact boundary) is still a transient at the classification
    tolerance, and reads as quasi-periodic (no recurrence, exponent within the zero band of
    a short window), as a spurious subharmonic (a decaying rotation recurring after n
    periods), or as undetermined.

    Parameters
    ----------
    system, omega, y0, omega_T
        As in :func:`geardyn.simulate`.
    settings : Settings
        ``transient``, ``periods``, ``settle`` and the solver options.
    tol : float
        The classification tolerance the window must resolve.

    Returns
    -------
    tr : Trajectory
        The last run (its kept window is the last ``settings.periods`` periods).
    extra : int
        Periods integrated beyond ``transient + periods``.
    """
    tr = _simulate(system, omega, omega_T, y0, settings)
    # a restart at t = 0 from a Poincare point keeps the phases of both excitations only
    # when they share the period; otherwise rerun from y0 with the longer transient
    restart = omega_T is None or omega_T == omega or not system.has_external
    extra, chunk, prev = 0, max(settings.periods, settings.transient), math.inf
    target = SETTLE_MARGIN * tol
    while tr.ok and extra < settings.settle:
        r = recurrence_residual(tr, enough=target)
        if r <= target or r > SETTLE_RATE * prev:
            break
        if _chaotic(tr):
            break
        c = min(chunk, settings.settle - extra)
        if restart:
            tr = _simulate(system, omega, omega_T, tr.final_state, settings, transient=c)
        else:
            total = settings.transient + extra + settings.periods + c
            tr = _simulate(system, omega, omega_T, y0, settings, transient=total)
        extra += c + settings.periods
        prev, chunk = r, 2 * chunk
    return tr, extra


def _record(a: dict, i: int, tr, s: Settings) -> str:
    """Fill row ``i`` from a trajectory; return the reason text."""
    sys_ = tr.system
    a["status"][i] = int(tr.status)
    a["events"][i] = int(tr.stats.get("events", -1))
    k = min(a["poincare"].shape[1], tr.n_periods)
    if k:
        a["poincare"][i, -k:] = _full_state(sys_, tr.poincare[-k:])
    a["final_state"][i] = _full_state(sys_, np.asarray(tr.final_state))
    if not tr.ok:
        return f"simulation did not finish: {tr.message}"
    m = measures(tr, check_settled=False)  # (settle= judges the window of a sweep point)
    a["measures"][i] = [m[n] for n in MEASURE_NAMES]
    st = classify(tr, check_settled=False) if s.classify else None  # (as measures above)
    # classify() carries the contact regimes it computed: not computed twice
    for name, r in (contact_regimes(tr) if st is None else st.regimes).items():
        j = COORDINATES.index(name)
        a["regime"][i, j] = REGIMES.index(r.regime)
        a["impacts_per_period"][i, j] = r.impacts_per_period
        a["back_impacts_per_period"][i, j] = r.back_impacts_per_period
    if st is None:
        return "not classified (classify=False)"
    a["kind"][i] = CLASSES.index(st.kind)
    a["period"][i] = -1 if st.period is None else st.period
    for name in ("lyapunov", "lyapunov_stderr", "distortion", "broadband", "poincare_points"):
        a[name][i] = getattr(st, name)
    a["stable"][i] = -1 if st.stable is None else int(st.stable)
    a["switches"][i] = -1 if st.switches is None else st.switches
    return st.reason


class Cancelled(Exception):
    """A task stopped between two points because its study was cancelled."""


def run_task(task: Task, callback=None, cancel=None, on_row=None) -> TaskResult:
    """Run a task's points in order (module level, so process pools and Dask can ship it).

    A point that fails is recorded with its status (never raised): with ``warm=True`` the
    next point starts from the last *successful* final state (zeros before the first one),
    since a failed run's final state may be non-physical. ``callback()`` is called after
    each point (progress of in-process runs). ``cancel`` (a ``threading.Event``) is looked
    at before each point: once set, the task raises :class:`Cancelled` (nothing of it is
    kept, so a resumed study recomputes the whole task). ``on_row(key, i, row, reason)``,
    if given, is called after each point with the task's key, the point's index in the task
    and its per-point arrays (``{name: value}``); an exception it raises ends the task.
    """
    s = task.settings
    n = len(task.points)
    a = _empty(n, s)
    reasons = []
    y_warm = None if task.y0 is None else np.asarray(task.y0, dtype=float)
    first = _first_point_settings(task)
    for i, (system, omega, omega_T) in enumerate(task.points):
        if cancel is not None and cancel.is_set():
            raise Cancelled(task.key)
        y0 = y_warm if (task.warm or i == 0) else None
        try:
            tr, extra = settle_simulate(system, omega, first if i == 0 else s, y0, omega_T)
            a["settle_periods"][i] = extra
            reasons.append(_record(a, i, tr, s))
            if task.warm and tr.ok:
                y_warm = np.asarray(tr.final_state, dtype=float)
        except Exception as e:  # noqa: BLE001 -- one bad point must not abort a study
            a["status"][i] = Status.ERROR
            reasons.append(f"error: {type(e).__name__}: {e}")
        if callback is not None:
            callback()
        if on_row is not None:
            on_row(task.key, i, {k: v[i] for k, v in a.items()}, reasons[i])
    return TaskResult(task.key, task.fingerprint(), a, reasons)


#: the first point of a warm branch starts from rest (or ``y0``) while every later point
#: starts on the attractor of its neighbour; it settles adaptively (settle_simulate) for up
#: to this many times ``transient`` periods more, so it is as settled as the others (the
#: first point of the Fig. 5 down sweep at Omega 2.0, default settings: y_g2a 0.0506 after
#: 300 periods, 0.04933 settled, the value of an 8000-period run)
FIRST_SETTLE = 8


def _first_point_settings(task: Task) -> Settings:
    s = task.settings
    if not task.warm or len(task.points) < 2:
        return s
    from dataclasses import replace

    return replace(s, settle=max(s.settle, FIRST_SETTLE * max(s.transient, s.periods)))


def system_identity(system) -> dict:
    """Everything a result depends on about a system, as strings (floats by exact repr):
    its parameters, its physical scale (the *_um / *_N measures depend on it) and the code
    digests of its custom laws. The one definition behind every study fingerprint."""
    hit = system.__dict__.get("_identity")  # systems are immutable: computed once each
    if hit is None:
        hit = {**{k: repr(v) for k, v in system.parameters().items()},
               "scale": repr(system.scale), **_law_digests(system)}  # fmt: skip
        system.__dict__["_identity"] = hit
    return dict(hit)


def _law_digests(system) -> dict:
    """Code digests of the system's compiled custom laws (none: {}, so the fingerprints of
    systems with the paper's laws, and the results stored under them, stay as they were)."""
    from ..model.elements import CompiledLaw

    laws = (getattr(system, "mesh", None), system.bearing)
    digests = [law.digest for law in laws if isinstance(law, CompiledLaw)]
    return {"laws": ",".join(digests)} if digests else {}
