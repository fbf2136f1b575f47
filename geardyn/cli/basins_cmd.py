"""``geardyn basins``: basins of attraction of a preset over two start coordinates.

``geardyn basins fig4 --omega 1.15 --x p:-6:6:100 --y p_dot:-6:6:100 --out b.nc --plot b.png``
runs :func:`geardyn.basins`, prints the attractors found (class, period, Floquet moduli,
basin fraction) and the basin entropies, and writes the dataset (:meth:`Basins.to_xarray`,
NetCDF-4) and the figure. ``--store DIR`` keeps every finished grid row in a study store,
so a killed run resumes with only the missing rows (a store of another computation is
refused, as for every study). Exit status 3 when some starts escaped or failed (label -1).
"""

from __future__ import annotations

import click

from ._common import (
    check_outputs,
    dump_json,
    output_options,
    set_option,
    system_from,
    workers_option,
    write_dataset,
    write_figure,
)

__all__ = ["basins_cmd", "parse_axis"]


def parse_axis(text: str, field: str) -> tuple:
    """``"NAME:LO:HI:N"`` -> ``(NAME, LO, HI, N)`` (checked further by geardyn.basins)."""
    parts = text.strip().split(":")
    try:
        if len(parts) != 4 or not parts[0]:
            raise ValueError
        return parts[0], float(parts[1]), float(parts[2]), int(parts[3])
    except ValueError:
        raise click.BadParameter(f"{text!r} is not NAME:LO:HI:N (e.g. p_dot:-6:6:100).",
                                 param_hint=field) from None  # fmt: skip


@click.command("basins")
@click.argument("preset_name", metavar="PRESET")
@click.option("--omega", "-w", type=float, required=True, help="Excitation frequency Omega_h.")
@click.option("--x", "x_text", required=True, metavar="NAME:LO:HI:N",
              help="First start coordinate and its grid, e.g. p:-6:6:100.")
@click.option("--y", "y_text", required=True, metavar="NAME:LO:HI:N",
              help="Second start coordinate and its grid, e.g. p_dot:-6:6:100.")
@click.option("--fix", "fixes", multiple=True, metavar="NAME=VALUE",
              help="Start value of another coordinate (default 0); repeatable.")
@click.option("--transient", type=int, default=500, show_default=True,
              help="Periods after which an unmatched start is classified as it stands.")
@click.option("--max-periods", type=int, default=4000, show_default=True,
              help="Most periods per start (then escape / failed).")
@click.option("--method", type=click.Choice(["auto", "exact", "rk"]), default="auto",
              show_default=True, help="Solver.")
@set_option
@workers_option
@click.option("--store", "store", type=click.Path(file_okay=False), default=None,
              help="Study store directory: finished rows are kept, a rerun resumes.")
@output_options("the basins", "the figure")
@click.option("--json", "as_json", is_flag=True, help="Print the attractors as JSON.")
def basins_cmd(preset_name, omega, x_text, y_text, fixes, transient, max_periods, method,
               assignments, workers, store, out_path, plot_path, overwrite, progress,
               as_json) -> None:  # fmt: skip
    """Basins of attraction of PRESET at --omega over a grid of start states.

    Example: geardyn basins fig4 --omega 1.15 --x p:-6:6:100 --y p_dot:-6:6:100 --plot b.png
    """
    from ..basins import basins

    x, y = parse_axis(x_text, "--x"), parse_axis(y_text, "--y")
    fixed = {}
    for f in fixes:
        name, sep, value = f.partition("=")
        try:
            if not sep or not name.strip():
                raise ValueError
            fixed[name.strip()] = float(value)
        except ValueError:
            raise click.BadParameter(f"{f!r} is not NAME=VALUE (e.g. y_g2=0.5).",
                                     param_hint="--fix") from None  # fmt: skip
    check_outputs(out_path, plot_path, overwrite)
    system = system_from(preset_name, assignments)
    b = basins(system, omega, x=x, y=y, fixed=fixed or None, transient=transient,
               max_periods=max_periods, method=method, workers=workers, progress=progress,
               store=store)  # fmt: skip
    sb, sbb = b.entropy()
    if as_json:
        dump_json({"preset": preset_name, "omega": omega, "basin_entropy": sb,
                   "boundary_basin_entropy": sbb,
                   "escape_or_failed": b.fractions.get(-1, 0.0),
                   "attractors": [_describe(a) for a in b.attractors]})  # fmt: skip
    else:
        st = b.stats
        click.echo(f"{system.name or preset_name}, Omega_h = {omega:g}: {b.labels.shape[0]} x "
                   f"{b.labels.shape[1]} starts over {b.y_name} x {b.x_name} "
                   f"({b.settings['method']} solver); {st['elapsed_s']:.1f} s on "
                   f"{st['workers']} worker(s), {st['tasks_loaded']} of {st['tasks']} rows "
                   f"loaded from the store; {b.periods.mean():.0f} periods per start")  # fmt: skip
        for a in b.attractors:
            d = _describe(a)
            extra = (f", |mu|max {d['multiplier_max']:.4f}" if a.periodic else "")
            click.echo(f"  {a.index}: {a.describe()}, Lyapunov {a.lyapunov:.4f}{extra}")
        failed = b.fractions.get(-1, 0.0)
        if failed:
            click.echo(f"  escape / failed: {100 * failed:.1f} %")
        click.echo(f"basin entropy {sb:.4f}, boundary basin entropy {sbb:.4f}")
    if out_path:
        write_dataset(out_path, b.to_xarray)
    if plot_path:
        write_figure(plot_path, b.plot)
    failed = int((b.labels == -1).sum())
    if failed:  # as every study: done, but some starts did not reach an attractor
        click.echo(f"{failed} start(s) escaped or failed (label -1)", err=True)
        raise SystemExit(3)


def _describe(a) -> dict:
    import numpy as np

    d = {"index": a.index, "kind": a.kind, "period": a.period, "fraction": a.fraction,
         "lyapunov": a.lyapunov, "stable": a.stable}  # fmt: skip
    if a.multipliers is not None:
        d["multiplier_max"] = float(np.max(np.abs(a.multipliers)))
        d["state"] = [float(v) for v in a.points[0]]
    return d
