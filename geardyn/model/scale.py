"""Physical scale of a dimensionless system: what is needed to convert results back to SI.

The dimensionless model (3a) uses the characteristic length b_c, the mesh natural frequency
omega_n = sqrt(k_h / m_c1) and time t = omega_n * t_bar. A :class:`PhysicalScale` stores those
and the stiffnesses and dampings needed for forces; any field may be unknown (``None``), and a
conversion that needs an unknown field raises :class:`MissingScaleError` naming it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

from .._validate import GeardynError, check_int, check_nonneg, check_positive

__all__ = ["PhysicalScale", "MissingScaleError"]


class MissingScaleError(GeardynError, ValueError):
    """A physical conversion needs a quantity the system was not given.

    See Also
    --------
    PhysicalScale : the quantities a conversion needs.
    GeardynError : the base class.

    Examples
    --------
    >>> import geardyn as gd
    >>> try:
    ...     gd.PhysicalScale().length_um(1.0)
    ... except gd.MissingScaleError as e:
    ...     print(type(e).__name__, isinstance(e, gd.GeardynError))
    MissingScaleError True
    """


def _nonneg_frequency(name: str, value, unit: str):
    """A finite, non-negative frequency (scalar or array), else ParameterError naming it."""
    import numpy as np

    from .._validate import ParameterError

    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(f"`{name}` must be a number in {unit} (got {value!r:.60}).") from None
    if not np.all(np.isfinite(a)) or np.any(a < 0):
        raise ParameterError(f"`{name}` must be finite and >= 0 {unit} (got {value!r:.60}).")
    return float(a) if a.ndim == 0 else a


@dataclass(frozen=True)
class PhysicalScale:
    """SI quantities behind a dimensionless system (``None`` = unknown).

    Attributes
    ----------
    b_c : characteristic length [m]
    k_h : mesh stiffness [N/m]
    omega_n : mesh natural frequency sqrt(k_h / m_c1) [rad/s]
    m_c1 : equivalent gear-pair mass, eq. (1e) [kg]
    m_g1, m_g2 : gear masses [kg]
    k_b1, k_b2 : bearing stiffnesses [N/m]
    c_h, c_b1, c_b2 : viscous damping coefficients [N s/m]
    F_mean : mean mesh force F_m bar = 2 T_g1m / d_g1 [N]
    teeth : tooth count z_1 of gear 1 (mesh frequency = z_1 * shaft speed)
    inputs : the SI arguments of :meth:`GearRotorSystem.from_physical` that built the system,
        as ``(name, value)`` pairs (empty for a scale given by hand): what a study varying
        ``T_mean``, ``backlash``, ... rebuilds the system from. Not part of the scale's
        equality, hash or repr (so neither of the fingerprints of stored results).

    See Also
    --------
    GearRotorSystem : holds the scale as ``scale``.
    GearRotorSystem.omega_from_rpm : a shaft speed in rpm as Omega_h.
    MissingScaleError : raised when a needed quantity is unknown.

    Examples
    --------
    >>> import geardyn as gd
    >>> sc = gd.PhysicalScale(b_c=1e-4, omega_n=2000.0, teeth=25)
    >>> round(float(sc.length_um(0.5)), 6), round(float(sc.time_s(2000.0)), 6)
    (50.0, 1.0)
    >>> round(float(sc.rpm(1.0)), 2)
    763.94
    """

    b_c: float | None = None
    k_h: float | None = None
    omega_n: float | None = None
    m_c1: float | None = None
    m_g1: float | None = None
    m_g2: float | None = None
    k_b1: float | None = None
    k_b2: float | None = None
    c_h: float | None = None
    c_b1: float | None = None
    c_b2: float | None = None
    F_mean: float | None = None
    teeth: int | None = None
    inputs: tuple = field(default=(), compare=False, repr=False)

    def __post_init__(self):
        for name, value in self.known().items():
            if value is None:
                continue
            if name == "teeth":
                check_int("teeth", value, minimum=1)
            elif name.startswith("c_") or name == "F_mean":
                check_nonneg(name, value)
            else:
                check_positive(name, value)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The physical quantities (every field but ``inputs``)."""
        return tuple(f.name for f in fields(cls) if f.name != "inputs")

    def known(self) -> dict:
        """``{field: value}`` of the physical quantities (``None`` = unknown)."""
        return {k: getattr(self, k) for k in self.field_names()}

    @property
    def si_inputs(self) -> dict:
        """The SI arguments of from_physical behind the system (``{}`` if none)."""
        return dict(self.inputs)

    def to_attrs(self) -> dict:
        """``{"scale_<field>": value}`` of the known quantities: what every dataset of
        geardyn stores, so that :meth:`from_attrs` rebuilds the scale from a file."""
        return {f"scale_{k}": v for k, v in self.known().items() if v is not None}

    @classmethod
    def from_attrs(cls, attrs) -> PhysicalScale | None:
        """The scale stored in a dataset's attributes (``scale_<field>``; others ignored),
        e.g. ``PhysicalScale.from_attrs(xarray.open_dataset(path).attrs)``; None if the
        dataset has none.

        Examples
        --------
        >>> from geardyn import PhysicalScale
        >>> sc = PhysicalScale(omega_n=2000.0, teeth=25)
        >>> PhysicalScale.from_attrs(sc.to_attrs()) == sc
        True
        """
        got = {k: attrs[f"scale_{k}"] for k in cls.field_names() if f"scale_{k}" in attrs}
        if not got:
            return None
        got = {k: (int(v) if k == "teeth" else float(v)) for k, v in got.items()}
        return cls(**got)

    def need(self, *names: str):
        """Return the named fields, raising :class:`MissingScaleError` if one is unknown."""
        values = []
        for name in names:
            value = getattr(self, name)
            if value is None:
                raise MissingScaleError(
                    f"this conversion needs the physical quantity `{name}`, which the system "
                    "does not have; build it with GearRotorSystem.from_physical(...) or pass "
                    "scale=PhysicalScale(...)."
                )
            values.append(value)
        return values[0] if len(values) == 1 else tuple(values)

    # -- conversions -----------------------------------------------------------------------
    def length_um(self, x):
        """Dimensionless length -> micrometres."""
        return x * self.need("b_c") * 1e6

    def frequency_hz(self, omega):
        """Dimensionless frequency Omega -> Hz (Omega * omega_n / 2 pi)."""
        return omega * self.need("omega_n") / (2.0 * math.pi)

    def rpm(self, omega):
        """Dimensionless mesh frequency Omega_h -> speed of gear 1 in rpm (needs ``teeth``)."""
        return 60.0 * self.frequency_hz(omega) / self.need("teeth")

    def omega_from_hz(self, f):
        """Mesh (excitation) frequency in Hz -> dimensionless Omega (2 pi f / omega_n); the
        inverse of :meth:`frequency_hz`. Arrays work element-wise.

        Examples
        --------
        >>> from geardyn import PhysicalScale
        >>> sc = PhysicalScale(omega_n=2000.0, teeth=25)
        >>> round(sc.omega_from_hz(sc.frequency_hz(1.4)), 12)
        1.4

        See Also
        --------
        omega_from_rpm : the same from the speed of gear 1.
        """
        return _nonneg_frequency("f", f, "Hz") * (2.0 * math.pi) / self.need("omega_n")

    def omega_from_rpm(self, rpm):
        """Speed of gear 1 in rpm -> dimensionless mesh frequency Omega_h (needs ``teeth``:
        the mesh frequency is ``teeth * rpm / 60`` Hz); the inverse of :meth:`rpm`.

        Examples
        --------
        >>> from geardyn import PhysicalScale
        >>> sc = PhysicalScale(omega_n=2000.0, teeth=25)
        >>> round(sc.omega_from_rpm(1200.0), 6)  # 25 teeth x 20 rev/s = 500 Hz
        1.570796

        See Also
        --------
        rpm : the inverse; omega_from_hz : from the mesh frequency.
        """
        rpm = _nonneg_frequency("rpm", rpm, "rpm")
        return self.omega_from_hz(rpm * self.need("teeth") / 60.0)

    def time_s(self, t):
        """Dimensionless time -> seconds."""
        return t / self.need("omega_n")

    def mesh_force(self, f, fdot_velocity):
        """Mesh force [N] from f_h(p) and dp/dt (dimensionless): k_h b_c f + c_h b_c omega_n p'."""
        b_c, k_h, w = self.need("b_c", "k_h", "omega_n")
        c_h = self.c_h or 0.0
        return k_h * b_c * f + c_h * b_c * w * fdot_velocity

    def bearing_force(self, i: int, f, velocity):
        """Bearing i force [N] from f_bi(y) and dy/dt (dimensionless)."""
        b_c, w = self.need("b_c", "omega_n")
        k = self.need(f"k_b{i}")
        c = getattr(self, f"c_b{i}") or 0.0
        return k * b_c * f + c * b_c * w * velocity
