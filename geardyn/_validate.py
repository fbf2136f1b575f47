"""Small named validators used at every public boundary.

Every message names the field, shows the bad value and says what is allowed, so a user
reading a one-line CLI error knows what to change. Compiled kernels never validate.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

__all__ = [
    "GeardynError",
    "ParameterError",
    "check_finite",
    "check_nonneg",
    "check_positive",
    "check_choice",
    "check_int",
]


class GeardynError(Exception):
    """Base class of every error geardyn raises on purpose."""


class ParameterError(GeardynError, ValueError):
    """A parameter is outside its physically meaningful range."""


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) or (
        hasattr(value, "dtype") and getattr(value, "shape", None) == ()
    )


def check_finite(name: str, value) -> float:
    """Return ``value`` as a float, refusing non-numbers, NaN and infinities."""
    if not _is_number(value):
        raise ParameterError(f"`{name}` must be a real number (got {value!r}).")
    value = float(value)
    if not math.isfinite(value):
        raise ParameterError(f"`{name}` must be finite (got {value}).")
    return value


def check_nonneg(name: str, value, hint: str = "") -> float:
    """Return ``value`` as a finite float >= 0."""
    value = check_finite(name, value)
    if value < 0:
        raise ParameterError(f"`{name}` must be >= 0 (got {value}){'; ' + hint if hint else ''}.")
    return value


def check_positive(name: str, value, hint: str = "") -> float:
    """Return ``value`` as a finite float > 0."""
    value = check_finite(name, value)
    if value <= 0:
        raise ParameterError(f"`{name}` must be > 0 (got {value}){'; ' + hint if hint else ''}.")
    return value


def check_int(name: str, value, minimum: int = 0) -> int:
    """Return ``value`` as an int >= ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, int) and not (
        hasattr(value, "dtype")
        and getattr(value, "shape", None) == ()
        and float(value).is_integer()
    ):
        raise ParameterError(f"`{name}` must be an integer >= {minimum} (got {value!r}).")
    value = int(value)
    if value < minimum:
        raise ParameterError(f"`{name}` must be an integer >= {minimum} (got {value}).")
    return value


def check_choice(name: str, value, allowed: Iterable[str]):
    """Return ``value`` if it is one of ``allowed``."""
    allowed = tuple(allowed)
    if value not in allowed:
        opts = ", ".join(repr(a) for a in allowed)
        raise ParameterError(f"`{name}` must be one of {opts} (got {value!r}).")
    return value
