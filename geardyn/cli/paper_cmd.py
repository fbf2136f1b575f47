"""``geardyn paper``: rebuild every table and figure of Kahraman & Singh (1991), check each
statement of the paper and write ``report.html`` (a thin layer over
:func:`geardyn.paper.reproduce`)."""

from __future__ import annotations

import click

__all__ = ["paper_cmd"]


@click.command("paper")
@click.option(
    "--out",
    "-o",
    default="paper-out",
    show_default=True,
    type=click.Path(file_okay=False),
    help="Output folder.",
)
@click.option(
    "--only",
    default=None,
    metavar="ITEMS",
    help="Comma-separated items, e.g. table1,fig17,18 (default: all).",
)
@click.option(
    "--quick",
    is_flag=True,
    help="Coarse settings: fewer frequencies, shorter "
    "transients (a smoke run of every figure and check).",
)
@click.option(
    "--workers",
    "-j",
    type=int,
    default=None,
    help="Threads for the jobs and processes for the figures (default: all cores).",
)
@click.option("--no-progress", is_flag=True, help="No progress bars.")
@click.option(
    "--overwrite",
    is_flag=True,
    help="Write into a non-empty folder not made by geardyn paper (its other files are kept).",
)
@click.option(
    "--formats",
    default="png",
    show_default=True,
    metavar="LIST",
    help="Figure formats, comma-separated, of png, svg, pdf (e.g. png,svg).",
)
@click.option("--list", "list_items", is_flag=True, help="List the items and exit.")
def paper_cmd(out, only, quick, workers, no_progress, overwrite, formats, list_items) -> None:
    """Reproduce the paper: tables, figures (PNG; SVG or PDF with --formats), data (NetCDF)
    and checks.

    Each statement of the paper about a table or figure is checked against geardyn's own
    computation and gets a verdict (agrees / differs / inconclusive) with the measured
    value; OUT/report.html shows them beside the figures.

    Every finished job is kept in OUT/store: a run that was stopped or killed resumes
    where it stopped when run again into the same OUT, and computes only the missing
    jobs. OUT is locked while a run writes into it; a non-empty folder that geardyn paper
    did not make is refused unless --overwrite.

    \b
    Exit status:
      0  every job finished and every item was built;
      2  a usage error (bad option, OUT refused or in use), nothing computed;
      3  some job failed or some item had errors (the one-line summary says how
         many; report.html shows them); every finished result is kept.
    """
    from rich.console import Console

    from ..paper import entries, reproduce

    con = Console(stderr=True)
    if list_items:
        for e in entries():
            click.echo(f"{e.key:10s} {e.title}")
        return
    from ..paper.pipeline import check_formats

    formats = check_formats(formats)  # (a bad name: one line, exit 2, before any work)
    rep = reproduce(out, only=only, quick=quick, workers=workers, progress=not no_progress,
                    overwrite=overwrite, formats=formats)  # fmt: skip
    c, t = rep.counts(), rep.timings
    con.print(f"checks: [green]{c.get('agrees', 0)} agree[/], [red]{c.get('differs', 0)} "
              f"differ[/], [yellow]{c.get('inconclusive', 0)} inconclusive[/]; "
              f"{t['jobs']} jobs ({t['jobs_computed']} computed, {t['jobs_loaded']} loaded); "
              f"{t['total_s']:.1f} s on {t['workers']} worker(s)")  # fmt: skip
    click.echo(f"{out}/report.html")
    if not rep.ok:
        bad = sum(1 for v in rep.results.values() if v["errors"])
        click.echo(f"failed: {t['jobs_failed']} of {t['jobs']} jobs failed, {bad} of "
                   f"{len(rep.results)} items with errors; see {out}/report.html",
                   err=True)  # fmt: skip
        click.get_current_context().exit(3)
