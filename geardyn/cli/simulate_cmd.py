"""``geardyn simulate``: one steady state, classified, plotted and saved.

Runs :func:`geardyn.simulate` on a preset (optionally changed with ``--set``), classifies the
kept window (:func:`geardyn.classify`), prints the class with its evidence and the amplitude
measures, and optionally writes the figure (layout of Figs 11-18) and a NetCDF file of the
trajectory (xarray Dataset, dims ``time``/``period``/``state``, every parameter and setting in
the attributes).
"""

from __future__ import annotations

import click

from .._defaults import POINT_PERIODS, STEADY_TRANSIENT
from ..analysis import classify, measures
from ..integrate import simulate
from ..study.engine import trajectory_dataset
from ._common import (
    check_outputs,
    dump_json,
    set_option,
    system_from,
    write_dataset,
    write_figure,
)

__all__ = ["simulate_cmd", "trajectory_dataset"]


@click.command("simulate")
@click.argument("preset_name", metavar="PRESET")
@click.option("--omega", "-w", type=float, required=True, help="Excitation frequency Omega_h.")
@click.option(
    "--periods",
    type=int,
    default=POINT_PERIODS,
    show_default=True,
    help="Forcing periods kept (analysed, plotted, saved); as geardyn.simulate.",
)
@click.option(
    "--transient",
    type=int,
    default=STEADY_TRANSIENT,
    show_default=True,
    help="Forcing periods integrated and discarded first; the steady-state default of "
    "geardyn.simulate, sweeps and the explorer.",
)
@click.option(
    "--method",
    type=click.Choice(["auto", "exact", "rk"]),
    default="auto",
    show_default=True,
    help="Solver: exact (piecewise-linear laws) or rk.",
)
@click.option(
    "--dense", type=int, default=64, show_default=True, help="Dense samples per forcing period."
)
@click.option(
    "--tangent/--no-tangent",
    default=True,
    show_default=True,
    help="Integrate the tangent dynamics (Lyapunov exponent for the class).",
)
@set_option
@click.option(
    "--plot",
    "plot_path",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the figure (PNG, PDF, SVG by extension).",
)
@click.option(
    "--out",
    "out_path",
    type=click.Path(dir_okay=False),
    default=None,
    help="Write the trajectory as NetCDF-4 (.nc).",
)
@click.option("--overwrite", is_flag=True, help="Replace existing --plot / --out files.")
@click.option("--json", "as_json", is_flag=True, help="Print class, evidence and measures as JSON.")
def simulate_cmd(preset_name, omega, periods, transient, method, dense, tangent, assignments,
                 plot_path, out_path, overwrite, as_json) -> None:  # fmt: skip
    """Simulate PRESET at --omega from zero initial conditions; print the steady-state class.

    Example: geardyn simulate fig17 --omega 1.44 --transient 2000 --plot fig17c.png
    """
    if dense < 4:
        raise click.UsageError(f"--dense must be >= 4 samples per period (got {dense}).")
    check_outputs(out_path, plot_path, overwrite)  # (as every command: before any work)
    system = system_from(preset_name, assignments)
    traj = simulate(system, omega, periods=periods, transient=transient, method=method,
                    save=dense, tangent=tangent)  # fmt: skip
    steady = classify(traj)
    meas = measures(traj, check_settled=False)  # (the class says whether it settled)
    if as_json:
        dump_json({"preset": preset_name, "omega": omega, "class": steady.to_dict(),
                   "measures": meas})  # fmt: skip
    else:
        click.echo(f"{system.name or preset_name}, Omega_h = {omega:g} ({traj.method} solver, "
                   f"{transient} + {periods} periods)")  # fmt: skip
        click.echo(f"class: {steady.label}")
        click.echo(f"reason: {steady.reason}")
        if steady.settled is False:
            click.echo(f"warning: the window has not settled; increase --transient (now "
                       f"{transient})", err=True)  # fmt: skip
        click.echo(f"evidence: {steady.evidence()}")
        keys = ("p_a", "y_g1a", "y_g2a", "dte_a", "p_rms", "p_h1", "dynamic_factor")
        click.echo("measures: " + ", ".join(f"{k} = {meas[k]:.5g}" for k in keys))
    if plot_path:
        from ..plot.trajectory import plot_trajectory

        write_figure(plot_path, lambda: plot_trajectory(traj, steady))
    if out_path:
        write_dataset(out_path, lambda: trajectory_dataset(traj, steady, meas), "trajectory")
