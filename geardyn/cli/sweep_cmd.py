"""``geardyn sweep``: a frequency-response sweep of a preset, with its jumps, from the shell.

``geardyn sweep fig6a --omega 0.3:0.6:31 --direction both --out f.nc --plot f.png`` runs
:func:`geardyn.sweep` (warm-started up and down branches by default, so the jumps and the
coexisting solutions show), prints the classes per branch and the jumps found, and writes
the dataset (:meth:`Sweep.to_xarray`, NetCDF-4) and the frequency-response figure (the linear
response dashed). For a study that resumes after a kill, use a study file (``geardyn run``).
"""

from __future__ import annotations

import click
import numpy as np

from ..analysis import MEASURE_NAMES
from ._common import (
    check_outputs,
    output_options,
    set_option,
    system_from,
    workers_option,
    write_dataset,
    write_figure,
)

__all__ = ["sweep_cmd", "parse_range"]

#: most points of one command-line sweep (a study file takes more)
MAX_POINTS = 100_000


def parse_range(text: str, field: str = "--omega") -> np.ndarray:
    """``"START:STOP:N"`` -> ``np.linspace(START, STOP, N)``; ``"a,b,c"`` -> those values.

    Raises
    ------
    click.BadParameter
        Malformed text, non-finite or non-positive values, N < 1 or above
        :data:`MAX_POINTS`.
    """
    t = text.strip()
    try:
        if ":" in t:
            parts = t.split(":")
            if len(parts) != 3:
                raise ValueError
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
            if not 1 <= n <= MAX_POINTS:
                raise click.BadParameter(f"N must be between 1 and {MAX_POINTS} (got {n}).",
                                         param_hint=field)  # fmt: skip
            values = np.linspace(lo, hi, n)
        else:
            values = np.array([float(v) for v in t.split(",") if v.strip()])
    except ValueError:
        raise click.BadParameter(f"{text!r} is not START:STOP:N (e.g. 0.3:0.6:31) nor a "
                                 "comma-separated list of numbers.", param_hint=field) from None
    if values.size == 0 or not np.all(np.isfinite(values)) or np.any(values <= 0):
        raise click.BadParameter(f"the values must be finite and > 0 (got {text!r}).",
                                 param_hint=field)  # fmt: skip
    return values


@click.command("sweep")
@click.argument("preset_name", metavar="PRESET")
@click.option("--omega", "-w", "omega_text", required=True, metavar="START:STOP:N",
              help="Excitation frequencies Omega_h: START:STOP:N (linspace) or a,b,c.")
@click.option("--direction", type=click.Choice(["up", "down", "both"]), default="both",
              show_default=True, help="Branches: increasing, decreasing Omega_h, or both.")
@click.option("--warm/--cold", default=True, show_default=True,
              help="Warm: each point starts from the previous one's final state (jumps, "
                   "hysteresis). Cold: every point from rest (as for Fig. 17).")
@click.option("--transient", type=int, default=300, show_default=True,
              help="Forcing periods discarded per point.")
@click.option("--periods", type=int, default=64, show_default=True,
              help="Forcing periods kept and analysed per point.")
@click.option("--method", type=click.Choice(["auto", "exact", "rk"]), default="auto",
              show_default=True, help="Solver.")
@click.option("--measure", type=click.Choice(MEASURE_NAMES), default="p_a", show_default=True,
              help="Amplitude plotted and searched for jumps.")
@set_option
@workers_option
@output_options("the sweep", "the frequency-response figure")
def sweep_cmd(preset_name, omega_text, direction, warm, transient, periods, method, measure,
              assignments, workers, out_path, plot_path, overwrite, progress) -> None:  # fmt: skip
    """Sweep Omega_h over PRESET up and/or down; print the classes and the jumps.

    Example: geardyn sweep fig6a --omega 0.3:0.6:31 --direction both --out f.nc --plot f.png
    """
    from ..study import sweep

    omegas = parse_range(omega_text)
    check_outputs(out_path, plot_path, overwrite)
    system = system_from(preset_name, assignments)
    sw = sweep(system, omega=omegas, direction=direction, warm_start=warm, transient=transient,
               periods=periods, method=method, workers=workers, progress=progress)  # fmt: skip
    click.echo(f"{system.name or preset_name}: {omegas.size} values of Omega_h in "
               f"[{omegas.min():g}, {omegas.max():g}], {'warm' if warm else 'cold'} "
               f"{'/'.join(sw.directions)}; {sw.stats['elapsed_s']:.1f} s on "
               f"{sw.stats['workers']} worker(s)")  # fmt: skip
    for d, counts in sw.counts().items():
        click.echo(f"{d}: " + ", ".join(f"{k} {n}" for k, n in sorted(counts.items())))
    jumps = sw.jumps(measure)
    click.echo(f"jumps of {measure}: {len(jumps)}")
    for j in jumps:
        click.echo(f"  {j}")
    if out_path:
        write_dataset(out_path, sw.to_xarray)
    if plot_path:
        from ..plot.response import plot_response

        write_figure(plot_path, lambda: plot_response(sw, measure))
    failed = int((~sw.ok).sum())
    if failed:
        click.echo(f"{failed} point(s) failed; see the `reason` variable of the dataset",
                   err=True)  # fmt: skip
        raise SystemExit(3)
