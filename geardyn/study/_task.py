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

from .._validate import ParameterError, check_choice, check_int, check_positive
from ..analysis import CLASSES, MEASURE_NAMES, REGIMES, classify, contact_regimes, measures
from ..integrate import SaveAt, Status, simulate
from ..model.system import COORDINATES, GearRotorSystem

__all__ = ["Settings", "Task", "TaskResult", "run_task", "STATE_NAMES", "STATUS_NAMES",
           "ERROR"]  # fmt: skip

#: full 3-DOF state (clamped coordinates are stored as zeros)
STATE_NAMES = COORDINATES + tuple(f"{c}_dot" for c in COORDINATES)
#: status code of a point whose computation raised (message in ``reason``)
ERROR = -1
STATUS_NAMES = {ERROR: "ERROR", **{int(s): s.name for s in Status}}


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
    """

    transient: int = 300
    periods: int = 64
    per_period: int = 64
    n_keep: int | None = None
    method: str = "auto"
    tangent: bool = True
    classify: bool = True
    rtol: float = 1e-9
    atol: float = 1e-12
    max_events: int = 10_000_000
    chatter: int = 10_000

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

    def to_dict(self) -> dict:
        return asdict(self)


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
        """
        pts = [
            {**{k: repr(v) for k, v in s.parameters().items()}, "omega": repr(float(w)),
             "omega_T": repr(None if wT is None else float(wT)),
             "scale": repr(s.scale)}  # the *_um / *_N measures depend on it
            for s, w, wT in self.points
        ]  # fmt: skip
        doc = {
            "points": pts,
            "settings": {k: repr(v) for k, v in self.settings.to_dict().items()},
            "warm": self.warm,
            "y0": None if self.y0 is None else [repr(v) for v in self.y0],
        }
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


#: scalar per-point fields of a TaskResult (name -> dtype, fill)
_SCALARS = {
    "status": (np.int64, ERROR), "kind": (np.int64, CLASSES.index("undetermined")),
    "period": (np.int64, -1), "lyapunov": (np.float64, math.nan),
    "lyapunov_stderr": (np.float64, math.nan), "stable": (np.int64, -1),
    "poincare_points": (np.int64, 0), "distortion": (np.float64, math.nan),
    "broadband": (np.float64, math.nan), "switches": (np.int64, -1),
    "events": (np.int64, -1),
}  # fmt: skip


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
    a["poincare"] = np.full((n, settings.n_keep, len(STATE_NAMES)), math.nan)
    a["final_state"] = np.full((n, len(STATE_NAMES)), math.nan)
    return a


def _full_state(system: GearRotorSystem, x: np.ndarray) -> np.ndarray:
    """Map active-state columns to the full 3-DOF state (clamped coordinates -> 0)."""
    out = np.zeros(x.shape[:-1] + (len(STATE_NAMES),))
    for j, name in enumerate(system.state_names):
        out[..., STATE_NAMES.index(name)] = x[..., j]
    return out


def _simulate(system, omega, omega_T, y0, s: Settings):
    return simulate(
        system, omega, periods=s.periods, transient=s.transient, y0=y0, omega_T=omega_T,
        method=s.method, save=SaveAt(per_period=s.per_period), tangent=s.tangent,
        max_events=s.max_events, chatter=s.chatter, rtol=s.rtol, atol=s.atol, throw=False,
    )  # fmt: skip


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
    m = measures(tr)
    a["measures"][i] = [m[n] for n in MEASURE_NAMES]
    for name, r in contact_regimes(tr).items():
        j = COORDINATES.index(name)
        a["regime"][i, j] = REGIMES.index(r.regime)
        a["impacts_per_period"][i, j] = r.impacts_per_period
        a["back_impacts_per_period"][i, j] = r.back_impacts_per_period
    if not s.classify:
        return "not classified (classify=False)"
    st = classify(tr)
    a["kind"][i] = CLASSES.index(st.kind)
    a["period"][i] = -1 if st.period is None else st.period
    for name in ("lyapunov", "lyapunov_stderr", "distortion", "broadband", "poincare_points"):
        a[name][i] = getattr(st, name)
    a["stable"][i] = -1 if st.stable is None else int(st.stable)
    a["switches"][i] = -1 if st.switches is None else st.switches
    return st.reason


def run_task(task: Task, callback=None) -> TaskResult:
    """Run a task's points in order (module level, so process pools and Dask can ship it).

    A point that fails is recorded with its status (never raised): with ``warm=True`` the
    next point starts from the last *successful* final state (zeros before the first one),
    since a failed run's final state may be non-physical. ``callback()`` is called after
    each point (progress of in-process runs).
    """
    s = task.settings
    n = len(task.points)
    a = _empty(n, s)
    reasons = []
    y_warm = None if task.y0 is None else np.asarray(task.y0, dtype=float)
    for i, (system, omega, omega_T) in enumerate(task.points):
        y0 = y_warm if (task.warm or i == 0) else None
        try:
            tr = _simulate(system, omega, omega_T, y0, s)
            reasons.append(_record(a, i, tr, s))
            if task.warm and tr.ok:
                y_warm = np.asarray(tr.final_state, dtype=float)
        except Exception as e:  # noqa: BLE001 -- one bad point must not abort a study
            a["status"][i] = ERROR
            reasons.append(f"error: {type(e).__name__}: {e}")
        if callback is not None:
            callback()
    return TaskResult(task.key, task.fingerprint(), a, reasons)
