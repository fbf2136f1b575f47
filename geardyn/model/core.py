"""Array form of a system for the compiled kernels.

The kernels integrate the first-order form of eq. (3a) with x = (q, q')::

    q'' = -Ci q' - Ki f(q) + F0i + Fhi Omega_h^2 sin(Omega_h t + phi_h) + FTi sin(Omega_T t + phi_T)

where Ci = M^-1 C, Ki = M^-1 K, F0i = M^-1 F0, ... (M is unit lower triangular, so the
inverse is exact) and f(q) is the vector of element forces, one element per coordinate.

Beyond the paper (issue 15), the general form the kernels integrate is::

    q'' = -Ci q' - Ki f(q) - (k(t) - 1) kt_col f_p(q)
          + F0i + sum_l Fhl[l] (te_l[l] Omega_h)^2 sin(te_l[l] Omega_h t + phi_hl[l])
          + FTi sin(Omega_T t + phi_T)

i.e. the mesh element's column of Ki (``kt_col``, the column of p, the last coordinate) is
multiplied by the mesh stiffness over its mean k(t) (:class:`~geardyn.MeshStiffness`):

- ``kt_kind`` 0: k = 1 (no stiffness, or one of zero amplitude: the arrays of today);
- ``kt_kind`` 1, Fourier: k(t) = 1 + sum_j kt_amp[j] cos((j + 1) Omega_h t + kt_phase[j]);
- ``kt_kind`` 2, rectangular: with u = frac(Omega_h t / 2 pi + kt_phase0),
  k = 1 + kt_a (2 - kt_cr) for u < kt_cr - 1 (two pairs), else 1 - kt_a (kt_cr - 1).

With ``mesh_stiffness=None`` and a scalar ``Fah`` every field of before issue 15 is what it
was, and te_l = [1], Fhl = [Fhi], phi_hl = [phi_h]. With a multi-harmonic ``Fah``, ``Fhi``
and ``phi_h`` are those of harmonic 1 (row 0 of ``Fhl``).
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from .system import GearRotorSystem

__all__ = ["CoreArrays", "core_arrays", "KT_NONE", "KT_FOURIER", "KT_RECTANGULAR"]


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
    # -- issue 15 (appended; None in a CoreArrays built by hand means "as before") ----------
    te_l: np.ndarray | None = None  # (L,) int64 harmonic numbers 1..L of the static TE
    Fhl: np.ndarray | None = None  # (L, n) M^-1 Fh_l per harmonic (row 0 = Fhi, scalar Fah)
    phi_hl: np.ndarray | None = None  # (L,) phases of the TE harmonics
    kt_kind: int = 0  # 0 constant stiffness, 1 fourier, 2 rectangular
    kt_col: np.ndarray | None = None  # (n,) column of Ki that k(t) multiplies (mesh element)
    kt_amp: np.ndarray | None = None  # (L_k,) fourier amplitudes a_j of harmonic j + 1
    kt_phase: np.ndarray | None = None  # (L_k,) fourier phases
    kt_cr: float = 0.0  # rectangular: contact ratio
    kt_a: float = 0.0  # rectangular: peak-to-peak amplitude
    kt_phase0: float = 0.0  # rectangular: phase in mesh cycles


#: ``kt_kind`` codes
KT_NONE, KT_FOURIER, KT_RECTANGULAR = 0, 1, 2


def core_arrays(system: GearRotorSystem) -> CoreArrays:
    """The arrays the kernels need, in contiguous float64 / int64.

    Computed once per system object (systems are immutable; a sweep over Omega runs every
    point on one) and shared: the arrays are read-only.
    """
    hit = system.__dict__.get("_core_arrays")
    if hit is None:
        hit = _core_arrays(system)
        system.__dict__["_core_arrays"] = hit  # (a frozen dataclass: not through setattr)
    # read-only always, also after a pickle round trip (unpickled arrays are writable): a
    # read-only and a writable array are two Numba types, two compiles of a kernel
    for a in hit:
        if isinstance(a, np.ndarray) and a.flags.writeable:
            a.flags.writeable = False
    return hit


def _core_arrays(system: GearRotorSystem) -> CoreArrays:
    M, C, K = system.matrices()
    F0, Fh, FT = system.forcing()
    Mi = np.linalg.inv(M)
    els = system.elements
    Fhi = Mi @ Fh
    te = system.te_harmonics
    Fhl = np.empty((len(te), system.n_dof))
    for r, (_, a, _) in enumerate(te):
        Fhl[r] = Fhi if r == 0 else Mi @ (_mesh_unit(system) * a)
    ks = system.mesh_stiffness
    kt: dict[str, Any] = {}
    if ks is not None and not ks.is_constant:
        kt = dict(kt_kind=KT_FOURIER if ks.kind == "fourier" else KT_RECTANGULAR)
        if ks.kind == "fourier":
            kt.update(kt_amp=np.array(ks.amplitudes, dtype=np.float64),
                      kt_phase=np.array(ks.phases, dtype=np.float64))  # fmt: skip
        else:
            kt.update(kt_cr=float(ks.contact_ratio), kt_a=float(ks.amplitude),
                      kt_phase0=float(ks.phase))  # fmt: skip
    Ki = np.ascontiguousarray(Mi @ K)
    return CoreArrays(
        n=system.n_dof,
        Ci=np.ascontiguousarray(Mi @ C),
        Ki=Ki,
        F0i=Mi @ F0,
        Fhi=Fhi,
        FTi=Mi @ FT,
        kind=np.array([e.kind for e in els], dtype=np.int64),
        gap=np.array([e.gap for e in els], dtype=np.float64),
        expo=np.array([e.exponent for e in els], dtype=np.float64),
        scale=np.array([e.scale for e in els], dtype=np.float64),
        nelem=np.array([e.elements for e in els], dtype=np.int64),
        phi_h=float(system.te_harmonics[0][2]),
        phi_T=float(system.phi_T),
        laws=tuple(e.law for e in els),
        te_l=np.array([ell for ell, _, _ in te], dtype=np.int64),
        Fhl=Fhl,
        phi_hl=np.array([ph for _, _, ph in te], dtype=np.float64),
        kt_col=np.ascontiguousarray(Ki[:, system.n_dof - 1]),
        kt_amp=kt.pop("kt_amp", np.zeros(0)),
        kt_phase=kt.pop("kt_phase", np.zeros(0)),
        **kt,
    )


def _mesh_unit(system: GearRotorSystem) -> np.ndarray:
    """The forcing vector of a unit internal excitation: 1 on p (the last coordinate)."""
    e = np.zeros(system.n_dof)
    e[-1] = 1.0
    return e
