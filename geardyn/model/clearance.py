"""The elements of a :class:`~geardyn.LumpedSystem` (issue 24): :class:`Clearance` (a
clearance, contact or linear element acting along a row of the coordinates) and
:class:`Harmonic` (an excitation), and the frequency ratios both take.

A ratio is a :class:`fractions.Fraction` (exact), an int, an ``(int, int)`` pair, or a float:
a float equal to p/q (q <= ``MAX_DENOMINATOR`` = 64) to round-off is that fraction, any
other float is incommensurate (no common period with the others).

References: A. Kahraman, R. Singh, J. Sound Vib. 144(3) (1991) 469-506 (the rolling-element
law, eq. (6)).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from .._validate import ParameterError, _brief, check_array, check_finite, check_int, check_positive
from .elements import (
    DEADZONE,
    LINEAR,
    CompiledLaw,
    Element,
    RollingBearing,
    bearing_element,
    custom_element,
)
from .stiffness import MeshStiffness

__all__ = ["Clearance", "Harmonic", "as_ratio", "ONESIDED", "LAW_NAMES", "MAX_DENOMINATOR",
           "MAX_TE"]  # fmt: skip

#: law code of one-sided contact (the other codes are those of :mod:`.elements`)
ONESIDED = 4
#: the laws a :class:`Clearance` takes by name (besides a RollingBearing or a CompiledLaw)
LAW_NAMES = ("deadzone", "one-sided", "linear", "roller", "ball")
#: largest denominator of a commensurate frequency ratio
MAX_DENOMINATOR = 64
#: most transmission-error harmonics of one element
MAX_TE = 64
UNITS = ("dimensionless", "SI")


# -- frequency ratios ------------------------------------------------------------------------
def as_ratio(name: str, value) -> Fraction | float:
    """A frequency ratio > 0: a Fraction (exact; from a Fraction, an int, an ``(int, int)``
    pair, or a float equal to p/q, q <= 64, to round-off), else the float (incommensurate)."""
    if isinstance(value, tuple) and len(value) == 2:
        p, q = (check_int(f"{name}[{i}]", v, minimum=1) for i, v in enumerate(value))
        frac = Fraction(p, q)
    elif isinstance(value, Fraction):
        frac = value
    elif isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        frac = Fraction(int(value))
    else:
        f = check_positive(name, value, "a frequency ratio p/q of the reference frequency")
        frac = Fraction(f).limit_denominator(MAX_DENOMINATOR)
        if abs(float(frac) - f) > 4.0 * math.ulp(f):
            return f
    if frac <= 0:
        raise ParameterError(f"`{name}` must be > 0 (got {frac}); a frequency ratio p/q of "
                             "the reference frequency.")  # fmt: skip
    return frac


def _commensurate(ratio) -> bool:
    return isinstance(ratio, Fraction) and ratio.denominator <= MAX_DENOMINATOR


def _vector(name: str, value) -> tuple:
    arr = check_array(name, value, (-1,), " (one entry per coordinate)")
    if arr.size == 0:
        raise ParameterError(f"`{name}` must have at least one entry (got {_brief(value)}).")
    return tuple(float(v) for v in arr)


def _name(field_name: str, value) -> str | None:
    if value is None:
        return None
    if not isinstance(value, str) or not value.isidentifier():
        raise ParameterError(f"`{field_name}` must be a Python identifier such as 'mesh1' or "
                             f"'y_g1' (got {_brief(value)}).")  # fmt: skip
    return value


# -- excitations -----------------------------------------------------------------------------
@dataclass(frozen=True)
class Harmonic:
    """One harmonic excitation, ``vector * (ratio Omega)^power * sin(ratio Omega t + phase)``.

    Parameters
    ----------
    vector : array_like, shape (n,)
        Force amplitude on each coordinate (finite). Stored as a tuple of floats.
    ratio : Fraction, int, (int, int) or float
        Frequency over the reference frequency Omega, > 0. A float equal to p/q (q <= 64)
        to round-off is that fraction; any other float is incommensurate.
    phase : float
        Phase [rad].
    power : {0, 2}
        0: a fixed amplitude; 2: an inertial force whose amplitude grows as
        (ratio Omega)^2 (the paper's internal excitation F_ah Omega_h^2, an unbalance).
    name : str, optional
        Label (a Python identifier).

    See Also
    --------
    LumpedSystem : takes it in ``excitations``.
    Clearance : the clearance elements.

    Examples
    --------
    >>> import geardyn as gd
    >>> h = gd.Harmonic([0.0, 1.0], ratio=(3, 2), phase=0.5)
    >>> h.ratio, h.vector
    (Fraction(3, 2), (0.0, 1.0))
    >>> gd.Harmonic([1.0], ratio=0.5).ratio
    Fraction(1, 2)
    """

    vector: Any
    _: dataclasses.KW_ONLY
    ratio: Any = 1
    phase: float = 0.0
    power: int = 0
    name: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "vector", _vector("vector", self.vector))
        object.__setattr__(self, "ratio", as_ratio("ratio", self.ratio))
        object.__setattr__(self, "phase", check_finite("phase", self.phase))
        if self.power not in (0, 2) or isinstance(self.power, bool):
            raise ParameterError(f"`power` must be 0 (a fixed amplitude) or 2 (an inertial "
                                 f"force, (ratio Omega)^2) (got {_brief(self.power)}).")
        object.__setattr__(self, "power", int(self.power))
        object.__setattr__(self, "name", _name("name", self.name))

    def __call__(self, t, omega) -> np.ndarray:
        """The force at time ``t`` (scalar) for the reference frequency ``omega``."""
        w = float(self.ratio) * float(omega)
        return np.asarray(self.vector) * (w**self.power * math.sin(w * float(t) + self.phase))


# -- clearance elements ----------------------------------------------------------------------
def _te(value) -> tuple:
    """``te`` as ((a_1, phi_1), (a_2, phi_2), ...): each entry an amplitude (phase 0) or an
    (amplitude, phase) pair."""
    if value is None or (isinstance(value, (tuple, list)) and not value):
        return ()
    what = " (amplitudes, or (amplitude, phase) pairs)"
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise ParameterError(f"`te` must be a sequence{what} (got {_brief(value)}).")
    if not 1 <= len(value) <= MAX_TE:
        raise ParameterError(f"`te` must hold 1 to {MAX_TE} harmonics{what} (got "
                             f"{len(value)}).")  # fmt: skip
    out = []
    for ell, item in enumerate(value, start=1):
        pair = check_array(f"te[{ell - 1}]", item, None, what).reshape(-1)
        if pair.size not in (1, 2):
            raise ParameterError(f"`te[{ell - 1}]` must be an amplitude or an (amplitude, "
                                 f"phase) pair (got {_brief(item)}).")  # fmt: skip
        out.append((float(pair[0]), float(pair[1]) if pair.size == 2 else 0.0))
    return tuple(out)


@dataclass(frozen=True)
class Clearance:
    """One element of a :class:`LumpedSystem`: the force ``k(t) d f(b @ q - e(t))``.

    Parameters
    ----------
    row : array_like, shape (n,)
        Deflection row b: the element deflects by u = b . q (minus its transmission error).
    stiffness : float
        Stiffness k > 0 (the mean, with ``mesh_stiffness``).
    gap : float
        >= 0. Dead zone: the half-gap (free for ``|u| <= gap``); one-sided: contact for
        u > gap; rolling-element law: the radial half-clearance; linear: 0; a CompiledLaw:
        the law's own ``gap``.
    direction : array_like, shape (n,), optional
        Force direction d; default ``row`` (the symmetric case, a potential force).
    law : {"deadzone", "one-sided", "linear", "roller", "ball"}, RollingBearing or CompiledLaw
        f(u): u - gap sign(u) outside the gap and 0 inside; max(u - gap, 0); u; the exact
        rolling-element law (6) of Kahraman & Singh (1991) (unit tangent slope at three
        clearances, see :mod:`geardyn.model.elements`); or a user's compiled law.
    mesh_stiffness : MeshStiffness, optional
        k(t) = k s(t), s a :class:`~geardyn.MeshStiffness` (mean 1) at ``ratio`` Omega.
    ratio : Fraction, int, (int, int) or float
        The element's frequency over the reference frequency (its mesh frequency), > 0.
    te : sequence, optional
        Transmission error e(t) = sum_l a_l sin(l ratio Omega t + phi_l): amplitudes a_l, or
        (a_l, phi_l) pairs, l = 1, 2, ... (at most 64).
    name : str, optional
        A Python identifier (the system names unnamed elements ``e1``, ``e2``, ...).

    See Also
    --------
    LumpedSystem : the system of elements.
    Harmonic : an excitation.
    CompiledLaw : a user's law.

    Examples
    --------
    >>> import geardyn as gd
    >>> c = gd.Clearance([1.0, -1.0], 2.0, 0.5, name="mesh")
    >>> c.zones, c.direction == c.row
    (3, True)
    >>> gd.Clearance([0.0, 1.0], 1.0, 0.1, law="one-sided").zones
    2
    >>> float(c.force(0.75))
    0.25
    """

    row: Any
    stiffness: float
    gap: float
    _: dataclasses.KW_ONLY
    direction: Any = None
    law: Any = "deadzone"
    mesh_stiffness: MeshStiffness | None = None
    ratio: Any = 1
    te: Any = None
    name: str | None = None

    def __post_init__(self):
        set_ = functools.partial(object.__setattr__, self)
        row = _vector("row", self.row)
        if not any(row):
            raise ParameterError("`row` must have a non-zero entry (got all zeros); it is the "
                                 "deflection b . q of the element.")  # fmt: skip
        set_("row", row)
        set_("direction", row if self.direction is None else _vector("direction", self.direction))
        if len(self.direction) != len(row):
            raise ParameterError(f"`direction` must have as many entries as `row` ({len(row)}) "
                                 f"(got {len(self.direction)}).")  # fmt: skip
        set_("stiffness", check_positive("stiffness", self.stiffness))
        gap = check_finite("gap", self.gap)
        if gap < 0:
            raise ParameterError(f"`gap` must be >= 0 (got {gap}); use 0 for no clearance.")
        set_("gap", gap)
        self._check_law()
        ms = self.mesh_stiffness
        if ms is not None and not isinstance(ms, MeshStiffness):
            raise ParameterError("`mesh_stiffness` must be None or a MeshStiffness, from "
                                 "MeshStiffness.fourier(...) or .rectangular(...) (got "
                                 f"{_brief(ms)}).")  # fmt: skip
        set_("ratio", as_ratio("ratio", self.ratio))
        set_("te", _te(self.te))
        set_("name", _name("name", self.name))

    def _check_law(self):
        law = self.law
        if isinstance(law, CompiledLaw):
            if self.gap != law.gap:
                raise ParameterError(f"`gap` must equal the gap of the law {law.describe()} "
                                     f"(got {self.gap}); the law's own gap places its kinks.")
            return
        if isinstance(law, RollingBearing):
            return
        if not isinstance(law, str) or law not in LAW_NAMES:
            opts = ", ".join(repr(a) for a in LAW_NAMES)
            raise ParameterError(f"`law` must be one of {opts}, a RollingBearing or a "
                                 f"CompiledLaw (got {_brief(law)}).")  # fmt: skip
        if law == "linear" and self.gap != 0:
            raise ParameterError(f"`gap` must be 0 with law 'linear' (got {self.gap}); use "
                                 "'deadzone' or 'one-sided' for a clearance.")  # fmt: skip

    def replace(self, **changes) -> Clearance:
        """A copy with some fields changed (validated again); a symmetric element given a
        new ``row`` stays symmetric unless ``direction`` is given too.

        See Also
        --------
        LumpedSystem.replace : the same for a system.

        Examples
        --------
        >>> import geardyn as gd
        >>> c = gd.Clearance([1.0, 0.0], 1.0, 0.1).replace(row=[1.0, -1.0])
        >>> c.direction, c.symmetric
        ((1.0, -1.0), True)
        """
        allowed = {f.name for f in dataclasses.fields(self) if f.name != "_"}
        for key in changes:
            if key not in allowed:
                raise ParameterError(f"unknown field `{key}` of Clearance; accepted: "
                                     f"{', '.join(sorted(allowed))}.")  # fmt: skip
        if "row" in changes and "direction" not in changes and self.symmetric:
            changes["direction"] = None
        return dataclasses.replace(self, **changes)

    # -- the law -------------------------------------------------------------------------
    @functools.cached_property
    def code(self) -> int:
        """Kernel law code: LINEAR 0, DEADZONE 1, HERTZ 2, CUSTOM 3, ONESIDED 4 (a dead
        zone of zero gap is LINEAR, as the paper's b_h = 0)."""
        return self.element.kind if self.law != "one-sided" else ONESIDED

    @functools.cached_property
    def element(self) -> Element:
        """The :class:`~geardyn.model.elements.Element` of the law (unit stiffness; the
        one-sided law has kind ONESIDED, which :meth:`Element.force` does not evaluate)."""
        law = self.law
        if isinstance(law, CompiledLaw):
            return custom_element(law)
        if isinstance(law, RollingBearing) or law in ("roller", "ball"):
            return bearing_element(self.gap, law)
        if law == "one-sided":
            return Element(ONESIDED, gap=self.gap, label="one-sided")
        if law == "linear" or self.gap == 0:
            return Element(LINEAR)
        return Element(DEADZONE, gap=self.gap, label="dead zone")

    @property
    def zones(self) -> int:
        """Number of contact zones: 3 for a dead zone (and a rolling or compiled law with a
        gap), 2 for one-sided contact, 1 for a law without a switch."""
        if self.code == ONESIDED:
            return 2
        return 3 if self.element.switches else 1

    @property
    def symmetric(self) -> bool:
        """True when the force direction is the deflection row (a potential force)."""
        return self.direction == self.row

    @property
    def time_varying(self) -> bool:
        """True when the stiffness varies or a transmission error enters the deflection."""
        ms = self.mesh_stiffness
        return bool(self.te) or (ms is not None and not ms.is_constant)

    def force(self, u):
        """f(u) of the law (unit stiffness), vectorised."""
        u = np.asarray(u, dtype=float)
        if self.code == ONESIDED:
            return np.maximum(u - self.gap, 0.0)
        if self.code == DEADZONE:
            return np.where(u > self.gap, u - self.gap, np.where(u < -self.gap, u + self.gap, 0.0))
        if self.code == LINEAR:
            return u.copy()
        return self.element.force(u)

    def slope(self, u):
        """df/du of the law, vectorised (a CompiledLaw needs its ``stiffness``)."""
        u = np.asarray(u, dtype=float)
        if self.code == ONESIDED:
            return (u > self.gap).astype(float)
        return self.element.stiffness(u)

    def deflection_offset(self, t, omega) -> float:
        """The transmission error e(t) at time ``t`` for the reference frequency ``omega``."""
        w = float(self.ratio) * float(omega)
        return sum(a * math.sin(ell * w * float(t) + ph)
                   for ell, (a, ph) in enumerate(self.te, start=1))  # fmt: skip

    def stiffness_at(self, t, omega) -> float:
        """k(t) at time ``t`` for the reference frequency ``omega``."""
        ms = self.mesh_stiffness
        if ms is None:
            return self.stiffness
        return self.stiffness * float(ms(float(t), float(self.ratio) * float(omega)))

    def law_name(self) -> str:
        """The law in words (for tables and messages)."""
        law = self.law
        if isinstance(law, (CompiledLaw, RollingBearing)):
            return law.describe() if isinstance(law, CompiledLaw) else f"rolling {law.name}"
        return str(law)
