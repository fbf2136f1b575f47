"""Result objects of continuation: :class:`Branch` and :class:`Bifurcation`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._enum import Status
from .._result import Result, new_axes, result_attrs

__all__ = ["Branch", "Bifurcation", "BIFURCATION_KINDS"]

#: kinds of detected points; "branch-point" is a simple branch point (pitchfork, mu = +1
#: without a fold), reported besides the three the issue names
BIFURCATION_KINDS = ("fold", "period-doubling", "neimark-sacker", "branch-point")


@dataclass
class Bifurcation:
    """A detected special point on a branch, located by secant/bisection on the arclength.

    Attributes
    ----------
    kind : str
        "fold", "period-doubling", "neimark-sacker" or "branch-point".
    parameter : str
        Name of the continuation parameter; ``value`` is its value at the point.
    value : float
    omega : float
        Omega_h at the point (= ``value`` when continuing in "omega").
    state : ndarray
        The unknowns at the point (HB coefficients, or the shooting state x(0)).
    multipliers : ndarray, complex
    index : int
        The point is between branch points ``index`` and ``index + 1``.
    eigenvector : ndarray or None
        For a period doubling: the real eigenvector of the monodromy for mu = -1.
    tangent : ndarray
        Branch tangent (unknowns, parameter) at the point.

    See Also
    --------
    Branch : holds them in ``bifurcations``.
    continue_branch : detects them.

    Examples
    --------
    >>> import geardyn as gd
    >>> br = gd.continue_branch(gd.shoot(gd.preset("fig17"), 1.58), "omega", 1.45, max_points=60)
    >>> [b.kind for b in br.bifurcations]
    ['period-doubling']
    >>> round(br.of("period-doubling")[0].value, 2)
    1.49
    """

    kind: str
    parameter: str
    value: float
    omega: float
    state: np.ndarray
    multipliers: np.ndarray
    index: int
    eigenvector: np.ndarray | None = None
    tangent: np.ndarray | None = None
    problem: object = field(default=None, repr=False)
    measures: dict = field(default_factory=dict, repr=False)

    def __repr__(self):
        return f"Bifurcation({self.kind!r}, {self.parameter}={self.value:.10g})"


@dataclass
class Branch(Result):
    """A continued branch of periodic solutions (harmonic balance or shooting).

    Attributes
    ----------
    parameter : str
        Continuation parameter ("omega" or a system parameter name).
    values : ndarray (n_points,)
        Parameter value of each point.
    states : ndarray (n_points, n_unknowns)
        HB coefficients (flattened (n_dof, 2H+1)) or shooting states x(0).
    stable : ndarray (n_points,) of bool
        All Floquet multipliers inside the unit circle.
    multipliers : ndarray (n_points, 2 n_dof) complex
    measures : dict of ndarray (n_points,)
        Response measures, e.g. "p_a" (half peak-to-peak, the paper's amplitude), "p_h1"
        (first-harmonic amplitude), "p_m" (mean), "p_rms", for each coordinate; also under
        the names of :func:`geardyn.measures` and sweeps ("y_g2a" = "y_g2_a", "p_mean" =
        "p_m"), so a branch and a sweep overlay with one name.
    bifurcations : list of Bifurcation
    kind : str
        "hb" or "shooting"; ``period`` is nu (HB) or n (shooting), in forcing periods.
    status : Status
        ``SUCCESS`` when the branch reached the stop value (``ok``), else why it stopped.
    stats : dict
        Counters of the run (points, corrector iterations, ...).

    See Also
    --------
    continue_branch : makes it.
    Bifurcation : its special points.

    Examples
    --------
    >>> import geardyn as gd
    >>> br = gd.continue_branch(gd.shoot(gd.preset("fig17"), 1.58), "omega", 1.6, max_points=20)
    >>> br.parameter, bool(br.stable.all()), br.measure("p_a").shape == br.values.shape
    ('omega', True, True)
    """

    parameter: str
    values: np.ndarray
    states: np.ndarray
    stable: np.ndarray
    multipliers: np.ndarray
    measures: dict
    bifurcations: list
    kind: str
    period: int
    system: object
    omega: np.ndarray
    status: Status
    stats: dict = field(default_factory=dict)
    problem: object = field(default=None, repr=False)

    def __len__(self):
        return len(self.values)

    def plot(self, measure: str = "p_a", ax=None):
        """``measure`` along the branch, stable segments solid, unstable dashed, bifurcations
        as dotted lines; the Figure (:func:`geardyn.plot.plot_branches` overlays branches)."""
        ax = new_axes(ax)
        for x, y, stable in self.segments(measure):
            ax.plot(x, y, "-" if stable else "--", color="tab:blue", lw=1.0)
        for b in self.bifurcations:
            ax.axvline(b.value, color="tab:red", ls=":", lw=0.8)
        ax.set_xlabel(self.parameter)
        ax.set_ylabel(measure)
        ax.set_title(f"{self.kind} branch, period {self.period}", fontsize=9)
        return ax.figure

    def of(self, kind: str) -> list:
        """The bifurcations of one kind, in branch order."""
        return [b for b in self.bifurcations if b.kind == kind]

    @property
    def folds(self) -> list:
        return self.of("fold")

    def measure(self, name: str) -> np.ndarray:
        try:
            return self.measures[name]
        except KeyError:
            avail = ", ".join(self.measures)
            raise KeyError(f"unknown measure {name!r}; available: {avail}") from None

    def segments(self, measure: str):
        """Runs of equal stability: list of (values, measure values, stable) for plotting."""
        y = self.measure(measure)
        out, start = [], 0
        for k in range(1, len(self) + 1):
            if k == len(self) or self.stable[k] != self.stable[start]:
                stop = min(k + 1, len(self))  # overlap one point so the curve is continuous
                out.append((self.values[start:stop], y[start:stop], bool(self.stable[start])))
                start = k
        return out

    def solution(self, i: int):
        """The HBSolution or PeriodicOrbit of point ``i``."""
        return self.problem.solution(self.states[i], self.values[i])  # type: ignore[attr-defined]

    def to_xarray(self):
        """``xarray.Dataset`` with dimensions ``point``, ``multiplier``, ``bifurcation``."""
        import xarray as xr

        data = {
            "stable": ("point", self.stable.astype(bool)),
            "omega": ("point", np.asarray(self.omega, dtype=float)),
            "multiplier_abs": (("point", "multiplier"), np.abs(self.multipliers)),
            "multiplier_angle": (("point", "multiplier"), np.angle(self.multipliers)),
            "bifurcation_kind": (
                "bifurcation",
                np.array([b.kind for b in self.bifurcations], dtype=str),
            ),
            "bifurcation_value": (
                "bifurcation",
                np.array([b.value for b in self.bifurcations], dtype=float),
            ),
        }
        for k, v in self.measures.items():
            if k not in SWEEP_NAMES:  # one variable per quantity (the aliases are not written)
                data[k] = ("point", np.asarray(v, dtype=float))
        name = self.parameter if self.parameter != "omega" else "parameter_omega"
        ds = xr.Dataset(data, coords={name: ("point", self.values)})
        ds.attrs.update(result_attrs("Branch", self.system, self.status, extra={
            "parameter": self.parameter, "kind": self.kind, "period": int(self.period)}))
        from .._io import label_cf

        return label_cf(ds, {
            "stable": "1 where the orbit is stable (Floquet multipliers inside the unit circle)",
            "omega": "dimensionless excitation frequency Omega_h", name: self.parameter,
            "multiplier_abs": "modulus of the Floquet multipliers",
            "multiplier_angle": "argument of the Floquet multipliers",
            "bifurcation_kind": "kind of bifurcation (fold, period-doubling, Neimark-Sacker)",
            "bifurcation_value": f"{self.parameter} at the bifurcation",
        }, {"multiplier_angle": "rad"})  # fmt: skip

    def __repr__(self):
        bif = ", ".join(f"{b.kind}@{b.value:.6g}" for b in self.bifurcations)
        return (
            f"Branch({self.kind}, period={self.period}, {self.parameter} in "
            f"[{np.min(self.values):.6g}, {np.max(self.values):.6g}], {len(self)} points, "
            f"bifurcations=[{bif}], status={self.status.name})"
        )


#: the aliases :func:`with_sweep_names` adds
SWEEP_NAMES = frozenset({"y_g1a", "y_g2a", "p_mean", "y_g1_mean", "y_g2_mean"})


def with_sweep_names(out: dict) -> dict:
    """Add the :data:`geardyn.MEASURE_NAMES` spelling of each branch measure: ``y_g1_a`` ->
    ``y_g1a``, ``<q>_m`` -> ``<q>_mean`` (``p_a`` and ``dte_a`` are spelt alike)."""
    for k in list(out):
        if k.endswith("_a") and k[:-2] in ("y_g1", "y_g2"):
            out.setdefault(k[:-2] + "a", out[k])
        elif k.endswith("_m"):
            out.setdefault(k[:-2] + "_mean", out[k])
    return out
