"""``reproduce()``: every table and figure of the paper, its data, its checks and a report.

Two kinds of work, spread over one local process pool (both cores by default):

1. **jobs**: the unique studies of the selected entries (sweeps shared between figure pairs
   such as Figs 6/7 are computed once);
2. **entries**: per table or figure, the figures (PNG and SVG), the data (NetCDF, engine
   NetCDF-4) and the checks, from the job results.

On a pool both kinds share the workers: an entry is built as soon as its jobs are done,
longest ready item first (:func:`_schedule`).

Then ``report.html`` and ``checks.json`` are written.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass, field
from pathlib import Path

from matplotlib.ticker import NullLocator

from .._io import write_netcdf
from .._validate import ParameterError, check_int
from ._base import INCONCLUSIVE, CheckResult, RunConfig
from .registry import EntryData, entries, entry
from .studies import run_study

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


def _pool(workers):
    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() else None
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx)


def _job(spec, cfg):
    t = time.perf_counter()
    try:
        return spec.key, run_study(spec, cfg), None, time.perf_counter() - t
    except Exception:  # noqa: BLE001 -- one failed job must not abort the reproduction
        return spec.key, None, traceback.format_exc(), time.perf_counter() - t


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
    """Figures, data and checks of one entry (module level, for the pool)."""
    t = time.perf_counter()
    e = entry(key)
    D = EntryData(e, cfg, data)
    owners = owners or {}
    # panels whose data file another entry writes
    shared = {lab: owners[s.key] for lab, s in D.specs.items()
              if not isinstance(s, (list, tuple)) and s.key in owners
              and owners[s.key] != f"data/{key}-{_safe(lab)}.nc"}  # fmt: skip
    missing = [lab for lab, s in D.specs.items() if data.get(s.key) is None]
    res = {"checks": [], "figures": [], "datasets": [], "errors": [], "table": None,
           "notes": ""}  # fmt: skip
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
                _fixed_layout(fig)
                for fmt in formats:
                    path = out / "figures" / f"{name}.{fmt}"
                    fig.savefig(path, dpi=100 if cfg.quick else 130)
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
                write_netcdf(ds, path)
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
    return key, res


#: margins of :func:`_fixed_layout` in inches: left, right, bottom, top, between columns
#: (tick labels and y label of the next axes), between rows (x label and title)
_MARGINS = (0.8, 0.2, 0.55, 0.4, 0.95, 1.0)


def _fixed_layout(fig) -> None:
    """Replace a figure's constrained layout by fixed margins in inches.

    The paper's figures are single grids of axes (``Figure.subplots``) with a title, labels
    and a suptitle per figure; constrained layout measures every text object in an extra
    pass at each save (~1 s per multi-panel figure and format, a third of the plotting
    time of the reproduction). Fixed margins sized for one line of tick labels, axis label
    and title give the same look at no cost. Single-axes figures (cheap) and figures that
    are not one grid keep their layout engine.
    """
    axes = fig.get_axes()
    gs = {ax.get_subplotspec().get_gridspec() if ax.get_subplotspec() else None for ax in axes}
    if len(axes) < 2 or len(gs) != 1 or None in gs:
        return
    (g,) = gs
    rows, cols = g.get_geometry()
    w, h = fig.get_size_inches()
    left, right, bottom, top, ws, hs = _MARGINS
    if fig._suptitle is not None:
        top += 0.1 + 0.2 * (fig._suptitle.get_text().count("\n") + 1)
    aw = (w - left - right - (cols - 1) * ws) / cols  # axes size in inches
    ah = (h - bottom - top - (rows - 1) * hs) / rows
    if aw <= 0.5 or ah <= 0.5:
        return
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


def reproduce(out="paper-out", *, only=None, quick: bool = False, workers: int | None = None,
              progress: bool = True, formats=("png", "svg"), report: bool = True,
              cfg: RunConfig | None = None) -> Reproduction:  # fmt: skip
    """Rebuild the selected tables and figures of Kahraman & Singh (1991) and check them.

    Parameters
    ----------
    out : str or Path
        Output folder (created): ``figures/``, ``data/`` (NetCDF), ``report.html``,
        ``checks.json``.
    only : str or sequence of str, optional
        Entry keys (``"table1"``, ``"fig17"``, ``"17"``, ...); default all.
    quick : bool
        Coarse settings (:meth:`RunConfig.fast`).
    workers : int, optional
        Processes (default: the cores this process may use); 1 runs in this process.
    progress : bool
        Rich progress bars on the terminal.
    formats : tuple of str
        Figure formats (``--quick`` writes PNG only unless other formats are asked for).
    cfg : RunConfig, optional
        Explicit settings (overrides ``quick``).

    Returns
    -------
    Reproduction
    """
    t0 = time.perf_counter()
    cfg = cfg or (RunConfig.fast() if quick else RunConfig.full())
    if cfg.quick and tuple(formats) == ("png", "svg"):
        formats = ("png",)  # a smoke run: SVG doubles the plotting time
    sel = select(only)
    workers = check_int("workers", workers, minimum=1) if workers is not None else \
        max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else 2)  # fmt: skip
    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    (out / "data").mkdir(parents=True, exist_ok=True)
    jobs = {}
    for e in sel:
        for s in e.jobs(cfg):
            jobs.setdefault(s.key, s)
    order = sorted(jobs.values(), key=lambda s: -s.cost)
    data, errors, job_s = {}, {}, {}
    with _progress(progress) as bar:
        t = bar.add_task(f"studies ({len(order)} jobs)", total=len(order)) if bar else None
        if workers == 1:
            results = (_job(s, cfg) for s in order)
            for k, r, err, dt in results:
                data[k], job_s[k] = r, dt
                if err:
                    errors[k] = err
                bar and bar.advance(t)
            built = {}
            t2 = bar.add_task(f"figures and checks ({len(sel)} items)", total=len(sel)) \
                if bar else None  # fmt: skip
            owners = _owners(sel, cfg)
            for e in sel:
                k, res = _build(e.key, cfg, _subset(e, cfg, data), out, formats, owners)
                built[k] = res
                bar and bar.advance(t2)
        else:
            t2 = bar.add_task(f"figures and checks ({len(sel)} items)", total=len(sel)) \
                if bar else None  # fmt: skip

            def job_done(k, r, err, dt):
                data[k], job_s[k] = r, dt
                if err:
                    errors[k] = err
                bar and bar.advance(t)

            def built_one(k, res):
                built[k] = res
                bar and bar.advance(t2)

            built = {}
            _schedule(workers, order, sel, cfg, data, out, formats, job_done, built_one)
    t_jobs = time.perf_counter() - t0
    results = {e.key: built[e.key] for e in sel}
    for k, err in errors.items():
        for e in sel:
            if any(s.key == k for s in e.jobs(cfg)):
                results[e.key]["errors"].append(err)
    rep = Reproduction(out, cfg, results, {
        "total_s": time.perf_counter() - t0, "workers": workers, "jobs": len(order),
        "job_cpu_s": sum(job_s.values()), "build_cpu_s": sum(r["seconds"] for r in built.values()),
        "job_s": {k: round(v, 3) for k, v in sorted(job_s.items(), key=lambda kv: -kv[1])},
        "build_s": {k: round(v["seconds"], 3) for k, v in built.items()},
    })  # fmt: skip
    del t_jobs
    _write_json(rep, out / "checks.json")
    if report:
        from .report import write_report

        write_report(rep, out / "report.html")
    rep.timings["total_s"] = time.perf_counter() - t0
    return rep


def _build_cost(e, cfg, formats) -> float:
    """Estimated seconds of an entry's figures and checks (~0.5 s per figure and format;
    one figure per single steady state, plus the entry's own)."""
    singles = sum(1 for s in e.jobs(cfg) if s.kind == "single")
    return 0.5 * len(formats) * (1 + singles) if e.figures is not None else 0.05


def _schedule(workers, order, sel, cfg, data, out, formats, job_done, built_one):
    """Run the jobs and the entry builds on one pool, longest ready item first.

    An entry's build is ready once all its jobs are done, so figures are drawn while
    the remaining jobs run, and both cores stay busy to the end (list scheduling by
    estimated cost: jobs by :attr:`StudySpec.cost`, builds by :func:`_build_cost`). At
    most ``workers`` items are in flight, so a late-ready long item is not queued behind
    short ones.
    """
    needs = {e.key: {s.key for s in e.jobs(cfg)} for e in sel}
    owners = _owners(sel, cfg)
    ready = [(s.cost, 0, s.key, s) for s in order]  # (cost, kind 0 job / 1 build, key, x)
    done_jobs: set = set()

    def release():
        for e in sel:
            if needs[e.key] is not None and needs[e.key] <= done_jobs:
                needs[e.key] = None
                ready.append((_build_cost(e, cfg, formats), 1, e.key, e))

    release()
    with _pool(workers) as pool:
        running = {}
        while ready or running:
            ready.sort(key=lambda r: -r[0])
            while ready and len(running) < workers:
                _, kind, key, x = ready.pop(0)
                if kind == 0:
                    f = pool.submit(_job, x, cfg)
                else:
                    f = pool.submit(_build, key, cfg, _subset(x, cfg, data), out, formats,
                                    owners)  # fmt: skip
                running[f] = kind
            fin, _ = wait(running, return_when=FIRST_COMPLETED)
            for f in fin:
                kind = running.pop(f)
                if kind == 0:
                    k, r, err, dt = f.result()
                    job_done(k, r, err, dt)
                    done_jobs.add(k)
                else:
                    built_one(*f.result())
            release()


def _subset(e, cfg, data) -> dict:
    return {s.key: data.get(s.key) for s in e.jobs(cfg)}


def _write_json(rep: Reproduction, path: Path):
    doc = {"settings": rep.cfg.to_dict(), "timings": rep.timings, "items": {
        k: {"checks": [{"key": ck, "statement": st, **r.__dict__} for ck, st, r in v["checks"]],
            "figures": v["figures"], "datasets": v["datasets"], "errors": v["errors"]}
        for k, v in rep.results.items()}}  # fmt: skip
    path.write_text(json.dumps(doc, indent=1, default=str))


class _NoBar:
    def __enter__(self):
        return None

    def __exit__(self, *a):
        return False


def _progress(on: bool):
    if not on:
        return _NoBar()
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    return Progress("[progress.description]{task.description}", BarColumn(),
                    MofNCompleteColumn(), TimeElapsedColumn(), transient=False)  # fmt: skip
