"""Figure 3 of Kahraman & Singh (1991): exact and approximate bearing deflection functions.

The exact curve is eq. (6) for a roller bearing (n = 10/9, Z = 15 in the paper), normalised
as in :mod:`geardyn.model.elements`: unit tangent slope at y = 3 b_b, so that the same
kappa_ii multiplies it and the approximations (7). Approximation A is the dead zone with
clearance b_b, approximation B the dead zone with clearance 1.63 b_b (section 4.3). The
tangent at 3 b_b cuts the axis at :func:`~geardyn.model.elements.tangent_clearance`
(1.35 b_b for the paper's roller bearing, against the paper's 1.63 b_b for B).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .._validate import ParameterError, check_int, check_positive
from ..model.elements import (
    APPROX_B_FACTOR,
    ROLLER,
    RollingBearing,
    bearing_element,
    hertz_reference,
    tangent_clearance,
)
from ._style import legend_clear

__all__ = ["bearing_curves", "plot_bearing_curves"]


def bearing_curves(bearing: RollingBearing = ROLLER, *, y_max: float = 5.0,
                   n_points: int = 501) -> dict:  # fmt: skip
    """The curves of Fig. 3 in units of the bearing clearance (b_c = b_b).

    Parameters
    ----------
    bearing : RollingBearing
        Exact law (6); default the paper's roller bearing, n = 10/9, Z = 15.
    y_max : float
        Largest displacement y / b_b (> 1).
    n_points : int
        Number of samples of y in [0, y_max].

    Returns
    -------
    dict
        ``y`` (n_points,), ``exact``, ``A``, ``B`` (forces f_b(y), same shape),
        ``tangent`` (the unit-slope tangent at y = 3), ``tangent_clearance`` (float),
        ``b_factor`` (1.63), ``label`` (str).
    """
    if not isinstance(bearing, RollingBearing):
        raise ParameterError(f"`bearing` must be a RollingBearing (got {bearing!r}).")
    y_max = check_positive("y_max", y_max)
    if y_max <= 1.0:
        raise ParameterError(f"`y_max` must be > 1 clearance (got {y_max}).")
    n_points = check_int("n_points", n_points, minimum=2)
    y = np.linspace(0.0, y_max, n_points)
    exact = bearing_element(1.0, bearing)
    b_eq = tangent_clearance(1.0, bearing)
    y_ref = hertz_reference(1.0)
    f_ref = float(exact.force(np.array([y_ref]))[0])
    return {
        "y": y,
        "exact": exact.force(y),
        "A": bearing_element(1.0, "A").force(y),
        "B": bearing_element(1.0, "B").force(y),
        "tangent": np.where(y > b_eq, f_ref + (y - y_ref), np.nan),
        "tangent_clearance": b_eq,
        "b_factor": APPROX_B_FACTOR,
        "label": f"exact (n = {bearing.exponent:.4g}, Z = {bearing.elements})",
    }


def plot_bearing_curves(bearing: RollingBearing = ROLLER, *, y_max: float = 5.0,
                        n_points: int = 501) -> Figure:  # fmt: skip
    """Figure 3: exact bearing law (6) and the approximations A and B of eq. (7).

    See :func:`bearing_curves` for the parameters. Returns a matplotlib Figure.
    """
    c = bearing_curves(bearing, y_max=y_max, n_points=n_points)
    fig = Figure(figsize=(6.0, 4.5), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(c["y"], c["exact"], "k-", lw=2, label=c["label"])
    ax.plot(c["y"], c["A"], "b:", lw=2, label="approximation A (clearance $b_b$)")
    ax.plot(c["y"], c["B"], "rs", ms=3, markevery=max(1, len(c["y"]) // 40),
            label=f"approximation B (clearance {c['b_factor']:.2f} $b_b$)")  # fmt: skip
    b_eq = c["tangent_clearance"]
    ax.plot(c["y"], c["tangent"], color="0.5", lw=0.8, ls="--",
            label=f"unit-slope tangent at $3b_b$ (meets axis at {b_eq:.2f} $b_b$)")  # fmt: skip
    ax.set_xlim(0.0, c["y"][-1])
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("$y_{gi} / b_{bi}$")
    ax.set_ylabel("$f_{bi}(y_{gi})$ (unit slope for $y > 3 b_{bi}$)")
    # the figure's title, not the axes': the paper reproduction puts the caption there, and
    # a second copy above the axes said the same again
    fig.suptitle("Fig. 3: exact and approximate bearing deflection functions")
    ax.grid(True, alpha=0.3)
    legend_clear(ax, ncols=1, fontsize=8)
    return fig
