"""Which parameters a study can vary, and how a value is applied to a system.

A study varies either a solver-level frequency (``omega``, ``omega_T``), a field of
:class:`~geardyn.model.system.GearRotorSystem` (any dimensionless parameter of eq. 3a), or a
*derived* parameter: a name the paper uses that is not a field but sets several of them.

Derived parameters (:data:`DERIVED`)
------------------------------------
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

Beyond the paper (issue 15), the time-varying mesh stiffness and the multi-harmonic
transmission error:

``stiffness_amplitude``
    The amplitude of the system's :class:`~geardyn.MeshStiffness`: peak-to-peak of the
    rectangular form, a_1 of the Fourier form (its other harmonics kept).
``contact_ratio``
    The contact ratio of the rectangular form, in [1.001, 1.999].
``stiffness_phase``
    The phase of the rectangular form (mesh cycles) or phi_1 of the Fourier form (rad).
``Fah2``, ``Fah3``
    The amplitude of harmonic 2 (3) of the static transmission error (``Fah`` becomes a
    sequence; missing harmonics are 0).

SI names (issue 21)
------------------
``rpm``, ``hz``
    The excitation frequency as the speed of gear 1 [rpm] (needs the scale's ``teeth``) or
    the mesh frequency [Hz], converted to ``omega`` with the system's
    :class:`~geardyn.PhysicalScale` (``omega_from_rpm``, ``omega_from_hz``). A fixed
    ``rpm`` / ``hz`` is converted after the other changes of a point, so it stays a speed
    when a swept ``k_h`` or mass moves omega_n.
:data:`~geardyn.model.si.SI_PARAMETERS` (``T_mean``, ``backlash``, ``clearance1``, ``e_amp``,
``k_h``, ...)
    An SI argument of :meth:`~geardyn.GearRotorSystem.from_physical`, for a system built
    with it: the system is rebuilt from its SI inputs (kept in its scale) with that one
    changed, at the same characteristic length b_c (so that the dimensionless results of
    every point are in the same unit, and a backlash of 0 is a point like any other).
    ``e_amp`` is the amplitude of harmonic 1; setting ``k_b1`` / ``k_b2`` of a system given
    ``k_hat`` sets both from it first, ``c_h`` replaces ``zeta_h`` (and so on). A system
    changed after from_physical (its dimensionless parameters no longer those of its SI
    inputs) is refused, as is one without SI inputs.

Caps (:data:`CAPS`)
-------------------
So that no study can exhaust memory or run without bound by mistake, the sizes that set the
work are capped, and checked before any array or task is built: at most
:data:`MAX_VALUES` = 100,000 values on one axis (points of a sweep), :data:`MAX_CELLS` =
100,000 cells of a map, frequencies ``omega``/``omega_T`` in [:data:`OMEGA_MIN`,
:data:`OMEGA_MAX`] = [1e-4, 1e4] (dimensionless, in units of omega_n; the paper's range is
0.1-3), and for the solver settings of a study ``transient`` <= 10**8 periods,
``periods`` <= 10**6, ``per_period`` <= 4096, ``periods * per_period`` <= 10**7 samples per
point (the API's caps, :data:`geardyn._validate.LIMITS`, raised with
``geardyn.set_limits``), ``max_events`` and ``chatter`` <= 10**9. A bigger study is split
into several (e.g. one per range of Omega, each with its own results directory).
"""

from __future__ import annotations

import numpy as np

from .._validate import LIMITS, OMEGA_RANGE, ParameterError, _brief, check_finite, check_omega
from ..model.si import SI_PARAMETERS, SI_UNITS
from ..model.system import (
    DIMENSIONLESS_PARAMETERS,
    GearRotorSystem,
    field_change,
)

__all__ = ["CAPS", "DERIVED", "FREQUENCY_NAMES", "MAX_CELLS", "SI_FREQUENCIES", "SI_PARAMETERS",
           "SI_UNITS", "apply_changes", "MAX_VALUES", "OMEGA_MAX", "OMEGA_MIN",
           "SOLVER_PARAMETERS", "allowed_parameters", "apply", "check_cells", "check_frequency",
           "check_settings_caps", "check_parameter", "parse_values"]  # fmt: skip

#: most values on one axis of a study (points of a sweep)
MAX_VALUES = 100_000
#: most cells of a regime map
MAX_CELLS = 100_000
#: bounds of a dimensionless excitation frequency (units of omega_n)
OMEGA_MIN, OMEGA_MAX = OMEGA_RANGE  # the API's bound (geardyn._validate), one for both
#: upper bounds of the study-only solver settings; ``transient``, ``periods``,
#: ``per_period`` and ``samples`` are the API's caps (:data:`geardyn._validate.LIMITS`, raised
#: with ``geardyn.set_limits``), read when checked, so a study and ``simulate`` agree
CAPS = {"max_events": 10**9, "chatter": 10**9, "settle": 10**8}
_SHARED_CAPS = ("transient", "periods", "per_period", "samples")
_SPLIT = "split the study into several (e.g. one per range of values)"

#: frequencies passed to simulate, not system fields
SOLVER_PARAMETERS = ("omega", "omega_T")
#: the excitation frequency in SI units, converted to omega with the system's scale
SI_FREQUENCIES = ("rpm", "hz")
#: the names that set the excitation frequency (one of them is needed by every point)
FREQUENCY_NAMES = ("omega", *SI_FREQUENCIES)


def _k_hat(system: GearRotorSystem, value: float) -> dict:
    return {"kappa11": value * system.kappa13, "kappa22": value * system.kappa23}


def _stiffness(field: str):
    """Changes of the system's MeshStiffness: ``field`` (a derived name) set to the value."""

    def change(system: GearRotorSystem, value: float) -> dict:
        ks = system.mesh_stiffness
        if ks is None:
            raise ParameterError(
                f"cannot vary `{field}`: the system has no `mesh_stiffness`; give it one "
                "(MeshStiffness.rectangular(...) or MeshStiffness.fourier(...))."
            )
        if field == "contact_ratio" and ks.kind != "rectangular":
            raise ParameterError(
                "cannot vary `contact_ratio`: the system's mesh stiffness is the Fourier form; "
                "only the rectangular form has a contact ratio."
            )
        try:
            return {"mesh_stiffness": ks.with_scalar(field.removeprefix("stiffness_"), value)}
        except ParameterError as exc:
            raise ParameterError(f"`{field}` = {value:g}: {exc}") from None

    return change


def _te_harmonic(ell: int):
    """Changes of Fah: the amplitude of harmonic ``ell`` set to the value."""

    def change(system: GearRotorSystem, value: float) -> dict:
        amps = [a for _, a, _ in system.te_harmonics]
        amps += [0.0] * (ell - len(amps))
        amps[ell - 1] = value
        if value < 0 or not np.isfinite(value):
            raise ParameterError(f"`Fah{ell}` must be >= 0 and finite (got {value:g}).")
        change = {"Fah": tuple(amps)}
        if isinstance(system.phi_h, tuple):  # one phase per harmonic: 0 for the new ones
            change["phi_h"] = tuple(system.phi_h) + (0.0,) * (len(amps) - len(system.phi_h))
        return change

    return change


#: derived name -> (function(system, value) -> field changes, one-line description)
DERIVED = {
    "k_hat": (_k_hat, "k_bi/k_h: kappa11 = k_hat kappa13, kappa22 = k_hat kappa23"),
    "bb": (lambda s, v: {"bb1": v, "bb2": v}, "both bearing clearances, bb1 = bb2"),
    "Fah_ratio": (lambda s, v: {"Fah": v * s.Fm}, "F_ah / F_m: Fah = value * Fm"),
    "stiffness_amplitude": (_stiffness("stiffness_amplitude"),
                            "mesh stiffness amplitude (rectangular peak-to-peak; Fourier a_1)"),
    "contact_ratio": (_stiffness("contact_ratio"), "rectangular mesh stiffness contact ratio"),
    "stiffness_phase": (_stiffness("stiffness_phase"),
                        "mesh stiffness phase (rectangular, mesh cycles; Fourier phi_1)"),
    "Fah2": (_te_harmonic(2), "amplitude of harmonic 2 of the static transmission error"),
    "Fah3": (_te_harmonic(3), "amplitude of harmonic 3 of the static transmission error"),
}  # fmt: skip


def allowed_parameters() -> tuple[str, ...]:
    """Every name a study may vary."""
    return (SOLVER_PARAMETERS + SI_FREQUENCIES + DIMENSIONLESS_PARAMETERS + tuple(DERIVED)
            + SI_PARAMETERS)  # fmt: skip


def _group(label: str, names, shown: int) -> str:
    if len(names) <= shown:
        return f"{', '.join(names)} ({label})"
    return f"{', '.join(names[:shown])}, ... ({label}, {len(names)} in all)"


def allowed_summary() -> str:
    """The allowed names grouped, each group cut after a few (a one-line message)."""
    return "; ".join([
        _group("frequencies", SOLVER_PARAMETERS + SI_FREQUENCIES, 4),
        _group("fields of eq. 3a", DIMENSIONLESS_PARAMETERS, 6),
        _group("derived", tuple(DERIVED), 4),
        _group("SI inputs of from_physical", SI_PARAMETERS, 6),
    ]) + "; all of them: geardyn.study.allowed_parameters()"  # fmt: skip


def check_parameter(name, settings=()) -> str:
    """Return ``name`` if a study can vary it, else raise with the allowed names (grouped
    and cut short: :func:`allowed_summary`) and, for a near miss of a parameter or of one of
    the caller's ``settings`` keywords (``transiet`` for ``transient``), a "did you mean"."""
    if not isinstance(name, str) or name not in allowed_parameters():
        import difflib

        hint = ""
        if isinstance(name, str):
            close = difflib.get_close_matches(name, [*allowed_parameters(), *settings], n=1,
                                              cutoff=0.75)  # fmt: skip
            if close:
                what = "the setting" if close[0] in settings else "the parameter"
                hint = f"did you mean {what} `{close[0]}`? "
        shown = repr(name) if len(repr(name)) <= 40 else repr(name)[:37] + "..."
        raise ParameterError(f"cannot vary parameter {shown}; {hint}allowed: "
                             f"{allowed_summary()}.")  # fmt: skip
    return name


# -- SI names ------------------------------------------------------------------------------------
#: from_physical arguments that exclude one another: setting the key drops the value's
_EXCLUSIVE = {"c_h": "zeta_h", "c_b1": "zeta_b1", "c_b2": "zeta_b2"}


def _si_inputs(system: GearRotorSystem, name: str) -> dict:
    """The SI inputs of a system built with from_physical (still the system's own)."""
    scale = system.scale
    inputs = scale.si_inputs if scale is not None else {}
    if not inputs:
        raise ParameterError(f"`{name}` needs a system built with "
                             "GearRotorSystem.from_physical(...) (this one has no SI inputs).")
    same = system.__dict__.get("_si_current")  # (systems are immutable: checked once each)
    if same is None:
        same = GearRotorSystem.from_physical(**inputs).parameters() == system.parameters()
        system.__dict__["_si_current"] = same
    if not same:
        raise ParameterError(
            f"`{name}` needs the SI inputs of the system, but it was changed after "
            "GearRotorSystem.from_physical(...) (its dimensionless parameters are no longer "
            "those of its SI inputs); build it again with from_physical(...) instead."
        )
    return inputs


def _apply_si(system: GearRotorSystem, name: str, value: float) -> GearRotorSystem:
    """The system rebuilt by from_physical with the SI input ``name`` set to ``value``."""
    new = dict(_si_inputs(system, name))
    if name in ("k_b1", "k_b2") and new.get("k_hat") is not None:
        new["k_b1"] = new["k_b2"] = new.pop("k_hat") * new["k_h"]
    if name in _EXCLUSIVE:
        new[_EXCLUSIVE[name]] = None
    old = new.get(name)
    if name == "e_amp" and old is not None and np.ndim(old) > 0 and np.size(old) > 1:
        value = (value, *tuple(np.ravel(old))[1:])  # harmonic 1; the others kept
    new[name] = value
    new["b_c"] = system.scale.b_c  # one unit of length for every point
    new.update(name=system.name, description=system.description, statement=system.statement)
    try:
        return GearRotorSystem.from_physical(**new)
    except ParameterError as exc:
        raise ParameterError(f"`{name}` = {np.ravel(value)[0]:g} {SI_UNITS[name][0]}: {exc}") \
            from None  # fmt: skip


def _omega_of(system: GearRotorSystem, name: str, value: float) -> float:
    """The dimensionless omega of a speed in rpm or a mesh frequency in Hz."""
    if system.scale is None:
        raise ParameterError(f"`{name}` needs a system with a physical scale: build it with "
                             "GearRotorSystem.from_physical(...) (with `teeth` for rpm) or "
                             "pass scale=PhysicalScale(omega_n=..., teeth=...).")  # fmt: skip
    if not value > 0:
        raise ParameterError(f"`{name}` must be > 0 (got {value:g}).")
    if name == "rpm" and system.scale.teeth is None:
        raise ParameterError("`rpm` needs the tooth count of gear 1 (the mesh frequency is "
                             "teeth x rpm / 60): build the system with from_physical(..., "
                             "teeth=...), or give the mesh frequency as `hz`.")  # fmt: skip
    if system.scale.omega_n is None:
        raise ParameterError(f"`{name}` needs the scale's `omega_n` (the mesh natural "
                             "frequency), which the system's physical scale does not have.")
    w = system.omega_from_rpm(value) if name == "rpm" else system.omega_from_hz(value)
    if not OMEGA_MIN <= w <= OMEGA_MAX:
        raise ParameterError(f"`{name}` = {value:g} {SI_UNITS[name][0]} is omega = {w:g}, "
                             f"outside [{OMEGA_MIN:g}, {OMEGA_MAX:g}].")  # fmt: skip
    return float(w)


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


def apply_changes(system: GearRotorSystem, omega, omega_T, changes):
    """``(system, omega, omega_T)`` after each ``(name, value)`` of ``changes`` in turn,
    ``rpm`` / ``hz`` last (converted with the scale of the system they end up with)."""
    changes = list(changes)
    for name, value in sorted(changes, key=lambda c: c[0] in SI_FREQUENCIES):
        system, omega, omega_T = apply(system, omega, omega_T, name, value)
    return system, omega, omega_T


def apply(system: GearRotorSystem, omega, omega_T, name: str, value: float):
    """``(system, omega, omega_T)`` with parameter ``name`` set to ``value`` (validated).

    ``omega_T = None`` means "equal to omega" (Fig. 10) and stays tied when omega varies.
    ``Fah`` / ``phi_h`` of a multi-harmonic transmission error are those of harmonic 1.
    """
    value = float(value)
    if name == "omega":
        return system, value, omega_T
    if name == "omega_T":
        return system, omega, value
    if name in SI_FREQUENCIES:
        return system, _omega_of(system, name, value), omega_T
    if name in SI_PARAMETERS:
        return _apply_si(system, name, value), omega, omega_T
    if name in DERIVED:
        return system.replace(**DERIVED[name][0](system, value)), omega, omega_T
    return system.replace(**field_change(system, name, value)), omega, omega_T


def parse_values(name: str, values) -> np.ndarray:
    """A 1-D float array of distinct, finite values, sorted ascending.

    ``values`` is a sequence or a ``{"start", "stop", "num"}`` mapping (``numpy.linspace``).
    """
    if isinstance(values, dict):
        missing = {"start", "stop", "num"} - set(values)
        extra = set(values) - {"start", "stop", "num"}
        if missing or extra:
            raise ParameterError(
                f"`{name}` range must have exactly the keys start, stop, num "
                f"(got {', '.join(sorted(values))})."
            )
        num = values["num"]
        if isinstance(num, bool) or not isinstance(num, (int, np.integer)) or num < 1:
            raise ParameterError(f"`{name}.num` must be an integer >= 1 (got {num!r}).")
        _check_count(f"{name}.num", int(num))
        start = finite_scalar(f"{name}.start", values["start"])
        stop = finite_scalar(f"{name}.stop", values["stop"])
        values = np.linspace(start, stop, int(num))
    elif hasattr(values, "__len__") and not isinstance(values, (str, bytes)):
        _check_count(name, len(values))
    if isinstance(values, (str, bytes)) or _has_text(values):
        raise ParameterError(f"`{name}` values must be numbers (got {_brief(values)}).")
    try:
        arr = np.asarray(values, dtype=float).reshape(-1)
    except (TypeError, ValueError, OverflowError, RecursionError):
        raise ParameterError(f"`{name}` values must be numbers (got {_brief(values)}).") from None
    _check_count(name, arr.size)
    if arr.size == 0:
        raise ParameterError(f"`{name}` needs at least one value (got none).")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(f"`{name}` values must be finite (got {arr}).")
    arr = np.sort(arr)
    if arr.size > 1 and np.min(np.diff(arr)) <= 0:
        raise ParameterError(f"`{name}` values must be distinct (got {arr}).")
    if name in SOLVER_PARAMETERS + SI_FREQUENCIES and arr[0] <= 0:
        raise ParameterError(f"`{name}` values must be > 0 (got {arr[0]:g}).")
    if name in SOLVER_PARAMETERS:
        check_frequency(name, arr[0])
        check_frequency(name, arr[-1])
    return arr


def _has_text(values) -> bool:
    return isinstance(values, (list, tuple)) and any(
        isinstance(v, (str, bytes, bool)) for v in values)  # fmt: skip


def _check_count(name: str, n: int) -> None:
    if n > MAX_VALUES:
        raise ParameterError(
            f"`{name}`: {n:,} values is more than the cap of {MAX_VALUES:,} points per "
            f"axis; {_SPLIT}."
        )


def check_cells(nx: int, ny: int, name: str = "map") -> None:
    """Refuse a map of more than :data:`MAX_CELLS` cells (before any task is built)."""
    if nx * ny > MAX_CELLS:
        raise ParameterError(
            f"`{name}`: {nx:,} x {ny:,} = {nx * ny:,} cells is more than the cap of "
            f"{MAX_CELLS:,} cells; {_SPLIT}."
        )


def check_frequency(name: str, value) -> float:
    """``value`` as a float in [:data:`OMEGA_MIN`, :data:`OMEGA_MAX`], the API's bound
    (:func:`geardyn._validate.check_omega`)."""
    return check_omega(name, value)


def check_settings_caps(settings: dict, where: str = "") -> None:
    """Refuse solver settings above their caps (:data:`CAPS` and the API's; integers only, the
    types are checked by :class:`~geardyn.study._task.Settings`)."""
    caps = {**{k: LIMITS[k] for k in _SHARED_CAPS}, **CAPS}
    for k, cap in caps.items():
        v = settings.get(k)
        if isinstance(v, (int, np.integer)) and not isinstance(v, bool) and v > cap:
            how = (f"; raise it with geardyn.set_limits({k}=...) if you mean it"
                   if k in _SHARED_CAPS else "")
            raise ParameterError(f"`{where}{k}` must be <= {cap:,} (got {v:,}), the cap on "
                                 f"the work of one point of a study{how}.")  # fmt: skip
    per, n = settings.get("per_period", 64), settings.get("periods", 64)
    if all(isinstance(v, int) and not isinstance(v, bool) for v in (per, n)) and \
            per * n > caps["samples"]:  # fmt: skip
        raise ParameterError(
            f"`{where}periods` x `{where}per_period` = {n:,} x {per:,} = {n * per:,} samples "
            f"per point is more than the cap of {caps['samples']:,}; keep fewer periods or "
            "fewer samples per period."
        )


def is_array(value) -> bool:
    """True for a sequence/array of values or a start/stop/num mapping (not a scalar)."""
    if isinstance(value, dict):
        return True
    if isinstance(value, (str, bytes)):
        return False
    return np.ndim(value) > 0


def finite_scalar(name: str, value) -> float:
    """``value`` as a finite float (a Python or numpy number; text and bool refused):
    :func:`geardyn._validate.check_finite`."""
    return check_finite(name, value)
