"""Per-point study arrays -> labelled :class:`xarray.Dataset` (shared by sweeps and maps).

Codes are CF-style: an integer variable with ``flag_values`` and ``flag_meanings``
attributes (``class``: the analysis classes; ``status``: :class:`geardyn.Status` codes, -1 ERROR;
``regime_<element>``: the contact regimes, -1 for an element without clearance or a point
without result). Text is the ``reason`` variable (why the class was chosen).
"""

from __future__ import annotations

import math

import numpy as np

from .._enum import status_flags
from .._io import clean_attr
from .._result import result_attrs
from ..analysis import CLASSES, MEASURE_NAMES, REGIMES
from ..model.si import SI_UNITS
from ..model.system import COORDINATES
from ._task import STATE_NAMES

__all__ = ["point_dataset", "attrs_for", "clean_attr", "trajectory_dataset"]


def _flags(names: dict) -> dict:
    keys = sorted(names)
    return {"flag_values": np.array(keys, dtype=np.int64),
            "flag_meanings": " ".join(names[k].replace(" ", "_") for k in keys)}  # fmt: skip


def point_dataset(data: dict, reason: np.ndarray, dims: tuple, coords: dict):
    """Dataset of per-point arrays whose leading axes are ``dims``."""
    import xarray as xr

    d = tuple(dims)
    v: dict[str, tuple] = {}
    for j, name in enumerate(MEASURE_NAMES):
        v[name] = (d, data["measures"][..., j])
    v["class"] = (d, data["kind"], {**_flags(dict(enumerate(CLASSES))),
                                    "long_name": "steady-state class (section 5.1)"})  # fmt: skip
    v["status"] = (d, data["status"], status_flags("simulation status"))
    for name in ("period", "lyapunov", "lyapunov_stderr", "stable", "poincare_points",
                 "distortion", "broadband", "switches", "events", "settle_periods"):  # fmt: skip
        if name in data:
            v[name] = (d, data[name])
    regime_flags = _flags({-1: "n/a", **dict(enumerate(REGIMES))})
    for j, c in enumerate(COORDINATES):
        v[f"regime_{c}"] = (d, data["regime"][..., j], dict(regime_flags))
        v[f"impacts_per_period_{c}"] = (d, data["impacts_per_period"][..., j])
        v[f"back_impacts_per_period_{c}"] = (d, data["back_impacts_per_period"][..., j])
    v["poincare"] = (d + ("sample", "state"), data["poincare"])
    v["final_state"] = (d + ("state",), data["final_state"])
    v["reason"] = (d, np.asarray(reason, dtype=str))
    ds = xr.Dataset(v, coords={**coords, "sample": np.arange(data["poincare"].shape[-2]),
                               "state": list(STATE_NAMES)})  # fmt: skip
    for name in map(str, ds.variables):
        units, long_name = _cf(name, ds[name].dtype.kind)
        ds[name].attrs.setdefault("long_name", long_name)
        if units is not None:
            ds[name].attrs.setdefault("units", units)
    return ds


#: long names of the per-point variables and coordinates that are not measures
_LONG = {
    "period": "period n in forcing periods (-1: not periodic)",
    "lyapunov": "largest Lyapunov exponent per forcing period",
    "lyapunov_stderr": "standard error of the largest Lyapunov exponent",
    "stable": "1 stable, 0 unstable, -1 unknown",
    "poincare_points": "distinct Poincare points of the kept window",
    "distortion": "harmonic distortion of the displacements (max)",
    "broadband": "fraction of the alternating energy outside the spectral lines",
    "switches": "contact switches in the kept window",
    "events": "contact switches in the whole run",
    "settle_periods": "forcing periods integrated beyond transient + periods (settling)",
    "poincare": "state once per forcing period (last n_keep periods)",
    "final_state": "state at the end of the run (warm start of the next point)",
    "reason": "why the class was chosen",
    "direction": "sweep direction",
    "sample": "index of the kept Poincare sample",
    "state": "state component (displacements / b_c, then their rates)",
    "omega": "dimensionless excitation frequency Omega_h (units of omega_n)",
    "omega_T": "dimensionless torque excitation frequency Omega_T",
}
_MEASURE_WORDS = {"a": "half peak-to-peak", "mean": "time mean", "rms": "RMS of the "
                  "alternating part", "h1": "first-harmonic amplitude", "h1_phase":
                  "first-harmonic phase"}  # fmt: skip


def _cf(name: str, kind: str) -> tuple[str | None, str]:
    """(CF units, long_name) of a per-point variable or coordinate (units None for text)."""
    text = kind in "USO"
    if name in MEASURE_NAMES:
        if name.endswith("_um"):
            return "um", f"{name[:-3]} in micrometres"
        if name.endswith("_N"):
            return "N", f"{name[:-2].replace('_', ' ')} in newtons"
        if name in ("mesh_force_peak", "mesh_force_min"):
            return "1", f"{name.replace('_', ' ')} (dimensionless, row 3 of eq. 3a)"
        if name == "dynamic_factor":
            return "1", "peak mesh force / mean mesh force F_m"
        for suffix, words in sorted(_MEASURE_WORDS.items(), key=lambda kv: -len(kv[0])):
            base = name[: -len(suffix) - 1] if name.endswith("_" + suffix) else None
            if suffix == "a" and name.endswith("a") and name[:-1] in ("y_g1", "y_g2"):
                base = name[:-1]
            if base:
                units = "rad" if suffix == "h1_phase" else "1"
                return units, f"{words} of {base} (in units of b_c)" if units == "1" \
                    else f"{words} of {base}"  # fmt: skip
    for prefix, words in (("regime_", "contact regime of"), ("impacts_per_period_",
                          "entries into contact per forcing period of"),
                          ("back_impacts_per_period_", "back-side impacts per forcing "
                           "period of")):  # fmt: skip
        if name.startswith(prefix):
            return "1", f"{words} {name[len(prefix):]}"
    if name in SI_UNITS:  # an SI axis of a study (T_mean, backlash, rpm, ...)
        return SI_UNITS[name]
    if name == "class":
        return "1", "steady-state class (section 5.1)"
    if name == "status":
        return "1", "simulation status"
    return (None if text else "1"), _LONG.get(name, name.replace("_", " "))


def scale_attrs(system) -> dict:
    """``scale_<field>`` of the known quantities of the system's physical scale ({} if it
    has none): :meth:`geardyn.PhysicalScale.from_attrs` rebuilds the scale from them."""
    scale = getattr(system, "scale", None)
    return {} if scale is None else {k: clean_attr(v) for k, v in scale.to_attrs().items()}


def attrs_for(system, settings, extra: dict, *, result: str, status) -> dict:
    """The common attribute schema (:func:`geardyn._result.result_attrs`: every system
    parameter ``param_*``, its physical scale ``scale_*``, the solver settings ``setting_*``,
    ``result``, ``status``, ``system``, the package version, ...) and ``extra``."""
    return result_attrs(result, system, status, settings=settings.to_dict(), extra=extra)


def trajectory_dataset(tr, steady=None, meas=None, extra: dict | None = None):
    """:meth:`Trajectory.to_xarray` with its class (``class_*``) and measures
    (``measure_*``) as attributes: what ``geardyn simulate --out``, ``geardyn run`` and
    ``geardyn paper`` write for one steady state."""
    attrs = dict(extra or {})
    if steady is not None:
        attrs.update({f"class_{k}": clean_attr(v) for k, v in steady.to_dict().items()})
    if meas is not None:
        attrs.update({f"measure_{k}": float(v) for k, v in meas.items() if not math.isnan(v)})
    return tr.to_xarray(attrs)
