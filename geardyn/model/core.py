"""Array form of a system for the compiled kernels.

The kernels integrate the first-order form of eq. (3a) with x = (q, q')::

    q'' = -Ci q' - Ki f(q) + F0i + Fhi Omega_h^2 sin(Omega_h t + phi_h) + FTi sin(Omega_T t + phi_T)

where Ci = M^-1 C, Ki = M^-1 K, F0i = M^-1 F0, ... (M is unit lower triangular, so the
inverse is exact) and f(q) is the vector of element forces, one element per coordinate.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .system import GearRotorSystem

__all__ = ["CoreArrays", "core_arrays"]


class CoreArrays(NamedTuple):
    n: int  # number of active coordinates
    Ci: np.ndarray  # (n, n) M^-1 C
    Ki: np.ndarray  # (n, n) M^-1 K
    F0i: np.ndarray  # (n,) M^-1 F0
    Fhi: np.ndarray  # (n,) M^-1 Fh (multiplied by Omega_h^2 in the kernel)
    FTi: np.ndarray  # (n,) M^-1 FT
    kind: np.ndarray  # (n,) int64 element law (LINEAR, DEADZONE, HERTZ, CUSTOM)
    gap: np.ndarray  # (n,) float clearance half-width
    expo: np.ndarray  # (n,) float Hertz exponent
    scale: np.ndarray  # (n,) float Hertz scale
    nelem: np.ndarray  # (n,) int64 rolling elements
    phi_h: float
    phi_T: float
    laws: tuple = ()  # (n,) the CompiledLaw of each CUSTOM element, None for the others


def core_arrays(system: GearRotorSystem) -> CoreArrays:
    """The arrays the kernels need, in contiguous float64 / int64.

    Computed once per system object (systems are immutable; a sweep over Omega runs every
    point on one) and shared: the arrays are read-only.
    """
    hit = system.__dict__.get("_core_arrays")
    if hit is None:
        hit = _core_arrays(system)
        for a in hit:
            if isinstance(a, np.ndarray):
                a.flags.writeable = False
        system.__dict__["_core_arrays"] = hit  # (a frozen dataclass: not through setattr)
    return hit


def _core_arrays(system: GearRotorSystem) -> CoreArrays:
    M, C, K = system.matrices()
    F0, Fh, FT = system.forcing()
    Mi = np.linalg.inv(M)
    els = system.elements
    return CoreArrays(
        n=system.n_dof,
        Ci=np.ascontiguousarray(Mi @ C),
        Ki=np.ascontiguousarray(Mi @ K),
        F0i=Mi @ F0,
        Fhi=Mi @ Fh,
        FTi=Mi @ FT,
        kind=np.array([e.kind for e in els], dtype=np.int64),
        gap=np.array([e.gap for e in els], dtype=np.float64),
        expo=np.array([e.exponent for e in els], dtype=np.float64),
        scale=np.array([e.scale for e in els], dtype=np.float64),
        nelem=np.array([e.elements for e in els], dtype=np.int64),
        phi_h=float(system.phi_h),
        phi_T=float(system.phi_T),
        laws=tuple(e.law for e in els),
    )
