"""2-D regime maps over any two parameters (e.g. Omega_h x F_m, Omega_h x k-hat).

Each cell is one steady state, coloured by its class (section 5.1), with the largest
Lyapunov exponent, the period and the contact (impact) regime of every clearance element as
further layers.

Initial conditions (documented choice): by default every cell starts from zero initial
conditions, as the paper's Fig. 17 does, so cells are independent tasks (perfectly parallel,
and a cell's result never depends on its neighbours or on the grid). With
``warm_start="rows"`` each row (fixed y) is an up sweep in x with warm starts, one task per
row: the map then shows the attractor reached by slowly increasing x, which is where the
jumps of the frequency-response figures sit.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._defaults import STEADY_TRANSIENT, SWEEP_PERIODS
from .._result import Result, new_axes
from .._validate import ParameterError
from ..analysis import CLASSES, MEASURE_NAMES, REGIMES
from ..model.system import COORDINATES, GearRotorSystem
from . import params as P
from ._dataset import attrs_for, point_dataset
from ._task import Settings, Task, blank_arrays
from .engine import execute
from .sweep import _check_y0, _defaults, check_on_point, check_system, study_settings

#: the solver keywords of regime_map() (checked against its ``settings``)
_OPTIONS = ("transient", "periods", "per_period", "n_keep", "method", "tangent", "classify")

__all__ = ["RegimeMap", "regime_map"]


@dataclass
class RegimeMap(Result):
    """Result of :func:`regime_map`; arrays have leading axes (y, x).

    Attributes
    ----------
    x, y : tuple (name, values)
    data : dict of ndarray
        As :attr:`Sweep.data` with leading axes (ny, nx).
    reason : ndarray of str, shape (ny, nx)

    See Also
    --------
    regime_map : makes it.
    Sweep : the one-parameter result.

    Examples
    --------
    >>> import geardyn as gd
    >>> rm = gd.regime_map(gd.preset("fig17"), ("omega", [1.55, 1.6]), ("Fah", [0.05, 0.1]),
    ...                    periods=16, transient=100, workers=1, progress=False)
    >>> rm.x[0], rm.y[0], sum(rm.counts().values())
    ('omega', 'Fah', 4)
    """

    system: GearRotorSystem
    x: tuple
    y: tuple
    data: dict
    reason: np.ndarray
    settings: Settings
    warm_start: str | None
    fixed: dict
    stats: dict = field(default_factory=dict)

    @property
    def kinds(self) -> np.ndarray:
        """Class name of every cell, shape (ny, nx)."""
        return np.array(CLASSES)[self.data["kind"]]

    @property
    def lyapunov(self) -> np.ndarray:
        return self.data["lyapunov"]

    @property
    def status(self) -> np.ndarray:
        """:class:`geardyn.Status` code of every cell, shape (ny, nx); ``ok`` is the boolean
        array of ``SUCCESS``."""
        return np.asarray(self.data["status"])

    def plot(self, layer: str = "class", ax=None):
        """The map coloured by the class code or the Lyapunov exponent (``layer``), failed
        cells blank; the Figure (:func:`geardyn.plot.plot_regime_map` adds the legend and
        the impact regimes)."""
        if layer not in ("class", "lyapunov"):
            raise ParameterError(f"`layer` must be 'class' or 'lyapunov' (got {layer!r}).")
        ax = new_axes(ax)
        z = self.data["kind"] if layer == "class" else self.lyapunov
        z = np.where(self.ok, z, np.nan)
        (xn, xv), (yn, yv) = self.x, self.y
        mesh = ax.pcolormesh(xv, yv, z, shading="auto")
        ax.figure.colorbar(mesh, ax=ax, label="class code (CLASSES)" if layer == "class"
                           else "largest Lyapunov exponent")  # fmt: skip
        ax.set_xlabel(xn)
        ax.set_ylabel(yn)
        return ax.figure

    def regime(self, element: str = "p") -> np.ndarray:
        """Contact regime names of one element ("p", "y_g1", "y_g2"), "n/a" where none."""
        if element not in COORDINATES:
            raise ParameterError(f"`element` must be one of {', '.join(COORDINATES)} "
                                 f"(got {element!r}).")  # fmt: skip
        names = np.array(list(REGIMES) + ["n/a"])
        return names[self.data["regime"][..., COORDINATES.index(element)]]

    def measure(self, name: str) -> np.ndarray:
        if name not in MEASURE_NAMES:
            raise ParameterError(
                f"unknown measure {name!r}; available: {', '.join(MEASURE_NAMES)}."
            )
        return self.data["measures"][..., MEASURE_NAMES.index(name)]

    def counts(self) -> dict:
        kinds = np.where(self.ok, self.kinds, "failed")
        u, c = np.unique(kinds, return_counts=True)
        return {str(k): int(n) for k, n in zip(u, c)}

    def to_xarray(self):
        """Dataset with dimensions (y name, x name, sample, state); see :meth:`Sweep.to_xarray`."""
        (xn, xv), (yn, yv) = self.x, self.y
        ds = point_dataset(self.data, self.reason, (yn, xn), {yn: yv, xn: xv})
        ds.attrs.update(attrs_for(self.system, self.settings, {
            "study_kind": "map", "x": xn, "y": yn, "warm_start": self.warm_start or "none",
            **{f"fixed_{k}": v for k, v in self.fixed.items()}}, result="RegimeMap",
            status=self.status))  # fmt: skip
        return ds

    def __repr__(self):
        return (f"RegimeMap({self.y[0]} x {self.x[0]}: {self.y[1].size} x {self.x[1].size}, "
                f"{self.counts()})")  # fmt: skip


def _axis(label, spec):
    if not (isinstance(spec, tuple | list) and len(spec) == 2 and isinstance(spec[0], str)):
        raise ParameterError(f"`{label}` must be a (parameter name, values) pair, e.g. "
                             f"('omega', np.linspace(0.2, 2, 50)) (got {spec!r}).")  # fmt: skip
    name = P.check_parameter(spec[0])
    return name, P.parse_values(name, spec[1])


def map_tasks(system, x, y, fixed, settings, warm_start, y0=None):
    """Tasks of a map: one per cell (cold) or one per row (``warm_start="rows"``)."""
    check_system(system)
    if warm_start not in (None, False, "rows"):
        raise ParameterError(f"`warm_start` must be None/False (independent cells) or 'rows' "
                             f"(got {warm_start!r}).")  # fmt: skip
    (xn, xv), (yn, yv) = x, y
    if xn == yn:
        raise ParameterError(f"`x` and `y` must be different parameters (both {xn!r}).")
    for k in fixed:
        P.check_parameter(k)
        if k in (xn, yn):
            raise ParameterError(f"`{k}` is a map axis; do not also fix it.")
    fixed = {k: P.finite_scalar(k, v) for k, v in fixed.items()}
    if not any(f in (xn, yn, *fixed) for f in P.FREQUENCY_NAMES):
        raise ParameterError("a map over two other parameters needs a fixed `omega` (or "
                             "`rpm`, `hz`).")  # fmt: skip
    P.check_one_frequency((xn, yn, *fixed), "a map")
    base, w, wT = system, fixed.get("omega"), fixed.get("omega_T")
    late = [(k, v) for k, v in fixed.items() if k in P.SI_FREQUENCIES]
    for k, v in fixed.items():
        if k not in P.SOLVER_PARAMETERS + P.SI_FREQUENCIES:
            base, w, wT = P.apply(base, w, wT, k, v)
    y0 = _check_y0(base, y0)
    tasks = []
    y_late = yn in P.SI_FREQUENCIES  # (rpm / Hz converted last, with each cell's system)
    for iy, vy in enumerate(yv):
        row_sys, row_w, row_wT = (base, w, wT) if y_late else P.apply(base, w, wT, yn, vy)
        cell = [(yn, vy)] if y_late else []
        pts = [P.apply_changes(row_sys, row_w, row_wT, [(xn, vx), *cell, *late]) for vx in xv]
        if warm_start == "rows":
            tasks.append(Task(f"row-{iy:05d}", tuple(pts), settings, True, y0))
        else:
            tasks += [Task(f"cell-{iy:05d}-{ix:05d}", (p,), settings, False, y0)
                      for ix, p in enumerate(pts)]  # fmt: skip
    return base, fixed, tasks


def regime_map(system: GearRotorSystem, x, y, *, warm_start=None, transient: int = STEADY_TRANSIENT,
               periods: int = SWEEP_PERIODS, per_period: int = 64, n_keep: int | None = 8,
               method: str = "auto", tangent: bool = True, classify: bool = True, y0=None,
               settings: Settings | None = None, workers: int | None = None, scheduler=None,
               executor=None, store=None, progress: bool = True, on_point=None,
               **fixed) -> RegimeMap:  # fmt: skip
    """Classify the steady state on a grid of two parameters.

    Parameters
    ----------
    x, y : (str, values)
        Axis parameter names (any of :func:`geardyn.study.params.allowed_parameters`,
        e.g. ``"omega"``, ``"Fm"``, ``"k_hat"``) and their values (array or ``{"start",
        "stop", "num"}``).
    warm_start : None or "rows"
        None (default): every cell from zero initial conditions (independent cells);
        ``"rows"``: each row an up sweep in x with warm starts.
    **fixed
        Fixed parameters, e.g. ``omega=1.2`` when neither axis is ``omega``.
    transient, periods, per_period, n_keep, method, tangent, classify, settings, y0
        As in :func:`geardyn.sweep` (``n_keep`` defaults to 8 Poincare samples per cell; a
        keyword that conflicts with ``settings`` is refused).
    workers, scheduler, executor, store, progress
        As in :func:`geardyn.sweep`.
    on_point : callable, optional
        ``on_point(iy, ix, row, reason)`` for each cell as it finishes, as in
        :func:`geardyn.sweep`.

    Returns
    -------
    RegimeMap

    See Also
    --------
    RegimeMap : the result.
    sweep : one parameter.

    Examples
    --------
    >>> import geardyn as gd
    >>> rm = gd.regime_map(gd.preset("fig17"), ("omega", [1.55, 1.6]), ("Fah", [0.05, 0.1]),
    ...                    periods=16, transient=100, workers=1, progress=False)
    >>> rm.kinds.shape
    (2, 2)
    """
    x, y = _axis("x", x), _axis("y", y)
    P.check_cells(x[1].size, y[1].size)  # before a task is built
    check_on_point(on_point)
    s = study_settings(settings, _defaults(regime_map, _OPTIONS), transient=transient,
                       periods=periods, per_period=per_period, n_keep=n_keep, method=method,
                       tangent=tangent, classify=classify)  # fmt: skip
    base, fixed, tasks = map_tasks(system, x, y, fixed, s, warm_start, y0)
    manifest = {"kind": "map", "x": [x[0], x[1].tolist()], "y": [y[0], y[1].tolist()],
                "fixed": fixed, "warm_start": warm_start, "settings": s.to_dict(),
                "system": base.parameters()}  # fmt: skip
    results, stats = execute(tasks, store=store, workers=workers, scheduler=scheduler,
                             executor=executor, progress=progress, manifest=manifest,
                             label=f"map {y[0]} x {x[0]}",
                             on_point=on_point and _cell_hook(on_point))  # fmt: skip
    data, reason = _assemble(results, x[1].size, y[1].size, warm_start == "rows")
    return RegimeMap(base, x, y, data, reason, s, warm_start or None, fixed, stats)


def _assemble(results, nx, ny, rows):
    data, reason = None, np.empty((ny, nx), dtype=object)
    for iy in range(ny):
        for ix in range(nx):
            if rows:
                r, k = results[f"row-{iy:05d}"], ix
            else:
                r, k = results[f"cell-{iy:05d}-{ix:05d}"], 0
            if data is None:
                data = blank_arrays((ny, nx), r.arrays)
            for a, v in r.arrays.items():
                if a in data:  # (a field unknown to the first result is dropped)
                    data[a][iy, ix] = v[k]
            reason[iy, ix] = r.reason[k]
    return data, reason.astype(str)


def _cell_hook(on_point):
    """The engine's ``on_point(key, i, row, reason)`` as ``on_point(iy, ix, row, reason)``."""
    def hook(key, i, row, reason):
        parts = key.split("-")  # "row-IY" (warm rows) or "cell-IY-IX"
        iy, ix = (int(parts[1]), i) if parts[0] == "row" else (int(parts[1]), int(parts[2]))
        on_point(iy, ix, row, reason)
    return hook
