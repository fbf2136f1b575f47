"""The one reader of a system specification: :func:`system_from_spec` (issue 23).

A specification is a mapping with exactly one source, ``preset`` (a name),
``dimensionless`` (the fields of :class:`~geardyn.GearRotorSystem`) or ``physical`` (the SI
arguments of :meth:`~geardyn.GearRotorSystem.from_physical`), and optional ``set`` changes
by any name of the parameter registry (:mod:`geardyn.model.parameters`). A study file's
``[system]`` table, the explorer's JSON (``"preset"`` / ``"set"``, ``"system"`` for
``dimensionless``, ``"physical"``) and the CLI's ``--set NAME=VALUE`` are only syntaxes for
this mapping, so they accept the same names and give the same messages.
"""

from __future__ import annotations

import difflib
import inspect
from collections.abc import Mapping
from typing import Any

from .._validate import ParameterError, check_finite
from .parameters import PARAMETERS, apply, suggest
from .stiffness import MeshStiffness
from .system import GearRotorSystem

__all__ = ["LABELS", "SOURCES", "STIFFNESS_FORMS", "SpecError", "apply_set",
           "mesh_stiffness_from", "physical_arguments", "set_names",
           "system_from_spec"]  # fmt: skip

#: the sources of a system, one of which a specification names
SOURCES = ("preset", "dimensionless", "physical")
#: the labels of a system: given with its source, not changed by ``set``
LABELS = ("name", "description", "statement")
#: the forms of a ``mesh_stiffness`` value (the text ones are also the CLI's)
STIFFNESS_FORMS = ("rectangular:CR:A[:PHASE]", "fourier:A1[,A2...]", "none", "null",
                   '{"kind": "rectangular", "contact_ratio", "amplitude", "phase"}',
                   '{"kind": "fourier", "amplitudes", "phases"}')  # fmt: skip
_STIFFNESS_KEYS = {"rectangular": ("contact_ratio", "amplitude", "phase"),
                   "fourier": ("amplitudes", "phases")}  # fmt: skip
#: fields of the system that are set as they are (Python objects, not registry numbers)
_OBJECT_FIELDS = ("mesh", "scale")


class SpecError(ParameterError):
    """A bad system specification; ``where`` is the part it is in (``"preset"``,
    ``"dimensionless"``, ``"physical"``, ``"set"`` or ``""`` for the mapping itself), so that
    a front end can say where in its own syntax (``system.set`` of a study file).

    See Also
    --------
    system_from_spec : raises it.
    """

    def __init__(self, message: str, where: str = ""):
        super().__init__(message)
        self.where = where


def _short(v) -> str:
    t = repr(v)
    return t if len(t) <= 60 else t[:57] + "..."


# -- values ---------------------------------------------------------------------------------------
def _stiffness_form(v) -> ParameterError:
    return ParameterError(f"`mesh_stiffness` must be {', '.join(STIFFNESS_FORMS)} "
                          f"(got {_short(v)}).")  # fmt: skip


def mesh_stiffness_from(v):
    """A ``mesh_stiffness`` value -> :class:`~geardyn.MeshStiffness` or None.

    Parameters
    ----------
    v : MeshStiffness, str, dict or None
        A MeshStiffness (as it is), the text ``"rectangular:CR:A[:PHASE]"``,
        ``"fourier:A1[,A2...]"`` or ``"none"``, an object as :meth:`MeshStiffness.to_dict`
        writes it (``{"kind": "rectangular", "contact_ratio", "amplitude", "phase"}``,
        ``{"kind": "fourier", "amplitudes", "phases"}``; the phase(s) optional), or None (a
        constant mesh stiffness).

    Raises
    ------
    ParameterError
        Naming ``mesh_stiffness`` first (then MeshStiffness's own message: the value out of
        range, e.g. ``contact_ratio`` outside (1, 2)).

    See Also
    --------
    system_from_spec : reads a whole system.

    Examples
    --------
    >>> from geardyn.model.spec import mesh_stiffness_from
    >>> mesh_stiffness_from("rectangular:1.6:0.2").contact_ratio
    1.6
    """
    if v is None or isinstance(v, MeshStiffness):
        return v
    if isinstance(v, str):
        kind, _, rest = v.partition(":")
        kind = kind.strip().lower()
        if kind == "none" and not rest.strip():
            return None
        try:
            nums = [float(x) for x in rest.split("," if kind == "fourier" else ":")]
        except ValueError:
            raise _stiffness_form(v) from None
        if kind == "rectangular" and len(nums) in (2, 3):
            v = dict(zip(_STIFFNESS_KEYS[kind], nums), kind=kind)
        elif kind == "fourier":
            v = {"kind": kind, "amplitudes": nums}
        else:
            raise _stiffness_form(v)
    if not isinstance(v, dict) or v.get("kind") not in _STIFFNESS_KEYS:
        raise _stiffness_form(v)
    keys = _STIFFNESS_KEYS[v["kind"]]
    for k in v:
        if k != "kind" and k not in keys:
            raise ParameterError(f"`mesh_stiffness`: `{k}` is not a key of the "
                                 f"{v['kind']} form; it takes {', '.join(keys)}.")  # fmt: skip
    if keys[0] not in v or (v["kind"] == "rectangular" and "amplitude" not in v):
        raise ParameterError(f"`mesh_stiffness`: the {v['kind']} form needs "
                             f"{' and '.join(keys[:2 if v['kind'] == 'rectangular' else 1])}.")
    args = {k: v[k] for k in keys if k in v}
    try:
        if v["kind"] == "rectangular":
            return MeshStiffness.rectangular(**args)
        return MeshStiffness.fourier(**args)
    except ParameterError as e:
        raise ParameterError(f"`mesh_stiffness`: {e}") from None


def _clamp(v):
    """``clamp`` as comma-separated text or a list -> a tuple (anything else as it is: the
    system names it)."""
    if isinstance(v, str):
        return tuple(c.strip() for c in v.split(",") if c.strip())
    if isinstance(v, list):
        return tuple(v)
    return v


def _value(name: str, v):
    if name == "clamp":
        return _clamp(v)
    if name == "mesh_stiffness":
        return mesh_stiffness_from(v)
    if name in ("Fah", "phi_h") and isinstance(v, list):
        return tuple(v)
    return v


# -- names ----------------------------------------------------------------------------------------
_FIELDS = tuple(f for f in GearRotorSystem.__dataclass_fields__ if f not in LABELS)


def set_names(system: GearRotorSystem | None = None) -> tuple[str, ...]:
    """Every name ``set`` accepts: the fields of the system (not its labels), the derived
    names, and the SI inputs (for a system built with from_physical).

    Examples
    --------
    >>> from geardyn.model.spec import set_names
    >>> {"kappa11", "k_hat", "mesh_stiffness", "backlash"} <= set(set_names())
    True
    """
    derived = tuple(k for k, p in PARAMETERS.items() if p.kind in ("derived", "si"))
    return _FIELDS + derived


def _unknown(name, allowed, where: str) -> SpecError:
    close = suggest(name, allowed) or next(iter(difflib.get_close_matches(
        str(name), list(allowed), n=1, cutoff=0.6)), None)  # fmt: skip
    hint = f"did you mean {close}? " if close else ""
    fields = sorted(k for k in allowed if k not in PARAMETERS or PARAMETERS[k].kind == "field")
    groups = [", ".join(fields)]
    for kind, label in (("derived", "derived"), ("si", "SI inputs of from_physical")):
        names = [k for k in allowed if k in PARAMETERS and PARAMETERS[k].kind == kind]
        if names:
            groups.append(f"{label}: {', '.join(names)}")
    return SpecError(f"unknown parameter `{name}`; {hint}accepted: {'; '.join(groups)}.", where)


def _check_name(name, value, where: str, source: str) -> None:
    if name in LABELS:
        if source == "preset":
            raise SpecError(f"`{name}` is the preset's label, not a parameter, and cannot be "
                            f"overridden (got {name}={value!r:.40}); to relabel a system use "
                            "GearRotorSystem.replace(name=...) on it.", where)  # fmt: skip
        raise SpecError(f"`{name}` is the system's label, not a parameter: give it in "
                        f"`{source}`, not in `set`.", where)  # fmt: skip
    p = PARAMETERS.get(name) if isinstance(name, str) else None
    if p is not None and p.kind in ("frequency", "si_frequency"):
        raise SpecError(f"`{name}` is a frequency of the run, not a parameter of the system; "
                        "give it to the study or call (omega=..., rpm=..., hz=...).", where)
    if name not in set_names():
        raise _unknown(name, set_names(), where)


def _pairs(changes, where: str) -> list[tuple[str, Any]]:
    if changes is None:
        return []
    if isinstance(changes, Mapping):
        return list(changes.items())
    if isinstance(changes, (list, tuple)) and all(
            isinstance(c, (list, tuple)) and len(c) == 2 for c in changes):  # fmt: skip
        return [(c[0], c[1]) for c in changes]
    raise SpecError(f"`{where}` must be a mapping of names to values (got {_short(changes)}).",
                    where)


def apply_set(system: GearRotorSystem, pairs, source: str = "set") -> GearRotorSystem:
    """The ``set`` changes: the fields at once (one validation, as
    :meth:`GearRotorSystem.replace`), then the registry's derived and SI names in order, each
    from the system as it is at that point."""
    for k, v in pairs:
        _check_name(k, v, "set", source)
    fields = {k: _value(k, v) for k, v in pairs if k in _FIELDS}
    try:
        if fields:
            system = system.replace(**fields)
        for k, v in pairs:
            if k not in _FIELDS:
                system = apply(system, None, None, k, check_finite(k, v))[0]
    except SpecError:
        raise
    except ParameterError as e:
        raise SpecError(str(e), "set") from None
    return system


# -- sources --------------------------------------------------------------------------------------
def _preset(name):
    from .presets import preset

    if not isinstance(name, str):
        raise SpecError(f"`preset` must be a preset name (got {_short(name)}).", "preset")
    try:
        return preset(name)
    except ParameterError as e:
        raise SpecError(str(e), "preset") from None


def _table(v, where: str) -> dict:
    if not isinstance(v, Mapping):
        raise SpecError(f"`{where}` must be a table of names to values (got {_short(v)}).",
                        where)
    return dict(v)


def _dimensionless(tab, pairs: list) -> GearRotorSystem:
    """The fields to the constructor; a registry name that is no field (``k_hat``) is a
    change applied after, before those of ``set``."""
    tab = _table(tab, "dimensionless")
    allowed = (*_FIELDS, *LABELS, *set_names()[len(_FIELDS):])
    for k in tab:
        if k not in allowed:
            raise _unknown(k, (*set_names(), *LABELS), "dimensionless")
    kw = {k: _value(k, v) for k, v in tab.items() if k in _FIELDS or k in LABELS}
    pairs[:0] = [(k, v) for k, v in tab.items() if k not in kw]
    try:
        return GearRotorSystem.from_dimensionless(**kw)
    except ParameterError as e:
        raise SpecError(str(e), "dimensionless") from None


def physical_arguments() -> list[str]:
    """The arguments of :meth:`GearRotorSystem.from_physical` a ``physical`` table takes."""
    sig = inspect.signature(GearRotorSystem.from_physical).parameters
    known = [k for k, p in sig.items() if p.kind == p.KEYWORD_ONLY]
    return known + ["bearing", "clamp", "phi_h", "phi_T", "mesh_stiffness", *LABELS]


def _physical(tab, pairs: list) -> GearRotorSystem:
    """from_physical of the table; the names of ``set`` that from_physical takes (the SI
    inputs, ``k_hat``, ``bearing``, ``clamp``, ...) are merged into it first (set wins), so
    that they are the system's own SI inputs and a study can still vary an SI input of it."""
    tab = _table(tab, "physical")
    known = physical_arguments()
    for k, v in list(pairs):
        if k in known and k not in LABELS:
            tab[k] = v
            pairs.remove((k, v))
    for k in tab:
        if k not in known:
            close = suggest(k, known)
            hint = f"did you mean `{close}`? " if close else ""
            raise SpecError(f"`{k}` is not an argument of from_physical; {hint}accepted: "
                            f"{', '.join(known)}.", "physical")  # fmt: skip
    sig = inspect.signature(GearRotorSystem.from_physical).parameters
    missing = [k for k in known if k in sig and sig[k].default is sig[k].empty
               and k not in tab]  # fmt: skip
    if missing:
        raise SpecError(f"`{missing[0]}` is required for SI data (missing: "
                        f"{', '.join(missing)}).", "physical")  # fmt: skip
    kw = {k: _value(k, v) for k, v in tab.items()}
    try:
        for k, v in kw.items():
            if k not in ("teeth", "strict", "bearing", "clamp", "mesh_stiffness", "e_amp",
                         "phi_h", *LABELS) and v is not None:  # fmt: skip
                check_finite(k, v)
        return GearRotorSystem.from_physical(**kw)
    except ParameterError as e:
        raise SpecError(str(e), "physical") from None
    except TypeError as e:  # (a value of the wrong type deep in from_physical)
        raise SpecError(f"`physical`: {e}", "physical") from None


def system_from_spec(spec: Mapping, /) -> GearRotorSystem:
    """A system from its specification: the one reader behind study files, the explorer's
    JSON and the CLI's ``--set``.

    Parameters
    ----------
    spec : mapping
        Exactly one source:

        - ``"preset"``: a preset name (:func:`geardyn.preset`);
        - ``"dimensionless"``: the fields of :class:`~geardyn.GearRotorSystem` by name
          (``kappa11``, ..., ``bearing``, ``clamp``, ``mesh_stiffness``, labels), and any
          derived name of the registry (``k_hat``, ``bb``, ...), applied after;
        - ``"physical"``: the arguments of :meth:`~geardyn.GearRotorSystem.from_physical`
          (SI quantities, ``k_hat``, ``teeth``, ``bearing``, ...);

        and optionally ``"set"``: changes by name (a mapping, or a sequence of
        ``(name, value)`` pairs), any field, derived name or SI input of
        :data:`geardyn.model.parameters.PARAMETERS` (SI inputs of a ``physical`` source are
        merged into it). The fields are set at once, then the derived and SI names in order.
        ``clamp`` may be comma-separated text, ``mesh_stiffness`` any of
        :data:`STIFFNESS_FORMS` (:func:`mesh_stiffness_from`).

    Returns
    -------
    GearRotorSystem

    Raises
    ------
    SpecError
        A :class:`~geardyn.ParameterError` naming the field first, with the value and what
        is allowed (a typo gets a "did you mean"); ``.where`` is the part of ``spec`` it is
        in.

    See Also
    --------
    geardyn.model.parameters.PARAMETERS : every name, with its bounds and meaning.
    preset : a system of the paper by name.
    GearRotorSystem.from_physical : the SI source.

    Examples
    --------
    >>> import geardyn as gd
    >>> s = gd.system_from_spec({"preset": "fig17", "set": {"k_hat": 2.0, "Fm": 0.2}})
    >>> s.kappa11, s.Fm
    (0.5, 0.2)
    >>> try:
    ...     gd.system_from_spec({"preset": "fig17", "set": {"k_hta": 2.0}})
    ... except gd.ParameterError as e:
    ...     print(str(e)[:50])
    unknown parameter `k_hta`; did you mean k_hat? acc
    """
    if not isinstance(spec, Mapping):
        raise SpecError(f"`system` must be a mapping (got {_short(spec)}).")
    for k in spec:
        if k not in (*SOURCES, "set"):
            close = suggest(k, (*SOURCES, "set"))
            hint = f"did you mean `{close}`? " if close else ""
            raise SpecError(f"unknown key `{k}` of a system; {hint}it takes one of "
                            f"{', '.join(SOURCES)} and optionally set.")  # fmt: skip
    given = [k for k in SOURCES if spec.get(k) is not None]
    if len(given) != 1:
        raise SpecError("`system` needs exactly one of `preset`, `dimensionless`, `physical` "
                        f"(got {', '.join(given) or 'none'}).")  # fmt: skip
    src = given[0]
    pairs = _pairs(spec.get("set"), "set")
    if src == "preset":
        system = _preset(spec["preset"])
    elif src == "dimensionless":
        system = _dimensionless(spec["dimensionless"], pairs)
    else:
        system = _physical(spec["physical"], pairs)
    return apply_set(system, pairs, src) if pairs else system
