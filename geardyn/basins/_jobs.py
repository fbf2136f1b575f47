"""Study-engine jobs of the basin computations: one grid row, or one frequency of a scan.

Each job is run by :func:`geardyn.study.engine.execute` (threads, store, progress, resume)
like every study task. Its result holds plain arrays: per start, the attractor label it
reached (an index into the job's own attractor table) and the periods integrated; and the
table of the attractors its starts reached (class, period, points, scale, Lyapunov
exponent, amplitudes), so a stored row says what its labels mean without the registry of
the run that made it. :func:`merge` turns the tables of all jobs into one attractor list.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass

import numpy as np

from ..study.engine import Cancelled, TaskResult, system_identity
from ._engine import FAILED, CellEngine, Entry, Registry

__all__ = ["CellsJob", "entries_of", "merge"]

#: share of a start's time spent in Python, GIL held (see :attr:`CellsJob.estimate_held_s`)
HELD_SHARE = 0.15


def _sha(doc) -> str:
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()


@dataclass(frozen=True, eq=False)
class CellsJob:
    """Start states integrated to their attractors with a shared :class:`CellEngine`.

    ``starts`` is (k, ns); ``engine`` is shared by every job of a study (its registry is
    how a later cell stops early on an attractor an earlier one found). The fingerprint
    covers the system, frequency, starts and engine settings, not the registry: a job's
    labels do not depend on what was found before it, only its cost does.
    """

    key: str
    starts: np.ndarray
    engine: CellEngine
    estimate_s: float = 0.01

    @property
    def estimate_held_s(self) -> float:
        """The Python (GIL-held) part of ``estimate_s``. With the exact solver a start's
        chunk loop runs compiled with the GIL released (one call of
        :func:`~geardyn.basins._kernels.settle_chunks`, plus Python only for a new
        attractor); measured, Fig. 4 at 1.15: 0.165 ms per start on one thread, 0.13 ms of
        it in the kernel; 200 x 200 on one thread 6.6 s, on two 4.2 s (it was 10.0 s and
        16.0 s with the chunk loop in Python, which kept a basin on one thread). With RK
        the loop is Python, but a chunk's RK integration is ~25 times its Python part."""
        return HELD_SHARE * self.estimate_s

    @property
    def points(self) -> tuple:
        return tuple(range(len(self.starts)))

    def estimate(self) -> tuple[float, float]:
        """(GIL released, GIL held) estimated seconds: ``estimate_s`` split by
        :attr:`estimate_held_s` (the job protocol, :class:`geardyn.study.engine.Job`)."""
        held = min(self.estimate_held_s, self.estimate_s)
        return self.estimate_s - held, held

    def fingerprint(self) -> str:
        e = self.engine
        hit = self.__dict__.get("_fp")
        if hit is None:
            hit = _sha({"job": "basin-cells", "system": system_identity(e.system),
                        "omega": repr(e.omega), "method": e.method,
                        "settings": [e.transient, e.max_periods, repr(e.tol), e.max_period],
                        "starts": [repr(float(v)) for v in np.ravel(self.starts)]})  # fmt: skip
            object.__setattr__(self, "_fp", hit)
        return hit

    def run(self, callback=None, cancel=None, on_row=None) -> TaskResult:
        """Settle every start in order; ``on_row`` is not called (labels are only final
        once the study's attractor tables are merged)."""
        eng = self.engine
        n = len(self.starts)
        labels = np.full(n, FAILED, dtype=np.int64)
        periods = np.zeros(n, dtype=np.int64)
        for i, x0 in enumerate(self.starts):
            if cancel is not None and cancel.is_set():
                raise Cancelled(self.key)
            labels[i], periods[i] = eng.settle(x0)
            if callback is not None:
                callback()
        entries = list(eng.registry.entries)
        used = sorted({int(v) for v in labels if v != FAILED})
        local = {g: j for j, g in enumerate(used)}
        arrays = {"label": np.array([local.get(int(v), FAILED) for v in labels], np.int64),
                  "periods": periods, **table([entries[g] for g in used], eng.ns)}  # fmt: skip
        return TaskResult(self.key, self.fingerprint(), arrays, [""] * n)


def table(entries, ns: int) -> dict:
    """Plain arrays of a list of registry entries (points padded with NaN)."""
    m = max([len(e.points) for e in entries] + [1])
    pts = np.full((len(entries), m, ns), np.nan)
    for j, e in enumerate(entries):
        pts[j, : len(e.points)] = e.points
    return {
        "att_kind": np.array([e.kind for e in entries], dtype="U32"),
        "att_period": np.array([e.period for e in entries], dtype=np.int64),
        "att_npoints": np.array([len(e.points) for e in entries], dtype=np.int64),
        "att_points": pts,
        "att_scale": np.array([e.scale for e in entries], dtype=float).reshape(-1, ns),
        "att_lyapunov": np.array([e.lyapunov for e in entries], dtype=float),
        "att_radius": np.array([e.radius for e in entries], dtype=float),
        "att_stable": np.array([bool(e.stable) for e in entries], dtype=np.int64),
        "att_amplitude": np.array([e.amplitude for e in entries], dtype=float).reshape(-1, ns),
    }


def entries_of(result: TaskResult) -> list[Entry]:
    """The attractor table of a job result as registry entries."""
    a = result.arrays
    out = []
    for j in range(len(a["att_kind"])):
        k = int(a["att_npoints"][j])
        out.append(Entry(str(a["att_kind"][j]), int(a["att_period"][j]),
                         a["att_points"][j, :k].copy(), a["att_scale"][j].copy(),
                         float(a["att_lyapunov"][j]), radius=float(a["att_radius"][j]),
                         stable=bool(a["att_stable"][j]),
                         amplitude=a["att_amplitude"][j].copy()))  # fmt: skip
    return out


def merge(results: list[TaskResult], tol: float):
    """(entries, per-result maps local index -> merged index) over job results in order."""
    reg = Registry(tol)
    maps = []
    for r in results:
        maps.append(np.array([reg.add(e) for e in entries_of(r)], dtype=np.int64))
    return reg.entries, maps


def relabel(result: TaskResult, mapping: np.ndarray) -> np.ndarray:
    """The result's labels as merged indices (FAILED stays FAILED)."""
    lab = result.arrays["label"]
    out = np.full(lab.shape, FAILED, dtype=np.int64)
    ok = lab != FAILED
    out[ok] = mapping[lab[ok]]
    return out
