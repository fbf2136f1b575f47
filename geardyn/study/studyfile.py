"""TOML study files: one file describes a whole study, validated before anything runs.

Layout (``examples/*.toml`` has one file per kind)::

    kind = "sweep"                 # simulate | sweep | bifurcation | map
    name = "fig6a-jump"            # optional: label and default output directory
    description = "..."            # optional

    [system]                       # exactly one of preset / dimensionless / physical
    preset = "fig6a"               #   a paper preset (geardyn presets lists them)
    # dimensionless = {kappa11 = 1.25, ..., bh = 1.0}   GearRotorSystem.from_dimensionless
    # physical = {m_g1 = 1.0, ..., backlash = 2e-4}     GearRotorSystem.from_physical (SI)
    set = {Fm = 1.0}               # optional overrides, applied last

    [sweep]                        # the table named by `kind`
    parameter = "omega"            # any allowed parameter (omega, Fm, k_hat, ...)
    values = {start = 0.3, stop = 0.6, num = 31}   # or a list
    direction = "both"             # up | down | both
    warm_start = true
    fixed = {omega_T = 1.0}        # other parameters held fixed (omega when not swept)

    [solver]                       # transient, periods, per_period, n_keep, method, ...
    [run]                          # workers, scheduler (Dask address)
    [output]                       # dir, netcdf, zarr, figures, measure

``[bifurcation]`` takes ``parameter``, ``values``, ``observable``, ``direction``,
``warm_start``, ``fixed``; ``[map]`` takes ``x`` and ``y`` (each ``{parameter, values}``),
``warm_start`` ("none" or "rows") and ``fixed``; ``[simulate]`` takes ``omega``, ``omega_T``
and ``y0``.

Every error names the key (``sweep.direction``), the value and what is allowed; unknown keys
are refused with the list of allowed ones.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._validate import ParameterError
from . import params as P
from ._task import Settings
from .storage import safe_dir_name, safe_output_path
from .sweep import DIRECTIONS, OBSERVABLES, settings_from

#: largest study file read (bytes): a study is a page of TOML
_MAX_FILE = 1_000_000

__all__ = ["Study", "StudyFileError", "load_study", "parse_study", "KINDS"]

KINDS = ("simulate", "sweep", "bifurcation", "map")
_TOP = ("kind", "name", "description", "system", "solver", "run", "output") + KINDS
_SYSTEM = ("preset", "dimensionless", "physical", "set")
_SOLVER = ("transient", "periods", "per_period", "n_keep", "method", "tangent", "classify",
           "rtol", "atol", "max_events", "chatter")  # fmt: skip
_RUN = ("workers", "scheduler")
_OUTPUT = ("dir", "netcdf", "zarr", "figures", "measure")
_SECTION = {
    "simulate": ("omega", "omega_T", "y0"),
    "sweep": ("parameter", "values", "direction", "warm_start", "fixed", "y0"),
    "bifurcation": ("parameter", "values", "observable", "direction", "warm_start", "fixed",
                    "y0"),
    "map": ("x", "y", "warm_start", "fixed", "y0"),
}  # fmt: skip
_REQUIRED = {"simulate": ("omega",), "sweep": ("parameter", "values"),
             "bifurcation": ("parameter", "values"), "map": ("x", "y")}  # fmt: skip


class StudyFileError(ParameterError):
    """A study file is not valid (the message names the key, the value and what is allowed)."""


def _fail(msg: str):
    raise StudyFileError(f"study file: {msg}")


def _keys(table, allowed, where: str) -> dict:
    if not isinstance(table, dict):
        _fail(f"`{where}` must be a table (got {table!r}).")
    for k in table:
        if k not in allowed:
            _fail(f"unknown key `{where + '.' if where else ''}{k}`; allowed: "
                  f"{', '.join(allowed)}.")  # fmt: skip
    return table


def _type(value, types, where: str, what: str):
    if isinstance(value, bool) and bool not in types or not isinstance(value, types):
        _fail(f"`{where}` must be {what} (got {value!r}).")
    return value


@dataclass(frozen=True)
class Study:
    """A validated study: what to run, on which system, with which settings, where to write.

    ``plan`` holds the kind-specific, validated arguments (values as arrays).
    """

    kind: str
    name: str
    description: str
    system: object
    plan: dict
    settings: Settings
    workers: int | None = None
    scheduler: str | None = None
    output: dict = field(default_factory=dict)
    source: str = ""

    def out_dir(self, out=None) -> Path:
        """Where results go: ``--out`` if given, else ``output.dir``, else ``name``
        (both relative to the current directory)."""
        if out is not None:
            return Path(out)
        return Path(self.output.get("dir") or self.name or "study")

    def fingerprint(self) -> str:
        """SHA-256 of the whole study (:func:`geardyn.study.storage.study_fingerprint`):
        kind, system (parameters, physical scale, custom-law digests), plan values and
        settings; not the name, description or outputs."""
        from .storage import study_fingerprint

        return study_fingerprint(self.kind, self.system, self.plan, self.settings)

    def outputs(self) -> list[tuple[str, str, bool]]:
        """``(name, field, is_folder)`` of every output file, relative to the results
        directory: the NetCDF, the Zarr folder (if any) and the figures."""
        outs = [(self.output.get("netcdf") or f"{self.name}.nc", "output.netcdf", False)]
        if self.output.get("zarr"):
            outs.append((self.output["zarr"], "output.zarr", True))
        outs += [(f, "output.figures", False) for f in self.output.get("figures", [])]
        return outs


def _system(tab: dict):
    from ..model.presets import preset
    from ..model.system import GearRotorSystem

    _keys(tab, _SYSTEM, "system")
    given = [k for k in ("preset", "dimensionless", "physical") if k in tab]
    if len(given) != 1:
        _fail("`system` needs exactly one of `preset`, `dimensionless`, `physical` "
              f"(got {', '.join(given) or 'none'}).")  # fmt: skip
    src = given[0]
    where = f"system.{src}"
    try:
        if src == "preset":
            system = preset(_type(tab["preset"], (str,), where, "a preset name"))
        else:
            kw = _keys(tab[src], tab[src], where)  # a table; the builder checks its keys
            if "clamp" in kw and isinstance(kw["clamp"], list):
                kw = {**kw, "clamp": tuple(kw["clamp"])}
            build = (GearRotorSystem.from_dimensionless if src == "dimensionless"
                     else GearRotorSystem.from_physical)  # fmt: skip
            system = build(**kw)
        where = "system.set"
        changes = dict(_keys(tab.get("set", {}), tab.get("set", {}), where))
        if "clamp" in changes and isinstance(changes["clamp"], list):
            changes["clamp"] = tuple(changes["clamp"])
        return system.replace(**changes) if changes else system
    except StudyFileError:
        raise
    except (ParameterError, TypeError) as e:
        _fail(f"`{where}`: {e}")


def _values(v, where: str, name: str) -> np.ndarray:
    if not isinstance(v, list | dict):
        _fail(f"`{where}` must be a list of numbers or {{start, stop, num}} (got {v!r}).")
    try:
        return P.parse_values(name, v)
    except ParameterError as e:
        _fail(f"`{where}`: {e}")


def _param(v, where: str) -> str:
    try:
        return P.check_parameter(v)
    except ParameterError as e:
        _fail(f"`{where}` = {v!r}: {e}")


def _fixed(tab, where: str) -> dict:
    _keys(tab, P.allowed_parameters(), where)
    for k, v in tab.items():
        _type(v, (int, float), f"{where}.{k}", "a number")
        if k in P.SOLVER_PARAMETERS:
            _frequency(v, f"{where}.{k}")
    try:
        return {k: P.finite_scalar(f"{where}.{k}", v) for k, v in tab.items()}
    except ParameterError as e:
        _fail(str(e))


def _frequency(v, where: str) -> float:
    _type(v, (int, float), where, "a number > 0")
    try:
        return P.check_frequency(where, v)
    except ParameterError as e:
        _fail(str(e))


#: largest |y0| entry (units of b_c): far beyond any clearance, below overflow
_Y0_MAX = 1e6


def _y0(v, where: str):
    if v is None:
        return None
    if not isinstance(v, list) or not v or len(v) > 6 or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):  # fmt: skip
        _fail(f"`{where}` must be a list of up to 6 numbers, the start state (got {v!r}).")
    if not all(abs(float(x)) <= _Y0_MAX for x in v):  # also refuses nan and inf
        _fail(f"`{where}` entries must be finite with |y0| <= {_Y0_MAX:g} (got {v!r}).")
    return [float(x) for x in v]


def _choice(v, allowed, where: str):
    if v not in allowed:
        _fail(f"`{where}` must be one of {', '.join(repr(a) for a in allowed)} (got {v!r}).")
    return v


def _plan(kind: str, tab: dict) -> dict:
    _keys(tab, _SECTION[kind], kind)
    for k in _REQUIRED[kind]:
        if k not in tab:
            _fail(f"`{kind}.{k}` is required (keys of [{kind}]: {', '.join(_SECTION[kind])}).")
    plan = {"y0": _y0(tab.get("y0"), f"{kind}.y0"),
            "fixed": _fixed(tab.get("fixed", {}), f"{kind}.fixed")}  # fmt: skip
    if kind == "simulate":
        plan["omega"] = _frequency(tab["omega"], "simulate.omega")
        if "omega_T" in tab:
            plan["omega_T"] = _frequency(tab["omega_T"], "simulate.omega_T")
        return plan
    if kind == "map":
        for ax in ("x", "y"):
            a = _keys(tab[ax], ("parameter", "values"), f"map.{ax}")
            if set(a) != {"parameter", "values"}:
                _fail(f"`map.{ax}` needs `parameter` and `values` (got {', '.join(a)}).")
            name = _param(a["parameter"], f"map.{ax}.parameter")
            plan[ax] = (name, _values(a["values"], f"map.{ax}.values", name))
        try:
            P.check_cells(plan["x"][1].size, plan["y"][1].size)
        except ParameterError as e:
            _fail(str(e))
        plan["warm_start"] = _choice(tab.get("warm_start", "none"), ("none", "rows"),
                                     "map.warm_start")  # fmt: skip
        return plan
    plan["parameter"] = _param(tab["parameter"], f"{kind}.parameter")
    plan["values"] = _values(tab["values"], f"{kind}.values", plan["parameter"])
    plan["direction"] = _choice(tab.get("direction", "both"), DIRECTIONS, f"{kind}.direction")
    plan["warm_start"] = _type(tab.get("warm_start", True), (bool,), f"{kind}.warm_start",
                               "true or false")  # fmt: skip
    if kind == "bifurcation":
        plan["observable"] = _choice(tab.get("observable", "p"), OBSERVABLES,
                                     "bifurcation.observable")  # fmt: skip
    return plan


def _settings(tab: dict) -> Settings:
    _keys(tab, _SOLVER, "solver")
    try:
        P.check_settings_caps(tab, "solver.")
    except ParameterError as e:
        _fail(str(e))
    try:
        return settings_from(**tab)
    except ParameterError as e:
        key = re.search(r"`(\w+)`", str(e))
        _fail(f"`solver.{key.group(1) if key else '?'}`: {e}")


def _output(tab: dict) -> dict:
    _keys(tab, _OUTPUT, "output")
    for k in ("dir", "netcdf", "zarr", "measure"):
        if k in tab:
            _type(tab[k], (str,), f"output.{k}", "a string")
    figs = tab.get("figures", [])
    if isinstance(figs, str):
        figs = [figs]
    if not isinstance(figs, list) or not all(isinstance(f, str) for f in figs):
        _fail(f"`output.figures` must be a list of file names (got {figs!r}).")
    for f in figs:
        if Path(f).suffix.lower() not in (".png", ".pdf", ".svg"):
            _fail(f"`output.figures` entry {f!r} must end in .png, .pdf or .svg.")
    if "netcdf" in tab and not tab["netcdf"].endswith(".nc"):
        _fail(f"`output.netcdf` must end in .nc (got {tab['netcdf']!r}).")
    try:  # the names alone; links are resolved against the results directory at run time
        if "dir" in tab:
            safe_dir_name(tab["dir"], "output.dir")
        for k in ("netcdf", "zarr"):
            if k in tab:
                safe_output_path(".", tab[k], f"output.{k}", check_links=False)
        for f in figs:
            safe_output_path(".", f, "output.figures", check_links=False)
    except ParameterError as e:
        _fail(str(e))
    names = [tab.get("netcdf"), tab.get("zarr"), *figs]
    names = [Path(n).as_posix() for n in names if n]
    if len(set(names)) < len(names):
        _fail(f"`output`: two outputs have the same name ({', '.join(names)}).")
    if "measure" in tab:
        from ..analysis import MEASURE_NAMES

        _choice(tab["measure"], MEASURE_NAMES, "output.measure")
    return {**tab, "figures": figs}


def parse_study(doc: dict, source: str = "") -> Study:
    """Validate a parsed TOML document into a :class:`Study` (see module docs)."""
    _keys(doc, _TOP, "")
    kind = _choice(doc.get("kind"), KINDS, "kind")
    for other in KINDS:
        if other != kind and other in doc:
            _fail(f"table [{other}] does not belong to a study of kind {kind!r}.")
    name = _type(doc.get("name", Path(source).stem if source else "study"), (str,), "name",
                 "a string")  # fmt: skip
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name) or name.strip(".") == "":
        _fail(f"`name` must be letters, digits, '_', '-', '.' (got {name!r}).")
    if "system" not in doc:
        _fail("table [system] is required (preset, dimensionless or physical).")
    system = _system(doc["system"])
    plan = _plan(kind, doc.get(kind, {}))
    settings = _settings(doc.get("solver", {}))
    run = _keys(doc.get("run", {}), _RUN, "run")
    workers = run.get("workers")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):  # fmt: skip
        _fail(f"`run.workers` must be an integer >= 1 (got {workers!r}).")
    sched = run.get("scheduler")
    if sched is not None:
        _type(sched, (str,), "run.scheduler", "a scheduler address like 'tcp://host:8786'")
    study = Study(kind, name, str(doc.get("description", "")), system, plan, settings, workers,
                  sched, _output(doc.get("output", {})), source)  # fmt: skip
    _dry_run(study)
    return study


def _dry_run(study: Study) -> None:
    """Build every task (validates every parameter value) without running anything."""
    from .maps import map_tasks
    from .sweep import sweep_tasks

    p, s = study.plan, study.settings
    try:
        if study.kind in ("sweep", "bifurcation"):
            sweep_tasks(study.system, p["parameter"], p["values"], _with_omega(p), s,
                        p["direction"], p["warm_start"], p["y0"])  # fmt: skip
        elif study.kind == "map":
            ws = None if p["warm_start"] == "none" else "rows"
            map_tasks(study.system, p["x"], p["y"], dict(p["fixed"]), s, ws, p["y0"])
    except StudyFileError:
        raise
    except ParameterError as e:
        _fail(f"[{study.kind}]: {e}")


def _with_omega(p: dict) -> dict:
    fixed = dict(p["fixed"])
    if p["parameter"] == "omega":
        fixed.pop("omega", None)
    elif "omega" not in fixed:
        _fail(f"sweeping `{p['parameter']}` needs `fixed.omega` (the excitation frequency).")
    if p["parameter"] in fixed:
        _fail(f"`fixed.{p['parameter']}`: the swept parameter cannot also be fixed.")
    return fixed


def load_study(path) -> Study:
    """Read and validate a TOML study file.

    Raises
    ------
    StudyFileError
        Invalid TOML, unknown key, bad value (the message names the key and what is allowed).
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > _MAX_FILE:
            raise StudyFileError(f"study file {str(path)!r} is {size:,} bytes; a study file "
                                 f"is at most {_MAX_FILE:,} bytes.")  # fmt: skip
        doc = tomllib.loads(path.read_bytes().decode("utf-8"))
    except FileNotFoundError:
        raise StudyFileError(f"study file {str(path)!r} does not exist.") from None
    except UnicodeDecodeError as e:
        raise StudyFileError(f"study file {str(path)!r} is not UTF-8 text (byte "
                             f"{e.start}); TOML files are UTF-8.") from None  # fmt: skip
    except tomllib.TOMLDecodeError as e:
        raise StudyFileError(f"study file {str(path)!r} is not valid TOML: {e}") from None
    except RecursionError:
        raise StudyFileError(f"study file {str(path)!r} nests arrays or tables too deeply "
                             "to read.") from None  # fmt: skip
    except OSError as e:
        raise StudyFileError(f"study file {str(path)!r} cannot be read: "
                             f"{e.strerror or e}.") from None  # fmt: skip
    try:
        return parse_study(doc, str(path))
    except RecursionError:
        raise StudyFileError(f"study file {str(path)!r} nests values too deeply.") from None
