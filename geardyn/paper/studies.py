"""The computations behind the paper's figures, as independent jobs (:class:`StudySpec`).

A job is one of

``sweep``
    A warm-started frequency sweep of a system by :func:`geardyn.sweep`, up and down (or one
    direction for a bifurcation diagram): each point starts from the final state of the
    previous one (the first from rest), which is how the jumps of the frequency-response
    figures show. Result: the :class:`geardyn.study.Sweep` (measures, class, regimes and
    Poincare samples of every point).
``single``
    One steady state from given initial conditions (zeros as in the paper, or a perturbed
    state): the :class:`~geardyn.integrate.Trajectory` and its class (Figs 11-18).
``df``
    The describing-function harmonic balance of section 4.2 with all its solutions (Fig. 4).

Jobs are pure functions of their spec, so they run in any process in any order.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from ..analysis import classify
from ._base import RunConfig

__all__ = [
    "StudySpec",
    "run_study",
    "sweep_spec",
    "single_spec",
    "df_spec",
    "omega_grid",
    "trajectory_dataset",
]


@dataclass(frozen=True)
class StudySpec:
    """One job: ``kind`` in {"sweep", "single", "df"}, its system and arguments."""

    key: str
    kind: str
    system: object
    omega: tuple = ()
    direction: str = "both"
    y0: tuple | None = None
    cost: float = 1.0
    classes: bool = True
    meta: dict = field(default_factory=dict, compare=False)


def _digest(*parts) -> str:
    """Stable short digest (``hash()`` of str is salted per process)."""
    return hashlib.sha256(repr(parts).encode()).hexdigest()[:12]


def _fingerprint(system) -> str:
    p = system.parameters()
    return repr(sorted((k, repr(v)) for k, v in p.items() if k not in ("name",)))


def omega_grid(lo: float, hi: float, n: int) -> tuple:
    return tuple(float(w) for w in np.linspace(lo, hi, n))


def sweep_spec(system, omegas, *, direction: str = "both", rk: bool = False,
               classes: bool = True) -> StudySpec:  # fmt: skip
    """A warm-started sweep job of a system; the key depends on the parameters, so equal
    systems of different figures (e.g. Figs 4, 5-A, 6(a), 10-internal) share one job.

    ``classes=False`` for a sweep whose figures and checks use amplitudes and contact
    regimes only (overlays of Figs 5, 10, 30): no tangent dynamics, no classification and
    no settling (class "undetermined" in its data), a third of the cost.
    """
    parts = (_fingerprint(system), omegas, direction) + (() if classes else ("noclass",))
    key = f"sweep:{_digest(*parts)}"
    n = len(omegas) * (2 if direction == "both" else 1)
    # estimated seconds on one core: ~8 ms per classified point (settling included), a
    # third without classes; the RK solver of the exact Hertzian bearing law ~15x that
    cost = n * (0.008 if classes else 0.003) * (15.0 if rk else 1.0)
    return StudySpec(key, "sweep", system, tuple(omegas), direction, cost=cost,
                     classes=classes)  # fmt: skip


def single_spec(system, omega: float, y0=None, tag: str = "") -> StudySpec:
    y = None if y0 is None else tuple(float(v) for v in y0)
    key = f"single:{_digest(_fingerprint(system), omega, y)}{tag}"
    return StudySpec(key, "single", system, (float(omega),), y0=y, cost=0.1)


def df_spec(system, omegas) -> StudySpec:
    key = f"df:{_digest(_fingerprint(system), omegas)}"
    return StudySpec(key, "df", system, tuple(omegas), cost=0.5)


def run_study(spec: StudySpec, cfg: RunConfig):
    """Run one job (module level, so a process pool can ship it)."""
    if spec.kind == "sweep":
        return _sweep(spec, cfg)
    if spec.kind == "single":
        return _single(spec, cfg)
    if spec.kind == "df":
        from ..hb import describing_function

        # n_scan 500 brackets every root of the smooth amplitude equation on this curve
        # (the default 2000 costs 4x for the same solutions)
        return describing_function(spec.system, np.asarray(spec.omega), n_scan=500)
    raise ValueError(f"unknown study kind {spec.kind!r}")


# -- sweeps ------------------------------------------------------------------------------------
def _sweep(spec: StudySpec, cfg: RunConfig):
    """A warm-started sweep (both directions, or the one of ``spec.direction``) by
    :func:`geardyn.sweep`, in this process (the paper pool runs jobs side by side)."""
    from ..study import sweep

    n_keep = min(cfg.n_keep, cfg.periods)
    c = spec.classes
    return sweep(
        spec.system, omega=np.asarray(spec.omega), direction=spec.direction, warm_start=True,
        transient=cfg.transient, periods=cfg.periods, per_period=cfg.per_period,
        n_keep=n_keep, tangent=c, classify=c, settle=cfg.settle if c else 0, workers=1,
        progress=False,
    )  # fmt: skip


# -- single steady states ----------------------------------------------------------------------
def _single(spec: StudySpec, cfg: RunConfig):
    """A steady state from the spec's start, settled (:func:`geardyn.study.settle_simulate`)."""
    from ..study import Settings, settle_simulate

    s = Settings(transient=cfg.single_transient, periods=cfg.single_periods,
                 per_period=cfg.single_per_period, settle=cfg.single_settle)  # fmt: skip
    tr, extra = settle_simulate(spec.system, spec.omega[0], s, y0=spec.y0)
    st = classify(tr) if tr.ok else None
    return {"trajectory": tr, "steady": st, "settle_periods": extra}


def trajectory_dataset(tr, st) -> xr.Dataset:
    """Dense samples, Poincare samples and the class of a trajectory, for NetCDF."""
    names = list(tr.state_names)
    ds = xr.Dataset(
        {"state": (("t", "state_name"), tr.dense),
         "poincare": (("period_index", "state_name"), tr.poincare)},
        coords={"t": tr.t, "state_name": names, "period_index": np.arange(tr.n_periods)},
    )  # fmt: skip
    ds["e"] = ("t", tr.static_te)
    ds.attrs.update(omega=tr.omega, status=tr.status.name,
                    kind=st.kind if st else "failed", period=-1 if not st or st.period is None
                    else st.period, lyapunov=st.lyapunov if st else math.nan,
                    reason=st.reason if st else tr.message)  # fmt: skip
    ds.attrs.update({f"system_{k}": str(v) for k, v in tr.system.parameters().items()})
    return ds
