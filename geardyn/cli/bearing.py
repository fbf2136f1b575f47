"""``geardyn bearing-curves``: Figure 3 of the paper (bearing deflection functions)."""

from __future__ import annotations

from pathlib import Path

import click

from .._validate import ParameterError
from ..model.elements import APPROX_B_FACTOR, BALL, ROLLER, RollingBearing

__all__ = ["bearing_curves"]


@click.command("bearing-curves")
@click.option("--out", "-o", type=click.Path(dir_okay=False, writable=True), default="fig3.png",
              show_default=True,
              help="Image file to write (format from the suffix: .png, .pdf, .svg).")  # fmt: skip
@click.option("--law", type=click.Choice(["roller", "ball"]), default="roller",
              show_default=True,
              help="Exact law (6): roller (n = 10/9, Z = 15, as Fig. 3) or ball (n = 3/2, "
                   "Z = 9).")  # fmt: skip
@click.option("--elements", "-Z", type=int, default=None,
              help="Number of rolling elements Z (overrides the law's default).")
@click.option("--exponent", "-n", type=float, default=None,
              help="Load-deflection exponent n (overrides the law's default; >= 1).")
@click.option("--y-max", type=float, default=5.0, show_default=True,
              help="Largest displacement on the axis, in bearing clearances y / b_b.")
@click.option("--dpi", type=int, default=150, show_default=True,
              help="Resolution of raster output (dots per inch).")
def bearing_curves(out: str, law: str, elements: int | None, exponent: float | None,
                   y_max: float, dpi: int) -> None:  # fmt: skip
    """Figure 3: exact rolling-element bearing law and approximations A and B.

    Plots f_b(y) against y / b_b from 0 to --y-max for the exact law (6), normalised to
    unit tangent slope at y = 3 b_b (see geardyn.model.elements), approximation A
    (dead zone, clearance b_b) and approximation B (clearance 1.63 b_b), and prints the
    clearance at which the unit-slope tangent meets the axis (1.35 b_b for the paper's
    roller bearing, against the paper's 1.63 b_b).
    """
    from ..model.elements import tangent_clearance
    from ..plot.bearing import plot_bearing_curves

    base = ROLLER if law == "roller" else BALL
    if dpi < 10:
        raise ParameterError(f"`--dpi` must be >= 10 (got {dpi}).")
    bearing = RollingBearing(
        base.exponent if exponent is None else exponent,
        base.elements if elements is None else elements,
        base.name,
    )
    fig = plot_bearing_curves(bearing, y_max=y_max)
    path = Path(out)
    if path.parent != Path("") and not path.parent.is_dir():
        raise ParameterError(f"`--out` folder {str(path.parent)!r} does not exist.")
    try:
        fig.savefig(path, dpi=dpi)
    except ValueError as e:  # unknown image format
        raise ParameterError(f"`--out` {out!r}: {e}") from None
    b_eq = tangent_clearance(1.0, bearing)
    click.echo(
        f"tangent clearance of the exact {bearing.name} law (n = {bearing.exponent:.4g}, "
        f"Z = {bearing.elements}): {b_eq:.3f} b_b (paper's approximation B: "
        f"{APPROX_B_FACTOR} b_b)"
    )
    click.echo(f"wrote {path}")
