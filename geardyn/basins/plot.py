"""Figures of basin results: :func:`plot_basins`, :func:`plot_attractor_scan`."""

from __future__ import annotations

import numpy as np

from ..plot._style import legend_clear

__all__ = ["plot_basins", "plot_attractor_scan", "attractor_colors"]

_FAILED_COLOR = "#000000"
#: colours of the attractors in label order (qualitative, colour-blind safe)
_PALETTE = ("#4c72b0", "#dd8452", "#55a868", "#c44e52", "#8172b3", "#937860", "#da8bc3",
            "#8c8c8c", "#ccb974", "#64b5cd")  # fmt: skip
_LABEL = {"p": r"$p$", "p_dot": r"$\dot p$", "y_g1": r"$y_{g1}$", "y_g2": r"$y_{g2}$",
          "y_g1_dot": r"$\dot y_{g1}$", "y_g2_dot": r"$\dot y_{g2}$"}  # fmt: skip


def attractor_colors(n: int) -> list:
    return [_PALETTE[i % len(_PALETTE)] for i in range(n)]


def _new_axes(ax, **kw):
    if ax is not None:
        return ax.figure, ax
    from matplotlib.figure import Figure

    fig = Figure(figsize=kw.get("figsize", (6.4, 5.2)), layout="constrained")
    return fig, fig.add_subplot()


def plot_basins(b, ax=None, *, points: bool = True):
    """Basins of a :class:`~geardyn.Basins` coloured by attractor (black: escape / failed),
    each attractor's Poincare points overlaid in the grid plane, a legend with the basin
    fractions. Returns the Figure."""
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    fig, ax = _new_axes(ax)
    K = len(b.attractors)
    colors = [_FAILED_COLOR] + attractor_colors(K)
    cmap = ListedColormap(colors)
    norm = BoundaryNorm(np.arange(-1.5, K), cmap.N)
    ax.pcolormesh(b.x, b.y, b.labels, cmap=cmap, norm=norm, shading="nearest",
                  rasterized=True)  # fmt: skip
    jx = b.system.state_names.index(b.x_name)
    jy = b.system.state_names.index(b.y_name)
    handles: list = []
    for a, c in zip(b.attractors, colors[1:]):
        handles.append(Patch(color=c, label=a.describe()))
        if points:
            ax.plot(a.points[:, jx], a.points[:, jy], "o" if a.periodic else ".",
                    ms=6 if a.periodic else 1.5, mfc="white" if a.periodic else c,
                    mec="k", mew=0.8, ls="none")  # fmt: skip
    failed = b.fractions.get(-1, 0.0)
    if failed:
        handles.append(Patch(color=_FAILED_COLOR, label=f"escape / failed ({100 * failed:.1f} %)"))
    if points and K:
        handles.append(Line2D([], [], marker="o", mfc="white", mec="k", ls="none",
                              label="attractor Poincare points"))  # fmt: skip
    ax.set_xlim(b.x[0], b.x[-1])
    ax.set_ylim(b.y[0], b.y[-1])
    ax.set_xlabel(_LABEL.get(b.x_name, b.x_name) + " at t = 0")
    ax.set_ylabel(_LABEL.get(b.y_name, b.y_name) + " at t = 0")
    ax.set_title(rf"Basins of attraction, $\Omega_h$ = {b.omega:g} ({b.system.name or 'system'})",
                 fontsize=10)  # fmt: skip
    # the basins fill the axes: the legend goes beside them, never over a basin
    ax.legend(handles=handles, fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.13),
              ncols=2, borderaxespad=0.0)  # fmt: skip
    return fig


_KIND_MARK = {"harmonic": "s", "period-one-nonharmonic": "^", "subharmonic": "o",
              "quasi-periodic": "D", "chaotic": "*"}  # fmt: skip


def plot_attractor_scan(scan, observable: str | None = None, axes=None):
    """Coexisting attractors over Omega: top, the alternating amplitude of ``observable``
    on each attractor (marker by class, size by basin fraction); below it, the number of
    attractors found and their basin fractions stacked. Returns the Figure."""
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    if axes is None:
        fig = Figure(figsize=(7.0, 5.6), layout="constrained")
        top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    else:
        top, bottom = axes
        fig = top.figure
    names = scan.system.state_names
    obs = observable or ("p" if "p" in names else names[0])
    j = names.index(obs)
    w = scan.omega
    dw = float(np.min(np.diff(w))) if len(w) > 1 else 0.05
    for i, atts in enumerate(scan.attractors):
        base = 0.0
        for a in atts:
            top.scatter([w[i]], [a.amplitude[j]], marker=_KIND_MARK.get(a.kind, "x"),
                        s=12 + 60 * a.fraction, facecolors="none" if a.periodic else "C3",
                        edgecolors="k" if a.periodic else "C3", linewidths=0.8)  # fmt: skip
            bottom.bar(w[i], a.fraction, width=0.8 * dw, bottom=base,
                       color=_KIND_COLOR.get(a.kind, "#bbbbbb"), edgecolor="k",
                       linewidth=0.3)  # fmt: skip
            base += a.fraction
        if scan.failed[i]:
            bottom.bar(w[i], scan.failed[i], width=0.8 * dw, bottom=base, color="k")
    for i in range(len(w)):  # the number of coexisting attractors above each bar
        bottom.text(w[i], 1.02, str(int(scan.count[i])), ha="center", va="bottom", fontsize=7)
    top.set_ylabel(_LABEL.get(obs, obs)[:-1] + r"_a$" if obs in _LABEL else f"{obs} amplitude")
    bottom.set_ylabel("basin fraction\n(count above)")
    bottom.set_ylim(0, 1.15)
    bottom.set_xlabel(r"$\Omega_h$")
    hs = [Line2D([], [], marker=m, ls="none", mfc="none", mec="k", label=k)
          for k, m in _KIND_MARK.items()]  # fmt: skip
    legend_clear(top, hs, ncols=3)
    from matplotlib.patches import Patch

    seen = sorted({a.kind for atts in scan.attractors for a in atts}, key=list(_KIND_COLOR).index)
    legend_clear(bottom, [Patch(color=_KIND_COLOR[k], label=k) for k in seen]
                 + ([Patch(color="k", label="escape / failed")] if np.any(scan.failed) else []),
                 ncols=3)  # fmt: skip
    top.set_title(f"Coexisting attractors from {scan.samples} random starts per frequency "
                  f"({scan.system.name or 'system'})", fontsize=10)  # fmt: skip
    return fig


_KIND_COLOR = {"harmonic": "#4c72b0", "period-one-nonharmonic": "#55a868",
               "subharmonic": "#dd8452", "quasi-periodic": "#8172b3", "chaotic": "#c44e52"}
