"""Frequency (or any parameter) sweeps with jumps, and bifurcation diagrams.

An *up* sweep runs the values in increasing order, a *down* sweep in decreasing order; with
``warm_start=True`` each point starts from the final state of the previous one
(``simulate(..., y0=previous.final_state)``), so a branch follows the attractor it is on until
that attractor disappears: this is what exposes the jumps and the coexisting solutions of
Figs 4-10 and 19-28 of Kahraman & Singh (1991). Both branches are kept, indexed by the same
(ascending) parameter values, so the hysteresis band is where they differ. With
``warm_start=False`` every point starts from zero initial conditions, as for Fig. 17; the
points are then independent (one task each, run in parallel) and "up" and "down" are the same
numbers, computed once.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field

import numpy as np

from .._defaults import STEADY_TRANSIENT, SWEEP_PERIODS
from .._result import Result, new_axes
from .._validate import ParameterError, check_choice
from ..analysis import CLASSES, MEASURE_NAMES
from ..model.system import GearRotorSystem
from . import params as P
from ._dataset import attrs_for, point_dataset
from ._task import STATE_NAMES, Settings, Task, blank_arrays
from .engine import execute

__all__ = ["Sweep", "Jump", "sweep", "BifurcationDiagram", "bifurcation_diagram",
           "settings_from", "OBSERVABLES"]  # fmt: skip

DIRECTIONS = ("up", "down", "both")
#: Poincare observables of a bifurcation diagram: state components, and dte = p + e
OBSERVABLES = STATE_NAMES + ("dte",)
_OMEGA_LONG = "dimensionless excitation frequency Omega_h (units of omega_n)"
#: the solver keywords of sweep() (checked against its ``settings``)
_SWEEP_OPTIONS = ("transient", "periods", "per_period", "n_keep", "method", "tangent",
                  "classify", "settle")
_SETTING_KEYS = ("transient", "periods", "per_period", "n_keep", "method", "tangent",
                 "classify", "rtol", "atol", "max_events", "chatter", "settle")  # fmt: skip


def check_settings(settings) -> Settings | None:
    """``settings`` of a study call: None or a :class:`Settings` (a dict or anything else
    reached ``settings.to_dict()`` as an AttributeError)."""
    if settings is not None and not isinstance(settings, Settings):
        raise ParameterError(
            f"`settings` must be a geardyn.study.Settings or None (got "
            f"{type(settings).__name__} {settings!r:.60}); or pass the solver options as "
            "keywords (transient=..., periods=...)."
        )
    return settings


def check_on_point(on_point):
    """``on_point`` of a study call: None or a callable (an int was called in a worker, a
    TypeError mid-study)."""
    if on_point is not None and not callable(on_point):
        raise ParameterError(f"`on_point` must be a callable or None (got "
                             f"{type(on_point).__name__} {on_point!r:.40}).")  # fmt: skip
    return on_point


def settings_from(settings=None, **kw) -> Settings:
    """A :class:`Settings` from keyword options (unknown ones refused)."""
    check_settings(settings)
    for k in kw:
        if k not in _SETTING_KEYS:
            raise ParameterError(
                f"unknown option `{k}`; solver options: {', '.join(_SETTING_KEYS)}."
            )
    base = {} if settings is None else settings.to_dict()
    return Settings(**{**base, **kw})


def study_settings(settings, defaults: dict, **given) -> Settings:
    """The settings of a study call from ``settings`` and its solver keywords ``given``
    (whose defaults, in the call's signature, are ``defaults``).

    Without ``settings``: the keywords. With it: ``settings``, and a keyword given a value
    other than its default that differs from the one in ``settings`` is refused, naming
    both (never silently ignored, as it was: ``sweep(settings=s, transient=5000)`` ran
    ``s.transient``). Refused rather than merged because either merge rule would override a
    value the caller wrote down: a keyword left at its default cannot be told from one not
    given, so "keywords win" would reset ``settings`` to the defaults, and "settings win" is
    the silent ignoring itself.
    """
    if settings is None:
        return settings_from(**given)
    check_settings(settings)
    have = settings.to_dict()
    for k, v in given.items():
        if k in defaults and v != defaults[k] and v != have.get(k):
            raise ParameterError(
                f"`{k}`={v!r} conflicts with `settings.{k}`={have.get(k)!r}; give each solver "
                f"option once: in the Settings (Settings(..., {k}={v!r})) or as keywords "
                "without `settings`."
            )
    return settings


def _defaults(func, names) -> dict:
    sig = inspect.signature(func).parameters
    return {k: sig[k].default for k in names}


@dataclass(frozen=True)
class Jump:
    """A jump of one branch: between ``values[i_from]`` and ``values[i_to]`` (adjacent).

    See Also
    --------
    Sweep.jumps : finds them.
    Sweep.hysteresis : where the branches differ.

    Examples
    --------
    >>> import numpy as np
    >>> import geardyn as gd
    >>> sw = gd.sweep(gd.preset("fig6a"), np.linspace(0.3, 0.7, 21), periods=16, transient=200,
    ...               workers=1, progress=False)
    >>> [(j.direction, round(float(j.at[0]), 2), round(float(j.at[1]), 2))
    ...  for j in sw.jumps("y_g2a")]
    [('up', 0.4, 0.42), ('down', 0.38, 0.36)]
    """

    direction: str
    measure: str
    at: tuple  # (value before, value after) in the direction of travel
    before: float
    after: float

    def __str__(self):
        return (f"{self.direction} jump of {self.measure} between {self.at[0]:.6g} and "
                f"{self.at[1]:.6g}: {self.before:.4g} -> {self.after:.4g}")  # fmt: skip


@dataclass
class Sweep(Result):
    """Result of :func:`sweep`: every point's measures, class, regimes and status per branch.

    Attributes
    ----------
    parameter : str
        The swept name (``"omega"``, ``"Fm"``, ``"k_hat"``, ...).
    values : ndarray, shape (n,)
        Ascending; branch arrays are indexed by it for both directions.
    directions : tuple of str
        ``("up",)``, ``("down",)`` or ``("up", "down")``.
    data : dict of ndarray
        Per-point arrays with leading axes (direction, value): ``measures`` (...,
        len(MEASURE_NAMES)), ``kind`` (index into CLASSES), ``period``, ``lyapunov``,
        ``status``, ``regime`` (..., 3: codes per y_g1, y_g2, p), ``poincare`` (..., n_keep,
        6), ``final_state`` (..., 6), ...
    reason : ndarray of str, shape (n_dir, n)
    systems : list of GearRotorSystem
        The system of each value (the same for solver-level parameters).
    stats : dict
        Tasks loaded from a store / computed, workers, elapsed seconds.

    See Also
    --------
    sweep : makes it.
    Jump : a jump of one branch.

    Examples
    --------
    >>> import geardyn as gd
    >>> sw = gd.sweep(gd.preset("fig17"), [1.55, 1.6], direction="up", periods=16,
    ...               transient=100, workers=1, progress=False)
    >>> sw.parameter, sw.values.tolist(), sw.counts()
    ('omega', [1.55, 1.6], {'up': {'harmonic': 2}})
    """

    system: GearRotorSystem
    parameter: str
    values: np.ndarray
    directions: tuple
    data: dict
    reason: np.ndarray
    settings: Settings
    warm_start: bool
    fixed: dict
    systems: list = field(repr=False, default_factory=list)
    stats: dict = field(default_factory=dict)
    #: omega of each value when the frequency was given in rpm or Hz (else None)
    omegas: np.ndarray | None = field(repr=False, default=None)

    # -- access ------------------------------------------------------------------------------
    def _d(self, direction: str) -> int:
        if direction not in self.directions:
            raise ParameterError(
                f"`direction` {direction!r} is not in this sweep; it has "
                f"{', '.join(self.directions)}."
            )
        return self.directions.index(direction)

    def measure(self, name: str, direction: str | None = None) -> np.ndarray:
        """A measure (key of :data:`MEASURE_NAMES`) along one branch, shape (n,)."""
        if name not in MEASURE_NAMES:
            raise ParameterError(
                f"unknown measure {name!r}; available: {', '.join(MEASURE_NAMES)}."
            )
        d = self._d(direction or self.directions[0])
        return self.data["measures"][d, :, MEASURE_NAMES.index(name)]

    def kinds(self, direction: str | None = None) -> np.ndarray:
        """Class names along one branch, shape (n,)."""
        return np.array(CLASSES)[self.data["kind"][self._d(direction or self.directions[0])]]

    def poincare(self, observable: str = "p", direction: str | None = None) -> np.ndarray:
        """Poincare samples of an observable (:data:`OBSERVABLES`), shape (n, n_keep)."""
        check_choice("observable", observable, OBSERVABLES)
        d = self._d(direction or self.directions[0])
        pc = self.data["poincare"][d]
        if observable == "dte":
            # the sections are at t = k T: every harmonic of e(t) is at its phase there
            e = np.array([float(s.static_te(0.0, 1.0)) for s in self.systems])
            return pc[:, :, STATE_NAMES.index("p")] + e[:, None]
        return pc[:, :, STATE_NAMES.index(observable)]

    @property
    def status(self) -> np.ndarray:
        """:class:`geardyn.Status` code of every point, shape (n_dir, n); ``ok`` is the
        boolean array of ``SUCCESS`` (points that finished)."""
        return np.asarray(self.data["status"])

    def plot(self, measure: str = "p_a", ax=None):
        """``measure`` against the parameter, one line per direction, finished points only;
        the Figure (:func:`geardyn.plot.plot_response` marks the classes and the linear
        response)."""
        ax = new_axes(ax)
        for d, name in enumerate(self.directions):
            y = np.where(self.ok[d], self.measure(measure, name), np.nan)
            ax.plot(self.values, y, ".-", ms=3, lw=0.8, label=name)
        ax.set_xlabel(self.parameter)
        ax.set_ylabel(measure)
        ax.legend(fontsize=8)
        return ax.figure

    def counts(self) -> dict:
        """``{direction: {class: count}}``; failed points counted as ``"failed"``."""
        out = {}
        for d, name in enumerate(self.directions):
            kinds = np.array(CLASSES)[self.data["kind"][d]]
            c: dict[str, int] = {}
            for k, ok in zip(kinds, self.ok[d]):
                key = str(k) if ok else "failed"
                c[key] = c.get(key, 0) + 1
            out[name] = c
        return out

    # -- hysteresis and jumps ----------------------------------------------------------------
    def hysteresis(self, measure: str = "p_a", rtol: float = 0.02) -> np.ndarray:
        """Where the up and down branches differ: ``|up - down| > rtol * max |measure|``.

        Needs both directions; shape (n,) of bool.
        """
        up, down = self.measure(measure, "up"), self.measure(measure, "down")
        both = np.abs(np.concatenate([up, down]))
        scale = np.nanmax(both) if np.isfinite(both).any() else 0.0  # (all failed: no band)
        with np.errstate(invalid="ignore"):
            return np.abs(up - down) > rtol * scale

    def jumps(self, measure: str = "p_a", rtol: float = 0.02) -> list[Jump]:
        """Jumps of each branch.

        With both directions (the physical definition): each contiguous band where the
        branches differ (:meth:`hysteresis`) is a pair of coexisting solutions; the up branch
        jumps where it leaves the band at its top, the down branch where it leaves it at its
        bottom. With one direction only, a heuristic: a step between neighbours larger than
        20 % of the branch's range and 3 times both neighbouring steps.
        """
        v = self.values
        out = []
        if set(self.directions) == {"up", "down"} and self.warm_start:
            band = self.hysteresis(measure, rtol)
            up, down = self.measure(measure, "up"), self.measure(measure, "down")
            i = 0
            while i < v.size:
                if not band[i]:
                    i += 1
                    continue
                j = i
                while j + 1 < v.size and band[j + 1]:
                    j += 1
                if j + 1 < v.size:
                    out.append(Jump("up", measure, (v[j], v[j + 1]), up[j], up[j + 1]))
                if i > 0:
                    out.append(Jump("down", measure, (v[i], v[i - 1]), down[i], down[i - 1]))
                i = j + 1
            return out
        for name in self.directions:
            m = self.measure(measure, name)
            dm = np.abs(np.diff(m))
            if not np.isfinite(m).any():  # every point of the branch failed: no jumps
                continue
            rng = np.nanmax(m) - np.nanmin(m)
            for k in range(dm.size):
                nb = max(dm[k - 1] if k > 0 else 0.0, dm[k + 1] if k + 1 < dm.size else 0.0)
                if dm[k] > 0.2 * rng and dm[k] > 3 * nb:
                    a, b = (k, k + 1) if name == "up" else (k + 1, k)
                    out.append(Jump(name, measure, (v[a], v[b]), m[a], m[b]))
        return out

    # -- output ------------------------------------------------------------------------------
    def to_xarray(self):
        """The sweep as an :class:`xarray.Dataset`.

        Dimensions ``direction``, the parameter (e.g. ``omega``), ``sample`` (Poincare
        samples), ``state``; variables: every measure, ``class`` (int code, CF
        ``flag_values``/``flag_meanings``), ``period``, ``lyapunov``, ``status``,
        ``regime_<element>``, ``poincare``, ``final_state``, ``reason``, ...; attributes:
        every system parameter (``param_*``), the solver settings (``setting_*``), the
        sweep options and ``geardyn_version``. Save with
        ``ds.to_netcdf(path, engine="h5netcdf")``.
        """
        ds = point_dataset(
            self.data,
            self.reason,
            ("direction", self.parameter),
            {"direction": list(self.directions), self.parameter: self.values},
        )
        if self.omegas is not None:  # (the frequency given in rpm or Hz)
            ds = ds.assign_coords(omega=(self.parameter, np.asarray(self.omegas, dtype=float)))
            ds["omega"].attrs.update(units="1", long_name=_OMEGA_LONG)
        ds.attrs.update(attrs_for(self.system, self.settings, {
            "study_kind": "sweep", "swept": self.parameter, "warm_start": self.warm_start,
            **{f"fixed_{k}": v for k, v in self.fixed.items()}}, result="Sweep",
            status=self.status))  # fmt: skip
        return ds

    def __repr__(self):
        failed = int((~self.ok).sum())
        return (f"Sweep({self.parameter}: {self.values.size} values "
                f"[{self.values[0]:g}, {self.values[-1]:g}], directions={self.directions}, "
                f"warm_start={self.warm_start}, failed={failed})")  # fmt: skip


# -- building the tasks ----------------------------------------------------------------------
#: keyword arguments of sweep() beyond the parameters (for "did you mean" of a typo)
_KEYWORDS = (*_SETTING_KEYS, "direction", "warm_start", "workers", "scheduler", "executor",
             "store", "progress", "y0", "settings", "observable", "overwrite")


def _split_parameters(omega, params: dict):
    """(name, values, fixed) from ``omega=...`` and ``**params``; exactly one array-valued."""
    given = dict(params)
    if omega is not None:
        given = {"omega": omega, **given}
    for name in given:  # (a near miss of a keyword of sweep(): "did you mean the setting")
        P.check_parameter(name, _KEYWORDS)
    arrays = [k for k, v in given.items() if P.is_array(v)]
    if len(arrays) != 1:
        raise ParameterError(
            "exactly one parameter must be given an array of values to sweep "
            f"(got {len(arrays)}: {', '.join(arrays) or 'none'}); e.g. "
            "sweep(system, omega=np.linspace(0.2, 2, 200)) or sweep(system, omega=1.2, "
            "Fm=[0.1, 0.2])."
        )
    name = arrays[0]
    fixed = {k: P.finite_scalar(k, v) for k, v in given.items() if k != name}
    if name not in P.FREQUENCY_NAMES and not any(f in fixed for f in P.FREQUENCY_NAMES):
        raise ParameterError(f"sweeping `{name}` needs a fixed `omega` (or `rpm`, `hz`) "
                             "(got none).")  # fmt: skip
    P.check_one_frequency(given, f"sweeping `{name}`")
    return name, P.parse_values(name, given[name]), fixed


def _points(system, name, values, fixed):
    """One (system, omega, omega_T) per value, validated here (before any task runs); a
    fixed ``rpm`` / ``hz`` is converted last at each point (:func:`params.apply_changes`)."""
    base_sys, omega, omega_T = system, fixed.get("omega"), fixed.get("omega_T")
    late = [(k, v) for k, v in fixed.items() if k in P.SI_FREQUENCIES]
    for k, v in fixed.items():
        if k not in P.SOLVER_PARAMETERS + P.SI_FREQUENCIES:
            base_sys, omega, omega_T = P.apply(base_sys, omega, omega_T, k, v)
    pts = [P.apply_changes(base_sys, omega, omega_T, [(name, v), *late]) for v in values]
    for _, w, wT in pts:
        if not w > 0 or (wT is not None and not wT > 0):
            raise ParameterError(f"`omega` and `omega_T` must be > 0 (got {w}, {wT}).")
    return base_sys, pts


def _check_y0(system, y0):
    if y0 is None:
        return None
    try:
        x = np.asarray(y0, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        x = np.full(0, np.nan)  # (a string, a ragged list: refused below, naming `y0`)
    if x.shape != (2 * system.n_dof,) or not np.all(np.isfinite(x)):
        raise ParameterError(
            f"`y0` must be {2 * system.n_dof} finite numbers ({', '.join(system.state_names)}) "
            f"(got {y0!r:.80})."
        )
    return tuple(float(v) for v in x)


def check_system(system) -> GearRotorSystem:
    """``system`` of a study call (a preset name reached ``system.parameters()`` as an
    AttributeError)."""
    if not isinstance(system, GearRotorSystem):
        raise ParameterError(f"`system` must be a GearRotorSystem (got {type(system).__name__}"
                             f"); for a preset, geardyn.preset({system!r:.40})."
                             if isinstance(system, str) else
                             f"`system` must be a GearRotorSystem (got "
                             f"{type(system).__name__}).")  # fmt: skip
    return system


def sweep_tasks(system, name, values, fixed, settings, direction, warm_start, y0=None):
    """The tasks of a sweep and the points (for the result)."""
    check_system(system)
    check_choice("direction", direction, DIRECTIONS)
    if not isinstance(warm_start, bool):
        raise ParameterError(f"`warm_start` must be True or False (got {warm_start!r}).")
    base, pts = _points(system, name, values, fixed)
    y0 = _check_y0(base, y0)
    dirs = ("up", "down") if direction == "both" else (direction,)
    if warm_start:
        tasks = [Task(d, tuple(pts if d == "up" else pts[::-1]), settings, True, y0) for d in dirs]
    else:
        tasks = [Task(f"pt-{i:05d}", (p,), settings, False, y0) for i, p in enumerate(pts)]
    return base, pts, dirs, tasks


def assemble(results, n, dirs, warm_start):
    """Stack task results into (direction, value) arrays (values ascending)."""
    data, reason = None, np.empty((len(dirs), n), dtype=object)
    for d, name in enumerate(dirs):
        for i in range(n):
            if warm_start:
                r, k = results[name], (i if name == "up" else n - 1 - i)
            else:
                r, k = results[f"pt-{i:05d}"], 0
            if data is None:
                data = blank_arrays((len(dirs), n), r.arrays)
            for a in data:
                # a result stored before an array existed (settle_periods) keeps its fill
                if a in r.arrays:
                    data[a][d, i] = r.arrays[a][k]
            reason[d, i] = r.reason[k]
    return data, reason.astype(str)


def _point_hook(on_point, n, dirs, warm_start):
    """The engine's ``on_point(key, i, row, reason)`` as ``on_point(direction, index, ...)``."""
    def hook(key, i, row, reason):
        if warm_start:
            on_point(key, i if key == "up" else n - 1 - i, row, reason)
        else:
            for d in dirs:
                on_point(d, int(key[3:]), row, reason)
    return hook


def sweep(system: GearRotorSystem, omega=None, *, direction: str = "both",
          warm_start: bool = True, transient: int = STEADY_TRANSIENT, periods: int = SWEEP_PERIODS,
          per_period: int = 64, n_keep: int | None = None, method: str = "auto",
          tangent: bool = True, classify: bool = True, settle: int = 0, y0=None,
          settings: Settings | None = None,
          workers: int | None = None, scheduler=None, executor=None, store=None,
          progress: bool = True, on_point=None, **parameter) -> Sweep:  # fmt: skip
    """Sweep one parameter up and/or down, classifying every steady state.

    Parameters
    ----------
    system : GearRotorSystem
    omega : float or array_like or dict
        Excitation frequency Omega_h: the swept values (array, or ``{"start", "stop",
        "num"}``) or, when another parameter is swept, its fixed value.
    **parameter
        Any other parameter of the registry (:data:`geardyn.model.parameters.PARAMETERS`,
        :func:`geardyn.study.allowed_parameters`: the fields of the system, ``omega_T``,
        derived ``k_hat``, ``bb``, ``Fah_ratio``, ..., SI inputs), fixed or swept,
        e.g. ``sweep(system, omega=1.2, Fm=np.linspace(0.05, 0.5, 40))``. Exactly one
        parameter is array-valued.
    direction : {"both", "up", "down"}
        Up: increasing values; down: decreasing; both: the two branches (hysteresis).
    warm_start : bool
        Carry each point's final state into the next (jumps, coexisting solutions);
        ``False``: every point from zero initial conditions (or ``y0``), as in Fig. 17.
    transient, periods, per_period, n_keep, method, tangent, classify
        Per-point settings (:class:`~geardyn.study._task.Settings`); or pass ``settings``
        (then a keyword given a value other than its default and the one in ``settings`` is
        refused, naming both: never silently ignored).
    settle : int
        Adaptive settling (0: off): up to this many periods more than ``transient`` at a
        point whose window is still converging (a periodic motion whose Poincare samples
        do not yet recur to 1e-7 of its size, and whose recurrence residual still halves
        between windows), so that a slow transient is not classified as quasi-periodic,
        subharmonic or undetermined (:func:`geardyn.study._task.settle_simulate`). The
        periods added per point are in ``data["settle_periods"]``. Deterministic: the
        same result for any number of workers.
    y0 : array_like, optional
        Start state of each branch (warm) or of every point (cold); zeros by default.
    workers : int, optional
        Local worker threads (the kernels release the GIL, so no process start-up and no
        ``if __name__ == "__main__":`` guard). Default: all cores, but serial where a
        pool would not gain (little work, or points whose Python part outweighs their
        kernel: :func:`geardyn.study.executors.worth_threads`); 1 runs in this thread.
        Parallel units are the points of a cold sweep and the two directions of a warm
        one.
    scheduler : str or distributed.Client, optional
        Run on a Dask distributed cluster instead.
    executor : {"threads", "processes", "serial"} or an executor, optional
        ``"processes"``: a spawn process pool of ``workers`` processes instead of threads
        (scripts then need the main guard); or reuse an open ``ThreadExecutor``,
        ``ProcessExecutor``, ``SerialExecutor`` or ``DaskExecutor`` (not closed here).
    store : str or Path, optional
        Results directory: each finished task is saved at once, and a rerun computes only
        the missing ones (:class:`~geardyn.study.storage.Store`).
    progress : bool
        Progress bar with ETA on stderr.
    on_point : callable, optional
        ``on_point(direction, index, row, reason)`` for each point as it finishes
        (``index`` into the ascending ``values``; ``row``: that point's entries of
        :attr:`Sweep.data`), from the worker thread that ran it (for process and Dask
        executors, and points loaded from ``store``, when their task's result arrives). A
        cold point is reported once per direction. An exception it raises (e.g.
        :class:`~geardyn.study._task.Cancelled`) stops the sweep and propagates.

    Returns
    -------
    Sweep

    Raises
    ------
    ParameterError
        Unknown parameter, not exactly one array, bad values (checked before anything runs).

    See Also
    --------
    Sweep : the result.
    bifurcation_diagram : the Poincare points of a sweep.
    regime_map : the same over two parameters.

    Examples
    --------
    >>> import geardyn as gd
    >>> sw = gd.sweep(gd.preset("fig17"), [1.55, 1.6], periods=16, transient=100, workers=1,
    ...               progress=False)
    >>> sw.directions, sw.kinds("up").tolist()
    (('up', 'down'), ['harmonic', 'harmonic'])
    >>> sw.measure("p_a", "up").round(3).tolist()
    [0.155, 0.143]
    """
    name, values, fixed = _split_parameters(omega, parameter)
    check_on_point(on_point)
    s = study_settings(settings, _defaults(sweep, _SWEEP_OPTIONS), transient=transient,
                       periods=periods, per_period=per_period, n_keep=n_keep, method=method,
                       tangent=tangent, classify=classify, settle=settle)  # fmt: skip
    base, pts, dirs, tasks = sweep_tasks(system, name, values, fixed, s, direction, warm_start, y0)
    manifest = {"kind": "sweep", "parameter": name, "values": values.tolist(), "fixed": fixed,
                "directions": dirs, "warm_start": warm_start, "settings": s.to_dict(),
                "system": base.parameters()}  # fmt: skip
    hook = None if on_point is None else _point_hook(on_point, values.size, dirs, warm_start)
    results, stats = execute(tasks, store=store, workers=workers, scheduler=scheduler,
                             executor=executor, progress=progress, manifest=manifest,
                             label=f"sweep {name}", on_point=hook)  # fmt: skip
    data, reason = assemble(results, values.size, dirs, warm_start)
    si_freq = name in P.SI_FREQUENCIES or any(k in P.SI_FREQUENCIES for k in fixed)
    return Sweep(base, name, values, dirs, data, reason, s, warm_start, fixed,
                 [p[0] for p in pts], stats,
                 np.array([p[1] for p in pts], dtype=float) if si_freq else None)  # fmt: skip


# -- bifurcation diagrams --------------------------------------------------------------------
@dataclass
class BifurcationDiagram(Result):
    """Poincare points of one observable against a parameter, per direction.

    Attributes
    ----------
    sweep : Sweep
        The underlying sweep (every point's class and measures).
    observable : str
    status : ndarray of int
        The sweep's status per point (``ok``: the boolean array of ``SUCCESS``).
    stats : dict
        The sweep's counters.

    See Also
    --------
    bifurcation_diagram : makes it.
    Sweep : the sweep it wraps.

    Examples
    --------
    >>> import geardyn as gd
    >>> bd = gd.bifurcation_diagram(gd.preset("fig17"), "omega", [1.55, 1.6], periods=8,
    ...                             transient=100, workers=1, progress=False)
    >>> bd.parameter, bd.observable, type(bd.sweep).__name__
    ('omega', 'p', 'Sweep')
    """

    sweep: Sweep
    observable: str

    @property
    def parameter(self) -> str:
        return self.sweep.parameter

    @property
    def status(self) -> np.ndarray:
        """The sweep's :class:`geardyn.Status` code per point, shape (n_dir, n)."""
        return self.sweep.status

    @property
    def stats(self) -> dict:
        """The sweep's counters."""
        return self.sweep.stats

    def plot(self, ax=None):
        """Poincare points of the observable against the parameter, per direction; the
        Figure (:func:`geardyn.plot.plot_bifurcation` is the paper's style)."""
        ax = new_axes(ax)
        for name in self.sweep.directions:
            x, y = self.points(name)
            ax.plot(x, y, ".", ms=1.5, label=name)
        ax.set_xlabel(self.parameter)
        ax.set_ylabel(f"{self.observable} (Poincare)")
        ax.legend(fontsize=8)
        return ax.figure

    def points(self, direction: str | None = None):
        """``(x, y)`` flattened: every kept Poincare sample of every finished point."""
        sw = self.sweep
        y = sw.poincare(self.observable, direction)
        ok = sw.ok[sw._d(direction or sw.directions[0])]
        x = np.broadcast_to(sw.values[:, None], y.shape)
        keep = ok[:, None] & np.isfinite(y)
        return x[keep], y[keep]

    def to_xarray(self):
        ds = self.sweep.to_xarray()
        ds["section"] = (("direction", self.parameter, "sample"),
                         np.stack([self.sweep.poincare(self.observable, d)
                                   for d in self.sweep.directions]))  # fmt: skip
        ds["section"].attrs.update(long_name=f"Poincare samples of {self.observable}",
                                   units="1")  # fmt: skip
        ds.attrs.update(study_kind="bifurcation", observable=self.observable,
                        result="BifurcationDiagram")
        return ds


def bifurcation_diagram(system: GearRotorSystem, parameter: str, values, *,
                        observable: str = "p", direction: str = "both", periods: int = 128,
                        n_keep: int | None = None, **kw) -> BifurcationDiagram:  # fmt: skip
    """Poincare points of ``observable`` against ``parameter``, up and down (a :func:`sweep`).

    Parameters
    ----------
    parameter : str
        Swept name (``"omega"``, ``"Fm"``, ``"k_hat"``, ...); when it is not ``omega``, pass
        the fixed ``omega=...`` in ``kw``.
    values : array_like or dict
    observable : str
        ``"p"``, ``"y_g1"``, ``"y_g2"``, their ``_dot`` velocities, or ``"dte"``.
    periods, n_keep
        Periods kept per point, and Poincare samples kept (default: all ``periods``).
    **kw
        Any option of :func:`sweep`.

    See Also
    --------
    BifurcationDiagram : the result.
    sweep : the sweep behind it.

    Examples
    --------
    >>> import geardyn as gd
    >>> bd = gd.bifurcation_diagram(gd.preset("fig17"), "omega", [1.55, 1.6], periods=8,
    ...                             transient=100, workers=1, progress=False)
    >>> x, y = bd.points("up")
    >>> x.shape, y.shape
    ((16,), (16,))
    """
    check_choice("observable", observable, OBSERVABLES)
    P.check_parameter(parameter)
    if parameter in kw:
        raise ParameterError(f"`{parameter}` is the swept parameter; give its values once.")
    kw[parameter] = values if P.is_array(values) else [values]
    if kw.get("settings") is not None:  # (its own periods and n_keep: as sweep's keywords)
        study_settings(kw["settings"], _defaults(bifurcation_diagram, ("periods", "n_keep")),
                       periods=periods, n_keep=n_keep)  # fmt: skip
    else:
        kw.update(periods=periods, n_keep=periods if n_keep is None else n_keep)
    sw = sweep(system, direction=direction, **kw)
    return BifurcationDiagram(sw, observable)
