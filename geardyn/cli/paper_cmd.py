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
@click.option("--workers", "-j", type=int, default=None, help="Processes (default: all cores).")
@click.option("--no-progress", is_flag=True, help="No progress bars.")
@click.option("--list", "list_items", is_flag=True, help="List the items and exit.")
def paper_cmd(out, only, quick, workers, no_progress, list_items) -> None:
    """Reproduce the paper: tables, figures (PNG, SVG), data (NetCDF) and checks.

    Each statement of the paper about a table or figure is checked against geardyn's own
    computation and gets a verdict (agrees / differs / inconclusive) with the measured
    value; OUT/report.html shows them beside the figures.
    """
    from rich.console import Console

    from ..paper import entries, reproduce

    con = Console(stderr=True)
    if list_items:
        for e in entries():
            click.echo(f"{e.key:10s} {e.title}")
        return
    rep = reproduce(out, only=only, quick=quick, workers=workers, progress=not no_progress)
    c = rep.counts()
    con.print(f"checks: [green]{c.get('agrees', 0)} agree[/], [red]{c.get('differs', 0)} "
              f"differ[/], [yellow]{c.get('inconclusive', 0)} inconclusive[/]; "
              f"{rep.timings['total_s']:.1f} s on {rep.timings['workers']} worker(s)")  # fmt: skip
    errs = sum(len(v["errors"]) for v in rep.results.values())
    if errs:
        con.print(f"[red]{errs} error(s)[/]: see {out}/report.html")
    click.echo(f"{out}/report.html")
