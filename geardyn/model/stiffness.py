"""Time-varying gear mesh stiffness, k(t) = k_h(t) / mean(k_h) (issue 15).

The mesh force of eq. (3a) of Kahraman & Singh (1991), the column (kappa_13, -kappa_23, 1)
times f_h(p), becomes k(t) f_h(p), with k(t) a periodic function of the mesh frequency
Omega_h and mean 1 (the mean mesh stiffness is the k_h of the dimensionless scaling). The
mesh damping stays constant. This extension follows Kahraman & Singh, "Interactions between
time-varying mesh stiffness and clearance non-linearities in a geared system", J. Sound Vib.
146(1) (1991) 135-156; it is beyond the paper this package reproduces.

Two forms:

- :meth:`MeshStiffness.fourier`: k(t) = 1 + sum_l a_l cos(l Omega_h t + phi_l), l = 1, 2, ...
- :meth:`MeshStiffness.rectangular`: the alternation of two and one tooth pairs in contact.
  With tau = frac(Omega_h t / (2 pi) + phase), k(t) = 1 + a s(tau), s = 2 - cr for
  tau < cr - 1 (two pairs) and s = -(cr - 1) otherwise; mean 1, peak-to-peak ``a``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import ParameterError, check_finite, check_nonneg

__all__ = ["MeshStiffness", "KINDS"]

KINDS = ("fourier", "rectangular")
#: most Fourier harmonics of a stiffness (a tooth-pass stiffness needs a handful)
MAX_HARMONICS = 64


def _as_tuple(name: str, values, check) -> tuple:
    if isinstance(values, (str, bytes)):
        raise ParameterError(f"`{name}` must be a sequence of real numbers (got {values!r}).")
    try:
        seq = list(np.atleast_1d(np.asarray(values, dtype=object)).reshape(-1))
    except (TypeError, ValueError):
        msg = f"`{name}` must be a sequence of real numbers (got {values!r})."
        raise ParameterError(msg) from None
    return tuple(check(f"{name}[{i}]", v) for i, v in enumerate(seq))


#: the scalars of :meth:`MeshStiffness.scalar`, per form: its field (Fourier: the field whose
#: first entry it is)
_SCALAR = {"rectangular": {"amplitude": "amplitude", "phase": "phase",
                           "contact_ratio": "contact_ratio"},
           "fourier": {"amplitude": "amplitudes", "phase": "phases"}}  # fmt: skip


#: largest magnitude of a phase (as of ``phi_h``, ``PARAMETER_MAX`` of the system): beyond
#: it Omega_h t + phase loses the time (at 1e300, k(t) is one constant level, mean != 1)
PHASE_MAX = 1e6


def _check_phase(name: str, value) -> float:
    value = check_finite(name, value)
    if abs(value) > PHASE_MAX:
        raise ParameterError(f"`{name}` must be in [-{PHASE_MAX:g}, {PHASE_MAX:g}] (got "
                             f"{value:g}); a phase is defined modulo one cycle.")  # fmt: skip
    return value


#: the fields of the other form, per form (they must keep their defaults)
_OTHER_FIELDS = {"fourier": ("contact_ratio", "amplitude", "phase"),
                 "rectangular": ("amplitudes", "phases")}  # fmt: skip
_ARGS = {"fourier": "amplitudes, phases", "rectangular": "contact_ratio, amplitude, phase"}


#: the rectangular form's contact ratio stays this far from 1 and 2 (each contact interval
#: at least a thousandth of a mesh cycle: closer, the switch times crowd and the work of a
#: period grows without bound)
CONTACT_RATIO_MARGIN = 1e-3
#: largest peak-to-peak amplitude of the rectangular form, in units of the mean stiffness
AMPLITUDE_MAX = 10.0

@dataclass(frozen=True)
class MeshStiffness:
    """Periodic mesh stiffness over its mean, k(t) (mean 1), at the mesh frequency Omega_h.

    Build it with :meth:`fourier` or :meth:`rectangular`; pass it to
    :class:`~geardyn.GearRotorSystem` as ``mesh_stiffness``.

    Attributes
    ----------
    kind : {"fourier", "rectangular"}
    amplitudes, phases : tuple of float
        Fourier form: a_l and phi_l of harmonic l = 1, 2, ... (empty for the rectangular form).
    contact_ratio, amplitude, phase : float
        Rectangular form: cr in [1.001, 1.999], peak-to-peak amplitude a, phase in mesh cycles
        (0 for the Fourier form).

    See Also
    --------
    parametric_stability : its parametric instability regions.
    GearRotorSystem : takes it as ``mesh_stiffness``.

    Notes
    -----
    Equal stiffnesses compare and hash equal; the object is immutable.

    Examples
    --------
    >>> import geardyn as gd
    >>> k = gd.MeshStiffness.rectangular(1.6, 0.2)
    >>> k.kind, round(k.minimum(), 4)
    ('rectangular', 0.88)
    >>> gd.MeshStiffness.fourier([0.1, 0.05]).amplitudes
    (0.1, 0.05)
    >>> s = gd.preset("fig17", mesh_stiffness=k)
    """

    kind: str
    amplitudes: tuple = ()
    phases: tuple = ()
    contact_ratio: float = 0.0
    amplitude: float = 0.0
    phase: float = 0.0

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ParameterError(
                f"`kind` must be one of {', '.join(KINDS)} (got {self.kind!r}); build a "
                "MeshStiffness with MeshStiffness.fourier or MeshStiffness.rectangular."
            )
        other = _OTHER_FIELDS[self.kind]
        for name in other:  # (kept silently, it made two equal forms compare unequal)
            v = getattr(self, name)
            if not (type(v) in (int, float, tuple) and v == type(v)()):
                raise ParameterError(
                    f"`{name}` is not a field of the {self.kind} form (got {v!r}); build a "
                    f"MeshStiffness with MeshStiffness.{self.kind}({_ARGS[self.kind]})."
                )
        if self.kind == "fourier":
            self._check_fourier()
        else:
            self._check_rectangular()

    def _check_fourier(self):
        amps = _as_tuple("amplitudes", self.amplitudes, check_nonneg)
        if not 1 <= len(amps) <= MAX_HARMONICS:
            raise ParameterError(
                f"`amplitudes` must hold 1 to {MAX_HARMONICS} harmonics (got {len(amps)})."
            )
        phs = self.phases if len(self.phases) or not amps else (0.0,) * len(amps)
        phs = _as_tuple("phases", phs, _check_phase)
        if len(phs) != len(amps):
            raise ParameterError(
                f"`phases` must hold one phase per amplitude ({len(amps)}) (got {len(phs)})."
            )
        object.__setattr__(self, "amplitudes", amps)
        object.__setattr__(self, "phases", phs)
        kmin = self.minimum()
        if not kmin > 0.0:
            raise ParameterError(
                f"`amplitudes` {list(amps)} make k(t) reach {kmin:.4g} <= 0; the mesh "
                "stiffness must stay positive (keep the sum of the amplitudes below 1)."
            )

    def _check_rectangular(self):  # (bounds: CONTACT_RATIO_MARGIN, AMPLITUDE_MAX)
        cr = check_finite("contact_ratio", self.contact_ratio)
        lo, hi = 1.0 + CONTACT_RATIO_MARGIN, 2.0 - CONTACT_RATIO_MARGIN
        if not lo <= cr <= hi:
            raise ParameterError(
                f"`contact_ratio` must be in [{lo:g}, {hi:g}] (got {cr!r}); it is the mean "
                "number of tooth pairs in contact, and within "
                f"{CONTACT_RATIO_MARGIN:g} of 1 or 2 one contact interval lasts under a "
                "thousandth of a mesh cycle (drop the stiffness variation instead)."
            )
        a = check_nonneg("amplitude", self.amplitude)
        if a > AMPLITUDE_MAX:
            raise ParameterError(
                f"`amplitude` must be <= {AMPLITUDE_MAX:g} (got {a:g}): the peak-to-peak "
                "variation in units of the mean mesh stiffness (real spur gears: 0.2-0.8)."
            )
        ph = _check_phase("phase", self.phase)
        if not 1.0 - a * (cr - 1.0) > 0.0:
            raise ParameterError(
                f"`amplitude` must be < 1 / (contact_ratio - 1) = {1.0 / (cr - 1.0):.6g} (got "
                f"{a}); the one-pair stiffness 1 - amplitude (contact_ratio - 1) must stay > 0."
            )
        for name, v in (("contact_ratio", cr), ("amplitude", a), ("phase", ph)):
            object.__setattr__(self, name, v)

    # -- constructors --------------------------------------------------------------------
    @classmethod
    def fourier(cls, amplitudes, phases=None) -> MeshStiffness:
        """k(t) = 1 + sum_l a_l cos(l Omega_h t + phi_l), l = 1, 2, ...

        Parameters
        ----------
        amplitudes : float or sequence of float
            a_1, a_2, ... (>= 0), one per harmonic of the mesh frequency, at most 64.
        phases : float or sequence of float, optional
            phi_1, phi_2, ... [rad], as many as ``amplitudes``, each in [-1e6, 1e6]; zeros by
            default.

        Returns
        -------
        MeshStiffness

        Raises
        ------
        ParameterError
            For a negative or non-finite amplitude, a phase count that differs from the
            amplitude count, or amplitudes that make k(t) reach 0 or below somewhere in the
            mesh cycle (the minimum of k is checked on a fine grid; the sum of the amplitudes
            may exceed 1 where the harmonics do not peak together: ``fourier([0.5, 0.5])``
            keeps k >= 0.44 and is accepted).
        """
        amps = _as_tuple("amplitudes", amplitudes, check_nonneg)
        if phases is None:
            return cls("fourier", amplitudes=amps, phases=(0.0,) * len(amps))
        phs = _as_tuple("phases", phases, _check_phase)
        if len(phs) != len(amps):  # (checked here too: an empty sequence is not "none")
            raise ParameterError(
                f"`phases` must hold one phase per amplitude ({len(amps)}) (got {len(phs)})."
            )
        return cls("fourier", amplitudes=amps, phases=phs)

    @classmethod
    def rectangular(cls, contact_ratio, amplitude, phase=0.0) -> MeshStiffness:
        """The single / double tooth contact alternation (a rectangular wave of mean 1).

        With tau = frac(Omega_h t / (2 pi) + phase), k(t) = 1 + a s(tau) with
        s = 2 - cr for tau < cr - 1 (two pairs in contact) and s = -(cr - 1) otherwise.

        Parameters
        ----------
        contact_ratio : float
            Profile contact ratio cr, 1.001 <= cr <= 1.999 (``CONTACT_RATIO_MARGIN``).
        amplitude : float
            Peak-to-peak amplitude a >= 0 (the two-pair level minus the one-pair level),
            with 1 - a (cr - 1) > 0.
        phase : float
            Phase in mesh cycles (a fraction of the tooth-pass period), in [-1e6, 1e6].

        Returns
        -------
        MeshStiffness

        Raises
        ------
        ParameterError
            For cr outside (1, 2), a negative amplitude, or one that makes the one-pair level
            1 - a (cr - 1) <= 0.
        """
        return cls("rectangular", contact_ratio=contact_ratio, amplitude=amplitude, phase=phase)

    # -- views ---------------------------------------------------------------------------
    @property
    def piecewise_constant(self) -> bool:
        """True for the rectangular form (the exact solver can take it)."""
        return self.kind == "rectangular"

    @property
    def is_constant(self) -> bool:
        """True when every amplitude is zero: k(t) = 1, the paper's model."""
        if self.kind == "rectangular":
            return self.amplitude == 0.0
        return all(a == 0.0 for a in self.amplitudes)

    @property
    def levels(self) -> tuple:
        """Rectangular form: ``(k_two_pairs, k_one_pair)`` = (1 + a (2 - cr), 1 - a (cr - 1))."""
        if self.kind != "rectangular":
            raise ParameterError("`levels` is defined for the rectangular stiffness only.")
        a, cr = self.amplitude, self.contact_ratio
        return (1.0 + a * (2.0 - cr), 1.0 - a * (cr - 1.0))

    def __call__(self, t, omega_h):
        """k(t) at times ``t`` (array_like) for the mesh frequency ``omega_h``."""
        t = np.asarray(t, dtype=float)
        w = float(omega_h)
        if self.kind == "fourier":
            k = np.ones_like(t)
            for ell, (a, ph) in enumerate(zip(self.amplitudes, self.phases), start=1):
                k = k + a * np.cos(ell * w * t + ph)
            return k
        two, one = self.levels
        tau = np.mod(w * t / (2.0 * math.pi) + self.phase, 1.0)
        return np.where(tau < self.contact_ratio - 1.0, two, one)

    def switch_times(self, t0, t1, omega_h) -> np.ndarray:
        """Sorted times in (t0, t1] where the rectangular k(t) jumps (tau crossing 0 and
        cr - 1); empty for the Fourier form. A zero amplitude keeps its switch times (the
        jump is then from a level to itself)."""
        if self.kind != "rectangular":
            return np.empty(0)
        w = float(omega_h)
        c = 2.0 * math.pi / w  # mesh period
        out = []
        for frac in (0.0, self.contact_ratio - 1.0):
            # times t = (m + frac - phase) c for integers m
            m0 = math.floor(t0 / c + self.phase - frac)
            m1 = math.floor(t1 / c + self.phase - frac) + 1
            for m in range(m0, m1 + 1):
                t = (m + frac - self.phase) * c
                if t0 < t <= t1:
                    out.append(t)
        return np.array(sorted(out))

    def minimum(self) -> float:
        """Smallest value of k(t) (the Fourier form sampled on 4096 points per mesh cycle,
        then refined by a local search)."""
        if self.kind == "rectangular":
            return min(self.levels)
        x = np.linspace(0.0, 2.0 * math.pi, 4096, endpoint=False)
        k = self(x, 1.0)
        i = int(np.argmin(k))
        lo, hi = x[i] - 2.0 * math.pi / 4096, x[i] + 2.0 * math.pi / 4096
        xs = np.linspace(lo, hi, 257)
        return float(min(k.min(), self(xs, 1.0).min()))

    def describe(self) -> str:
        """A short text (for parameters(), labels and messages)."""
        if self.kind == "fourier":
            return f"fourier(amplitudes={list(self.amplitudes)}, phases={list(self.phases)})"
        return (f"rectangular(contact_ratio={self.contact_ratio!r}, "
                f"amplitude={self.amplitude!r}, phase={self.phase!r})")  # fmt: skip

    def to_dict(self) -> dict:
        if self.kind == "fourier":
            return {"kind": self.kind, "amplitudes": list(self.amplitudes),
                    "phases": list(self.phases)}  # fmt: skip
        return {"kind": self.kind, "contact_ratio": self.contact_ratio,
                "amplitude": self.amplitude, "phase": self.phase}  # fmt: skip

    def scalar(self, name: str) -> float:
        """The scalar a study varies: ``"amplitude"`` (rectangular: the peak-to-peak
        amplitude; Fourier: a_1), ``"phase"`` (rectangular: the phase; Fourier: phi_1) or
        ``"contact_ratio"`` (rectangular only)."""
        v = getattr(self, _SCALAR[self.kind][name])
        return float(v if self.kind == "rectangular" else v[0])

    def with_scalar(self, name: str, value: float) -> MeshStiffness:
        """A copy with :meth:`scalar` ``name`` set to ``value`` (validated again)."""
        field = _SCALAR[self.kind].get(name)
        if field is None:
            raise ParameterError(f"a {self.kind} MeshStiffness has no `{name}`; it has "
                                 f"{', '.join(_SCALAR[self.kind])}.")  # fmt: skip
        value = check_finite(name, value)  # (float() let a string or 10**400 through raw)
        if self.kind == "rectangular":
            return self.with_(**{field: value})
        return self.with_(**{field: (value,) + tuple(getattr(self, field)[1:])})

    def with_(self, **changes) -> MeshStiffness:
        """A copy with some of its constructor arguments changed (validated again):
        ``amplitude``, ``contact_ratio``, ``phase`` (rectangular) or ``amplitudes``,
        ``phases`` (fourier)."""
        args: dict[str, Any]
        if self.kind == "rectangular":
            args = {"contact_ratio": self.contact_ratio, "amplitude": self.amplitude,
                    "phase": self.phase}  # fmt: skip
            allowed = tuple(args)
        else:
            args = {"amplitudes": self.amplitudes, "phases": self.phases}
            allowed = tuple(args)
        for key in changes:
            if key not in allowed:
                raise ParameterError(
                    f"unknown argument `{key}` of a {self.kind} MeshStiffness; accepted: "
                    f"{', '.join(allowed)}."
                )
        args.update(changes)
        return getattr(MeshStiffness, self.kind)(**args)

    def __str__(self):
        return self.describe()
