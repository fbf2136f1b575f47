"""Beyond the paper: basins of attraction and coexisting attractors (issue 16).

The paper reads single runs from rest. A clearance system often has several stable motions
at one operating point, and which one a gearbox settles into depends on how it got there.
This entry shows the basins of the Fig. 4 system at Omega_h = 1.15 (where a period-3 orbit
with bearing impacts coexists with the harmonic solution the paper's harmonic balance
follows) and of the Fig. 18 system at Omega_h = 1.1 (where the paper reports period three),
and the number of coexisting attractors, with their classes and basin fractions, across
the frequency ranges of Figs 4, 17 and 18 (:func:`geardyn.basins`, :func:`geardyn.attractors`).
"""

from __future__ import annotations

import math

import numpy as np

from ..model.presets import preset
from ._base import INCONCLUSIVE, Check, CheckResult, verdict
from .entry import Entry
from .studies import JobPlan, StudySpec, _digest, _fingerprint

__all__ = ["ENTRIES"]

#: (label, preset, Omega_h, x axis, y axis, cells per axis of the full run) of the basin
#: panels; starts with the other coordinates at rest (for Fig. 18, y_g1 = y_g2 = 0: the
#: mirror-symmetric starts). Full-run cost on one core of the shared machine: Fig. 4
#: 100 x 100 ~5 s; Fig. 18 (3-DOF, contraction 4 % per period) 60 x 60 ~8 s
_BASINS = (
    ("fig4-1.15", "fig4", 1.15, ("p", -6.0, 6.0), ("p_dot", -6.0, 6.0), 100),
    ("fig18-1.1", "fig18", 1.1, ("p", -3.0, 3.0), ("p_dot", -3.0, 3.0), 60),
)
#: (label, preset, Omega_h range, start box half width, (frequencies, starts) of the full
#: run) of the attractor counts; near Fig. 18's Neimark-Sacker points a start may need its
#: whole 4000 periods (contraction 0.5-2 % per period), so that scan is the smaller
_SCANS = (
    ("count-fig4", "fig4", (0.9, 1.4), 3.0, (26, 40)),
    ("count-fig17", "fig17", (1.35, 1.55), 1.5, (26, 40)),
    ("count-fig18", "fig18", (1.05, 1.45), 1.5, (21, 24)),
)


def _cells(cfg, full: int) -> int:
    return 20 if cfg.quick else full


def _scan_size(cfg, full: tuple) -> tuple[int, int]:
    """(frequencies, starts per frequency)."""
    return (5, 8) if cfg.quick else full


def _basin_spec(label, name, omega, x, y, full, cfg) -> StudySpec:
    n = _cells(cfg, full)
    system = preset(name)
    meta = {"what": "basins", "x": (*x, n), "y": (*y, n), "plan": _basin_job_plan}
    key = f"basins:{_digest(_fingerprint(system), omega, meta['x'], meta['y'])}"
    return StudySpec(key, "plan", system, (omega,), cost=n * n * 1e-3, meta=meta)


def _scan_spec(label, name, rng, half, full, cfg) -> StudySpec:
    nw, ns = _scan_size(cfg, full)
    system = preset(name)
    w = tuple(float(v) for v in np.linspace(rng[0], rng[1], nw))
    meta = {"what": "attractors", "samples": ns, "half": half, "plan": _scan_job_plan}
    key = f"attractors:{_digest(_fingerprint(system), w, ns, half)}"
    return StudySpec(key, "plan", system, w, cost=nw * ns * 3e-3, meta=meta)


def _basin_job_plan(spec, cfg, key) -> JobPlan:
    from ..basins.basins import basin_plan

    m = spec.meta
    plan = basin_plan(spec.system, spec.omega[0], x=m["x"], y=m["y"], prefix=f"{key}-")
    return JobPlan(spec, tuple(plan.jobs), lambda res: plan.finish(res))


def _scan_job_plan(spec, cfg, key) -> JobPlan:
    from ..basins.scan import scan_plan

    m = spec.meta
    box = {n: (-m["half"], m["half"]) for n in spec.system.state_names}
    plan = scan_plan(spec.system, omega=spec.omega, samples=m["samples"], box=box,
                     prefix=f"{key}-")  # fmt: skip
    return JobPlan(spec, tuple(plan.jobs), lambda res: plan.finish(res))


def _specs(cfg) -> dict:
    out = {b[0]: _basin_spec(*b, cfg) for b in _BASINS}
    out.update({sc[0]: _scan_spec(*sc, cfg) for sc in _SCANS})
    return out


def _figures(D) -> dict:
    out = {}
    for lab, *_ in _BASINS:
        out[f"basins-{lab}"] = D.raw(lab).plot()
    for lab, *_ in _SCANS:
        out[f"attractors-{lab[6:]}"] = D.raw(lab).plot()
    return out


def _datasets(D) -> dict:
    return {lab: D.raw(lab).to_xarray() for lab in D.labels()}


def _bands(scan) -> str:
    """Omega ranges where more than one attractor was found."""
    w, c = scan.omega, scan.count
    parts, i = [], 0
    while i < len(w):
        if c[i] > 1:
            j = i
            while j + 1 < len(w) and c[j + 1] > 1:
                j += 1
            parts.append(f"{w[i]:.3g}-{w[j]:.3g} (up to {int(c[i:j + 1].max())})"
                         if j > i else f"{w[i]:.3g} ({int(c[i])})")  # fmt: skip
            i = j + 1
        else:
            i += 1
    return ", ".join(parts) if parts else "none"


def _notes(D) -> str:
    rows = ["<b>Beyond the paper.</b> The paper reads single runs from rest; these grids and "
            "random starts show which motions coexist and how likely each is."]
    for lab, name, w, x, y, _ in _BASINS:
        b = D.raw(lab)
        sb, sbb = b.entropy()
        atts = "; ".join(
            a.describe() + (f", max |Floquet multiplier| {np.max(np.abs(a.multipliers)):.3f}"
                            if a.multipliers is not None else f", Lyapunov {a.lyapunov:.3f}")
            for a in b.attractors)  # fmt: skip
        fractal = ("above ln 2: a fractal boundary (Daza et al.'s sufficient condition)"
                   if sbb > math.log(2) else "below ln 2: no sign of a fractal boundary at "
                   "this resolution")  # fmt: skip
        rows.append(f"{name} at Omega_h = {w:g}, {b.labels.shape[1]} x {b.labels.shape[0]} "
                    f"starts over ({x[0]}, {y[0]}), the other coordinates at rest: {atts}. "
                    f"Basin entropy {sb:.3f}, boundary basin entropy {sbb:.3f} ({fractal}); "
                    f"{b.periods.mean():.0f} periods per start (early stop).")  # fmt: skip
    for lab, name, rng, h, _ in _SCANS:
        s = D.raw(lab)
        kinds = sorted({a.kind for atts in s.attractors for a in atts})
        rows.append(f"{name}, Omega_h {rng[0]:g}-{rng[1]:g}, {s.samples} random starts in "
                    f"[-{h:g}, {h:g}] per coordinate at each of {len(s.omega)} frequencies: "
                    f"coexistence at {_bands(s)}; classes found: {', '.join(kinds)}.")
    return "<br>".join(rows)


def _coexist(D) -> CheckResult:
    b = D.raw("fig4-1.15")
    found = {(a.kind, a.period) for a in b.attractors if a.stable}
    ok = ("harmonic", 1) in found and ("subharmonic", 3) in found
    return CheckResult(verdict(ok), "; ".join(a.describe() for a in b.attractors),
                       "stable attractors of the 2-D grid of starts of the Fig. 4 system at "
                       "Omega_h = 1.15 (shooting-refined, Floquet multipliers inside the unit "
                       "circle); expected the harmonic solution and a period-3 orbit.",
                       b.attractors[0].fraction if b.attractors else math.nan)  # fmt: skip


def _fig18_p3(D) -> CheckResult:
    b = D.raw("fig18-1.1")
    p3 = [a for a in b.attractors if a.period == 3]
    what = "; ".join(a.describe() for a in b.attractors)
    if not b.attractors:
        return CheckResult(INCONCLUSIVE, "no attractor found", "every start failed.")
    return CheckResult(verdict(bool(p3)), what,
                       "attractors reached from the grid of (p, p_dot) starts of the Fig. 18 "
                       "system at Omega_h = 1.1; the paper's period-three solution is one of "
                       "them if some start reaches a period-3 orbit.",
                       sum(a.fraction for a in p3))  # fmt: skip


_ENTRY = Entry(
    "basins",
    "Beyond the paper: basins of attraction and coexisting attractors",
    "Not a figure of the paper (issue 16). Basins of the Fig. 4 system at Omega_h = 1.15 and "
    "of the Fig. 18 system at Omega_h = 1.1 over two start coordinates, each start "
    "integrated to its attractor with the exact solver; attractor counts and basin fractions "
    "from random starts across the ranges of Figs 4, 17 and 18.",
    presets=("fig4", "fig17", "fig18"),
    specs=_specs,
    figures=_figures,
    datasets=_datasets,
    notes=_notes,
    checks=(
        Check("basins-fig4-coexist", "Beyond the paper: at Omega_h = 1.15 the Fig. 4 system "
              "has a stable period-3 orbit with bearing impacts beside the harmonic "
              "solution.", _coexist),
        Check("basins-fig18-p3", "A period-three solution at Omega_h = 1.1 (Fig. 18): reached "
              "from some start of the grid.", _fig18_p3),
    ),  # fmt: skip
)

ENTRIES = [_ENTRY]
