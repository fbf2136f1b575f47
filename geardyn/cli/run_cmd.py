"""``geardyn run STUDY.toml``: run a study file, write its results and figures, summarise.

The study file (:mod:`geardyn.study.studyfile`) is validated completely before anything runs.
Results go to the results directory (``--out``, else ``output.dir``, else the study name):
the resumable task store, the NetCDF (and optional Zarr) dataset and the figures. A study
killed at any moment and run again computes only the tasks that are not in the store; Ctrl-C
stops cleanly (exit status 130) and keeps what is done.

Safety and exit status: every output name stays inside the results directory, which is
checked (geardyn's marker and the study fingerprint, the lock, writability) with every
output before anything runs (:mod:`geardyn.study.safety`); ``--overwrite`` takes over a
foreign or other-study directory, replacing only geardyn's outputs. Exit status 0 done,
1 internal error, 2 user error or a full or read-only disk (one ``error:`` line), 3 points
that did not reach SUCCESS (a ``points:`` line; all kept), 130 interrupted.

Figures (``output.figures``): a sweep draws its frequency response of ``output.measure``
(default ``p_a``) with the linear response dashed; a bifurcation study its diagram; a map
draws, for its successive figure files, the layers class, lyapunov, regime_p, regime_y_g1,
regime_y_g2; a simulate study the time-history layout of Figs 11-18; a basins study its
basins, an attractors study its attractor counts (their ``plot()``).
"""

from __future__ import annotations

import click

__all__ = ["run_cmd"]

_MAP_LAYERS = ("class", "lyapunov", "regime_p", "regime_y_g1", "regime_y_g2")


def _figure(res, i):
    """The i-th figure of ``output.figures`` (saved by :func:`run_study` under its lock)."""
    kind, r = res.study.kind, res.result
    if kind == "sweep":
        from ..plot.response import plot_response

        return plot_response(r, res.study.output.get("measure", "p_a"))
    if kind == "bifurcation":
        from ..plot.response import plot_bifurcation

        return plot_bifurcation(r)
    if kind == "map":
        from ..plot.response import plot_regime_map

        return plot_regime_map(r, _MAP_LAYERS[i % len(_MAP_LAYERS)])
    if kind != "simulate" and hasattr(r, "plot"):  # the basins and attractors kinds
        return r.plot()
    from ..plot.trajectory import plot_trajectory

    return plot_trajectory(r, res.steady)


#: exit statuses of ``geardyn run`` (also in its --help and the README)
EXIT_DONE, EXIT_INTERNAL, EXIT_USER, EXIT_FAILED_POINTS, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


@click.command("run", epilog="""\b
Exit status:
  0    done, every point SUCCESS
  1    internal error (a bug: one line; GEARDYN_DEBUG=1 shows the traceback)
  2    user error: one 'error:' line naming the field (study file, option, output
       directory refused: foreign, another study, locked, read-only), or a full
       disk or quota while writing (the finished tasks are kept; rerun to resume)
  3    done, but some points did not reach SUCCESS (all points are kept; see the
       'points:' line and the status variable of the NetCDF)
  130  interrupted (Ctrl-C); finished tasks are kept, rerun to resume
""")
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
    help="Local worker threads (default: run.workers of the file, else all cores).",
)
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False),
    default=None,
    help="Results directory, anywhere (default: output.dir of the file, else the study "
    "name, relative to the current directory).",
)
@click.option(
    "--overwrite",
    is_flag=True,
    help="Take over a results directory without geardyn's marker or of another study: "
    "its store and the outputs this study names are replaced; other files are kept.",
)
@click.option(
    "--progress/--no-progress",
    default=True,
    show_default=True,
    help="Progress bar with ETA on stderr.",
)
@click.option("--check", is_flag=True, help="Only validate the study file and exit.")
def run_cmd(study_file, scheduler, workers, out_dir, overwrite, progress, check) -> None:
    """Run the study described by STUDY.toml (simulate, sweep, bifurcation or map).

    Every output name of the file stays inside the results directory; the study file, the
    directory (geardyn's marker, the study fingerprint, the lock) and every output are
    checked before anything is computed or written.

    Example: geardyn run examples/sweep.toml --workers 2 --out results/
    """
    from ..study import load_study, run_study

    study = load_study(study_file)
    if check:
        click.echo(f"{study_file}: valid {study.kind} study {study.name!r} on {study.system}")
        return
    command = " ".join(["geardyn run", study_file] + (["--out", out_dir] if out_dir else []))
    try:
        res = run_study(study, workers=workers, scheduler=scheduler, out=out_dir,
                        progress=progress, overwrite=overwrite, figures=_figure,
                        command=command)  # fmt: skip
    except KeyboardInterrupt:
        where = study.out_dir(out_dir) / "store"
        click.echo(f"interrupted: finished tasks are kept in {where}; run the same command "
                   "again to compute only the missing ones.", err=True)  # fmt: skip
        raise SystemExit(EXIT_INTERRUPTED) from None
    for line in res.summary():
        click.echo(line)
    click.echo(res.status_line())
    for name, path in res.files.items():
        click.echo(f"{name.split()[0]}: {path}")
    if res.failed:
        click.echo(f"warning: {res.failed} point(s) did not reach SUCCESS; every point is "
                   f"kept (exit status {EXIT_FAILED_POINTS}).", err=True)  # fmt: skip
        raise SystemExit(EXIT_FAILED_POINTS)
