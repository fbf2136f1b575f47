"""Restoring-force laws of the clearance elements, eqs. (4)-(7) of Kahraman & Singh (1991).

Each coordinate q_i of the model (y_g1, y_g2, p) has one element whose dimensionless force
f_i(q_i) enters eq. (3a). Three laws exist:

``LINEAR``    f(u) = u                                   (zero clearance)
``DEADZONE``  f(u) = u - b (u > b), 0 (|u| <= b), u + b (u < -b)     eqs. (4), (7)
``HERTZ``     f(u) = s * sum_r max(|u| cos a_r - b, 0)^n cos a_r * sign(u)    eq. (6)

The element is described to the compiled kernels by five numbers (kind, gap, exponent,
scale, number of rolling elements), see :func:`element_force`.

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
from dataclasses import dataclass

import numpy as np
from numba import njit

from .._validate import ParameterError, check_finite, check_int, check_positive

LINEAR = 0
DEADZONE = 1
HERTZ = 2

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


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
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


@dataclass(frozen=True)
class Element:
    """One clearance element as the kernels see it."""

    kind: int
    gap: float = 0.0
    exponent: float = 1.0
    scale: float = 1.0
    elements: int = 0
    label: str = "linear"

    @property
    def is_piecewise_linear(self) -> bool:
        return self.kind != HERTZ

    @property
    def switches(self) -> bool:
        """True if the element has contact zones (a clearance boundary to cross)."""
        return self.kind == DEADZONE or (self.kind == HERTZ and self.gap > 0)

    def force(self, u):
        """Vectorised f(u) (compiled loop), for observables, plots and checks."""
        u = np.asarray(u, dtype=float)
        out = np.empty(u.size)
        _forces(self.kind, self.gap, self.exponent, self.scale, self.elements, u.reshape(-1),
                out, False)  # fmt: skip
        return out.reshape(u.shape)

    def stiffness(self, u):
        """Vectorised df/du (compiled loop)."""
        u = np.asarray(u, dtype=float)
        out = np.empty(u.size)
        _forces(self.kind, self.gap, self.exponent, self.scale, self.elements, u.reshape(-1),
                out, True)  # fmt: skip
        return out.reshape(u.shape)


@njit(cache=True)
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
    if isinstance(law, str):
        if law not in BEARING_LAWS:
            opts = ", ".join(repr(a) for a in BEARING_LAWS)
            raise ParameterError(
                f"`bearing` must be one of {opts} or a RollingBearing (got {law!r})."
            )
        if law in ("A", "B"):
            if bb == 0:
                return Element(LINEAR)
            gap = bb if law == "A" else APPROX_B_FACTOR * bb
            return Element(DEADZONE, gap=gap, label=f"approximation {law}")
        law = ROLLER if law == "roller" else BALL
    if not isinstance(law, RollingBearing):
        raise ParameterError(
            "`bearing` must be one of 'A', 'B', 'roller', 'ball' or a RollingBearing "
            f"(got {law!r})."
        )
    return Element(
        HERTZ,
        gap=bb,
        exponent=float(law.exponent),
        scale=hertz_scale(bb, law),
        elements=int(law.elements),
        label=f"exact {law.name} (n={law.exponent:.4g}, Z={law.elements})",
    )
