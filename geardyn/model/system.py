"""The geared rotor-bearing model of Kahraman & Singh (1991), eq. (3a).

One class, :class:`GearRotorSystem`, for the 3-DOF transverse-torsional model; the 2-DOF
model of eq. (11) is the same model with ``clamp=("y_g1",)``, the torsional gear pair (SDOF)
with ``clamp=("y_g1", "y_g2")``. Clamping removes rows and columns; there is no separate code
path per DOF count.

Dimensionless equations (3a)-(3b), q = (y_g1, y_g2, p)::

    [ 1 0 0]       [z11  0   z13]       [k11  0   k13] [f_b1(y_g1)]
    [ 0 1 0] q'' + 2[ 0  z22 -z23] q' + [ 0  k22 -k23] [f_b2(y_g2)] = F(t)
    [-1 1 1]       [ 0   0   z33]       [ 0   0   1  ] [f_h(p)    ]

    F(t) = (-F_b1, F_b2, F_m) + (0, 0, F_ah Omega_h^2) sin(Omega_h t + phi_h)
                              + (0, 0, F_aT) sin(Omega_T t + phi_T)

with p = x + y_g1 - y_g2 - e (eq. 2a), the dynamic minus the static transmission error.

Beyond the paper (issue 15): a time-varying mesh stiffness multiplies the mesh force,
(kappa13, -kappa23, 1) k(t) f_h(p) with k(t) a :class:`~geardyn.MeshStiffness` (mean 1), and
the static transmission error may have several harmonics of the mesh frequency,
e(t) = sum_l F_ah,l sin(l Omega_h t + phi_h,l), so the internal excitation is
sum_l F_ah,l (l Omega_h)^2 sin(l Omega_h t + phi_h,l).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validate import ParameterError, check_finite, check_nonneg, check_positive
from .elements import CompiledLaw, RollingBearing, bearing_element, custom_element, mesh_element
from .parameters import PARAMETER_MAX, PARAMETERS
from .scale import MissingScaleError, PhysicalScale
from .si import check_plausible
from .stiffness import MeshStiffness

__all__ = ["GearRotorSystem", "COORDINATES", "DIMENSIONLESS_PARAMETERS"]

#: the three coordinates of eq. (3a), in order
COORDINATES = ("y_g1", "y_g2", "p")

#: every dimensionless parameter of eq. (3a), in the paper's names (kappa11 ... zeta33, Fm,
#: Fah, FaT, Fb1, Fb2, bh, bb1, bb2, phi_h, phi_T): the numeric fields of the registry
DIMENSIONLESS_PARAMETERS = tuple(k for k, p in PARAMETERS.items()
                                 if p.kind == "field" and p.numeric)  # fmt: skip

# the bounds of every field are those of the parameter registry (model/parameters.py)
_POSITIVE, _NONNEG, _FINITE = (tuple(k for k in DIMENSIONLESS_PARAMETERS
                                     if PARAMETERS[k].bound == b)
                               for b in ("positive", "nonneg", "finite"))  # fmt: skip


@dataclass(frozen=True)
class GearRotorSystem:
    """Dimensionless 3-DOF geared rotor-bearing system with clearances, eq. (3a).

    Build it with :meth:`from_dimensionless` (the paper's names) or :meth:`from_physical`
    (SI units, converted by eqs. 1d-g and 3c-k), or take a paper set with
    :func:`geardyn.preset`.

    Parameters
    ----------
    kappa11, kappa22 : float
        Bearing-to-mesh frequency ratios squared, omega_bi^2 / omega_n^2 (eq. 3f). > 0.
    kappa13, kappa23 : float
        Mass ratios m_c1 / m_gi (eq. 3g). > 0.
    zeta11, zeta22, zeta13, zeta23, zeta33 : float
        Damping ratios of eqs. (3c-e). >= 0.
    Fm : float
        Mean mesh force (eq. 3i).
    Fah : float or sequence of float
        Static transmission error amplitude e / b_c (eq. 3j); the internal excitation is
        F_ah Omega_h^2 sin(Omega_h t + phi_h). >= 0. A sequence (F_ah,1, F_ah,2, ...) is a
        multi-harmonic transmission error e(t) = sum_l F_ah,l sin(l Omega_h t + phi_h,l),
        harmonic l of the mesh frequency (beyond the paper); a one-element sequence is the
        scalar.
    FaT : float
        External torque-fluctuation force amplitude (eq. 3k). >= 0.
    Fb1, Fb2 : float
        Radial bearing preloads (eq. 3h).
    bh : float
        Half backlash b_h / b_c (eq. 4); 0 is a linear mesh. >= 0.
    bb1, bb2 : float
        Half radial bearing clearances b_bi / b_c; 0 is a linear bearing (laws A, B). >= 0.
    bearing : {"A", "B", "roller", "ball"}, RollingBearing or CompiledLaw
        Bearing law: eq. (7) with clearance b_b (A) or 1.63 b_b (B), the exact law (6), or a
        user's compiled law for both bearings (then ``bb1`` = ``bb2`` = 0: the law's own
        ``gap`` places its kinks).
    clamp : tuple of str
        Coordinates held at zero: ``()`` 3-DOF, ``("y_g1",)`` the 2-DOF model (11),
        ``("y_g1", "y_g2")`` the torsional gear pair. The parameters of a clamped
        coordinate (its kappa and zeta) are ignored; a preload or clearance on it is refused.
    phi_h, phi_T : float
        Excitation phases [rad]. With a sequence ``Fah``, ``phi_h`` may be a sequence of
        the same length (phi_h,l of each harmonic); a scalar is the phase of every harmonic.
    mesh : CompiledLaw, optional
        Mesh law: None (default) is the dead zone (4) of half-width ``bh``; a
        :class:`~geardyn.model.elements.CompiledLaw` replaces it (then ``bh`` = 0).
    mesh_stiffness : MeshStiffness, optional
        Time-varying mesh stiffness over its mean, k(t) (:class:`~geardyn.MeshStiffness`,
        Fourier or rectangular form): the mesh force becomes k(t) f_h(p); the mesh damping
        stays constant. None (default) is k = 1, the paper's model, bit for bit.
    scale : PhysicalScale, optional
        SI quantities to convert results back (lengths, forces, Hz, rpm).
    name, description, statement : str
        Labels (presets fill them with the paper's caption and statement).

    See Also
    --------
    preset : a system of the paper by name.
    PhysicalScale : the SI quantities behind the dimensionless parameters.
    simulate : integrate its equations of motion.

    Notes
    -----
    The velocity coupling in the third row follows (2b): the mesh damping acts on p'.
    References: A. Kahraman, R. Singh, J. Sound Vib. 144(3) (1991) 469-506.

    Examples
    --------
    >>> import geardyn as gd
    >>> s = gd.GearRotorSystem(bh=1.0, Fm=0.1, Fah=0.1)
    >>> s.dofs, s.is_linear
    (('y_g1', 'y_g2', 'p'), False)
    >>> s.replace(Fah=0.2).Fah
    0.2
    """

    kappa11: float = 0.25
    kappa22: float = 0.25
    kappa13: float = 0.25
    kappa23: float = 0.25
    zeta11: float = 0.01
    zeta22: float = 0.01
    zeta13: float = 0.0125
    zeta23: float = 0.0125
    zeta33: float = 0.05
    Fm: float = 0.0
    Fah: float = 0.0
    FaT: float = 0.0
    Fb1: float = 0.0
    Fb2: float = 0.0
    bh: float = 0.0
    bb1: float = 0.0
    bb2: float = 0.0
    bearing: Any = "A"
    clamp: tuple = ()
    phi_h: float = 0.0
    phi_T: float = 0.0
    mesh: Any = None
    mesh_stiffness: Any = None
    scale: PhysicalScale | None = field(default=None, compare=False)
    name: str = field(default="", compare=False)
    description: str = field(default="", compare=False)
    statement: str = field(default="", compare=False)

    # -- validation --------------------------------------------------------------------------
    def __post_init__(self):
        for name in _POSITIVE:
            object.__setattr__(self, name, check_positive(name, getattr(self, name)))
        self._check_harmonics()
        for name in _NONNEG:
            if name == "Fah" and isinstance(self.Fah, tuple):
                continue
            value = check_nonneg(name, getattr(self, name), PARAMETERS[name].hint)
            object.__setattr__(self, name, value)
        for name in _FINITE:
            if name == "phi_h" and isinstance(self.phi_h, tuple):
                continue
            object.__setattr__(self, name, check_finite(name, getattr(self, name)))
        for name in DIMENSIONLESS_PARAMETERS:
            value = getattr(self, name)
            if isinstance(value, tuple):
                value = max(abs(v) for v in value)
            if abs(value) > PARAMETER_MAX:
                raise ParameterError(
                    f"`{name}` must be in [-{PARAMETER_MAX:g}, {PARAMETER_MAX:g}] (got {value:g}); "
                    "the dimensionless parameters of the paper are below 10."
                )
        clamp = self.clamp
        if isinstance(clamp, str):
            clamp = (clamp,)
        if not isinstance(clamp, (tuple, list)):
            raise ParameterError(
                "`clamp` must be a tuple of coordinate names, 'y_g1' and/or 'y_g2' "
                f"(got {clamp!r})."
            )
        clamp = tuple(clamp)
        for c in clamp:
            if not isinstance(c, str) or c not in ("y_g1", "y_g2"):
                raise ParameterError(
                    f"`clamp` may contain only 'y_g1' and 'y_g2' (got {c!r}); p cannot be clamped."
                )
        clamp = tuple(c for c in ("y_g1", "y_g2") if c in clamp)
        object.__setattr__(self, "clamp", clamp)
        for i, coord in ((1, "y_g1"), (2, "y_g2")):
            if coord in clamp:
                if getattr(self, f"Fb{i}") != 0:
                    raise ParameterError(
                        f"`Fb{i}` must be 0 when {coord} is clamped "
                        f"(got {getattr(self, f'Fb{i}')}); "
                        "a clamped gear centre carries no bearing preload."
                    )
                if getattr(self, f"bb{i}") != 0:
                    raise ParameterError(
                        f"`bb{i}` must be 0 when {coord} is clamped "
                        f"(got {getattr(self, f'bb{i}')}); "
                        "a clamped gear centre has no bearing clearance."
                    )
        if not (isinstance(self.bearing, (str, RollingBearing, CompiledLaw))):
            raise ParameterError(
                "`bearing` must be one of 'A', 'B', 'roller', 'ball', a CompiledLaw or a "
                f"RollingBearing (got {self.bearing!r})."
            )
        if isinstance(self.bearing, CompiledLaw):
            for i in (1, 2):
                if getattr(self, f"bb{i}") != 0:
                    raise ParameterError(
                        f"`bb{i}` must be 0 with the custom bearing law "
                        f"{self.bearing.describe()} (got {getattr(self, f'bb{i}')}); the law's "
                        "own `gap` places its kinks."
                    )
        bearing_element(0.0, self.bearing)  # validates the name
        if self.mesh is not None:
            if not isinstance(self.mesh, CompiledLaw):
                raise ParameterError(
                    "`mesh` must be None (the dead zone of half-width `bh`) or a CompiledLaw "
                    f"(got {self.mesh!r})."
                )
            if self.bh != 0:
                raise ParameterError(
                    f"`bh` must be 0 with the custom mesh law {self.mesh.describe()} "
                    f"(got {self.bh}); the law's own `gap` places its kinks."
                )
        if self.mesh_stiffness is not None and not isinstance(self.mesh_stiffness, MeshStiffness):
            raise ParameterError(
                "`mesh_stiffness` must be None (a constant mesh stiffness) or a MeshStiffness, "
                "from MeshStiffness.fourier(...) or MeshStiffness.rectangular(...) "
                f"(got {self.mesh_stiffness!r})."
            )
        if self.scale is not None and not isinstance(self.scale, PhysicalScale):
            raise ParameterError(f"`scale` must be a PhysicalScale or None (got {self.scale!r}).")
        for label in ("name", "description", "statement"):
            if not isinstance(getattr(self, label), str):
                raise ParameterError(
                    f"`{label}` must be a string (got {type(getattr(self, label)).__name__})."
                )

    def _check_harmonics(self):
        """Fah and phi_h as sequences: tuples of floats (one element: the scalar)."""
        fah, phi = self.Fah, self.phi_h
        if _is_sequence(fah):
            vals = tuple(check_nonneg(f"Fah[{i}]", v) for i, v in enumerate(_items("Fah", fah)))
            if not 1 <= len(vals) <= MAX_TE_HARMONICS:
                raise ParameterError(
                    f"`Fah` must hold 1 to {MAX_TE_HARMONICS} harmonics (got {len(vals)})."
                )
            fah = vals[0] if len(vals) == 1 else vals
            object.__setattr__(self, "Fah", fah)
        if _is_sequence(phi):
            vals = tuple(check_finite(f"phi_h[{i}]", v) for i, v in enumerate(_items("phi_h", phi)))
            n_te = len(fah) if isinstance(fah, tuple) else 1
            if len(vals) != n_te:
                raise ParameterError(
                    f"`phi_h` must be a scalar or hold one phase per harmonic of `Fah` ({n_te}) "
                    f"(got {len(vals)})."
                )
            object.__setattr__(self, "phi_h", vals[0] if len(vals) == 1 else vals)

    # -- constructors ------------------------------------------------------------------------
    @classmethod
    def from_dimensionless(cls, **params) -> GearRotorSystem:
        """Build from the paper's dimensionless parameters (eq. 3a-k).

        Unknown keywords are refused with the list of accepted ones. Defaults are the
        paper's section 5.3 system with k-hat = 1 and no load: kappa_ii = kappa_i3 = 0.25,
        zeta_ii = 0.01, zeta_i3 = 0.0125, zeta_33 = 0.05.
        """
        allowed = {f.name for f in dataclasses.fields(cls)}
        for key in params:
            if key not in allowed:
                raise ParameterError(
                    f"unknown parameter `{key}`; accepted: {', '.join(sorted(allowed))}."
                )
        return cls(**params)

    @classmethod
    def from_physical(
        cls,
        *,
        m_g1: float,
        m_g2: float,
        I_g1: float,
        I_g2: float,
        d_g1: float,
        d_g2: float,
        k_h: float,
        k_b1: float | None = None,
        k_b2: float | None = None,
        k_hat: float | None = None,
        c_h: float | None = None,
        c_b1: float | None = None,
        c_b2: float | None = None,
        zeta_h: float | None = None,
        zeta_b1: float | None = None,
        zeta_b2: float | None = None,
        backlash: float = 0.0,
        clearance1: float = 0.0,
        clearance2: float = 0.0,
        T_mean: float = 0.0,
        T_alt: float = 0.0,
        F_b1: float = 0.0,
        F_b2: float = 0.0,
        e_amp: float = 0.0,
        b_c: float | None = None,
        teeth: int | None = None,
        strict: bool = True,
        **kwargs,
    ) -> GearRotorSystem:
        """Build from SI quantities, converted by eqs. (1d-g) and (3c-k).

        Parameters
        ----------
        m_g1, m_g2 : gear masses [kg]
        I_g1, I_g2 : gear polar inertias [kg m^2]
        d_g1, d_g2 : base-circle diameters [m]
        k_h : mesh stiffness [N/m]
        k_b1, k_b2 : bearing (shaft + bearing) stiffnesses [N/m]; or ``k_hat`` = k_bi / k_h
        c_h, c_b1, c_b2 : viscous damping [N s/m]; or the ratios ``zeta_h`` = c_h/(2 m_c1 omega_n)
            (the paper's zeta_33) and ``zeta_b1``, ``zeta_b2`` = c_bi/(2 m_gi omega_n)
        backlash : total backlash 2 b_h [m]
        clearance1, clearance2 : total radial bearing clearances 2 b_bi [m]
        T_mean : mean input torque T_g1m [N m]; F_m bar = 2 T_g1m / d_g1 (eq. 1f)
        T_alt : amplitude of the input torque fluctuation T_g1a [N m]
        F_b1, F_b2 : radial bearing preloads [N]
        e_amp : static transmission error amplitude e bar [m]; a sequence gives the
            amplitudes of harmonics 1, 2, ... of the mesh frequency (``Fah`` a sequence)
        b_c : characteristic length [m]; default b_h, else the larger b_bi
        teeth : tooth count of gear 1, for speeds in rpm
        strict : refuse (default) SI inputs outside the range of real gears (a backlash or a
            bearing clearance above 10 mm, a transmission error above 1 mm or above 100 x
            the backlash, a static mesh deflection above 1 mm: :mod:`geardyn.model.si`);
            False lets them through with an :class:`~geardyn.model.si.ImplausibleInputWarning`
        **kwargs : ``bearing``, ``mesh``, ``mesh_stiffness``, ``clamp``, ``phi_h``, ``phi_T``,
            ``name``, ``description``

        ``k_h`` is the mean mesh stiffness; its variation is ``mesh_stiffness``, a
        :class:`~geardyn.MeshStiffness` of the stiffness over its mean (dimensionless).

        Notes
        -----
        Eq. (1g) as printed, F_aT = m_c1 T_g1a / (2 I_g1), is not a force; the torsional
        equation gives F_aT = m_c1 d_g1 T_g1a / (2 I_g1), which is used here.
        """
        si = {k: v for k, v in locals().items() if k not in ("cls", "kwargs")}
        si.update(kwargs)  # (every argument: what a study rebuilds the system from)
        extra_ok = ("bearing", "mesh", "mesh_stiffness", "clamp", "phi_h", "phi_T", "name",
                    "description", "statement")  # fmt: skip
        for key in kwargs:  # refuse unknown keywords as a ParameterError, not a TypeError
            if key not in extra_ok:
                raise ParameterError(
                    f"unknown parameter `{key}` of from_physical; besides the SI quantities "
                    f"it accepts: {', '.join(extra_ok)}."
                )
        m1, m2 = check_positive("m_g1", m_g1), check_positive("m_g2", m_g2)
        I1, I2 = check_positive("I_g1", I_g1), check_positive("I_g2", I_g2)
        d1, d2 = check_positive("d_g1", d_g1), check_positive("d_g2", d_g2)
        k_h = check_positive("k_h", k_h)
        if k_hat is not None:
            if k_b1 is not None or k_b2 is not None:
                raise ParameterError("give either `k_hat` or `k_b1`/`k_b2`, not both.")
            k_b1 = k_b2 = check_positive("k_hat", k_hat) * k_h
        if k_b1 is None or k_b2 is None:
            raise ParameterError("`k_b1` and `k_b2` (or `k_hat`) are required [N/m].")
        k_b1, k_b2 = check_positive("k_b1", k_b1), check_positive("k_b2", k_b2)
        try:  # extreme SI magnitudes overflow or underflow a float
            m_c1 = 1.0 / (d1**2 / (4.0 * I1) + d2**2 / (4.0 * I2))  # eq. (1e)
            w_n = math.sqrt(k_h / m_c1)
            if not (math.isfinite(m_c1) and math.isfinite(w_n) and m_c1 > 0 and w_n > 0):
                raise OverflowError
            c_h = _damping("c_h", c_h, "zeta_h", zeta_h, 2.0 * m_c1 * w_n)
            c_b1 = _damping("c_b1", c_b1, "zeta_b1", zeta_b1, 2.0 * m1 * w_n)
            c_b2 = _damping("c_b2", c_b2, "zeta_b2", zeta_b2, 2.0 * m2 * w_n)
            b_h = check_nonneg("backlash", backlash, "use 0 for a linear mesh") / 2.0
            b_b1 = check_nonneg("clearance1", clearance1, "use 0 for a linear bearing") / 2.0
            b_b2 = check_nonneg("clearance2", clearance2, "use 0 for a linear bearing") / 2.0
            if b_c is None:
                b_c = b_h if b_h > 0 else max(b_b1, b_b2)
                if b_c == 0:
                    raise ParameterError(
                        "`b_c` (characteristic length [m]) is required when there is no backlash "
                        "and no bearing clearance."
                    )
            b_c = check_positive("b_c", b_c)
            F_mean = 2.0 * check_finite("T_mean", T_mean) / d1  # eq. (1f)
            F_alt = m_c1 * d1 * check_nonneg("T_alt", T_alt) / (2.0 * I1)  # eq. (1g), see Notes
            for force, what in ((F_mean, "`T_mean` over `d_g1` (2 T_mean / d_g1, the mean "
                                 "mesh force)"), (F_alt, "`T_alt` with `d_g1` and `I_g1` "
                                 "(m_c1 d_g1 T_alt / 2 I_g1, the torque excitation)")):
                if not math.isfinite(force):
                    raise ParameterError(f"{what} overflows a float (got {force}); check the "
                                         "units and magnitudes of these SI quantities.")
            u = b_c * w_n**2
            scale = PhysicalScale(
                b_c=b_c, k_h=k_h, omega_n=w_n, m_c1=m_c1, m_g1=m1, m_g2=m2, k_b1=k_b1, k_b2=k_b2,
                c_h=c_h, c_b1=c_b1, c_b2=c_b2, F_mean=abs(F_mean), teeth=teeth,
                inputs=tuple(si.items()),
            )  # fmt: skip
            derived = dict(
                kappa11=k_b1 / (m1 * w_n**2),
                kappa22=k_b2 / (m2 * w_n**2),
                kappa13=m_c1 / m1,
                kappa23=m_c1 / m2,
                zeta11=c_b1 / (2 * m1 * w_n),
                zeta22=c_b2 / (2 * m2 * w_n),
                zeta13=c_h / (2 * m1 * w_n),
                zeta23=c_h / (2 * m2 * w_n),
                zeta33=c_h / (2 * m_c1 * w_n),
                Fm=F_mean / (m_c1 * u),
                Fah=_te_amplitudes(e_amp, b_c),
                FaT=F_alt / (m_c1 * u),
                Fb1=check_finite("F_b1", F_b1) / (m1 * u),
                Fb2=check_finite("F_b2", F_b2) / (m2 * u),
                bh=b_h / b_c,
                bb1=b_b1 / b_c,
                bb2=b_b2 / b_c,
            )
        except (ZeroDivisionError, OverflowError):
            raise ParameterError(
                "the SI quantities (`m_g1`, `m_g2`, `I_g1`, `I_g2`, `d_g1`, `d_g2`, `k_h`, "
                "...) overflow or underflow the dimensionless parameters of eqs. (3c-k); "
                "check their units and magnitudes."
            ) from None
        for key, value in derived.items():
            value = max(value) if isinstance(value, tuple) else value
            if not (math.isfinite(value) and abs(value) <= PARAMETER_MAX):
                raise ParameterError(
                    f"the SI quantities give the dimensionless `{key}` = {value:g}, outside "
                    f"[-{PARAMETER_MAX:g}, {PARAMETER_MAX:g}]; check their units and magnitudes."
                )
        if not isinstance(strict, bool):
            raise ParameterError(f"`strict` must be True or False (got {strict!r}).")
        check_plausible(si, F_mean, strict)
        return cls(**derived, scale=scale, **kwargs)

    def replace(self, **changes) -> GearRotorSystem:
        """A copy with some parameters changed (validated again)."""
        allowed = {f.name for f in dataclasses.fields(self)}
        for key in changes:
            if key not in allowed:
                raise ParameterError(
                    f"unknown parameter `{key}`; accepted: {', '.join(sorted(allowed))}."
                )
        return dataclasses.replace(self, **changes)

    # -- SI frequencies both ways (need a physical scale) -----------------------------------
    def _need_scale(self) -> PhysicalScale:
        if self.scale is None:
            raise MissingScaleError(
                "this conversion needs a physical scale, which the system does not have; build "
                "it with GearRotorSystem.from_physical(...) or pass scale=PhysicalScale(...)."
            )
        return self.scale

    def omega_from_rpm(self, rpm):
        """Speed of gear 1 in rpm -> dimensionless Omega_h (:meth:`PhysicalScale.omega_from_rpm`).

        Examples
        --------
        >>> import geardyn as gd
        >>> s = gd.preset("fig17").replace(scale=gd.PhysicalScale(omega_n=2000.0, teeth=25))
        >>> w = s.omega_from_rpm(1200.0)  # 25 x 20 rev/s = 500 Hz mesh frequency
        >>> round(w, 6), round(s.rpm(w), 9), round(s.frequency_hz(w), 9)
        (1.570796, 1200.0, 500.0)

        See Also
        --------
        rpm, omega_from_hz, frequency_hz
        """
        return self._need_scale().omega_from_rpm(rpm)

    def omega_from_hz(self, f):
        """Mesh frequency in Hz -> dimensionless Omega_h (:meth:`PhysicalScale.omega_from_hz`).

        See Also
        --------
        frequency_hz : the inverse.
        """
        return self._need_scale().omega_from_hz(f)

    def rpm(self, omega):
        """Dimensionless Omega_h -> speed of gear 1 in rpm (:meth:`PhysicalScale.rpm`).

        See Also
        --------
        omega_from_rpm : the inverse.
        """
        return self._need_scale().rpm(omega)

    def frequency_hz(self, omega):
        """Dimensionless Omega_h -> mesh frequency in Hz (:meth:`PhysicalScale.frequency_hz`).

        See Also
        --------
        omega_from_hz : the inverse.
        """
        return self._need_scale().frequency_hz(omega)

    # -- derived views -----------------------------------------------------------------------
    @functools.cached_property
    def dofs(self) -> tuple[str, ...]:
        """Active coordinates, in the order of eq. (3a)."""
        return tuple(c for c in COORDINATES if c not in self.clamp)

    @functools.cached_property
    def n_dof(self) -> int:
        return len(self.dofs)

    @functools.cached_property
    def state_names(self) -> tuple[str, ...]:
        """Names of the first-order state: displacements, then velocities."""
        return self.dofs + tuple(f"{c}_dot" for c in self.dofs)

    @functools.cached_property
    def _index(self) -> list[int]:
        return [COORDINATES.index(c) for c in self.dofs]

    def matrices(self):
        """(M, C, K) of the active coordinates; K multiplies the element forces f(q)."""
        z = self
        M = np.array([[1.0, 0, 0], [0, 1.0, 0], [-1.0, 1.0, 1.0]])
        C = 2.0 * np.array(
            [[z.zeta11, 0, z.zeta13], [0, z.zeta22, -z.zeta23], [0, 0, z.zeta33]]
        )
        K = np.array([[z.kappa11, 0, z.kappa13], [0, z.kappa22, -z.kappa23], [0, 0, 1.0]])
        ix = np.ix_(self._index, self._index)
        return M[ix].copy(), C[ix].copy(), K[ix].copy()

    def forcing(self):
        """(F0, Fh, FT): mean force, internal amplitude per Omega_h^2, external amplitude.

        With a multi-harmonic ``Fah``, Fh is the first harmonic's (see :attr:`te_harmonics`).
        """
        F0 = np.array([-self.Fb1, self.Fb2, self.Fm])[self._index]
        Fh = np.array([0.0, 0.0, self.te_harmonics[0][1]])[self._index]
        FT = np.array([0.0, 0.0, self.FaT])[self._index]
        return F0, Fh, FT

    @functools.cached_property
    def elements(self):
        """One :class:`~geardyn.model.elements.Element` per active coordinate."""
        law = {
            "y_g1": lambda: bearing_element(self.bb1, self.bearing),
            "y_g2": lambda: bearing_element(self.bb2, self.bearing),
            "p": lambda: (mesh_element(self.bh) if self.mesh is None
                          else custom_element(self.mesh)),  # fmt: skip
        }
        return tuple(law[c]() for c in self.dofs)

    @functools.cached_property
    def is_piecewise_linear(self) -> bool:
        """True when every element is linear or a dead zone (the exact solver applies)."""
        return all(e.is_piecewise_linear for e in self.elements)

    @functools.cached_property
    def is_linear(self) -> bool:
        return not any(e.switches for e in self.elements)

    @property
    def has_internal(self) -> bool:
        return any(a > 0 for _, a, _ in self.te_harmonics)

    @property
    def te_harmonics(self) -> tuple:
        """``((l, F_ah,l, phi_h,l), ...)`` of the static transmission error, l = 1, 2, ...
        (one triple for a scalar ``Fah``)."""
        amps = self.Fah if isinstance(self.Fah, tuple) else (self.Fah,)
        phis = self.phi_h if isinstance(self.phi_h, tuple) else (self.phi_h,) * len(amps)
        return tuple((ell, a, ph) for ell, (a, ph) in enumerate(zip(amps, phis), start=1))

    @property
    def multi_harmonic(self) -> bool:
        """True when ``Fah`` is a sequence (several harmonics of the mesh frequency)."""
        return isinstance(self.Fah, tuple)

    @property
    def time_varying_stiffness(self) -> bool:
        """True when the mesh stiffness varies (a MeshStiffness with a non-zero amplitude)."""
        return self.mesh_stiffness is not None and not self.mesh_stiffness.is_constant

    @property
    def has_external(self) -> bool:
        return self.FaT > 0

    def parameters(self) -> dict:
        """Every dimensionless parameter, plus bearing law and clamping, as plain values
        (and the mesh law, ``mesh``, when it is a custom one)."""
        out = {k: getattr(self, k) for k in DIMENSIONLESS_PARAMETERS}
        b = self.bearing
        if isinstance(b, str):
            out["bearing"] = b
        elif isinstance(b, CompiledLaw):
            out["bearing"] = b.describe()
        else:
            out["bearing"] = f"RollingBearing({b.exponent}, {b.elements})"
        out["clamp"] = ",".join(self.clamp)
        if self.mesh is not None:
            out["mesh"] = self.mesh.describe()
        if self.mesh_stiffness is not None:
            out["mesh_stiffness"] = self.mesh_stiffness.describe()
        return out

    def law_description(self) -> str:
        """Which laws are not piecewise linear, in words (for error messages); '' if none."""
        parts = []
        if self.mesh is not None:
            parts.append(f"the mesh law {self.mesh.describe()} is a compiled custom law")
        b = self.bearing
        if any(c in self.dofs for c in ("y_g1", "y_g2")):
            if isinstance(b, CompiledLaw):
                parts.append(f"the bearing law {b.describe()} is a compiled custom law")
            elif not isinstance(b, str) or b in ("roller", "ball"):
                parts.append(f"the bearing law {b!r} is the exact rolling-element law")
        return " and ".join(parts)

    def static_te(self, t, omega):
        """Dimensionless static transmission error e(t) = F_ah sin(Omega_h t + phi_h)
        (sum_l F_ah,l sin(l Omega_h t + phi_h,l) for a multi-harmonic ``Fah``)."""
        if not self.multi_harmonic:
            return self.Fah * np.sin(omega * np.asarray(t) + self.phi_h)
        t = np.asarray(t, dtype=float)
        return sum(a * np.sin(ell * omega * t + ph) for ell, a, ph in self.te_harmonics)

    def __str__(self):
        label = self.name or "GearRotorSystem"
        laws = []
        if isinstance(self.bearing, CompiledLaw):
            laws.append(f"bearing law {self.bearing.name!r}")
        if self.mesh is not None:
            laws.append(f"mesh law {self.mesh.name!r}")
        if self.mesh_stiffness is not None:
            laws.append(f"{self.mesh_stiffness.kind} mesh stiffness")
        extra = f"; {', '.join(laws)}" if laws else ""
        return f"{label} ({self.n_dof}-DOF: {', '.join(self.dofs)}{extra})"


#: most harmonics of a multi-harmonic static transmission error
MAX_TE_HARMONICS = 64


def _is_sequence(value) -> bool:
    if isinstance(value, np.ndarray):
        return value.ndim > 0
    return isinstance(value, (list, tuple))


def _items(name, value) -> list:
    arr = np.asarray(value, dtype=object)
    if arr.ndim != 1:
        raise ParameterError(f"`{name}` must be a number or a flat sequence (got {value!r}).")
    return list(arr)


def _te_amplitudes(e_amp, b_c):
    """Fah from ``e_amp`` [m]: a float, or a tuple for a sequence of harmonics."""
    if _is_sequence(e_amp):
        return tuple(check_nonneg(f"e_amp[{i}]", v) / b_c
                     for i, v in enumerate(_items("e_amp", e_amp)))  # fmt: skip
    return check_nonneg("e_amp", e_amp) / b_c


def _damping(cname, c, zname, zeta, factor):
    if c is not None and zeta is not None:
        raise ParameterError(f"give either `{cname}` or `{zname}`, not both.")
    if c is not None:
        return check_nonneg(cname, c)
    if zeta is not None:
        return check_nonneg(zname, zeta) * factor
    return 0.0
