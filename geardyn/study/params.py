"""Which parameters a study can vary, and the caps on the size of a study.

The names a study varies, their bounds, meaning and preconditions, and how a value is applied
to a system, are those of the one parameter registry, :mod:`geardyn.model.parameters`
(:data:`~geardyn.model.parameters.PARAMETERS`): the solver frequencies ``omega`` and
``omega_T``, the SI frequencies ``rpm`` and ``hz``, the fields of eq. (3a), the derived names
(``k_hat``, ``bb``, ``Fah_ratio``, ``stiffness_amplitude``, ``contact_ratio``,
``stiffness_phase``, ``Fah2``, ``Fah3``) and the SI inputs of
:meth:`~geardyn.GearRotorSystem.from_physical` (``T_mean``, ``backlash``, ...). This module
re-exports the registry's functions under the names the study modules use and adds the
parsing of value lists and the caps.

Caps (:data:`CAPS`)
-------------------
So that no study can exhaust memory or run without bound by mistake, the sizes that set the
work are capped, and checked before any array or task is built: at most
:data:`MAX_VALUES` = 100,000 values on one axis (points of a sweep), :data:`MAX_CELLS` =
100,000 cells of a map, frequencies ``omega``/``omega_T`` in [:data:`OMEGA_MIN`,
:data:`OMEGA_MAX`] = [1e-4, 1e4] (dimensionless, in units of omega_n; the paper's range is
0.1-3), and for the solver settings of a study ``transient`` <= 10**8 periods,
``periods`` <= 10**6, ``per_period`` <= 4096, ``periods * per_period`` <= 10**7 samples per
point (the API's caps, :data:`geardyn._validate.LIMITS`, raised with
``geardyn.set_limits``), ``max_events`` and ``chatter`` <= 10**9. A bigger study is split
into several (e.g. one per range of Omega, each with its own results directory).
"""

from __future__ import annotations

import numpy as np

from .._validate import LIMITS, OMEGA_RANGE, ParameterError, _brief, check_finite, check_omega
from ..model.parameters import (
    DERIVED,
    FREQUENCY_NAMES,
    SI_FREQUENCIES,
    SOLVER_PARAMETERS,
    allowed_parameters,
    allowed_summary,
    apply,
    apply_changes,
    check_one_frequency,
    lookup,
)
from ..model.si import SI_PARAMETERS, SI_UNITS

__all__ = ["CAPS", "DERIVED", "FREQUENCY_NAMES", "MAX_CELLS", "SI_FREQUENCIES", "SI_PARAMETERS",
           "SI_UNITS", "apply_changes", "MAX_VALUES", "OMEGA_MAX", "OMEGA_MIN",
           "SOLVER_PARAMETERS", "allowed_parameters", "allowed_summary", "apply",
           "check_cells", "check_frequency", "check_one_frequency", "check_settings_caps",
           "check_parameter", "parse_values"]  # fmt: skip

#: most values on one axis of a study (points of a sweep)
MAX_VALUES = 100_000
#: most cells of a regime map
MAX_CELLS = 100_000
#: bounds of a dimensionless excitation frequency (units of omega_n)
OMEGA_MIN, OMEGA_MAX = OMEGA_RANGE  # the API's bound (geardyn._validate), one for both
#: upper bounds of the study-only solver settings; ``transient``, ``periods``,
#: ``per_period`` and ``samples`` are the API's caps (:data:`geardyn._validate.LIMITS`, raised
#: with ``geardyn.set_limits``), read when checked, so a study and ``simulate`` agree
CAPS = {"max_events": 10**9, "chatter": 10**9, "settle": 10**8}
_SHARED_CAPS = ("transient", "periods", "per_period", "samples")
_SPLIT = "split the study into several (e.g. one per range of values)"


def check_parameter(name, settings=()) -> str:
    """Return ``name`` if a study can vary it (:func:`geardyn.model.parameters.lookup`: the
    allowed names and a "did you mean", also of one of the caller's ``settings`` keywords,
    otherwise)."""
    return lookup(name, settings=settings).name


def parse_values(name: str, values) -> np.ndarray:
    """A 1-D float array of distinct, finite values, sorted ascending.

    ``values`` is a sequence or a ``{"start", "stop", "num"}`` mapping (``numpy.linspace``).
    """
    if isinstance(values, dict):
        missing = {"start", "stop", "num"} - set(values)
        extra = set(values) - {"start", "stop", "num"}
        if missing or extra:
            raise ParameterError(
                f"`{name}` range must have exactly the keys start, stop, num "
                f"(got {', '.join(sorted(values))})."
            )
        num = values["num"]
        if isinstance(num, bool) or not isinstance(num, (int, np.integer)) or num < 1:
            raise ParameterError(f"`{name}.num` must be an integer >= 1 (got {num!r}).")
        _check_count(f"{name}.num", int(num))
        start = finite_scalar(f"{name}.start", values["start"])
        stop = finite_scalar(f"{name}.stop", values["stop"])
        values = np.linspace(start, stop, int(num))
    elif hasattr(values, "__len__") and not isinstance(values, (str, bytes)):
        _check_count(name, len(values))
    if isinstance(values, (str, bytes)) or _has_text(values):
        raise ParameterError(f"`{name}` values must be numbers (got {_brief(values)}).")
    try:
        arr = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError, RecursionError):
        raise ParameterError(f"`{name}` values must be numbers (got {_brief(values)}).") from None
    _check_count(name, arr.size)
    if arr.size == 0:
        raise ParameterError(f"`{name}` needs at least one value (got none).")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"`{name}` values must be finite (got {arr}).")
    arr = np.sort(arr)
    if arr.size > 1 and np.min(np.diff(arr)) <= 0:
        raise ParameterError(f"`{name}` values must be distinct (got {arr}).")
    if name in SOLVER_PARAMETERS + SI_FREQUENCIES and arr[0] <= 0:
        raise ParameterError(f"`{name}` values must be > 0 (got {arr[0]:g}).")
    if name in SOLVER_PARAMETERS:
        check_frequency(name, arr[0])
        check_frequency(name, arr[-1])
    return arr


def _has_text(values) -> bool:
    return isinstance(values, (list, tuple)) and any(
        isinstance(v, (str, bytes, bool)) for v in values)  # fmt: skip


def _check_count(name: str, n: int) -> None:
    if n > MAX_VALUES:
        raise ParameterError(
            f"`{name}`: {n:,} values is more than the cap of {MAX_VALUES:,} points per "
            f"axis; {_SPLIT}."
        )


def check_cells(nx: int, ny: int, name: str = "map") -> None:
    """Refuse a map of more than :data:`MAX_CELLS` cells (before any task is built)."""
    if nx * ny > MAX_CELLS:
        raise ParameterError(
            f"`{name}`: {nx:,} x {ny:,} = {nx * ny:,} cells is more than the cap of "
            f"{MAX_CELLS:,} cells; {_SPLIT}."
        )


def check_frequency(name: str, value) -> float:
    """``value`` as a float in [:data:`OMEGA_MIN`, :data:`OMEGA_MAX`], the API's bound
    (:func:`geardyn._validate.check_omega`)."""
    return check_omega(name, value)


def check_settings_caps(settings: dict, where: str = "") -> None:
    """Refuse solver settings above their caps (:data:`CAPS` and the API's; integers only, the
    types are checked by :class:`~geardyn.study._task.Settings`)."""
    caps = {**{k: LIMITS[k] for k in _SHARED_CAPS}, **CAPS}
    for k, cap in caps.items():
        v = settings.get(k)
        if isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v > cap:
            how = (f"; raise it with geardyn.set_limits({k}=...) if you mean it"
                   if k in _SHARED_CAPS else "")
            raise ParameterError(f"`{where}{k}` must be <= {cap:,} (got {v:,}), the cap on "
                                 f"the work of one point of a study{how}.")  # fmt: skip
    per, n = settings.get("per_period", 64), settings.get("periods", 64)
    if all(isinstance(v, int) and not isinstance(v, bool) for v in (per, n)) and \
            per * n > caps["samples"]:  # fmt: skip
        raise ParameterError(
            f"`{where}periods` x `{where}per_period` = {n:,} x {per:,} = {n * per:,} samples "
            f"per point is more than the cap of {caps['samples']:,}; keep fewer periods or "
            "fewer samples per period."
        )


def is_array(value) -> bool:
    """True for a sequence/array of values or a start/stop/num mapping (not a scalar)."""
    if isinstance(value, dict):
        return True
    if isinstance(value, (str, bytes)):
        return False
    return np.ndim(value) > 0


def finite_scalar(name: str, value) -> float:
    """``value`` as a finite float (a Python or numpy number; text and bool refused):
    :func:`geardyn._validate.check_finite`."""
    return check_finite(name, value)
