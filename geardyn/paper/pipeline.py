"""``reproduce()``: every table and figure of the paper, its data, its checks and a report.

Two kinds of work:

1. **jobs**: the unique studies of the selected entries (sweeps shared between figure pairs
   such as Figs 6/7 are computed once), run by the study engine
   (:func:`geardyn.study.engine.execute`) on its thread pool: a sweep as its warm
   branches, a single steady state or a describing function as a self-running job
   (:func:`geardyn.paper.studies.job_plan`). Each finished task is saved at once under
   ``<out>/store`` (the study :class:`~geardyn.study.Store`, fingerprints of
   :func:`~geardyn.study.engine.system_identity` and the settings), so a killed reproduction
   (SIGKILL included) resumes with the missing jobs only, and ``--quick`` and full results
   live side by side.
2. **entries**: per table or figure, the figures (PNG and SVG), the data (NetCDF, engine
   NetCDF-4) and the checks, from the job results. They are built in this thread as soon as
   their jobs are done, while the engine's threads run the remaining jobs (the kernels
   release the GIL; matplotlib is used from this thread only, so no figure state is shared
   between threads).

Then ``report.html`` and ``checks.json`` are written.
"""

from __future__ import annotations

import hashlib
import json
import multiprocessing as mp
import os
import time
import traceback
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

from matplotlib.ticker import NullLocator

from .._io import write_netcdf
from .._validate import ParameterError, check_int
from ..plot._style import clear_legends
from ..study.engine import execute, progress_bar
from ..study.executors import default_workers, worker_init
from ..study.jobs import JobFailed, failed
from ..study.safety import (
    StoreMismatchError,
    check_inside,
    check_location,
    claim_results_dir,
    read_marker,
    replace_file,
)
from ..study.storage import Store
from ._base import INCONCLUSIVE, CheckResult, RunConfig
from .captions import caption_title, wrap
from .registry import EntryData, entries, entry
from .studies import job_plan

__all__ = ["reproduce", "Reproduction", "select"]


@dataclass
class Reproduction:
    """Result of :func:`reproduce`: per entry the checks and files, and the timings."""

    out: Path
    cfg: RunConfig
    results: dict  # entry key -> dict(checks=[(Check key, statement, CheckResult)], files=...)
    timings: dict = field(default_factory=dict)

    def checks(self):
        """Flat list of ``(entry, check key, statement, CheckResult)``."""
        return [(k, ck, st, r) for k, v in self.results.items() for ck, st, r in v["checks"]]

    def counts(self) -> dict:
        c: dict = {}
        for *_, r in self.checks():
            c[r.verdict] = c.get(r.verdict, 0) + 1
        return c

    @property
    def n_errors(self) -> int:
        """Errors of the entries (a job that failed counts in each entry that needs it)."""
        return sum(len(v["errors"]) for v in self.results.values())

    @property
    def ok(self) -> bool:
        """No job failed and no entry had errors (``geardyn paper`` exits 0)."""
        return not self.timings.get("jobs_failed") and not self.n_errors


def select(only=None) -> list:
    """Entries named in ``only`` (keys like ``"fig17"``; a bare number means that figure)."""
    if not only:
        return entries()
    keys = [k.strip().lower() for k in (only.split(",") if isinstance(only, str) else only)]
    out = []
    for k in keys:
        if not k:
            continue
        if k.isdigit():
            k = f"fig{k}"
        out.append(entry(k))
    if not out:
        raise ParameterError(f"`only` names no paper item (got {only!r}).")
    return out


def _safe(name) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in str(name))


def _owners(sel, cfg) -> dict:
    """Job key -> data file (``data/<entry>-<label>.nc``) of the first selected entry that
    writes it: a sweep shared by several figures (e.g. Figs 19-22 (a)) is written once
    and listed by each (NetCDF encoding is ~0.3 s per sweep)."""
    own: dict = {}
    for e in sel:
        if e.datasets is None:
            for label, s in (e.specs(cfg) if e.specs else {}).items():
                if not isinstance(s, (list, tuple)) and s.kind in ("sweep", "single"):
                    own.setdefault(s.key, f"data/{e.key}-{_safe(label)}.nc")
    return own


def _build(key, cfg, data, out: Path, formats, owners=None):
    """Figures, data and checks of one entry (in this thread: matplotlib is not shared)."""
    t, cpu = time.perf_counter(), time.thread_time()
    e = entry(key)
    D = EntryData(e, cfg, data)
    owners = owners or {}
    # panels whose data file another entry writes
    shared = {lab: owners[s.key] for lab, s in D.specs.items()
              if not isinstance(s, (list, tuple)) and s.key in owners
              and owners[s.key] != f"data/{key}-{_safe(lab)}.nc"}  # fmt: skip
    missing = [lab for lab, s in D.specs.items() if data.get(s.key) is None]
    res: dict[str, Any] = {"checks": [], "figures": [], "datasets": [], "errors": [],
                           "table": None, "notes": ""}  # fmt: skip
    if missing:
        res["errors"].append(f"jobs failed for panels {', '.join(missing)}")
    for name, fn in (("table", e.table), ("notes", e.notes)):
        if fn is not None and not missing:
            try:
                res[name] = fn(D)
            except Exception:  # noqa: BLE001
                res["errors"].append(traceback.format_exc())
    if e.figures is not None and not missing:
        try:
            for name, fig in e.figures(D).items():
                _finish_figure(fig, name)
                for fmt in formats:
                    path = out / "figures" / f"{name}.{fmt}"
                    _save(out, path, partial(fig.savefig, dpi=100 if cfg.quick else 130))
                    res["figures"].append(str(path.relative_to(out)))
        except Exception:  # noqa: BLE001
            res["errors"].append(traceback.format_exc())
    if not missing:
        try:
            if e.datasets is not None:
                sets, shared = e.datasets(D), {}
            else:
                sets = D.default_datasets(skip=shared)
            res["datasets"].extend(shared.values())
            for name, ds in sets.items():
                path = out / "data" / f"{key}-{_safe(name)}.nc"
                ds.attrs.update(paper_item=key, panel=str(name), quick=int(cfg.quick))
                _save(out, path, partial(write_netcdf, ds))
                res["datasets"].append(str(path.relative_to(out)))
        except Exception:  # noqa: BLE001
            res["errors"].append(traceback.format_exc())
    for c in e.checks:
        try:
            r = c.func(D) if not missing else CheckResult(INCONCLUSIVE, "not computed",
                                                          res["errors"][0])  # fmt: skip
        except Exception as ex:  # noqa: BLE001
            r = CheckResult(INCONCLUSIVE, f"check failed: {type(ex).__name__}: {ex}",
                            traceback.format_exc(limit=3))  # fmt: skip
        res["checks"].append((c.key, c.statement, r))
    res["seconds"] = time.perf_counter() - t
    res["cpu_seconds"] = time.thread_time() - cpu
    return key, res


def _save(out: Path, path: Path, write) -> None:
    """``write(tmp)``, renamed onto ``path`` (whole or not at all), unless ``path`` leads
    out of ``out`` through a link (refused: the link and its target are left alone)."""
    replace_file(check_inside(out, path, "--out"), write)


#: what a reproduction writes into its folder (checked for links that lead out)
_PATHS = ("store", "store/tasks", "figures", "data", "checks.json", "report.html")


def _check_paths(out: Path) -> None:
    """Refuse, before anything is written, a symbolic link that leads out of ``out`` where
    the reproduction writes: its folders and files, and every entry of ``figures`` and
    ``data``."""
    for rel in _PATHS:
        check_inside(out, out / rel, "--out")
    for sub in ("figures", "data"):
        d = out / sub
        if d.is_dir() and not d.is_symlink():
            for f in d.iterdir():
                check_inside(out, f, "--out")


def _finish_figure(fig, name: str) -> None:
    """The caption title, the final layout (fixed margins for a grid of axes, else the
    figure's own or deferred engine: :func:`geardyn.paper.figures.deferred_figure`) and the
    legends measured again at that layout."""
    _caption(fig, name)
    if not _fixed_layout(fig) and getattr(fig, "_geardyn_layout", None):
        fig.set_layout_engine(fig._geardyn_layout)
    clear_legends(fig)


def _caption(fig, name: str) -> None:
    """Title a figure with the paper's caption words, then what the figure itself says."""
    sup = fig._suptitle
    title = caption_title(name, sup.get_text() if sup is not None else None)
    if title is not None:
        size = sup.get_fontsize() if sup is not None else 10
        fig.suptitle(wrap(title, fig.get_size_inches()[0], size), fontsize=size)


#: margins of :func:`_fixed_layout` in inches: left, right, bottom, top, between columns
#: (tick labels and y label of the next axes), between rows (x label and title)
_MARGINS = (0.8, 0.2, 0.55, 0.4, 0.95, 1.0)


def _fixed_layout(fig) -> bool:
    """Replace a figure's constrained layout by fixed margins in inches.

    The paper's figures are single grids of axes (``Figure.subplots``) with a title, labels
    and a suptitle per figure; constrained layout measures every text object in an extra
    pass at each save (~1 s per multi-panel figure and format, a third of the plotting
    time of the reproduction). Fixed margins sized for one line of tick labels, axis label
    and title give the same look at no cost. Single-axes figures (cheap) and figures that
    are not one grid keep their layout engine. Returns whether the fixed layout was set.
    """
    axes = fig.get_axes()
    gs = {ax.get_subplotspec().get_gridspec() if ax.get_subplotspec() else None for ax in axes}
    if len(axes) < 2 or len(gs) != 1 or None in gs:
        return False
    (g,) = gs
    assert g is not None  # (None in gs returned above)
    rows, cols = g.get_geometry()
    w, h = fig.get_size_inches()
    left, right, bottom, top, ws, hs = _MARGINS
    if fig._suptitle is not None:
        top += 0.1 + 0.2 * (fig._suptitle.get_text().count("\n") + 1)
    aw = (w - left - right - (cols - 1) * ws) / cols  # axes size in inches
    ah = (h - bottom - top - (rows - 1) * hs) / rows
    if aw <= 0.5 or ah <= 0.5:
        return False
    # None, not "none": a placeholder engine still costs a layout draw at every save
    fig.set_layout_engine(None)
    for ax in axes:
        if ax.get_yscale() == "log":
            # minor ticks of a log axis are a dozen tick objects per decade, drawn at
            # every save (a fifth of the plotting time of Figs 11-18); the major
            # decades stay
            ax.yaxis.set_minor_locator(NullLocator())
        # a title placed explicitly skips the per-draw search for overlapping tick labels
        # (no axes here has ticks on top)
        t = ax.title
        if t.get_text():
            ax.set_title(t.get_text(), y=1.0, fontsize=t.get_fontsize())
    fig.subplots_adjust(left=left / w, right=1 - right / w, bottom=bottom / h, top=1 - top / h,
                        wspace=ws / aw, hspace=hs / ah)  # fmt: skip
    return True


#: figure formats ``geardyn paper`` writes (matplotlib's writers; PNG the default)
FIGURE_FORMATS = ("png", "svg", "pdf")


def check_formats(formats) -> tuple[str, ...]:
    """``formats`` (a sequence, or a comma-separated string as ``--formats`` takes it) as a
    tuple of distinct lower-case names of ``FIGURE_FORMATS``; else ParameterError."""
    from .._validate import ParameterError

    items = formats.split(",") if isinstance(formats, str) else formats
    try:
        names = [str(f).strip().lower().lstrip(".") for f in items]
    except TypeError:
        names = None
    if not names or any(n not in FIGURE_FORMATS for n in names):
        raise ParameterError(f"`formats` must be one or more of {', '.join(FIGURE_FORMATS)} "
                             f"(got {formats!r:.60}).")  # fmt: skip
    return tuple(dict.fromkeys(names))


def reproduce(out="paper-out", *, only=None, quick: bool = False, workers: int | None = None,
              progress: bool = True, formats=("png",), report: bool = True,
              cfg: RunConfig | None = None, overwrite: bool = False) -> Reproduction:  # fmt: skip
    """Rebuild the selected tables and figures of Kahraman & Singh (1991) and check them.

    Parameters
    ----------
    out : str or Path
        Output folder (created): ``figures/``, ``data/`` (NetCDF), ``store/`` (the finished
        jobs, for resuming), ``report.html``, ``checks.json``.
    only : str or sequence of str, optional
        Entry keys (``"table1"``, ``"fig17"``, ``"17"``, ...); default all.
    quick : bool
        Coarse settings (:meth:`RunConfig.fast`).
    workers : int, optional
        Threads of the jobs (default: the cores this process may use); 1 runs every job
        in this thread.
    progress : bool
        Progress bars on stderr (the jobs, then the figures left to draw).
    formats : tuple of str
        Figure formats, of ``FIGURE_FORMATS`` (png, svg, pdf); PNG only by default (SVG
        doubles the plotting time and most of the output's size: ``formats=("png", "svg")``,
        ``geardyn paper --formats png,svg``).
    cfg : RunConfig, optional
        Explicit settings (overrides ``quick``).
    overwrite : bool
        Write into a non-empty folder that geardyn did not make, or that holds the
        results of another geardyn study (its other files are kept).

    Returns
    -------
    Reproduction

    Raises
    ------
    ForeignDirectoryError, StoreMismatchError
        ``out`` is not empty and is not a ``geardyn paper`` folder (without ``overwrite``).
    DirectoryBusyError
        Another run is writing into ``out`` (its holder is named).
    OutputLocationError
        ``out`` cannot be created or written.

    Notes
    -----
    A rerun into the same folder loads every job finished before (same systems, physical
    scales, laws, frequencies and settings: the study fingerprint) from ``out/store`` and
    computes only the others; the job results, hence the checks, are the same either way.
    A stored job that had raised, or whose fingerprint no longer matches, is computed again.
    """
    t0, cpu0 = time.perf_counter(), time.process_time()
    cfg = cfg or (RunConfig.fast() if quick else RunConfig.full())
    formats = check_formats(formats)
    sel = select(only)
    # all cores by default, as `geardyn paper --help` says: the engine's estimate for
    # small studies (worth_threads) picked one thread for the full run, 80 s against 62 s
    # on two threads (measured on 2 cores)
    workers = default_workers() if workers is None else check_int("workers", workers, minimum=1)
    out = Path(out)
    with _claim(out, overwrite):
        if workers > 1:  # a cold cache: the back ends compile side by side, once
            from .._warmup import warm_up

            warm_up(processes=min(2, workers), verbose=progress)
        return _reproduce(out, sel, cfg, workers, progress, formats, report, t0, cpu0)


#: the fingerprint in the marker of a ``geardyn paper`` folder: one for every selection and
#: setting (the store keeps the jobs of each apart, the figures are rebuilt), so any
#: reproduction may write into any reproduction's folder, and nothing else may
PAPER_FINGERPRINT = hashlib.sha256(b"geardyn paper: Kahraman & Singh (1991)").hexdigest()
#: what a folder written by ``geardyn paper`` before folders were marked holds
_LEGACY = {"figures", "data", "report.html", "checks.json", "store"}


def _claim(out: Path, overwrite: bool):
    """Check, create, lock and mark the output folder (before anything is written)."""
    check_location(out, "--out")  # first: a name too long would fail is_dir below
    if out.is_dir():
        _check_paths(out)
    legacy = out.is_dir() and read_marker(out) is None and \
        {p.name for p in out.iterdir()} <= _LEGACY  # fmt: skip
    rd = claim_results_dir(out, PAPER_FINGERPRINT, overwrite=overwrite or legacy,
                           command="geardyn paper", study="geardyn paper", kind="paper")
    rd.remove_temps(out / "figures", out / "data")  # of a killed reproduction, under the lock
    return rd


def _children_cpu() -> float:
    """User + system CPU seconds of this process's finished child processes."""
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _reproduce(out, sel, cfg, workers, progress, formats, report, t0, cpu0) -> Reproduction:
    children0 = _children_cpu()
    _check_paths(out)  # again under the lock
    (out / "figures").mkdir(parents=True, exist_ok=True)
    (out / "data").mkdir(parents=True, exist_ok=True)
    builder = _Builder(workers, cfg, out, formats, _owners(sel, cfg))
    try:
        run = _Run(sel, cfg, builder, t0)
        store = Store(out / "store", root=out, field="--out/store")
        _drop_stale(store, run.tasks)
        _, stats = execute(run.tasks, store=store, workers=workers, progress=progress,
                           label=f"paper jobs ({len(run.plans)})", manifest={"kind": "paper"},
                           on_result=run.on_result)  # fmt: skip
        t_jobs = time.perf_counter() - t0
        run.build_ready()
        builder.finish(progress)
    finally:
        builder.close()
    # the build processes' CPU (reaped by the pool's shutdown), apart from the jobs'
    workers_cpu = _children_cpu() - children0
    run.built = builder.built
    results = {e.key: run.built[e.key] for e in sel}
    for k, err in run.errors.items():
        for e in sel:
            if any(s.key == k for s in e.jobs(cfg)):
                results[e.key]["errors"].append(err)
    rep = Reproduction(out, cfg, results, {
        "total_s": time.perf_counter() - t0, "workers": stats["workers"],
        "jobs": len(run.plans), "jobs_loaded": len(run.plans) - run.computed,
        "jobs_computed": run.computed, "jobs_failed": len(run.errors),
        "tasks_loaded": stats["tasks_loaded"], "tasks_computed": stats["tasks_computed"],
        "jobs_s": t_jobs, "cpu_s": time.process_time() - cpu0,
        "build_cpu_s": sum(r["cpu_seconds"] for r in run.built.values()),
        "build_processes_cpu_s": workers_cpu,
        "job_done_s": dict(sorted(run.done_at.items(), key=lambda kv: -kv[1])),
        "build_s": {k: round(v["seconds"], 3) for k, v in run.built.items()},
        "build_cpu_by_item_s": {k: round(v["cpu_seconds"], 3) for k, v in run.built.items()},
    })  # fmt: skip
    t_report = time.perf_counter()
    _write_json(rep, out / "checks.json")
    if report:
        from .report import write_report

        _save(out, out / "report.html", lambda tmp: write_report(rep, tmp))
    rep.timings["report_s"] = time.perf_counter() - t_report
    rep.timings["total_s"] = time.perf_counter() - t0
    return rep


class _Run:
    """Bookkeeping of one reproduction: the engine tasks of every job, the job results as
    their tasks arrive (:meth:`on_result`), and the entries built as their jobs complete."""

    def __init__(self, sel, cfg, builder, t0):
        self.sel, self.cfg, self.builder, self.t0 = sel, cfg, builder, t0
        specs = {}
        for e in sel:
            for s in e.jobs(cfg):
                specs.setdefault(s.key, s)
        self.plans = {k: job_plan(s, cfg) for k, s in specs.items()}
        self.owner = {t.key: k for k, p in self.plans.items() for t in p.tasks}
        # longest first (list scheduling): the two branches of the costliest sweeps start
        # at once, the short jobs fill in at the end
        self.tasks = sorted((t for p in self.plans.values() for t in p.tasks),
                            key=lambda t: -self.plans[self.owner[t.key]].spec.cost
                            / len(self.plans[self.owner[t.key]].tasks))  # fmt: skip
        self.needs = {e.key: {s.key for s in e.jobs(cfg)} for e in sel}
        self.got: dict = {k: {} for k in self.plans}
        self.data, self.errors, self.done_at = {}, {}, {}
        self.started: set = set()
        self.computed = 0
        self.built: dict[str, dict] = {}  # by entry, once the run is over

    def on_result(self, r, loaded: bool):
        """One task result (from the engine, in this thread): complete its job, and build
        the entries whose jobs are all done (not while only loading: in this thread, the
        builds then wait for the first computed result, so the engine's threads are busy
        meanwhile)."""
        k = self.owner[r.key]
        self.got[k][r.key] = r
        plan = self.plans[k]
        if len(self.got[k]) == len(plan.tasks):
            self._finish(k, plan, loaded)
        if not loaded or self.builder.pool is not None:
            self.build_ready()

    def _finish(self, k, plan, loaded):
        try:
            self.data[k] = plan.load(self.got.pop(k))
        except JobFailed as e:
            self.data[k], self.errors[k] = None, f"job {k} failed:\n{e}"
        except Exception:  # noqa: BLE001 -- one failed job must not abort the reproduction
            self.data[k], self.errors[k] = None, f"job {k} failed:\n{traceback.format_exc()}"
        self.computed += not loaded
        self.done_at[k] = round(time.perf_counter() - self.t0, 3)

    def build_ready(self):
        for e in self.sel:
            if e.key not in self.started and self.needs[e.key] <= self.data.keys():
                self.started.add(e.key)
                self.builder.submit(e.key, _subset(e, self.cfg, self.data))


class _Builder:
    """Builds entries (:func:`_build`): on a pool of ``n`` processes forked now, or with
    ``n = 1`` (or no ``fork``) in this thread.

    Why processes: drawing and saving figures is pure Python holding the GIL (three
    quarters of the CPU time of a ``--quick`` run), so threads would draw one figure at a
    time. Why forked here: the workers are started before the engine starts its threads (a
    fork copies the calling thread only, so a fork beside running threads can leave a lock
    held for ever in the child), they need no ``__main__`` guard, and they start with
    geardyn and matplotlib imported. They ignore Ctrl-C and end when this process dies,
    however it dies (:func:`geardyn.study.executors.worker_init`).
    """

    def __init__(self, n: int, cfg, out, formats, owners):
        self.args = (cfg, out, formats, owners)
        self.built: dict[str, dict] = {}
        self.futures: dict = {}
        self.data: dict = {}
        self.pool = None
        if n > 1 and "fork" in mp.get_all_start_methods():
            from concurrent.futures import ProcessPoolExecutor

            self.pool = ProcessPoolExecutor(n, mp_context=mp.get_context("fork"),
                                            initializer=_build_worker_init,
                                            initargs=(os.getpid(),))  # fmt: skip
            # with fork, the first submit starts every worker (before any thread exists)
            self.pool.submit(int).result()

    def submit(self, key, data):
        if self.pool is None:
            self.built[key] = _build(key, *self._call(data))[1]
        else:
            self.data[key] = data
            self.futures[key] = self.pool.submit(_build, key, *self._call(data))

    def _call(self, data):
        cfg, out, formats, owners = self.args
        return cfg, data, out, formats, owners

    def finish(self, progress: bool):
        """Wait for the builds in flight (a progress bar for them)."""
        from concurrent.futures import as_completed

        left = [f for f in self.futures.values() if not f.done()]
        with progress_bar(len(left), "figures and checks", progress and bool(left)) as advance:
            for _ in as_completed(left):
                advance()
        for k, f in self.futures.items():
            try:
                self.built[k] = f.result()[1]
            except Exception:  # noqa: BLE001 -- a lost worker: build it here instead
                self.built[k] = _build(k, *self._call(self.data[k]))[1]

    def close(self):
        if self.pool is not None:
            pool, self.pool = self.pool, None
            for f in self.futures.values():
                f.cancel()
            if any(not f.done() for f in self.futures.values()):  # stopped (Ctrl-C, error)
                for proc in list(getattr(pool, "_processes", {}).values()):
                    proc.terminate()
            pool.shutdown(wait=True, cancel_futures=True)


def _build_worker_init(parent: int):
    """A build worker: Ctrl-C ignored, ends with the parent, matplotlib warmed up (fonts,
    mathtext parser: ~1 s, in parallel with the first jobs rather than in the first
    build)."""
    worker_init(parent)
    # below the jobs: a figure waits for its jobs, so the jobs are the critical path and
    # take the cores first; the builds fill the time the jobs leave
    os.nice(10)
    import io

    from matplotlib.figure import Figure

    fig = Figure(figsize=(2, 2), layout="constrained")
    ax = fig.subplots()
    ax.plot([0, 1], [0, 1])
    ax.set(xlabel=r"$\Omega_h$", title="warm-up")
    fig.savefig(io.BytesIO(), format="png", dpi=50)


def _drop_stale(store: Store, tasks) -> None:
    """Remove the stored results that must be computed again: a job that raised (an error,
    not a result: a later run may not raise) and a task whose fingerprint changed (the
    store is this reproduction's own, so an outdated result is replaced, not refused)."""
    for t in tasks:
        try:
            r = store.load(t.key, t.fingerprint())
        except StoreMismatchError:
            r = None
            store._file(t.key).unlink(missing_ok=True)
        if r is not None and failed(r):
            store._file(t.key).unlink(missing_ok=True)


def _subset(e, cfg, data) -> dict:
    return {s.key: data.get(s.key) for s in e.jobs(cfg)}


def _write_json(rep: Reproduction, path: Path):
    doc = {"settings": rep.cfg.to_dict(), "timings": rep.timings, "items": {
        k: {"checks": [{"key": ck, "statement": st, **r.__dict__} for ck, st, r in v["checks"]],
            "figures": v["figures"], "datasets": v["datasets"], "errors": v["errors"]}
        for k, v in rep.results.items()}}  # fmt: skip
    text = json.dumps(doc, indent=1, default=str)
    _save(rep.out, path, lambda tmp: Path(tmp).write_text(text))
