"""Restoring-force laws of the clearance elements, eqs. (4)-(7) of Kahraman & Singh (1991).

Each coordinate q_i of the model (y_g1, y_g2, p) has one element whose dimensionless force
f_i(q_i) enters eq. (3a). Four laws exist:

``LINEAR``    f(u) = u                                   (zero clearance)
``DEADZONE``  f(u) = u - b (u > b), 0 (|u| <= b), u + b (u < -b)     eqs. (4), (7)
``HERTZ``     f(u) = s * sum_r max(|u| cos a_r - b, 0)^n cos a_r * sign(u)    eq. (6)
``CUSTOM``    f(u) a user's Numba-compiled function, see :class:`CompiledLaw`

The first three are described to the compiled kernels by five numbers (kind, gap, exponent,
scale, number of rolling elements), see :func:`element_force`; a custom law by its kind, its
gap and the compiled functions (first-class function values, see :class:`CompiledLaw`).

Normalisation of the exact rolling-element law
----------------------------------------------
Eq. (6) is written in units of k_t b_c^n while the approximation (7) has unit slope, so that
kappa_ii = k_bi / (m_gi omega_n^2) multiplies both. The paper states that both
approximations "have the same slope as the exact bearing stiffness curve for
y_gi > 3 b_bi / b_c". We therefore choose the scale s so that the *tangent* slope of the
exact curve at the reference displacement ``y_ref = 3 b`` (or ``y_ref = 1`` when the
clearance b is zero) equals one: then k_bi is the bearing's tangent stiffness at three
clearances, and kappa_ii has the same meaning for every law. The axis intercept of that
tangent, ``y_ref - f(y_ref)/f'(y_ref)``, is the clearance of the equivalent
piecewise-linear law; for the roller bearing of Fig. 3 (n = 10/9, Z = 15) it is 1.35 b,
between approximation A (b) and the paper's approximation B (1.63 b), see
:func:`tangent_clearance`.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import float64, njit
from numba.core.dispatcher import Dispatcher
from numba.core.errors import NumbaExperimentalFeatureWarning
from numba.core.types import WrapperAddressProtocol

from .._validate import ParameterError, check_finite, check_int, check_nonneg, check_positive

LINEAR = 0
DEADZONE = 1
HERTZ = 2
CUSTOM = 3

#: clearance factor of the paper's approximation B (section 4.3)
APPROX_B_FACTOR = 1.63


@dataclass(frozen=True)
class RollingBearing:
    """Exact rolling-element bearing law, eqs. (5)-(6).

    Parameters
    ----------
    exponent : float
        Load-deflection exponent n: 3/2 for ball bearings, 10/9 for roller bearings.
    elements : int
        Number Z of rolling elements, at angles alpha_r = 2 pi (r - 1) / Z.
    name : str
        Label used in tables and plots.

    See Also
    --------
    CompiledLaw : any other element law.
    GearRotorSystem : takes it as ``bearing``.

    Examples
    --------
    >>> import geardyn as gd
    >>> gd.RollingBearing(exponent=1.5, elements=9, name="ball") == gd.BALL
    True
    >>> s = gd.GearRotorSystem(bb1=1.0, bb2=1.0, bearing=gd.ROLLER)
    >>> s.bearing.name, s.bearing.elements
    ('roller', 15)
    """

    exponent: float = 10.0 / 9.0
    elements: int = 15
    name: str = "rolling"

    def __post_init__(self):
        n = check_positive("exponent", self.exponent)
        if n < 1.0:
            raise ParameterError(
                f"`exponent` must be >= 1 (got {n}); use 3/2 for ball and 10/9 for roller bearings."
            )
        check_int("elements", self.elements, minimum=1)


#: Roller bearing of Fig. 3: n = 10/9, Z = 15.
ROLLER = RollingBearing(10.0 / 9.0, 15, "roller")
#: Deep-groove ball bearing: n = 3/2; Z = 9 (the paper gives no count; 9 is typical).
BALL = RollingBearing(1.5, 9, "ball")


@njit(cache=True, nogil=True)
def _hertz_sum(u, gap, n, Z):
    """Unscaled eq. (6): returns (f, df/du) for u >= 0."""
    f = 0.0
    df = 0.0
    for r in range(Z):
        c = math.cos(2.0 * math.pi * r / Z)
        d = u * c - gap
        if c > 0.0 and d > 0.0:
            dn1 = d ** (n - 1.0)
            f += dn1 * d * c
            df += n * dn1 * c * c
    return f, df


@njit(cache=True, nogil=True)
def element_force(kind, gap, n, scale, Z, u):
    """Dimensionless force f(u) of one element (compiled; no validation)."""
    if kind == LINEAR:
        return u
    if kind == DEADZONE:
        if u > gap:
            return u - gap
        if u < -gap:
            return u + gap
        return 0.0
    f, _ = _hertz_sum(abs(u), gap, n, Z)
    return scale * f if u >= 0.0 else -scale * f


@njit(cache=True, nogil=True)
def element_stiffness(kind, gap, n, scale, Z, u):
    """Tangent stiffness df/du of one element (compiled; no validation)."""
    if kind == LINEAR:
        return 1.0
    if kind == DEADZONE:
        return 1.0 if (u > gap or u < -gap) else 0.0
    _, df = _hertz_sum(abs(u), gap, n, Z)
    return scale * df


def hertz_reference(gap: float) -> float:
    """Reference displacement at which the exact law has unit tangent slope."""
    return 3.0 * gap if gap > 0 else 1.0


def hertz_scale(gap: float, bearing: RollingBearing) -> float:
    """Scale s that gives eq. (6) unit tangent slope at :func:`hertz_reference`."""
    _, df = _hertz_sum(hertz_reference(gap), gap, bearing.exponent, bearing.elements)
    return 1.0 / df


def tangent_clearance(gap: float, bearing: RollingBearing) -> float:
    """Axis intercept of the unit-slope tangent at the reference point (equivalent clearance)."""
    y = hertz_reference(gap)
    f, df = _hertz_sum(y, gap, bearing.exponent, bearing.elements)
    return y - f / df


# -- custom laws: user-compiled functions ---------------------------------------------------
#: signature of the compiled functions of a :class:`CompiledLaw`
LAW_SIGNATURE = float64(float64)


class _FunctionValue(WrapperAddressProtocol):
    """A compiled ``float64(float64)`` function as a first-class function value.

    Numba types it as ``FunctionType(float64(float64))`` whatever the function, so the
    kernels that take it have one specialisation for every law (and cache to disk), and call
    it through the address of its C wrapper: no Python call, no dispatch. The dispatcher is
    kept alive with it.
    """

    def __init__(self, dispatcher):
        from numba.experimental.function_type import _get_wrapper_address

        self.dispatcher = dispatcher
        self._address = _get_wrapper_address(dispatcher, LAW_SIGNATURE)

    def __wrapper_address__(self):
        return self._address

    def signature(self):
        return LAW_SIGNATURE


@njit(cache=True, nogil=True)
def _nan_law(u):  # placeholder for the function slots of elements without a custom law
    return math.nan


_PLACEHOLDER: list = []


def placeholder_function():
    """The function value used for slots without a custom law (returns NaN; never called)."""
    if not _PLACEHOLDER:
        _nan_law.compile(LAW_SIGNATURE)
        _PLACEHOLDER.append(_FunctionValue(_nan_law))
    return _PLACEHOLDER[0]


class quiet_function_types(warnings.catch_warnings):
    """Silence Numba's "first-class function type feature is experimental" warning, which
    typing a tuple of function values raises on every call."""

    def __enter__(self):
        out = super().__enter__()
        warnings.simplefilter("ignore", NumbaExperimentalFeatureWarning)
        return out


def _compiled(role: str, fn) -> _FunctionValue:
    if not isinstance(fn, Dispatcher):
        raise ParameterError(
            f"`{role}` must be a Numba-compiled function f(u) -> float; decorate it with "
            f"@numba.njit (got {fn!r})."
        )
    try:
        fn.compile(LAW_SIGNATURE)
    except Exception as exc:  # noqa: BLE001 - numba raises many types; report the first line
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ParameterError(
            f"`{role}` ({getattr(fn, '__name__', fn)!r}) must compile for one float64 argument "
            f"and return a float64; Numba says: {first}"
        ) from None
    return _FunctionValue(fn)


def _call(role: str, fn, u: float) -> float:
    name = getattr(fn, "__name__", repr(fn))
    try:
        v = fn(float(u))
    except Exception as exc:  # noqa: BLE001
        raise ParameterError(f"`{role}` ({name!r}) raised {type(exc).__name__} at u = {u!r}: "
                             f"{exc}") from None  # fmt: skip
    if not isinstance(v, float) or not math.isfinite(v):
        raise ParameterError(
            f"`{role}` ({name!r}) must return a finite float; {name}({u!r}) = {v!r}."
        )
    return v


class CompiledLaw:
    """Element law given as Numba-compiled scalar functions (any mesh or bearing law).

    Attach it with ``GearRotorSystem(mesh=law)`` (replaces the dead zone of half-width b_h,
    which must then be 0) or ``GearRotorSystem(bearing=law)`` (both bearings; b_b1 and b_b2
    must then be 0: the law's own ``gap`` places its kinks). Only the RK solver integrates
    it (``method="rk"``, which ``"auto"`` picks); the exact solver needs piecewise-linear
    laws it knows.

    Parameters
    ----------
    force : numba.njit function
        Dimensionless restoring force f(u) -> float of the element, compiled by Numba for
        one float64 argument (``@numba.njit``; plain Python functions are refused, so the
        solver never calls Python per step). It must be continuous and must not raise.
    stiffness : numba.njit function, optional
        Its derivative df/du. Needed for the variational equations (``tangent=True``, hence
        shooting, continuation and Lyapunov exponents), harmonic balance and
        :meth:`Element.stiffness`; without it those refuse the law (no numerical
        derivative is substituted).
    gap : float
        >= 0. The law may have kinks (slope jumps) at u = -gap and u = +gap: like the dead
        zone, it then has zones -1 (u < -gap), 0 (``|u| <= gap``) and +1 (u > gap); the RK
        solver locates every crossing on its dense output and restarts there. Within a step
        each zone's piece is used, extended beyond the zone along its tangent at the
        boundary, so the stages never straddle a kink. 0: a smooth law, no zones.
    name : str
        Label in tables, parameters and messages.

    See Also
    --------
    RollingBearing : the exact rolling-element bearing law.
    GearRotorSystem : takes the law as ``mesh`` or ``bearing``.
    simulate : integrates it with ``method="rk"``.

    Notes
    -----
    Two laws are equal when they hold the same compiled functions (by identity), gap and
    name. The functions are checked at construction: compiled for float64, evaluated at
    u = 0, +-gap, +-(gap + 1), finite there, and the force continuous at +-gap.

    Examples
    --------
    >>> import numba
    >>> import geardyn as gd
    >>> @numba.njit
    ... def force(u):
    ...     return u + 0.1 * u**3
    >>> @numba.njit
    ... def stiffness(u):
    ...     return 1.0 + 0.3 * u**2
    >>> law = gd.CompiledLaw(force, stiffness, name="cubic")
    >>> s = gd.GearRotorSystem(Fm=0.1, Fah=0.1, mesh=law)
    >>> law.name, s.is_piecewise_linear
    ('cubic', False)
    """

    __slots__ = ("_force", "_stiffness", "_gap", "_name", "_fv", "_sv", "_edges")
    _force: Any
    _stiffness: Any
    _gap: float
    _name: str
    _fv: Any
    _sv: Any
    _edges: np.ndarray

    def __init__(self, force, stiffness=None, gap: float = 0.0, name: str = "custom"):
        if not isinstance(name, str) or not name:
            raise ParameterError(f"`name` must be a non-empty string (got {name!r}).")
        gap = check_nonneg("gap", gap, "the law's kinks sit at u = -gap and +gap; use 0 for "
                           "a smooth law")  # fmt: skip
        fv = _compiled("force", force)
        sv = None if stiffness is None else _compiled("stiffness", stiffness)
        probe = dict.fromkeys((0.0, gap, -gap, gap + 1.0, -gap - 1.0))  # u = 0 first
        for u in probe:
            _call("force", force, u)
            if stiffness is not None:
                _call("stiffness", stiffness, u)
        edges = np.zeros(6)
        if gap > 0:
            edges = _edge_data(force, stiffness, gap)
        object.__setattr__(self, "_force", force)
        object.__setattr__(self, "_stiffness", stiffness)
        object.__setattr__(self, "_gap", gap)
        object.__setattr__(self, "_name", name)
        object.__setattr__(self, "_fv", fv)
        object.__setattr__(self, "_sv", sv)
        object.__setattr__(self, "_edges", edges)

    def __setattr__(self, key, value):
        raise AttributeError("CompiledLaw is immutable")

    @property
    def force(self):
        """The compiled f(u)."""
        return self._force

    @property
    def stiffness(self):
        """The compiled df/du, or None."""
        return self._stiffness

    @property
    def gap(self) -> float:
        return self._gap

    @property
    def name(self) -> str:
        return self._name

    @property
    def functions(self):
        """(force, stiffness) as first-class function values for the kernels (stiffness None
        when not given)."""
        return self._fv, self._sv

    @property
    def edges(self) -> np.ndarray:
        """Boundary data of the zone extensions: f(-gap), f(+gap), the inner slopes at -gap
        and +gap, the outer slopes at -gap and +gap (zeros when gap = 0)."""
        return self._edges.copy()

    def _key(self):
        return (id(self._force), id(self._stiffness), self._gap, self._name)

    def __eq__(self, other):
        if not isinstance(other, CompiledLaw):
            return NotImplemented
        return (self._force is other._force and self._stiffness is other._stiffness
                and self._gap == other._gap and self._name == other._name)  # fmt: skip

    def __hash__(self):
        return hash(self._key())

    def __reduce__(self):  # the function values hold addresses: rebuild them
        return (CompiledLaw, (self._force, self._stiffness, self._gap, self._name))

    def __repr__(self):
        fn = getattr(self._force, "__name__", "?")
        st = getattr(self._stiffness, "__name__", None)
        return (f"CompiledLaw({self._name!r}, force={fn}, stiffness={st}, "
                f"gap={self._gap:g})")  # fmt: skip

    def describe(self) -> str:
        """Short label: ``CompiledLaw('name', gap=...)``."""
        return f"CompiledLaw({self._name!r}, gap={self._gap!r})"

    @property
    def digest(self) -> str:
        """SHA-256 of the Python code of ``force`` and ``stiffness`` (bytecode and constants),
        so that stored study results of two different laws with one name never mix. Globals
        the functions read are not part of it."""
        import hashlib
        import marshal

        h = hashlib.sha256()
        for fn in (self._force, self._stiffness):
            code = getattr(getattr(fn, "py_func", None), "__code__", None)
            h.update(marshal.dumps(code) if code is not None else b"-")
        return h.hexdigest()


def _edge_data(force, stiffness, gap: float) -> np.ndarray:
    """f(-gap), f(+gap), inner slopes at -gap, +gap, outer slopes at -gap, +gap; the force
    must be continuous at both boundaries."""
    out = np.empty(6)
    for j, b in enumerate((-gap, gap)):
        inner = math.nextafter(b, 0.0)
        outer = math.nextafter(b, math.copysign(math.inf, b))
        f_in, f_out, f_b = force(inner), force(outer), force(b)
        if not abs(f_out - f_in) <= 1e-8 * (1.0 + abs(f_b)):
            raise ParameterError(
                f"`force` must be continuous at u = {b:g} (a kink, not a jump, at +-gap): "
                f"f({inner!r}) = {f_in!r} but f({outer!r}) = {f_out!r}."
            )
        out[j] = f_b
        if stiffness is not None:
            k_in, k_out = stiffness(inner), stiffness(outer)
        else:  # one-sided second-order differences on each piece
            d = 1e-5 * max(1.0, gap)
            di = min(d, 0.25 * gap)  # stay inside zone 0
            s = -math.copysign(1.0, b)  # direction into zone 0
            k_in = s * (-3.0 * f_b + 4.0 * force(b + s * di) - force(b + 2 * s * di)) / (2 * di)
            k_out = -s * (-3.0 * f_b + 4.0 * force(b - s * d) - force(b - 2 * s * d)) / (2 * d)
        for v in (k_in, k_out):
            if not math.isfinite(v):
                raise ParameterError(
                    f"the slope of `force` at u = {b:g} must be finite (got {v!r})."
                )
        out[2 + j], out[4 + j] = k_in, k_out
    return out


@njit(cache=True, nogil=True)
def _apply(fn, u, out):
    for i in range(u.size):
        out[i] = fn(u[i])


def custom_element(law: CompiledLaw) -> Element:
    """Element of a :class:`CompiledLaw`."""
    return Element(CUSTOM, gap=law.gap, label=f"custom {law.name}", law=law)


@dataclass(frozen=True)
class Element:
    """One clearance element as the kernels see it."""

    kind: int
    gap: float = 0.0
    exponent: float = 1.0
    scale: float = 1.0
    elements: int = 0
    label: str = "linear"
    law: Any = None  # the CompiledLaw of a CUSTOM element

    @property
    def is_piecewise_linear(self) -> bool:
        return self.kind == LINEAR or self.kind == DEADZONE

    @property
    def switches(self) -> bool:
        """True if the element has contact zones (a clearance boundary to cross)."""
        return self.kind == DEADZONE or (self.kind in (HERTZ, CUSTOM) and self.gap > 0)

    def force(self, u):
        """Vectorised f(u) (compiled loop), for observables, plots and checks."""
        return self._eval(u, False)

    def stiffness(self, u):
        """Vectorised df/du (compiled loop)."""
        return self._eval(u, True)

    def _eval(self, u, derivative):
        u = np.asarray(u, dtype=float)
        out = np.empty(u.size)
        flat = np.ascontiguousarray(u.reshape(-1))
        if self.kind == CUSTOM:
            fv, sv = self.law.functions
            if derivative and sv is None:
                raise ParameterError(
                    f"the custom law {self.law.name!r} has no `stiffness`; pass its "
                    "derivative df/du as CompiledLaw(..., stiffness=...)."
                )
            with quiet_function_types():
                _apply(sv if derivative else fv, flat, out)
        else:
            _forces(self.kind, self.gap, self.exponent, self.scale, self.elements, flat, out,
                    derivative)  # fmt: skip
        return out.reshape(u.shape)


@njit(cache=True, nogil=True)
def _forces(kind, gap, n, scale, Z, u, out, derivative):
    for i in range(u.size):
        if derivative:
            out[i] = element_stiffness(kind, gap, n, scale, Z, u[i])
        else:
            out[i] = element_force(kind, gap, n, scale, Z, u[i])


def mesh_element(bh: float) -> Element:
    """Gear mesh of eq. (4): dead zone of half-width b_h/b_c; linear when b_h = 0."""
    if bh == 0:
        return Element(LINEAR)
    return Element(DEADZONE, gap=bh, label="dead zone")


BEARING_LAWS = ("A", "B", "roller", "ball")


def bearing_element(bb: float, law) -> Element:
    """Bearing element for half-clearance ``bb`` (in b_c) under ``law``.

    ``"A"``: eq. (7) with clearance b_b; ``"B"``: eq. (7) with clearance 1.63 b_b;
    ``"roller"``/``"ball"`` or a :class:`RollingBearing`: the exact law (6), normalised
    as explained in the module docstring. With b_b = 0 laws A and B are linear.
    """
    check_finite("bb", bb)
    if isinstance(law, CompiledLaw):
        if bb != 0:
            raise ParameterError(
                f"the bearing clearance must be 0 with a custom bearing law (got {bb}); the "
                f"law's own `gap` ({law.gap:g}) places its kinks."
            )
        return custom_element(law)
    if isinstance(law, str):
        if law not in BEARING_LAWS:
            opts = ", ".join(repr(a) for a in BEARING_LAWS)
            raise ParameterError(
                f"`bearing` must be one of {opts}, a CompiledLaw or a RollingBearing "
                f"(got {law!r})."
            )
        if law in ("A", "B"):
            if bb == 0:
                return Element(LINEAR)
            gap = bb if law == "A" else APPROX_B_FACTOR * bb
            return Element(DEADZONE, gap=gap, label=f"approximation {law}")
        law = ROLLER if law == "roller" else BALL
    if not isinstance(law, RollingBearing):
        raise ParameterError(
            "`bearing` must be one of 'A', 'B', 'roller', 'ball', a CompiledLaw or a "
            f"RollingBearing (got {law!r})."
        )
    return Element(
        HERTZ,
        gap=bb,
        exponent=float(law.exponent),
        scale=hertz_scale(bb, law),
        elements=int(law.elements),
        label=f"exact {law.name} (n={law.exponent:.4g}, Z={law.elements})",
    )
