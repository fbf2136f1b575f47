"""The computations behind the paper's figures, as independent jobs (:class:`StudySpec`).

A job is one of

``sweep``
    A warm-started frequency sweep of a system by :func:`geardyn.sweep`, up and down (or one
    direction for a bifurcation diagram): each point starts from the final state of the
    previous one (the first from rest), which is how the jumps of the frequency-response
    figures show. Result: the :class:`geardyn.study.Sweep` (measures, class, regimes and
    Poincare samples of every point).
``single``
    One steady state from given initial conditions (zeros as in the paper, or a perturbed
    state): the :class:`~geardyn.integrate.Trajectory` and its class (Figs 11-18).
``df``
    The describing-function harmonic balance of section 4.2 with all its solutions (Fig. 4).

Jobs are pure functions of their spec and the settings, so they run in any thread in any
order. :func:`job_plan` turns one into tasks of the study engine
(:func:`geardyn.study.engine.execute`): a sweep into its warm branches, a single steady
state and a describing function into self-running jobs (:mod:`geardyn.study.jobs`); each
task's result is stored under ``<out>/store`` and the job's result is rebuilt from the task
results whether they were computed or read back.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import xarray as xr

from ..analysis import classify
from ..model.system import GearRotorSystem
from ..study import Settings, Sweep
from ..study.engine import system_identity
from ..study.jobs import DescribingFunctionJob, SteadyStateJob
from ..study.params import parse_values
from ..study.sweep import assemble, settings_from, sweep_tasks
from ._base import RunConfig

__all__ = [
    "StudySpec",
    "JobPlan",
    "job_plan",
    "store_key",
    "run_study",
    "sweep_spec",
    "single_spec",
    "df_spec",
    "omega_grid",
    "trajectory_dataset",
]


@dataclass(frozen=True)
class StudySpec:
    """One job: ``kind`` in {"sweep", "single", "df"}, its system and arguments."""

    key: str
    kind: str
    system: GearRotorSystem
    omega: tuple = ()
    direction: str = "both"
    y0: tuple | None = None
    cost: float = 1.0
    classes: bool = True
    meta: dict = field(default_factory=dict, compare=False)


def _digest(*parts) -> str:
    """Stable short digest (``hash()`` of str is salted per process)."""
    return hashlib.sha256(repr(parts).encode()).hexdigest()[:12]


def _fingerprint(system) -> str:
    """The system's identity without its name (:func:`geardyn.study.engine.system_identity`:
    parameters, physical scale, custom-law digests), so equal systems of different figures
    share a job and systems that differ in scale or law do not."""
    return repr(sorted((k, v) for k, v in system_identity(system).items() if k != "name"))


def omega_grid(lo: float, hi: float, n: int) -> tuple:
    return tuple(float(w) for w in np.linspace(lo, hi, n))


def sweep_spec(system, omegas, *, direction: str = "both", rk: bool = False,
               classes: bool = True) -> StudySpec:  # fmt: skip
    """A warm-started sweep job of a system; the key depends on the parameters, so equal
    systems of different figures (e.g. Figs 4, 5-A, 6(a), 10-internal) share one job.

    ``classes=False`` for a sweep whose figures and checks use amplitudes and contact
    regimes only (overlays of Figs 5, 10, 30): no tangent dynamics, no classification and
    no settling (class "undetermined" in its data), a third of the cost.
    """
    parts = (_fingerprint(system), omegas, direction) + (() if classes else ("noclass",))
    key = f"sweep:{_digest(*parts)}"
    n = len(omegas) * (2 if direction == "both" else 1)
    # estimated seconds on one core: ~8 ms per classified point (settling included), a
    # third without classes; the RK solver of the exact Hertzian bearing law ~15x that
    cost = n * (0.008 if classes else 0.003) * (15.0 if rk else 1.0)
    return StudySpec(key, "sweep", system, tuple(omegas), direction, cost=cost,
                     classes=classes)  # fmt: skip


def single_spec(system, omega: float, y0=None, tag: str = "") -> StudySpec:
    y = None if y0 is None else tuple(float(v) for v in y0)
    key = f"single:{_digest(_fingerprint(system), omega, y)}{tag}"
    return StudySpec(key, "single", system, (float(omega),), y0=y, cost=0.1)


def df_spec(system, omegas) -> StudySpec:
    key = f"df:{_digest(_fingerprint(system), omegas)}"
    return StudySpec(key, "df", system, tuple(omegas), cost=0.5)


def run_study(spec: StudySpec, cfg: RunConfig):
    """Run one job in this thread: its engine tasks one after the other, then the loader
    (the same path as :func:`geardyn.paper.reproduce`, without the store)."""
    plan = job_plan(spec, cfg)
    return plan.load({t.key: t.run() for t in plan.tasks})


# -- jobs as engine tasks ----------------------------------------------------------------------
@dataclass(frozen=True)
class JobPlan:
    """The engine tasks of one paper job and how to rebuild its result from theirs.

    ``load(results)`` takes the :class:`~geardyn.study.engine.TaskResult` of every task (by
    key), computed or read from the store alike, and returns what the figures use: the
    :class:`~geardyn.study.Sweep`, ``{"trajectory", "steady", "settle_periods"}`` or the
    describing-function result. It raises :class:`~geardyn.study.jobs.JobFailed` when a
    job raised.
    """

    spec: StudySpec
    tasks: tuple
    load: Callable[[dict], Any]


def store_key(spec: StudySpec, cfg: RunConfig) -> str:
    """A safe file name (``[A-Za-z0-9_.-]+``) for a job under the given settings: the job's
    key (``sweep:1a2b...``, ``:`` -> ``-``) and a digest of the settings, so that quick and
    full results of one job live side by side in one store."""
    base = "".join(c if c.isalnum() or c in "_.-" else "-" for c in spec.key)
    return f"{base}-{_digest(sorted(cfg.to_dict().items()))[:8]}"


def job_plan(spec: StudySpec, cfg: RunConfig) -> JobPlan:
    """The :class:`JobPlan` of a job: a sweep's warm branches (one :class:`Task` per
    direction, as :func:`geardyn.sweep` makes them), or one self-running job."""
    key = store_key(spec, cfg)
    if spec.kind == "sweep":
        return _sweep_plan(spec, cfg, key)
    if spec.kind == "single":
        job = SteadyStateJob(key, spec.system, spec.omega[0], _single_settings(cfg), spec.y0,
                             estimate_s=spec.cost)  # fmt: skip
        return JobPlan(spec, (job,), lambda res: _single_load(job, res[key]))
    if spec.kind == "df":
        # n_scan 500 brackets every root of the smooth amplitude equation on this curve
        # (the default 2000 costs 4x for the same solutions)
        df = DescribingFunctionJob(key, spec.system, tuple(spec.omega), n_scan=500,
                                   estimate_s=spec.cost)  # fmt: skip
        return JobPlan(spec, (df,), lambda res: df.load(res[key]))
    if spec.kind == "plan":  # a job that plans itself (the basins entry, issue 16)
        return spec.meta["plan"](spec, cfg, key)
    raise ValueError(f"unknown study kind {spec.kind!r}")


# -- sweeps ------------------------------------------------------------------------------------
def _sweep_settings(spec: StudySpec, cfg: RunConfig) -> Settings:
    c = spec.classes
    return settings_from(transient=cfg.transient, periods=cfg.periods,
                         per_period=cfg.per_period, n_keep=min(cfg.n_keep, cfg.periods),
                         tangent=c, classify=c, settle=cfg.settle if c else 0)  # fmt: skip


def _sweep_plan(spec: StudySpec, cfg: RunConfig, key: str) -> JobPlan:
    """A warm-started sweep (both directions, or the one of ``spec.direction``): the tasks
    of :func:`geardyn.sweep` with store keys ``<job>-up`` / ``<job>-down``; the branches
    run side by side."""
    s = _sweep_settings(spec, cfg)
    values = parse_values("omega", np.asarray(spec.omega))
    base, pts, dirs, tasks = sweep_tasks(spec.system, "omega", values, {}, s, spec.direction,
                                         True)  # fmt: skip
    named = tuple(replace(t, key=f"{key}-{t.key}") for t in tasks)

    def load(res):
        by_dir = {t.key: res[n.key] for t, n in zip(tasks, named)}
        data, reason = assemble(by_dir, values.size, dirs, True)
        return Sweep(base, "omega", values, dirs, data, reason, s, True, {},
                     [p[0] for p in pts], {})  # fmt: skip

    return JobPlan(spec, named, load)


# -- single steady states ----------------------------------------------------------------------
def _single_settings(cfg: RunConfig) -> Settings:
    return Settings(transient=cfg.single_transient, periods=cfg.single_periods,
                    per_period=cfg.single_per_period, settle=cfg.single_settle)  # fmt: skip


def _single_load(job: SteadyStateJob, result) -> dict:
    """A steady state from the spec's start, settled (:func:`geardyn.study.settle_simulate`),
    and its class (classify() of the stored trajectory: deterministic, so a stored and a
    computed result give the same class)."""
    r = job.load(result)
    tr = r["trajectory"]
    return {**r, "steady": classify(tr) if tr.ok else None}


def trajectory_dataset(tr, st) -> xr.Dataset:
    """A steady state of a time-history figure for NetCDF: the trajectory schema
    (:meth:`Trajectory.to_xarray`) with its class (``class_*``)."""
    from ..study.engine import trajectory_dataset as dataset

    return dataset(tr, st, extra={} if st else {"class_kind": "failed",
                                                "class_reason": tr.message})  # fmt: skip
