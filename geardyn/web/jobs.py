"""Long work of the explorer as *jobs*: a registry with caps, progress, points so far, cancel.

A job is a function ``work(job)`` run in a thread of its own (never in a request thread);
the function calls the public API (:func:`geardyn.sweep`, :func:`geardyn.regime_map`,
:func:`geardyn.continue_branch`), whose study engine runs the points on its worker threads
and reports each finished point through ``on_point``; the job appends it to
:attr:`Job.points`, where ``GET /api/jobs/{id}`` reads it. Cancelling sets
:attr:`Job.cancel`; the next finished point then raises
:class:`~geardyn.study.engine.Cancelled` inside the engine, which drops the queued points,
lets the running ones end (one point each) and closes its pool: the workers are free.
A job whose client has not asked about it for :attr:`JobRegistry.abandon_s` seconds is
cancelled the same way (a closed browser tab frees its workers). A finished job stays
readable for :attr:`JobRegistry.keep_s` seconds, fewer only when the registry's caps on kept
jobs and points are reached, and never fewer than :attr:`JobRegistry.grace_s` (however many
other jobs start meanwhile).
"""

from __future__ import annotations

import itertools
import secrets
import threading
import time
from collections import OrderedDict

from .._validate import GeardynError
from ..study.engine import Cancelled

__all__ = ["Job", "JobRegistry", "TooManyJobs", "STATES"]

#: job states: ``running`` until ``done``, ``cancelled`` or ``failed``
STATES = ("running", "done", "cancelled", "failed")


class TooManyJobs(GeardynError):
    """The cap on concurrent jobs is reached (HTTP 429)."""


class Job:
    """One long computation: its progress, the points so far and its final result."""

    def __init__(self, kind: str, total: int, meta: dict | None = None):
        self.id = secrets.token_hex(8)
        self.kind = kind
        self.total = int(total)
        self.meta = dict(meta or {})
        self.points: list = []
        self.status = "running"
        self.error: str | None = None
        self.result = None  # the API's result object (Sweep, RegimeMap, Branch) when done
        self.cancel = threading.Event()
        self.started = time.monotonic()
        self.finished: float | None = None
        self.first_point_s: float | None = None
        self.last_seen = time.monotonic()
        self._lock = threading.Lock()
        self._abandon_s: float | None = None

    # -- called by the work ------------------------------------------------------------------
    def add(self, point: dict) -> None:
        """Record a finished point; raise :class:`Cancelled` if the job was cancelled or
        abandoned (the engine then stops the study and frees its workers)."""
        with self._lock:
            if self.first_point_s is None:
                self.first_point_s = time.monotonic() - self.started
            self.points.append(point)
        self.check()

    def check(self) -> None:
        """Raise :class:`Cancelled` once the job is cancelled or abandoned."""
        idle = time.monotonic() - self.last_seen
        if self._abandon_s is not None and idle > self._abandon_s and not self.cancel.is_set():
            self.error = f"abandoned: no client asked about it for {idle:.0f} s"
            self.cancel.set()
        if self.cancel.is_set():
            raise Cancelled(self.id)

    # -- read by the API ---------------------------------------------------------------------
    @property
    def done(self) -> int:
        return len(self.points)

    def snapshot(self, since: int = 0) -> dict:
        """Status, progress, ETA and the points from index ``since`` on (JSON-ready)."""
        self.last_seen = time.monotonic()
        with self._lock:
            pts = self.points[since:]
            done = len(self.points)
        end = self.finished if self.finished is not None else time.monotonic()
        elapsed = end - self.started
        eta = None
        if self.status == "running" and done:
            eta = elapsed / done * max(0, self.total - done)
        return {
            "id": self.id, "kind": self.kind, "status": self.status, "done": done,
            "total": self.total, "elapsed_s": round(elapsed, 3),
            "eta_s": None if eta is None else round(eta, 3),
            "first_point_s": None if self.first_point_s is None else round(self.first_point_s, 4),
            "error": self.error, "since": since, "points": pts,
            "meta": dict(self.meta),  # (a copy: the work adds to it when it ends)
        }  # fmt: skip


class JobRegistry:
    """The jobs of one server, with caps.

    Parameters
    ----------
    max_running : int
        Jobs running at once; one more is refused with :class:`TooManyJobs`.
    max_kept : int
        Finished jobs kept for reading and download beyond ``grace_s`` (the oldest finished
        are dropped first).
    keep_s : float
        A finished job is dropped this long after it finished, whatever the count.
    grace_s : float
        A job that finished less than this long ago is never dropped for the caps (however
        many others start and finish: its client polls it within a second or two); the
        caps then hold again once it is older. Memory stays bounded by how many jobs can
        finish in ``grace_s`` (``max_running`` at once, each within the explorer's caps).
    max_points : int
        Points held by the finished jobs beyond ``grace_s`` together (a bound on their
        memory: a map's cells, a sweep's points); the oldest finished are dropped first.
    abandon_s : float
        A running job nobody asked about for this long is cancelled.
    """

    def __init__(self, max_running: int = 2, max_kept: int = 256, abandon_s: float = 60.0, *,
                 keep_s: float = 900.0, grace_s: float = 60.0, max_points: int = 200_000):
        self.max_running = max_running
        self.max_kept = max_kept
        self.keep_s = keep_s
        self.grace_s = grace_s
        self.max_points = max_points
        self.abandon_s = abandon_s
        self._jobs: OrderedDict[str, Job] = OrderedDict()
        self._threads: dict[str, threading.Thread] = {}
        self._lock = threading.Lock()
        self._n = itertools.count(1)

    def running(self) -> list[Job]:
        with self._lock:
            return [j for j in self._jobs.values() if j.status == "running"]

    def start(self, job: Job, work) -> Job:
        """Run ``work(job)`` in a new thread; its return value becomes ``job.result``."""
        with self._lock:
            n_run = sum(j.status == "running" for j in self._jobs.values())
            if n_run >= self.max_running:
                raise TooManyJobs(
                    f"{n_run} jobs are running, the explorer's cap ({self.max_running}); "
                    "cancel one (DELETE /api/jobs/{id}) or wait for it to finish."
                )
            job._abandon_s = self.abandon_s
            self._jobs[job.id] = job
            self._drop_old()
            t = threading.Thread(target=self._run, args=(job, work), daemon=True,
                                 name=f"geardyn-web-job-{next(self._n)}")  # fmt: skip
            self._threads[job.id] = t
        t.start()
        return job

    def _run(self, job: Job, work) -> None:
        status, error, result = "failed", None, None
        try:
            result = work(job)
            status = "done"
        except Cancelled:
            status = "cancelled"
        except GeardynError as e:
            error = " ".join(str(e).split())
        except Exception as e:  # noqa: BLE001 -- reported to the client, not raised in a thread
            error = f"internal error: {type(e).__name__}: {e}"
        finally:
            # (finish time and result first: a job that reads as ended has both)
            job.finished = time.monotonic()
            job.result = result
            if error is not None:
                job.error = error
            job.status = status
            with self._lock:
                self._threads.pop(job.id, None)
                self._drop_old()

    def _drop_old(self) -> None:
        """Drop finished jobs past ``keep_s``, then the oldest finished beyond the caps
        (``max_kept``, ``max_points``) that finished more than ``grace_s`` ago (the lock
        held)."""
        now = time.monotonic()
        ended = sorted((j for j in self._jobs.values() if j.finished is not None),
                       key=lambda j: j.finished or 0.0)  # fmt: skip (all finished)
        n, points = len(ended), sum(j.done for j in ended)
        for j in ended:  # (oldest first: once one stays, every younger one stays too)
            age = now - (j.finished or 0.0)
            over = n > self.max_kept or points > self.max_points
            if not (age > self.keep_s or (over and age >= self.grace_s)):
                break
            self._jobs.pop(j.id, None)
            n, points = n - 1, points - j.done

    def get(self, job_id: str) -> Job | None:
        with self._lock:
            self._drop_old()
            return self._jobs.get(job_id)

    def cancel(self, job_id: str) -> Job | None:
        job = self.get(job_id)
        if job is not None and job.status == "running":
            job.cancel.set()
        return job

    def wait(self, job_id: str, timeout: float | None = None) -> bool:
        """Wait until the job's thread has ended; True if it has."""
        with self._lock:
            t = self._threads.get(job_id)
        if t is not None:
            t.join(timeout)
            return not t.is_alive()
        return True

    def shutdown(self, timeout: float = 10.0) -> None:
        """Cancel every running job and wait for their threads."""
        for j in self.running():
            j.cancel.set()
        with self._lock:
            threads = list(self._threads.values())
        for t in threads:
            t.join(timeout)
