"""Steady-state figures in the layout of Figs 11-18 of Kahraman & Singh (1991).

One row per observable, four panels: (a) time history, (b) phase plane with the Poincare
points overlaid, (c) Poincare map, (d) FFT amplitude spectrum (log amplitude, frequency in
units of Omega_h). The title gives the class and its evidence (:func:`geardyn.classify`).
Built from result objects only (a :class:`~geardyn.integrate.Trajectory` and optionally its
:class:`~geardyn.analysis.SteadyState`), without pyplot.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .._validate import GeardynError, ParameterError, check_int
from ..analysis.spectrum import amplitude_spectrum
from ._style import axis_label

__all__ = ["plot_trajectory"]

def _window(n_periods: int, period: int | None, show: int | None) -> int:
    if show is not None:
        return min(check_int("show_periods", show, minimum=1), n_periods)
    base = 10 if period is None else max(10, 4 * period)
    return min(base, n_periods)


def plot_trajectory(
    trajectory,
    steady=None,
    *,
    observables=None,
    show_periods: int | None = None,
    max_frequency: float = 4.0,
    figsize=None,
    title: str | None = None,
) -> Figure:
    """Time history, phase plane, Poincare map and spectrum of each observable (Figs 11-18).

    Parameters
    ----------
    trajectory : Trajectory
        With dense samples (``save=SaveAt(per_period=n)``).
    steady : SteadyState, optional
        Its class and evidence go into the title (computed by :func:`geardyn.classify` if
        not given).
    observables : sequence of str, optional
        Coordinates, one row each (default: the active displacements, ``p`` first).
    show_periods : int, optional
        Forcing periods in the time history (default max(10, 4 n); the phase plane shows up
        to 200 periods).
    max_frequency : float
        Upper limit of the spectrum axis, in units of Omega_h.
    figsize : tuple, optional
    title : str, optional
        First line of the figure title (default: the system's name and Omega_h); the class
        and its evidence follow on the next lines.

    Returns
    -------
    matplotlib.figure.Figure
    """
    tr = trajectory
    if tr.dense.shape[0] == 0:
        raise GeardynError(
            "plot_trajectory needs dense samples; simulate with save=SaveAt(per_period=N)."
        )
    dofs = tr.system.dofs
    if observables is None:
        observables = ("p",) + tuple(d for d in dofs if d != "p")
    for name in observables:
        if name not in dofs:
            raise ParameterError(
                f"`observables` must name active coordinates {', '.join(dofs)} (got {name!r})."
            )
    if steady is None:
        from ..analysis.classify import classify

        steady = classify(tr)
    K = tr.n_periods
    n = tr.dense.shape[0] // K
    rows = len(observables)
    fig = Figure(figsize=figsize or (15, 3.3 * rows + 0.9), layout="constrained")
    axes = fig.subplots(rows, 4, squeeze=False)
    show = _window(K, steady.period, show_periods)
    phase_k = min(K, 200)
    tau = (tr.t - tr.t0) / tr.T
    for row, name in enumerate(observables):
        x, v = tr.coordinate(name), tr.coordinate(f"{name}_dot")
        i = tr.state_names.index(name)
        px, pv = tr.poincare[:, i], tr.poincare[:, i + len(dofs)]
        ax = axes[row]
        sl = slice((K - show) * n, None)
        ax[0].plot(tau[sl], x[sl], lw=0.8)
        sym, rate = axis_label(name), axis_label(f"{name}_dot")
        ax[0].set(xlabel="$t / t_p$ (forcing periods)", ylabel=sym)
        ax[0].set_title(f"({chr(97 + 4 * row)}) time history")
        ps = slice((K - phase_k) * n, None)
        ax[1].plot(x[ps], v[ps], lw=0.5, alpha=0.7)
        ax[1].plot(px[-phase_k:], pv[-phase_k:], "o", ms=3, color="C3")
        ax[1].set(xlabel=sym, ylabel=rate)
        ax[1].set_title(f"({chr(98 + 4 * row)}) phase plane, Poincaré points")
        ax[2].plot(px, pv, ".", ms=2 if K > 100 else 4, color="C3")
        # the orbit's region, not the points' own: the points of a period-n orbit agree to
        # round-off, and autoscaling them draws a 1e-13 cloud that looks like chaos
        ax[2].set(xlabel=sym, ylabel=rate, xlim=_limits(x[ps]),
                  ylim=_limits(v[ps]))  # fmt: skip
        ax[2].set_title(f"({chr(99 + 4 * row)}) Poincaré map, {K} periods")
        _spectrum_panel(ax[3], x, n, K, steady.period, max_frequency)
        ax[3].set_title(f"({chr(100 + 4 * row)}) spectrum of {sym}")
    head = title or f"{tr.system.name or 'system'}, $\\Omega_h$ = {tr.omega:g}"
    fig.suptitle(f"{head}\ngeardyn: {steady.label}; {steady.evidence()}", fontsize=10)
    return fig


def _limits(values, margin: float = 0.05) -> tuple[float, float]:
    """Axis limits around the range of ``values`` (a tiny range gets a unit-size window)."""
    lo, hi = float(np.min(values)), float(np.max(values))
    span = hi - lo
    if not span > 1e-9 * max(1.0, abs(lo), abs(hi)):
        span = max(1.0, abs(lo)) * 1e-3
        return lo - span, hi + span
    return lo - margin * span, hi + margin * span


def _spectrum_panel(ax, x, n, K, period, fmax):
    # whole multiples of the motion's period, so its lines m Omega_h / n are exact bins
    use = K if period is None else (K // period) * period
    f, a = amplitude_spectrum(x[-use * n :], n)
    keep = (f > 0) & (f <= fmax)
    a = a[keep]
    top = a.max() if a.size and a.max() > 0 else 1.0
    ax.semilogy(f[keep], np.maximum(a, 1e-10 * top), lw=0.8)
    ax.set(xlabel=r"frequency / $\Omega_h$", ylabel="amplitude", xlim=(0, fmax),
           ylim=(1e-6 * top, 2 * top))  # fmt: skip
