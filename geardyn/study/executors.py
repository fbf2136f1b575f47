"""Where the tasks of a study run: in this process, a local process pool, or Dask.

Every executor has one method, ``run(tasks)``, yielding each :class:`TaskResult` as soon as
its task finishes (in completion order; the study puts them back in order by key). The unit
of work is always one :class:`~geardyn.study._task.Task` run by
:func:`~geardyn.study._task.run_task`, whatever the executor and the number of workers, so
the numbers never depend on them.

* :class:`SerialExecutor`: in this process (``workers=1``), with per-point progress.
* :class:`LocalExecutor`: ``concurrent.futures.ProcessPoolExecutor`` with the *spawn* start
  method (safe with threads and on every OS; the caller's ``__main__`` must be importable,
  i.e. scripts need the usual ``if __name__ == "__main__":`` guard). A worker process
  compiles each Numba kernel at most once: kernels are ``cache=True``, so it loads them from
  the on-disk cache at its first task and keeps them for all the following ones. Workers
  ignore SIGINT; Ctrl-C in the parent cancels queued tasks, ends the workers and re-raises
  ``KeyboardInterrupt``, so the finished tasks already saved are kept.
* :class:`DaskExecutor`: ``distributed.Client(address)`` (or a given ``Client``); the same
  tasks are submitted with ``pure=False`` and gathered as they complete.
"""

from __future__ import annotations

import os

from .._validate import ParameterError, check_int
from ._task import run_task

__all__ = ["SerialExecutor", "LocalExecutor", "DaskExecutor", "make_executor", "default_workers"]


def default_workers() -> int:
    """All local cores (the CPUs this process may use)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


class SerialExecutor:
    """Run tasks one after the other in this process."""

    workers = 1

    def run(self, tasks, on_point=None):
        for task in tasks:
            yield run_task(task, on_point)

    def close(self):
        pass

    def __repr__(self):
        return "SerialExecutor()"


def _ignore_sigint():
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


class LocalExecutor:
    """A spawn-safe process pool of ``workers`` processes, kept open until :meth:`close`.

    Keep one open across several studies to pay the worker start-up (interpreter, imports,
    loading the cached kernels, about a second each) once.
    """

    def __init__(self, workers: int | None = None):
        self.workers = default_workers() if workers is None else check_int("workers", workers, 1)
        self._pool = None

    def _get_pool(self):
        if self._pool is None:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor

            self._pool = ProcessPoolExecutor(
                max_workers=self.workers, mp_context=mp.get_context("spawn"),
                initializer=_ignore_sigint,
            )  # fmt: skip
        return self._pool

    def run(self, tasks, on_point=None):
        from concurrent.futures import as_completed

        pool = self._get_pool()
        futures = [pool.submit(run_task, t) for t in tasks]
        try:
            for f in as_completed(futures):
                yield f.result()
        except BaseException:  # Ctrl-C, or the consumer stopped early / failed
            for f in futures:
                f.cancel()
            self._terminate()
            raise

    def _terminate(self):
        pool, self._pool = self._pool, None
        if pool is None:
            return
        # The running tasks cannot be cancelled; end the worker processes this pool started
        # (by their own handles) instead of waiting for their branches to finish.
        for proc in list(getattr(pool, "_processes", {}).values()):
            proc.terminate()
        pool.shutdown(wait=True, cancel_futures=True)

    def close(self):
        pool, self._pool = self._pool, None
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __repr__(self):
        return f"LocalExecutor(workers={self.workers})"


class DaskExecutor:
    """Run tasks on a Dask distributed cluster.

    Parameters
    ----------
    scheduler : str or distributed.Client
        Scheduler address (``"tcp://host:8786"``) or an existing client (not closed here).
    """

    def __init__(self, scheduler):
        try:
            import distributed
        except ImportError:  # pragma: no cover - optional extra
            raise ParameterError(
                "`scheduler` needs Dask distributed: pip install 'geardyn[dask]'."
            ) from None
        if isinstance(scheduler, distributed.Client):
            self.client, self._own = scheduler, False
        elif isinstance(scheduler, str) and scheduler:
            self.client, self._own = distributed.Client(scheduler), True
        else:
            raise ParameterError(
                f"`scheduler` must be an address like 'tcp://host:8786' or a "
                f"distributed.Client (got {scheduler!r})."
            )
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))

    def run(self, tasks, on_point=None):
        from distributed import as_completed

        futures = [self.client.submit(run_task, t, pure=False) for t in tasks]
        try:
            for f in as_completed(futures):
                yield f.result()
        except BaseException:
            self.client.cancel(futures)
            raise

    def close(self):
        if self._own:
            self.client.close()

    def __repr__(self):
        return f"DaskExecutor({self.client.scheduler.address!r})"


def make_executor(workers=None, scheduler=None, n_tasks: int | None = None):
    """The executor for ``workers`` / ``scheduler`` (see module docs).

    ``scheduler`` wins over ``workers``; ``workers=None`` means all local cores; a process
    pool is never larger than the number of tasks, and one worker (or one task) runs here.
    """
    if scheduler is not None:
        return DaskExecutor(scheduler)
    n = default_workers() if workers is None else check_int("workers", workers, 1)
    if n_tasks is not None:
        n = min(n, max(1, n_tasks))
    return SerialExecutor() if n == 1 else LocalExecutor(n)
