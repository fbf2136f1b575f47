"""What an entry of the reproduction is: a table or figure of Kahraman & Singh (1991), the
studies that make it, the figure, the data and the checks of what the paper states about it.

An :class:`Entry` declares its jobs by panel label (``specs(cfg) -> {label: spec(s)}``), and
functions of an :class:`EntryData` (the computed results by label) that draw its figures,
return its datasets and check its statements. The section modules define the entries with
these (and the grid helpers below); :mod:`geardyn.paper.registry` collects them, so the
sections import this module and the registry imports the sections: no import circle.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..model.presets import preset_record
from . import measure as M
from .studies import StudySpec, omega_grid, single_spec, sweep_spec, trajectory_dataset

__all__ = ["Entry", "EntryData", "grid", "sweeps_of", "singles_of"]


@dataclass(frozen=True)
class Entry:
    """A table or figure of the paper.

    Attributes
    ----------
    key : str
        ``"table1"``, ``"fig17"``, ... (``--only`` names these).
    title, caption : str
        Our title and the paper's caption (read per ERRATA.md).
    presets : tuple of str
        Parameter sets used (``geardyn presets``).
    specs : callable
        ``specs(cfg) -> {label: StudySpec}``: the jobs.
    figures : callable
        ``figures(D) -> {name: Figure}``.
    datasets : callable or None
        ``datasets(D) -> {name: xarray.Dataset}``; default: every sweep and steady state.
    checks : tuple of Check
    notes : callable or None
        ``notes(D) -> str`` (HTML-safe text): readings, investigations (Figs 12/15).
    table : callable or None
        ``table(D) -> (header, rows)`` for tables.
    """

    key: str
    title: str
    caption: str
    presets: tuple = ()
    specs: Callable[[Any], dict] | None = None
    figures: Callable[[EntryData], dict] | None = None
    datasets: Callable[[EntryData], dict] | None = None
    checks: tuple = ()
    notes: Callable[[EntryData], str] | None = None
    table: Callable[[EntryData], tuple] | None = None
    meta: dict = field(default_factory=dict, compare=False)

    def jobs(self, cfg) -> list[StudySpec]:
        return list((self.specs(cfg) if self.specs else {}).values())


class EntryData:
    """The computed results of one entry, by panel label."""

    def __init__(self, entry: Entry, cfg, data: dict):
        self.entry, self.cfg = entry, cfg
        self.specs = entry.specs(cfg) if entry.specs else {}
        self.data = data
        self._resp: dict = {}

    def labels(self):
        return list(self.specs)

    def is_sweep(self, label) -> bool:
        v = self.specs[label]
        return not isinstance(v, (list, tuple)) and v.kind == "sweep"

    def resp(self, label):
        """The :class:`geardyn.study.Sweep` of a panel (up and down branches)."""
        return self.data[self.specs[label].key]

    def single(self, label) -> dict:
        return self.data[self.specs[label].key]

    def raw(self, label):
        return self.data[self.specs[label].key]

    def system(self, label):
        return self.specs[label].system

    def linear(self, label, observable):
        """Linear amplitude on the sweep grid (excitation as the system has)."""
        w = self.resp(label).values
        return M.linear_amplitude(self.system(label), w, observable, "auto")

    def ic(self, label) -> str:
        y0 = self.specs[label].y0
        if y0 is None or not any(y0):
            return "zero initial conditions"
        return "initial state (" + ", ".join(f"{v:g}" for v in y0) + ")"

    def default_datasets(self, skip=()) -> dict:
        """Every sweep and steady state by label (except the labels in ``skip``)."""
        out = {}
        for label, v in self.specs.items():
            if label in skip:
                continue
            if self.is_sweep(label):
                ds = self.resp(label).to_xarray()
                w = ds["omega"].values
                s = self.system(label)
                for obs in ("p", "y_g1", "y_g2", "dte"):
                    if obs in s.clamp:
                        continue
                    a = M.linear_amplitude(s, w, obs, "auto")
                    ds[f"linear_{M.MEASURE_OF[obs]}"] = (
                        "omega",
                        a,
                        {"long_name": f"corresponding linear response (eqs. 9-10), {obs}"},
                    )
                out[label] = ds
            elif v.kind == "single":
                r = self.single(label)
                out[label] = trajectory_dataset(r["trajectory"], r["steady"])
        return out


def grid(name_or_system, cfg, n=None, rng=None):
    """Omega grid of a preset's figure range (or ``rng``)."""
    lo, hi = rng if rng is not None else preset_record(name_or_system).omega_range
    return omega_grid(lo, hi, n or cfg.n_omega)


def sweeps_of(names: dict, cfg) -> dict:
    """``{label: preset name}`` -> ``{label: up/down sweep job}`` over each preset's range."""
    from ..model.presets import preset

    return {lab: sweep_spec(preset(n), grid(n, cfg)) for lab, n in names.items()}


def singles_of(name: str, omegas, cfg, y0=None) -> dict:
    from ..model.presets import preset

    return {f"{om:g}": single_spec(preset(name), om, y0) for om in omegas}


def caption_of(*names) -> str:
    return " ".join(preset_record(n).description for n in names)


def np_round(x, k=3):
    return float(np.round(x, k))
