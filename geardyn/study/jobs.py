"""Jobs that are not lists of sweep points, run by the same engine as every study.

:func:`geardyn.study.engine.execute` runs any object of the job protocol
(:class:`geardyn.study.engine.Job`: ``key``, ``points``, ``fingerprint()``,
``run(callback, cancel, on_row) -> TaskResult``, ``estimate()``) beside the study's own
tasks, on the same threads, with the same store and progress bar. Two are defined here,
both used by ``geardyn paper``:

:class:`SteadyStateJob`
    One settled steady state from a given start, keeping the whole trajectory (dense
    samples, Poincare samples, map Jacobians, events); :meth:`SteadyStateJob.load` rebuilds
    the :class:`~geardyn.integrate.Trajectory` from the stored arrays.
:class:`DescribingFunctionJob`
    The describing-function harmonic balance of a system over a frequency grid, every
    solution; :meth:`DescribingFunctionJob.load` rebuilds the
    :class:`~geardyn.hb.describing.DescribingFunctionResult`.

A job's result holds plain numpy arrays only (numbers, unicode text, a structured array of
events), so the :class:`~geardyn.study.storage.Store` writes it without pickle and reads it
back bit for bit. Callers should always use ``load(result)``, for a freshly computed result
as for a stored one: the two paths then give identical objects by construction.

A job that raises records the error (``arrays["error"] = 1``, the traceback in ``reason``)
instead of aborting the study; :meth:`load` of such a result raises :class:`JobFailed`.
"""

from __future__ import annotations

import hashlib
import json
import traceback
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import GeardynError
from ..model.system import GearRotorSystem
from ._task import Cancelled, Settings, TaskResult, settle_simulate, system_identity

__all__ = ["SteadyStateJob", "DescribingFunctionJob", "JobFailed", "failed"]


class JobFailed(GeardynError):
    """A job raised while it ran; the message is its traceback."""


def failed(result: TaskResult) -> bool:
    """Whether a job's result records an error instead of a result."""
    return "error" in result.arrays and bool(result.arrays["error"])


def _sha(doc: dict) -> str:
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


def _guarded(job, compute, callback, cancel) -> TaskResult:
    """``compute()`` -> (arrays, reason) as a TaskResult; an exception becomes a recorded
    error (one failed job must not abort the study), a cancellation propagates."""
    if cancel is not None and cancel.is_set():
        raise Cancelled(job.key)
    try:
        arrays, reason = compute()
    except Exception:  # noqa: BLE001 -- recorded, reported by the caller
        arrays, reason = {"error": np.array(1)}, traceback.format_exc()
    if callback is not None:
        callback()
    return TaskResult(job.key, job.fingerprint(), arrays, [reason])


def _check_ok(result: TaskResult):
    if failed(result):
        raise JobFailed(result.reason[0] if result.reason else "job failed")


# -- one steady state ----------------------------------------------------------------------
#: array fields of a Trajectory stored as they are (None: absent)
_TRAJ_ARRAYS = ("poincare", "t", "dense", "final_state", "events", "jacobians", "monodromy")
_TRAJ_FLOATS = ("omega", "omega_T", "T", "t0")


def _plain(v):
    """JSON-able form of a stats/settings value (numpy scalars as Python numbers)."""
    return v.item() if isinstance(v, np.generic) else v


def trajectory_arrays(tr) -> dict:
    """Plain arrays of every field of a Trajectory except its system (the job has it)."""
    a = {f"tr_{k}": np.asarray(getattr(tr, k)) for k in _TRAJ_ARRAYS if getattr(tr, k) is not None}
    a.update({f"tr_{k}": np.array(float(getattr(tr, k))) for k in _TRAJ_FLOATS})
    a["tr_status"] = np.array(int(tr.status))
    a["tr_method"] = np.array(str(tr.method))
    # JSON keeps floats by their shortest exact repr, so they read back bit for bit
    for k in ("stats", "settings"):
        a[f"tr_{k}"] = np.array(json.dumps({n: _plain(v) for n, v in getattr(tr, k).items()}))
    return a


def trajectory_from_arrays(system, a: dict):
    """The Trajectory that :func:`trajectory_arrays` stored, with ``system``."""
    from ..integrate import Status, Trajectory

    kw: dict[str, Any] = {k: a.get(f"tr_{k}") for k in _TRAJ_ARRAYS}
    if "tr_T" not in a and "tr_period" in a:  # a store written before issue 23 (period -> T)
        a = {**a, "tr_T": a["tr_period"]}
    kw.update({k: float(a[f"tr_{k}"]) for k in _TRAJ_FLOATS})
    return Trajectory(system=system, status=Status(int(a["tr_status"])),
                      method=str(a["tr_method"]), stats=json.loads(str(a["tr_stats"])),
                      settings=json.loads(str(a["tr_settings"])), **kw)  # fmt: skip


@dataclass(frozen=True)
class SteadyStateJob:
    """A settled steady state of ``system`` at ``omega`` from ``y0`` (zeros: None).

    Runs :func:`~geardyn.study.settle_simulate` with ``settings`` (transient, periods,
    per_period, settle, solver options); the result keeps the whole trajectory of the kept
    window and the periods of adaptive settling.

    Parameters
    ----------
    key : str
        Store key, a safe file name (``[A-Za-z0-9_.-]+``).
    system : GearRotorSystem
    omega : float
    settings : Settings
    y0 : tuple of float, optional
    estimate_s : float
        Estimated single-core seconds (the engine runs tiny studies serially).
    """

    key: str
    system: GearRotorSystem
    omega: float
    settings: Settings
    y0: tuple | None = None
    estimate_s: float = 0.1

    @property
    def points(self) -> tuple:
        return (self.omega,)

    def fingerprint(self) -> str:
        """SHA-256 of the system's identity (parameters, scale, custom laws), omega, start
        and settings, floats by exact repr, as :meth:`Task.fingerprint`."""
        settings = {k: repr(v) for k, v in self.settings.to_dict().items()}
        y0 = None if self.y0 is None else [repr(float(v)) for v in self.y0]
        return _sha({"job": "steady-state", "system": system_identity(self.system),
                     "omega": repr(float(self.omega)), "settings": settings, "y0": y0})

    def run(self, callback=None, cancel=None, on_row=None) -> TaskResult:
        """Compute the result (an error is recorded, not raised); one whole result, so
        ``on_row`` is not called."""

        def compute():
            tr, extra = settle_simulate(self.system, self.omega, self.settings, y0=self.y0)
            return {**trajectory_arrays(tr), "settle_periods": np.array(int(extra))}, (
                "" if tr.ok else f"simulation did not finish: {tr.message}")  # fmt: skip

        return _guarded(self, compute, callback, cancel)

    def estimate(self) -> tuple[float, float]:
        """``(estimate_s, 0)``: all of it in compiled kernels (the job protocol)."""
        return self.estimate_s, 0.0

    def load(self, result: TaskResult) -> dict:
        """``{"trajectory": Trajectory, "settle_periods": int}`` from a result.

        Raises
        ------
        JobFailed
            The job raised when it ran.
        """
        _check_ok(result)
        return {"trajectory": trajectory_from_arrays(self.system, result.arrays),
                "settle_periods": int(result.arrays["settle_periods"])}  # fmt: skip


# -- describing-function harmonic balance -------------------------------------------------------
_DF_FLOATS = ("omega", "ym", "ya", "pm", "pa", "Nm", "Na")


@dataclass(frozen=True)
class DescribingFunctionJob:
    """Every describing-function solution of ``system`` at each of ``omega``
    (:func:`geardyn.hb.describing_function` with ``n_scan``)."""

    key: str
    system: GearRotorSystem
    omega: tuple
    n_scan: int = 2000
    estimate_s: float = 0.5

    @property
    def points(self) -> tuple:
        return (self.omega,)  # one progress step for the whole curve

    def fingerprint(self) -> str:
        return _sha({"job": "describing-function", "system": system_identity(self.system),
                     "omega": [repr(float(w)) for w in self.omega],
                     "n_scan": self.n_scan})  # fmt: skip

    def run(self, callback=None, cancel=None, on_row=None) -> TaskResult:
        """Compute the result (an error is recorded, not raised); one whole result, so
        ``on_row`` is not called."""

        def compute():
            from ..hb import describing_function

            r = describing_function(self.system, np.asarray(self.omega), n_scan=self.n_scan)
            flat = [s for sols in r.solutions for s in sols]
            a = {f"df_{k}": np.array([float(getattr(s, k)) for s in flat], dtype=float)
                 for k in _DF_FLOATS}  # fmt: skip
            a["df_Y"] = np.array([complex(s.Y) for s in flat], dtype=complex)
            a["df_P"] = np.array([complex(s.P) for s in flat], dtype=complex)
            a["df_regime"] = np.array([s.regime for s in flat], dtype=str)
            a["df_count"] = np.array([len(s) for s in r.solutions], dtype=np.int64)
            a["df_grid"] = np.asarray(r.omega, dtype=float)
            a["df_settings"] = np.array(json.dumps({k: _plain(v) for k, v in r.settings.items()}))
            return a, ""

        return _guarded(self, compute, callback, cancel)

    def estimate(self) -> tuple[float, float]:
        """``(estimate_s, 0)``: all of it in compiled kernels (the job protocol)."""
        return self.estimate_s, 0.0

    def load(self, result: TaskResult):
        """The :class:`~geardyn.hb.describing.DescribingFunctionResult` of a result.

        Raises
        ------
        JobFailed
            The job raised when it ran.
        """
        from ..hb.describing import DescribingFunctionResult, DFSolution

        _check_ok(result)
        a = result.arrays
        cols = {k: a[f"df_{k}"] for k in _DF_FLOATS}
        flat = [DFSolution(**{k: float(cols[k][i]) for k in _DF_FLOATS},
                           Y=complex(a["df_Y"][i]), P=complex(a["df_P"][i]),
                           regime=str(a["df_regime"][i]))
                for i in range(len(a["df_regime"]))]  # fmt: skip
        ends = np.cumsum(a["df_count"])
        sols = [flat[e - n:e] for n, e in zip(a["df_count"], ends)]
        return DescribingFunctionResult(a["df_grid"].copy(), sols, self.system,
                                        json.loads(str(a["df_settings"])))  # fmt: skip
