"""Run a validated :class:`~geardyn.study.studyfile.Study` and write its data files.

Results directory (``Study.out_dir``)::

    store/            resumable task store (geardyn.study.storage): rerun to resume
    <output.netcdf>   the assembled dataset (default <name>.nc, NetCDF-4)
    <output.zarr>     the same as Zarr (optional; Zarr format 2, whose string type is
                      specified, unlike Zarr 3's)

Figures are drawn by the CLI (``geardyn run``), which sits above the plotting layer.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._io import write_netcdf
from ..analysis import classify, measures
from ..integrate import SaveAt, simulate
from ._dataset import attrs_for, clean_attr
from .maps import regime_map
from .studyfile import Study
from .sweep import bifurcation_diagram, sweep

__all__ = ["StudyResult", "run_study"]


@dataclass
class StudyResult:
    """What :func:`run_study` made: the result object, run statistics and files written."""

    study: Study
    result: object
    stats: dict
    files: dict = field(default_factory=dict)
    steady: object = None  # SteadyState of a "simulate" study

    def summary(self) -> list[str]:
        """Lines for the terminal: counts per class, jumps found, time."""
        s, r = self.stats, self.result
        lines = [f"study {self.study.name!r} ({self.study.kind}) on {self.study.system}"]
        if self.study.kind == "simulate":
            lines.append(f"class: {self.steady.label}; {self.steady.evidence()}")
        else:
            sw = r.sweep if hasattr(r, "sweep") else r
            counts = sw.counts()
            if isinstance(next(iter(counts.values()), None), dict):
                for d, c in counts.items():
                    lines.append(f"{d}: " + ", ".join(f"{k} {n}" for k, n in sorted(c.items())))
            else:
                lines.append(", ".join(f"{k} {n}" for k, n in sorted(counts.items())))
            if hasattr(sw, "jumps"):
                jumps = sw.jumps(self.study.output.get("measure", "p_a"))
                lines.append(f"jumps found: {len(jumps)}")
                lines += [f"  {j}" for j in jumps]
        lines.append(
            f"tasks: {s.get('tasks_computed', 1)} computed, {s.get('tasks_loaded', 0)} loaded "
            f"from the store; {s.get('workers', 1)} worker(s); {s.get('elapsed_s', 0):.1f} s"
        )
        return lines


def _simulate(study: Study, progress):
    p, s = study.plan, study.settings
    t0 = time.perf_counter()
    tr = simulate(study.system, p["omega"], periods=s.periods, transient=s.transient,
                  y0=p["y0"], omega_T=p.get("omega_T"), method=s.method,
                  save=SaveAt(per_period=s.per_period), tangent=s.tangent, rtol=s.rtol,
                  atol=s.atol, max_events=s.max_events, chatter=s.chatter,
                  throw=False)  # fmt: skip
    steady = classify(tr)
    return tr, steady, {"elapsed_s": time.perf_counter() - t0, "tasks_computed": 1}


def trajectory_dataset(tr, steady, settings):
    """A trajectory with its class and measures as a Dataset (dims time, period, state)."""
    import xarray as xr

    k = np.arange(tr.n_periods)
    ds = xr.Dataset(
        {"dense": (("time", "state"), tr.dense), "poincare": (("period", "state"), tr.poincare)},
        coords={"time": tr.t, "period": k, "state": list(tr.state_names)},
    )
    extra = {"study_kind": "simulate", "omega": tr.omega, "omega_T": tr.omega_T,
             "status": tr.status.name, "method": tr.method}  # fmt: skip
    extra.update({f"class_{k}": clean_attr(v) for k, v in steady.to_dict().items()})
    if tr.ok:
        extra.update({f"measure_{k}": v for k, v in measures(tr).items() if not math.isnan(v)})
    ds.attrs.update(attrs_for(tr.system, settings, extra))
    return ds


def run_study(study: Study, *, workers=None, scheduler=None, out=None, progress: bool = True,
              executor=None) -> StudyResult:  # fmt: skip
    """Run ``study`` (resuming from its store) and write its NetCDF / Zarr files.

    Parameters
    ----------
    workers, scheduler
        Override ``run.workers`` / ``run.scheduler`` of the file.
    out : str or Path, optional
        Results directory (default: ``output.dir`` of the file, else the study name).
    """
    out_dir = study.out_dir(out)
    out_dir.mkdir(parents=True, exist_ok=True)
    workers = workers if workers is not None else study.workers
    scheduler = scheduler if scheduler is not None else study.scheduler
    p, s = study.plan, study.settings
    common = dict(settings=s, workers=workers, scheduler=scheduler, executor=executor,
                  store=out_dir / "store", progress=progress, y0=p.get("y0"))  # fmt: skip
    steady = None
    if study.kind == "simulate":
        result, steady, stats = _simulate(study, progress)
        ds = trajectory_dataset(result, steady, s)
    elif study.kind == "sweep":
        kw = {p["parameter"]: p["values"], **p["fixed"]}
        result = sweep(study.system, direction=p["direction"], warm_start=p["warm_start"],
                       **common, **kw)  # fmt: skip
        stats, ds = result.stats, result.to_xarray()
    elif study.kind == "bifurcation":
        common.pop("settings")
        result = bifurcation_diagram(study.system, p["parameter"], p["values"],
                                     observable=p["observable"], direction=p["direction"],
                                     warm_start=p["warm_start"], settings=s, **common,
                                     **p["fixed"])  # fmt: skip
        stats, ds = result.sweep.stats, result.to_xarray()
    else:
        ws = None if p["warm_start"] == "none" else "rows"
        result = regime_map(study.system, p["x"], p["y"], warm_start=ws, **common, **p["fixed"])
        stats, ds = result.stats, result.to_xarray()
    ds.attrs.update(study_name=study.name, study_file=str(study.source),
                    study_description=study.description)  # fmt: skip
    files = {}
    nc = out_dir / study.output.get("netcdf", f"{study.name}.nc")
    write_netcdf(ds, nc)
    files["netcdf"] = nc
    if study.output.get("zarr"):
        z = out_dir / study.output["zarr"]
        ds.to_zarr(z, mode="w", zarr_format=2, consolidated=True)
        files["zarr"] = z
    return StudyResult(study, result, stats, files, steady)


def figure_paths(study: Study, out=None) -> list[Path]:
    """Where the figures of a study go (inside the results directory)."""
    return [study.out_dir(out) / Path(f) for f in study.output.get("figures", [])]
