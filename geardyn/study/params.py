"""Which parameters a study can vary, and how a value is applied to a system.

A study varies either a solver-level frequency (``omega``, ``omega_T``), a field of
:class:`~geardyn.model.system.GearRotorSystem` (any dimensionless parameter of eq. 3a), or a
*derived* parameter: a name the paper uses that is not a field but sets several of them.

Derived parameters (:data:`DERIVED`)
------------------------------------
``k_hat``
    k-hat = k_bi / k_h, the bearing-to-mesh stiffness ratio of the captions of Figs 5-28.
    With eqs. (3f-g), kappa_ii = k_bi / (m_gi omega_n^2) = k-hat k_h / (m_gi omega_n^2) =
    k-hat m_c1 / m_gi = k-hat kappa_i3, so ``k_hat`` sets kappa11 = k-hat kappa13 and
    kappa22 = k-hat kappa23. For the paper's physical system (kappa_i3 = 0.25) that is the
    kappa_ii = 0.25 k-hat of ERRATA.md.
``bb``
    Both bearing clearances at once, bb1 = bb2 (the "non-linear bearings" of section 5.3.2).
``Fah_ratio``
    F_ah / F_m, the excitation-to-load ratio of section 5.3.1 (Figs 23-24): sets
    F_ah = value * F_m of the system being varied.
"""

from __future__ import annotations

import math

import numpy as np

from .._validate import ParameterError
from ..model.system import DIMENSIONLESS_PARAMETERS, GearRotorSystem

__all__ = ["DERIVED", "SOLVER_PARAMETERS", "allowed_parameters", "apply", "check_parameter",
           "parse_values"]  # fmt: skip

#: frequencies passed to simulate, not system fields
SOLVER_PARAMETERS = ("omega", "omega_T")


def _k_hat(system: GearRotorSystem, value: float) -> dict:
    return {"kappa11": value * system.kappa13, "kappa22": value * system.kappa23}


#: derived name -> (function(system, value) -> field changes, one-line description)
DERIVED = {
    "k_hat": (_k_hat, "k_bi/k_h: kappa11 = k_hat kappa13, kappa22 = k_hat kappa23"),
    "bb": (lambda s, v: {"bb1": v, "bb2": v}, "both bearing clearances, bb1 = bb2"),
    "Fah_ratio": (lambda s, v: {"Fah": v * s.Fm}, "F_ah / F_m: Fah = value * Fm"),
}


def allowed_parameters() -> tuple[str, ...]:
    """Every name a study may vary."""
    return SOLVER_PARAMETERS + DIMENSIONLESS_PARAMETERS + tuple(DERIVED)


def check_parameter(name) -> str:
    """Return ``name`` if a study can vary it, else raise with the list of allowed names."""
    if not isinstance(name, str) or name not in allowed_parameters():
        raise ParameterError(
            f"cannot vary parameter {name!r}; allowed: {', '.join(allowed_parameters())} "
            f"(derived: {'; '.join(f'{k} = {d}' for k, (_, d) in DERIVED.items())})."
        )
    return name


def apply(system: GearRotorSystem, omega, omega_T, name: str, value: float):
    """``(system, omega, omega_T)`` with parameter ``name`` set to ``value`` (validated).

    ``omega_T = None`` means "equal to omega" (Fig. 10) and stays tied when omega varies.
    """
    value = float(value)
    if name == "omega":
        return system, value, omega_T
    if name == "omega_T":
        return system, omega, value
    if name in DERIVED:
        return system.replace(**DERIVED[name][0](system, value)), omega, omega_T
    return system.replace(**{name: value}), omega, omega_T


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
        values = np.linspace(float(values["start"]), float(values["stop"]), int(num))
    try:
        arr = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ParameterError(f"`{name}` values must be numbers (got {values!r}).") from None
    if arr.size == 0:
        raise ParameterError(f"`{name}` needs at least one value (got none).")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"`{name}` values must be finite (got {arr}).")
    arr = np.sort(arr)
    if arr.size > 1 and np.min(np.diff(arr)) <= 0:
        raise ParameterError(f"`{name}` values must be distinct (got {arr}).")
    if name in SOLVER_PARAMETERS and arr[0] <= 0:
        raise ParameterError(f"`{name}` values must be > 0 (got {arr[0]:g}).")
    return arr


def is_array(value) -> bool:
    """True for a sequence/array of values or a start/stop/num mapping (not a scalar)."""
    if isinstance(value, dict):
        return True
    if isinstance(value, (str, bytes)):
        return False
    return np.ndim(value) > 0


def finite_scalar(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"`{name}` must be a number (got {value!r}).") from None
    if not math.isfinite(v):
        raise ParameterError(f"`{name}` must be finite (got {value!r}).")
    return v
