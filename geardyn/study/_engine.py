"""Run a list of tasks: load finished ones from the store, compute the rest, save each result
as it arrives, and show progress. Shared by sweeps, bifurcation diagrams and maps."""

from __future__ import annotations

import os
import time
from contextlib import contextmanager, nullcontext

from .._validate import ParameterError
from .executors import (
    EXECUTORS,
    SerialExecutor,
    ThreadExecutor,
    estimate_seconds,
    is_executor,
    make_executor,
)
from .storage import Store, tasks_fingerprint

__all__ = ["execute", "progress_bar"]


@contextmanager
def progress_bar(total: int, label: str, enabled: bool):
    """A rich progress bar on stderr (bar, count, elapsed, ETA); yields ``advance(n)``."""
    if not enabled:
        yield lambda n=1: None
        return
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,  # fmt: skip
        TimeRemainingColumn,
    )

    cols = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
            TextColumn("points"), TimeElapsedColumn(), TextColumn("ETA"),
            TimeRemainingColumn())  # fmt: skip
    with Progress(*cols, console=Console(stderr=True), transient=False) as bar:
        tid = bar.add_task(label, total=total)
        yield lambda n=1: bar.advance(tid, n)


def check_executor(executor):
    """``executor`` as given: None, one of :data:`EXECUTORS`, or an executor instance."""
    if executor is None or is_executor(executor):
        return executor
    if isinstance(executor, str) and executor in EXECUTORS:
        return executor
    raise ParameterError(
        f"`executor` must be one of {', '.join(repr(k) for k in EXECUTORS)}, or a "
        "SerialExecutor, ThreadExecutor, ProcessExecutor or DaskExecutor "
        f"(got {executor!r})."
    )


def _executor(executor, workers, scheduler, todo):
    executor = check_executor(executor)
    if executor is not None and not isinstance(executor, str):
        return executor, False
    kind = executor or "threads"
    work = estimate_seconds(todo) if workers is None else None
    return make_executor(workers, scheduler, len(todo), kind, work), True


def execute(tasks, *, store=None, workers=None, scheduler=None, executor=None,
            progress: bool = True, label: str = "study", manifest: dict | None = None,
            on_result=None, on_point=None):  # fmt: skip
    """Results of every task by key, and run statistics.

    ``on_result(result, loaded)``, if given, is called in this thread with each result as
    it becomes available: first every task loaded from the store (``loaded=True``), then
    each computed one as it finishes (after it is saved), so a caller can use results
    while the rest still run (the paper builds its figures meanwhile).

    ``on_point(key, i, row, reason)``, if given, is called with each point of each task
    (``row``: its per-point arrays, ``{name: value}``): for the in-process executors in the
    worker that ran it, as soon as the point finishes (points of a warm branch one by one);
    for the others, and for tasks loaded from the store, in this thread for every point of
    a task when the task's result arrives. An exception it raises (e.g. ``Cancelled``)
    stops the study: queued tasks are dropped and running ones stop at their next point.

    Returns
    -------
    results : dict of str to TaskResult
    stats : dict
        ``tasks``, ``tasks_loaded``, ``tasks_computed``, ``points_computed``, ``workers``,
        ``elapsed_s``.
    """
    t_start = time.perf_counter()
    st, fps = _open_store(store, tasks, manifest)
    with st.locked() if st is not None else nullcontext():
        results, todo = {}, []
        for t, fp in zip(tasks, fps):
            r = st.load(t.key, fp) if st is not None else None
            if r is None:
                todo.append(t)
            else:
                results[t.key] = r
        for r in results.values():
            if on_point is not None:
                _rows(r, on_point)
            if on_result is not None:
                on_result(r, True)
        return _compute(tasks, todo, results, st, manifest, t_start, workers=workers,
                        scheduler=scheduler, executor=executor, progress=progress,
                        label=label, on_result=on_result, on_point=on_point)  # fmt: skip


def _rows(r, on_point):
    """``on_point`` for every point of a finished task result."""
    for i in range(r.n_points):
        on_point(r.key, i, {k: v[i] for k, v in r.arrays.items()}, r.reason[i])


def _open_store(store, tasks, manifest):
    """The store (checked and marked before its first byte is written) and the tasks'
    fingerprints. A path is opened for this study (:func:`tasks_fingerprint`): a store of
    another study is refused; a :class:`Store` instance is used as its opener made it."""
    fps = [t.fingerprint() for t in tasks]
    if store is None or isinstance(store, Store):
        return store, fps
    if not isinstance(store, (str, os.PathLike)):
        raise ParameterError(
            f"`store` must be a directory path (str or os.PathLike) or None "
            f"(got {type(store).__name__} {store!r:.60})."
        )
    kind = (manifest or {}).get("kind", "study")
    return Store(store, tasks_fingerprint(kind, tasks, fps), field="store"), fps


def _compute(tasks, todo, results, st, manifest, t_start, *, workers, scheduler, executor,
             progress, label, on_result, on_point=None):  # fmt: skip
    total = sum(len(t.points) for t in tasks)
    ex, own = _executor(executor, workers, scheduler, todo)
    if st is not None and manifest is not None:  # every check passed: now write
        st.write_manifest({**manifest, "tasks": [t.key for t in tasks]})
    computed = 0
    try:
        with progress_bar(total, label, progress) as advance:
            advance(total - sum(len(t.points) for t in todo))
            # in-process executors report every point; the others every finished task
            serial = isinstance(ex, (SerialExecutor, ThreadExecutor))
            rows = {"on_row": on_point} if serial and on_point is not None else {}
            for r in ex.run(todo, on_point=advance if serial else None, **rows):
                if st is not None:
                    st.save(r)
                results[r.key] = r
                computed += 1
                if not serial:
                    advance(r.n_points)
                    if on_point is not None:
                        _rows(r, on_point)
                if on_result is not None:
                    on_result(r, False)
    finally:
        if own:
            ex.close()
    stats = {
        "tasks": len(tasks), "tasks_loaded": len(tasks) - len(todo), "tasks_computed": computed,
        "points_computed": sum(len(t.points) for t in todo), "workers": ex.workers,
        "elapsed_s": time.perf_counter() - t_start,
    }  # fmt: skip
    return results, stats
