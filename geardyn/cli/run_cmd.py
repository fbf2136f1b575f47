"""``geardyn run STUDY.toml``: run a study file, write its results and figures, summarise.

The study file (:mod:`geardyn.study.studyfile`) is validated completely before anything runs.
Results go to the results directory (``--out``, else ``output.dir``, else the study name):
the resumable task store, the NetCDF (and optional Zarr) dataset and the figures. A study
killed at any moment and run again computes only the tasks that are not in the store; Ctrl-C
stops cleanly (exit status 130) and keeps what is done.

Figures (``output.figures``): a sweep draws its frequency response of ``output.measure``
(default ``p_a``) with the linear response dashed; a bifurcation study its diagram; a map
draws, for its successive figure files, the layers class, lyapunov, regime_p, regime_y_g1,
regime_y_g2; a simulate study the time-history layout of Figs 11-18.
"""

from __future__ import annotations

import click

__all__ = ["run_cmd"]

_MAP_LAYERS = ("class", "lyapunov", "regime_p", "regime_y_g1", "regime_y_g2")


def _figures(res, paths) -> list:
    kind, r = res.study.kind, res.result
    done = []
    for i, path in enumerate(paths):
        if kind == "sweep":
            from ..plot.response import plot_response

            fig = plot_response(r, res.study.output.get("measure", "p_a"))
        elif kind == "bifurcation":
            from ..plot.response import plot_bifurcation

            fig = plot_bifurcation(r)
        elif kind == "map":
            from ..plot.response import plot_regime_map

            fig = plot_regime_map(r, _MAP_LAYERS[i % len(_MAP_LAYERS)])
        else:
            from ..plot.trajectory import plot_trajectory

            fig = plot_trajectory(r, res.steady)
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path, dpi=120)
        done.append(path)
    return done


@click.command("run")
@click.argument("study_file", metavar="STUDY.toml", type=click.Path(dir_okay=False))
@click.option(
    "--scheduler",
    default=None,
    metavar="ADDRESS",
    help="Run on a Dask distributed cluster (e.g. tcp://host:8786).",
)
@click.option(
    "--workers",
    "-j",
    type=click.IntRange(min=1),
    default=None,
    help="Local worker processes (default: run.workers of the file, else all cores).",
)
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False),
    default=None,
    help="Results directory (default: output.dir of the file, else the study name).",
)
@click.option(
    "--progress/--no-progress",
    default=True,
    show_default=True,
    help="Progress bar with ETA on stderr.",
)
@click.option("--check", is_flag=True, help="Only validate the study file and exit.")
def run_cmd(study_file, scheduler, workers, out_dir, progress, check) -> None:  # fmt: skip
    """Run the study described by STUDY.toml (simulate, sweep, bifurcation or map).

    Example: geardyn run examples/sweep.toml --workers 2 --out results/
    """
    from ..study import load_study, run_study
    from ..study.run import figure_paths

    study = load_study(study_file)
    if check:
        click.echo(f"{study_file}: valid {study.kind} study {study.name!r} on {study.system}")
        return
    try:
        res = run_study(study, workers=workers, scheduler=scheduler, out=out_dir,
                        progress=progress)  # fmt: skip
    except KeyboardInterrupt:
        where = study.out_dir(out_dir) / "store"
        click.echo(f"interrupted: finished tasks are kept in {where}; run the same command "
                   "again to compute only the missing ones.", err=True)  # fmt: skip
        raise SystemExit(130) from None
    figs = _figures(res, figure_paths(study, out_dir))
    for line in res.summary():
        click.echo(line)
    for name, path in res.files.items():
        click.echo(f"{name}: {path}")
    for path in figs:
        click.echo(f"figure: {path}")
