"""The parameter registry: every name a user can set or vary, defined once (issue 23).

One :class:`Parameter` per name, with its kind, bounds, description, unit and precondition;
sweeps, regime maps, continuation, parametric stability, the CLI's ``--set``, the explorer's
JSON and study files all look names up here (:func:`lookup`), apply them here
(:func:`apply`) and read their value here (:func:`value_of`), so a name works everywhere
with one error message. :func:`geardyn.model.spec.system_from_spec` is the one reader of a
system built from these names.

Kinds (:data:`KINDS`)
---------------------
``frequency``
    ``omega``, ``omega_T``: solver-level frequencies passed to simulate, not system fields.
    ``omega_T = None`` means "equal to omega" (Fig. 10) and stays tied when omega varies.
``si_frequency``
    ``rpm``, ``hz``: the excitation frequency as the speed of gear 1 [rpm] (needs the scale's
    ``teeth``) or the mesh frequency [Hz], converted to ``omega`` with the system's
    :class:`~geardyn.PhysicalScale`. A fixed ``rpm`` / ``hz`` is converted after the other
    changes of a point (:func:`apply_changes`), so it stays a speed when a swept ``k_h`` or
    mass moves omega_n.
``field``
    A field of :class:`~geardyn.GearRotorSystem` (its dimensionless parameters of eq. 3a,
    whose bounds :class:`~geardyn.GearRotorSystem` itself checks from here; and the
    non-numeric ``bearing``, ``clamp``, ``mesh_stiffness``, which can be set, not varied).
    ``Fah`` / ``phi_h`` of a multi-harmonic transmission error are those of harmonic 1.
``derived``
    A name the paper uses that is not a field but sets several (``k_hat``, ``bb``,
    ``Fah_ratio``) and, beyond the paper (issue 15), the mesh stiffness and the
    transmission-error harmonics (``stiffness_amplitude``, ``contact_ratio``,
    ``stiffness_phase``, ``Fah2``, ``Fah3``).
``si``
    An SI argument of :meth:`~geardyn.GearRotorSystem.from_physical`, for a system built
    with it: the system is rebuilt from its SI inputs (kept in its scale) with that one
    changed, at the same characteristic length b_c (so that the dimensionless results of
    every point are in the same unit, and a backlash of 0 is a point like any other).
    ``e_amp`` is the amplitude of harmonic 1; setting ``k_b1`` / ``k_b2`` of a system given
    ``k_hat`` sets both from it first, ``c_h`` replaces ``zeta_h`` (and so on). A system
    changed after from_physical (its dimensionless parameters no longer those of its SI
    inputs) is refused, as is one without SI inputs.

Derived parameters
------------------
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
``stiffness_amplitude``, ``contact_ratio``, ``stiffness_phase``
    Of the system's :class:`~geardyn.MeshStiffness`: the amplitude (peak-to-peak of the
    rectangular form, a_1 of the Fourier form, its other harmonics kept), the contact ratio
    of the rectangular form in [1.001, 1.999], the phase (rectangular: mesh cycles; Fourier:
    phi_1, rad).
``Fah2``, ``Fah3``
    The amplitude of harmonic 2 (3) of the static transmission error (``Fah`` becomes a
    sequence; missing harmonics are 0).
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import OMEGA_RANGE, ParameterError, check_finite, check_nonneg, check_positive
from .si import SI_PARAMETERS, SI_UNITS

__all__ = ["DERIVED", "FREQUENCY_NAMES", "KINDS", "PARAMETERS", "PARAMETER_MAX", "Parameter",
           "SI_FREQUENCIES", "SOLVER_PARAMETERS", "allowed_parameters", "allowed_summary",
           "apply", "apply_changes", "check_one_frequency", "continuable_parameters",
           "lookup", "value_of"]  # fmt: skip

#: largest magnitude of a dimensionless parameter (the paper's are below 10): beyond it the
#: model is not a gear pair any more and the solvers lose every digit
PARAMETER_MAX = 1e6
#: the kinds of :class:`Parameter`, in the order :func:`allowed_parameters` lists them
KINDS = ("frequency", "si_frequency", "field", "derived", "si")


@dataclass(frozen=True)
class Parameter:
    """One name a user can set or vary: its kind, bounds, meaning and precondition.

    Attributes
    ----------
    name : str
        The name, as every front end spells it.
    kind : {"frequency", "si_frequency", "field", "derived", "si"}
        See the module docstring.
    description : str
        One line: what it means.
    unit : str
        ``"1"`` for a dimensionless number, an SI unit otherwise; ``""`` if not a number.
    bound : {"positive", "nonneg", "finite", "omega", None}
        Its values: > 0, >= 0, any finite real, in the solvers' frequency range
        (:data:`geardyn._validate.OMEGA_RANGE`), or not a number (None).
    hint : str
        Added to the message of a value out of bounds (``"use 0 for a linear mesh"``).
    requires : str
        The precondition on the system, in words ('' if none).
    continuable : bool
        :func:`geardyn.continue_branch` can follow a branch in it.

    See Also
    --------
    PARAMETERS : every one, by name.
    lookup : the one by name, with a "did you mean" for a typo.
    geardyn.system_from_spec : the reader of a system from these names.

    Examples
    --------
    >>> from geardyn.model.parameters import PARAMETERS
    >>> p = PARAMETERS["bh"]
    >>> p.kind, p.bound, p.allowed()
    ('field', 'nonneg', 'in [0, 1e+06]')
    >>> try:
    ...     p.check(-0.5)
    ... except ValueError as e:
    ...     print(e)
    `bh` must be >= 0 (got -0.5); use 0 for a linear mesh.
    """

    name: str
    kind: str
    description: str
    unit: str = "1"
    bound: str | None = "finite"
    hint: str = ""
    requires: str = ""
    continuable: bool = True
    _changes: Callable[..., dict] | None = None
    _value: Callable[..., float] | None = None
    _check: Callable[..., None] | None = None

    @property
    def numeric(self) -> bool:
        """True for a real-valued name (one a study can vary)."""
        return self.bound is not None

    def allowed(self) -> str:
        """The allowed values, in words (``"> 0"``, ``"[0.0001, 10000]"``...)."""
        return {"positive": f"in (0, {PARAMETER_MAX:g}]", "nonneg": f"in [0, {PARAMETER_MAX:g}]",
                "finite": f"in [-{PARAMETER_MAX:g}, {PARAMETER_MAX:g}]",
                "omega": f"in [{OMEGA_RANGE[0]:g}, {OMEGA_RANGE[1]:g}]",
                None: "not a number"}[self.bound]  # fmt: skip

    def check(self, value) -> float:
        """``value`` as a float within the bounds, else a :class:`~geardyn.ParameterError`
        naming the name, the value and what is allowed (the messages of
        :mod:`geardyn._validate`)."""
        if self.bound == "positive":
            value = check_positive(self.name, value, self.hint)
        elif self.bound == "nonneg":
            value = check_nonneg(self.name, value, self.hint)
        else:
            value = check_finite(self.name, value)
        if self.bound == "omega":
            lo, hi = OMEGA_RANGE
            if not lo <= value <= hi:
                raise ParameterError(f"`{self.name}` must be in [{lo:g}, {hi:g}] (got "
                                     f"{value:g}).")  # fmt: skip
        elif self.kind != "si" and abs(value) > PARAMETER_MAX:
            raise ParameterError(
                f"`{self.name}` must be in [-{PARAMETER_MAX:g}, {PARAMETER_MAX:g}] (got "
                f"{value:g}); the dimensionless parameters of the paper are below 10."
            )
        return value

    def require(self, system) -> None:
        """Raise a :class:`~geardyn.ParameterError` if ``system`` lacks what this name needs
        (a mesh stiffness, SI inputs, a physical scale...)."""
        if self._check is not None:
            self._check(system)


# -- preconditions ------------------------------------------------------------------------------
def _needs_stiffness(name: str, rectangular: bool = False):
    def check(system) -> None:
        ks = getattr(system, "mesh_stiffness", None)
        if ks is None:
            raise ParameterError(
                f"cannot vary `{name}`: the system has no `mesh_stiffness`; `{name}` needs "
                "a system with a `mesh_stiffness` (MeshStiffness.rectangular(...) or "
                "MeshStiffness.fourier(...))."
            )
        if rectangular and ks.kind != "rectangular":
            raise ParameterError(
                f"cannot vary `{name}`: the system's mesh stiffness is the Fourier form; "
                f"'{name}' needs a rectangular one (only it has a contact ratio)."
            )

    return check


def _needs_scale(name: str):
    def check(system) -> None:
        scale = system.scale
        if scale is None:
            raise ParameterError(f"`{name}` needs a system with a physical scale: build it "
                                 "with GearRotorSystem.from_physical(...) (with `teeth` for "
                                 "rpm) or pass scale=PhysicalScale(omega_n=..., teeth=...).")
        if name == "rpm" and scale.teeth is None:
            raise ParameterError("`rpm` needs the tooth count of gear 1 (the mesh frequency is "
                                 "teeth x rpm / 60): build the system with from_physical(..., "
                                 "teeth=...), or give the mesh frequency as `hz`.")  # fmt: skip
        if scale.omega_n is None:
            raise ParameterError(f"`{name}` needs the scale's `omega_n` (the mesh natural "
                                 "frequency), which the system's physical scale does not "
                                 "have.")  # fmt: skip

    return check


def _needs_si(name: str):
    return lambda system: _si_inputs(system, name) and None


def _si_inputs(system, name: str) -> dict:
    """The SI inputs of a system built with from_physical (still the system's own)."""
    scale = system.scale
    inputs = scale.si_inputs if scale is not None else {}
    if not inputs:
        raise ParameterError(f"`{name}` needs a system built with "
                             "GearRotorSystem.from_physical(...) (this one has no SI inputs).")
    same = system.__dict__.get("_si_current")  # (systems are immutable: checked once each)
    if same is None:
        same = type(system).from_physical(**inputs).parameters() == system.parameters()
        system.__dict__["_si_current"] = same
    if not same:
        raise ParameterError(
            f"`{name}` needs the SI inputs of the system, but it was changed after "
            "GearRotorSystem.from_physical(...) (its dimensionless parameters are no longer "
            "those of its SI inputs); build it again with from_physical(...) instead."
        )
    return inputs


# -- field changes of the derived names --------------------------------------------------------
#: fields that hold one value per transmission-error harmonic when ``Fah`` is a sequence
HARMONIC_FIELDS = ("Fah", "phi_h")


def _field(name: str):
    """Changes that set the plain field ``name``: of a multi-harmonic transmission error,
    ``Fah`` and ``phi_h`` are those of harmonic 1 (the others kept, as ``Fah2`` and ``Fah3``
    set theirs)."""

    def change(system, value: float) -> dict:
        old = getattr(system, name, None)
        if name in HARMONIC_FIELDS and isinstance(old, tuple):
            return {name: (float(value),) + tuple(old[1:])}
        return {name: float(value)}

    return change


def _field_value(name: str):
    def value(system) -> float:
        old = getattr(system, name)
        return float(old[0]) if isinstance(old, tuple) else float(old)

    return value


def _k_hat(system, value: float) -> dict:
    return {"kappa11": value * system.kappa13, "kappa22": value * system.kappa23}


def _k_hat_value(system) -> float:
    a, b = system.kappa11 / system.kappa13, system.kappa22 / system.kappa23
    if a != b:
        raise ParameterError(f"`k_hat` of the system is not defined: kappa11 / kappa13 = {a:g} "
                             f"and kappa22 / kappa23 = {b:g} differ.")  # fmt: skip
    return float(a)


def _bb_value(system) -> float:
    if system.bb1 != system.bb2:
        raise ParameterError(f"`bb` of the system is not defined: bb1 = {system.bb1:g} and "
                             f"bb2 = {system.bb2:g} differ.")  # fmt: skip
    return float(system.bb1)


def _ratio_value(system) -> float:
    if system.Fm == 0:
        raise ParameterError("`Fah_ratio` of the system is not defined: its `Fm` is 0.")
    return _field_value("Fah")(system) / system.Fm


def _stiffness(name: str):
    """Changes of the system's MeshStiffness: ``name`` (a derived name) set to the value."""
    scalar = name.removeprefix("stiffness_")

    def change(system, value: float) -> dict:
        try:
            return {"mesh_stiffness": system.mesh_stiffness.with_scalar(scalar, value)}
        except ParameterError as exc:
            raise ParameterError(f"`{name}` = {value:g}: {exc}") from None

    return change, lambda system: system.mesh_stiffness.scalar(scalar)


def _te_harmonic(ell: int):
    """Changes of Fah: the amplitude of harmonic ``ell`` set to the value."""

    def change(system, value: float) -> dict:
        amps = [a for _, a, _ in system.te_harmonics]
        amps += [0.0] * (ell - len(amps))
        amps[ell - 1] = value
        if value < 0 or not np.isfinite(value):
            raise ParameterError(f"`Fah{ell}` must be >= 0 and finite (got {value:g}).")
        out: dict[str, Any] = {"Fah": tuple(amps)}
        if isinstance(system.phi_h, tuple):  # one phase per harmonic: 0 for the new ones
            out["phi_h"] = tuple(system.phi_h) + (0.0,) * (len(amps) - len(system.phi_h))
        return out

    def value(system) -> float:
        h = system.te_harmonics
        return float(h[ell - 1][1]) if len(h) >= ell else 0.0

    return change, value


#: from_physical arguments that exclude one another: setting the key drops the value's
_EXCLUSIVE = {"c_h": "zeta_h", "c_b1": "zeta_b1", "c_b2": "zeta_b2"}


def _apply_si(system, name: str, value: float):
    """The system rebuilt by from_physical with the SI input ``name`` set to ``value``."""
    new = dict(_si_inputs(system, name))
    if name in ("k_b1", "k_b2") and new.get("k_hat") is not None:
        new["k_b1"] = new["k_b2"] = new.pop("k_hat") * new["k_h"]
    if name in _EXCLUSIVE:
        new[_EXCLUSIVE[name]] = None
    old = new.get(name)
    given: Any = value
    if name == "e_amp" and old is not None and np.ndim(old) > 0 and np.size(old) > 1:
        given = (value, *tuple(np.ravel(old))[1:])  # harmonic 1; the others kept
    new[name] = given
    new["b_c"] = system.scale.b_c  # one unit of length for every point
    new.update(name=system.name, description=system.description, statement=system.statement)
    try:
        return type(system).from_physical(**new)
    except ParameterError as exc:
        raise ParameterError(f"`{name}` = {np.ravel(given)[0]:g} {SI_UNITS[name][0]}: {exc}") \
            from None  # fmt: skip


def _si_value(name: str):
    def value(system) -> float:
        inputs = _si_inputs(system, name)
        v = inputs.get(name)
        if v is None and name in ("k_b1", "k_b2") and inputs.get("k_hat") is not None:
            v = inputs["k_hat"] * inputs["k_h"]
        if v is None:
            v = 0.0
        return float(np.ravel(v)[0])

    return value


def _omega_of(system, name: str, value: float) -> float:
    """The dimensionless omega of a speed in rpm or a mesh frequency in Hz."""
    if not value > 0:
        raise ParameterError(f"`{name}` must be > 0 (got {value:g}).")
    _needs_scale(name)(system)
    w = system.omega_from_rpm(value) if name == "rpm" else system.omega_from_hz(value)
    lo, hi = OMEGA_RANGE
    if not lo <= w <= hi:
        raise ParameterError(f"`{name}` = {value:g} {SI_UNITS[name][0]} is omega = {w:g}, "
                             f"outside [{lo:g}, {hi:g}].")  # fmt: skip
    return float(w)


# -- the registry -------------------------------------------------------------------------------
_FIELDS: tuple[tuple[str, str, str, str], ...] = (
    # name, bound, description, hint
    ("kappa11", "positive", "bearing-to-mesh frequency ratio squared of gear 1 (eq. 3f)", ""),
    ("kappa22", "positive", "bearing-to-mesh frequency ratio squared of gear 2 (eq. 3f)", ""),
    ("kappa13", "positive", "mass ratio m_c1 / m_g1 (eq. 3g)", ""),
    ("kappa23", "positive", "mass ratio m_c1 / m_g2 (eq. 3g)", ""),
    ("zeta11", "nonneg", "bearing damping ratio of gear 1 (eq. 3c)", ""),
    ("zeta22", "nonneg", "bearing damping ratio of gear 2 (eq. 3c)", ""),
    ("zeta13", "nonneg", "mesh damping ratio on gear 1 (eq. 3d)", ""),
    ("zeta23", "nonneg", "mesh damping ratio on gear 2 (eq. 3d)", ""),
    ("zeta33", "nonneg", "mesh damping ratio (eq. 3e)", ""),
    ("Fm", "finite", "mean mesh force (eq. 3i)", ""),
    ("Fah", "nonneg", "static transmission error amplitude e / b_c (eq. 3j), harmonic 1", ""),
    ("FaT", "nonneg", "external torque-fluctuation force amplitude (eq. 3k)", ""),
    ("Fb1", "finite", "radial preload of bearing 1 (eq. 3h)", ""),
    ("Fb2", "finite", "radial preload of bearing 2 (eq. 3h)", ""),
    ("bh", "nonneg", "half backlash b_h / b_c (eq. 4)", "use 0 for a linear mesh"),
    ("bb1", "nonneg", "half radial clearance of bearing 1, b_b1 / b_c",
     "use 0 for a linear bearing"),
    ("bb2", "nonneg", "half radial clearance of bearing 2, b_b2 / b_c",
     "use 0 for a linear bearing"),
    ("phi_h", "finite", "phase of the internal excitation [rad], harmonic 1", ""),
    ("phi_T", "finite", "phase of the external excitation [rad]", ""),
)  # fmt: skip


#: bounds of the SI inputs that may be 0 or negative (the others, masses, inertias,
#: diameters and stiffnesses, are > 0), with the hints of from_physical's messages
_SI_BOUNDS = {"backlash": ("nonneg", "use 0 for a linear mesh"),
              "clearance1": ("nonneg", "use 0 for a linear bearing"),
              "clearance2": ("nonneg", "use 0 for a linear bearing"),
              "e_amp": ("nonneg", ""), "T_alt": ("nonneg", ""), "c_h": ("nonneg", ""),
              "c_b1": ("nonneg", ""), "c_b2": ("nonneg", ""), "T_mean": ("finite", ""),
              "F_b1": ("finite", ""), "F_b2": ("finite", "")}  # fmt: skip


def _build() -> dict[str, Parameter]:
    reg: dict[str, Parameter] = {}

    def add(p: Parameter) -> None:
        reg[p.name] = p

    add(Parameter("omega", "frequency", "dimensionless excitation (mesh) frequency Omega_h",
                  bound="omega"))
    add(Parameter("omega_T", "frequency", "dimensionless frequency of the external torque "
                  "fluctuation Omega_T (default: omega)", bound="omega", continuable=False))
    for n in ("rpm", "hz"):
        add(Parameter(n, "si_frequency", SI_UNITS[n][1], unit=SI_UNITS[n][0],
                      bound="positive", requires="a physical scale"
                      + (" with `teeth`" if n == "rpm" else ""), continuable=False,
                      _check=_needs_scale(n)))  # fmt: skip
    for n, bound, what, hint in _FIELDS:
        add(Parameter(n, "field", what, bound=bound, hint=hint, _changes=_field(n),
                      _value=_field_value(n)))
    for n, what in (("bearing", "bearing law: 'A', 'B' (eq. 7), 'roller', 'ball' (eq. 6), a "
                     "RollingBearing or a CompiledLaw"),
                    ("clamp", "coordinates held at zero: 'y_g1' and/or 'y_g2' (comma-separated "
                     "text or a list)"),
                    ("mesh_stiffness", "time-varying mesh stiffness: a MeshStiffness, its "
                     "text 'rectangular:CR:A[:PHASE]', 'fourier:A1[,A2...]', 'none', or its "
                     "dict")):  # fmt: skip
        add(Parameter(n, "field", what, unit="", bound=None, continuable=False))
    add(Parameter("k_hat", "derived", "k_bi/k_h: kappa11 = k_hat kappa13, kappa22 = k_hat "
                  "kappa23", bound="positive", _changes=_k_hat, _value=_k_hat_value))
    add(Parameter("bb", "derived", "both bearing clearances, bb1 = bb2", bound="nonneg",
                  hint="use 0 for linear bearings",
                  _changes=lambda s, v: {"bb1": v, "bb2": v}, _value=_bb_value))
    add(Parameter("Fah_ratio", "derived", "F_ah / F_m: Fah = value * Fm",
                  _changes=lambda s, v: {"Fah": v * s.Fm}, _value=_ratio_value))
    for n, what, rect in (
            ("stiffness_amplitude", "mesh stiffness amplitude (rectangular peak-to-peak; "
             "Fourier a_1)", False),
            ("contact_ratio", "rectangular mesh stiffness contact ratio", True),
            ("stiffness_phase", "mesh stiffness phase (rectangular, mesh cycles; Fourier "
             "phi_1)", False)):  # fmt: skip
        change, value = _stiffness(n)
        add(Parameter(n, "derived", what, requires="a `mesh_stiffness`" + (
            " of the rectangular form" if rect else ""), _changes=change, _value=value,
            _check=_needs_stiffness(n, rect)))  # fmt: skip
    for ell in (2, 3):
        change, value = _te_harmonic(ell)
        add(Parameter(f"Fah{ell}", "derived", f"amplitude of harmonic {ell} of the static "
                      "transmission error", bound="nonneg", _changes=change,
                      _value=value))  # fmt: skip
    for n in SI_PARAMETERS:
        unit, what = SI_UNITS[n]
        add(Parameter(n, "si", f"{what} (SI input of from_physical)", unit=unit,
                      bound=_SI_BOUNDS.get(n, ("positive", ""))[0],
                      hint=_SI_BOUNDS.get(n, ("", ""))[1],
                      requires="a system built with GearRotorSystem.from_physical",
                      _value=_si_value(n), _check=_needs_si(n)))  # fmt: skip
    return reg


#: every name a user can set or vary, by name
PARAMETERS: dict[str, Parameter] = _build()
#: frequencies passed to simulate, not system fields
SOLVER_PARAMETERS = tuple(k for k, p in PARAMETERS.items() if p.kind == "frequency")
#: the excitation frequency in SI units, converted to omega with the system's scale
SI_FREQUENCIES = tuple(k for k, p in PARAMETERS.items() if p.kind == "si_frequency")
#: the names that set the excitation frequency (one of them is needed by every point)
FREQUENCY_NAMES = ("omega", *SI_FREQUENCIES)
#: derived name -> (function(system, value) -> field changes, one-line description)
DERIVED = {k: (p._changes, p.description) for k, p in PARAMETERS.items()
           if p.kind == "derived"}  # fmt: skip


def _names(kind: str, *, numeric: bool = True) -> tuple[str, ...]:
    return tuple(k for k, p in PARAMETERS.items() if p.kind == kind and p.numeric >= numeric)


def allowed_parameters() -> tuple[str, ...]:
    """Every name a study may vary (the numeric names of :data:`PARAMETERS`).

    See Also
    --------
    PARAMETERS : the registry, with bounds and descriptions.

    Examples
    --------
    >>> from geardyn.model.parameters import allowed_parameters
    >>> {"omega", "k_hat", "backlash"} <= set(allowed_parameters())
    True
    """
    return tuple(k for kind in KINDS for k in _names(kind))


def continuable_parameters() -> tuple[str, ...]:
    """Every name :func:`geardyn.continue_branch` can follow a branch in."""
    return tuple(k for k in allowed_parameters() if PARAMETERS[k].continuable)


def _group(label: str, names, shown: int) -> str:
    if len(names) <= shown:
        return f"{', '.join(names)} ({label})"
    return f"{', '.join(names[:shown])}, ... ({label}, {len(names)} in all)"


def allowed_summary() -> str:
    """The allowed names grouped, each group cut after a few (a one-line message)."""
    return "; ".join([
        _group("frequencies", SOLVER_PARAMETERS + SI_FREQUENCIES, 4),
        _group("fields of eq. 3a", _names("field"), 6),
        _group("derived", _names("derived"), 4),
        _group("SI inputs of from_physical", _names("si"), 6),
    ]) + "; all of them: geardyn.study.allowed_parameters()"  # fmt: skip


def suggest(name, candidates: Iterable[str]) -> str | None:
    """The closest of ``candidates`` to ``name`` (a typo), or None."""
    if not isinstance(name, str):
        return None
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.75)
    return close[0] if close else None


def _shown(name) -> str:
    text = repr(name)
    return text if len(text) <= 40 else text[:37] + "..."


def lookup(name, *, settings: Iterable[str] = (), continuable: bool = False) -> Parameter:
    """The :class:`Parameter` ``name`` that a study varies (or a branch follows), else a
    :class:`~geardyn.ParameterError` with the allowed names and, for a near miss of a name or
    of one of the caller's ``settings`` keywords (``transiet`` for ``transient``), a "did you
    mean".

    Examples
    --------
    >>> from geardyn.model.parameters import lookup
    >>> p = lookup("k_hat")
    >>> p.kind, p.continuable
    ('derived', True)
    >>> try:
    ...     lookup("k_hta")
    ... except ValueError as e:
    ...     print(str(e)[:60])
    cannot vary parameter 'k_hta'; did you mean the parameter `k
    """
    settings = tuple(settings)
    allowed = continuable_parameters() if continuable else allowed_parameters()
    if isinstance(name, str) and name in allowed:
        return PARAMETERS[name]
    if continuable:
        if isinstance(name, str) and name in PARAMETERS:
            raise ParameterError(f"`parameter` {name!r} cannot be continued (a branch follows "
                                 "a real parameter of the system or omega); continuable: "
                                 f"{', '.join(allowed)}.")  # fmt: skip
        close = suggest(name, allowed)
        hint = f"; did you mean `{close}`?" if close else "."
        raise ParameterError(f"`parameter` must be 'omega' or one of the continuable "
                             f"parameters {', '.join(allowed[1:])} (got {_shown(name)}){hint}")
    close = suggest(name, [*allowed, *settings])
    hint = ""
    if close:
        what = "the setting" if close in settings else "the parameter"
        hint = f"did you mean {what} `{close}`? "
    raise ParameterError(f"cannot vary parameter {_shown(name)}; {hint}allowed: "
                         f"{allowed_summary()}.")  # fmt: skip


def check_one_frequency(names, where: str = "a study") -> None:
    """Refuse a study given no excitation frequency (``omega``, ``rpm`` or ``hz``: as an
    axis or fixed) or more than one."""
    got = [n for n in FREQUENCY_NAMES if n in names]
    if len(got) > 1:
        raise ParameterError(f"`{got[1]}` and `{got[0]}` both set the excitation frequency "
                             f"({where}); give one of omega, rpm, hz.")  # fmt: skip
    if not got:
        raise ParameterError(f"{where} needs an excitation frequency: a fixed `omega` (or "
                             "`rpm`, `hz`) (got none).")  # fmt: skip


def apply_changes(system, omega, omega_T, changes):
    """``(system, omega, omega_T)`` after each ``(name, value)`` of ``changes`` in turn,
    ``rpm`` / ``hz`` last (converted with the scale of the system they end up with)."""
    changes = list(changes)
    for name, value in sorted(changes, key=lambda c: c[0] in SI_FREQUENCIES):
        system, omega, omega_T = apply(system, omega, omega_T, name, value)
    return system, omega, omega_T


def apply(system, omega, omega_T, name: str, value: float):
    """``(system, omega, omega_T)`` with parameter ``name`` set to ``value`` (validated).

    ``omega_T = None`` means "equal to omega" (Fig. 10) and stays tied when omega varies.
    ``Fah`` / ``phi_h`` of a multi-harmonic transmission error are those of harmonic 1.

    Examples
    --------
    >>> import geardyn as gd
    >>> from geardyn.model.parameters import apply
    >>> s, w, wT = apply(gd.preset("fig17"), 1.2, None, "k_hat", 2.0)
    >>> s.kappa11, w, wT
    (0.5, 1.2, None)
    """
    p = PARAMETERS[name]
    value = float(value)
    if p.kind == "frequency":
        return (system, value, omega_T) if name == "omega" else (system, omega, value)
    if p.kind == "si_frequency":
        return system, _omega_of(system, name, value), omega_T
    if p.kind == "si":
        return _apply_si(system, name, value), omega, omega_T
    p.require(system)
    if p.kind == "derived":  # (a field is checked by the system itself, with this bound)
        value = p.check(value)
    assert p._changes is not None, name  # (a numeric field or derived name)
    return system.replace(**p._changes(system, value)), omega, omega_T


def value_of(system, name: str, omega: float | None = None,
             omega_T: float | None = None) -> float:
    """The current value of parameter ``name`` of ``system`` (``omega`` / ``omega_T`` for
    the frequencies; ``omega_T=None`` is omega).

    Raises
    ------
    ParameterError
        Where the system lacks what the name needs, or the value is not defined (``k_hat``
        of a system with kappa11 / kappa13 != kappa22 / kappa23, ``bb`` with bb1 != bb2).

    Examples
    --------
    >>> import geardyn as gd
    >>> from geardyn.model.parameters import value_of
    >>> value_of(gd.preset("fig17").replace(kappa11=0.5, kappa22=0.5), "k_hat")
    2.0
    """
    p = PARAMETERS[name]
    if p.kind == "frequency":
        w = omega if name == "omega" or omega_T is None else omega_T
        if w is None:
            raise ParameterError(f"`{name}` has no value here (got none).")
        return float(w)
    if p.kind == "si_frequency":
        raise ParameterError(f"`{name}` has no value of the system; it is converted to omega.")
    p.require(system)
    assert p._value is not None, name
    return p._value(system)
