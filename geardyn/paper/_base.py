"""Run settings and check results of the paper reproduction (:mod:`geardyn.paper`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .._validate import check_int

__all__ = ["RunConfig", "CheckResult", "Check", "AGREES", "DIFFERS", "INCONCLUSIVE"]

AGREES, DIFFERS, INCONCLUSIVE = "agrees", "differs", "inconclusive"
VERDICTS = (AGREES, DIFFERS, INCONCLUSIVE)


@dataclass(frozen=True)
class RunConfig:
    """Resolution of the reproduction.

    Parameters
    ----------
    quick : bool
        ``--quick``: fewer frequencies and shorter windows (a smoke run of every figure).
    n_omega : int
        Frequencies per sweep direction of a frequency-response figure.
    n_omega_rk : int
        Frequencies per direction for the exact (Hertzian) bearing law of Fig. 5, which
        needs the adaptive RK solver (~20x the cost of the exact piecewise-linear solver).
    n_bifurcation : int
        Frequencies of a bifurcation diagram (Figs 17, 18).
    first_transient, transient, periods, per_period : int
        Forcing periods discarded at the first point of a warm-started sweep, at every
        later point, kept per point, and dense samples per kept period.
    single_transient, single_periods, single_per_period : int
        The same for the single-Omega figures 11-18 (zero initial conditions).
    n_keep : int
        Poincare samples kept per point of a bifurcation diagram.
    settle, single_settle : int
        Adaptive settling of sweep points and of the single-Omega steady states: up to
        this many periods more than the transient while the kept window is still
        converging (:func:`geardyn.study.settle_simulate`). Why: near the impact boundaries
        the largest Lyapunov exponent of a periodic orbit is only -0.005 to -0.05 per
        period, so 120 transient periods leave a transient at the classification
        tolerance, read as quasi-periodic, a spurious subharmonic or undetermined (Figs
        21(a), 23(a): a third of the points); with the settling every such point of those
        sweeps classifies as a 20000-period run from the same start does (checked on a
        sample of points). The cap 2000 changes no class of those sweeps against 8000.
        ``--quick`` (a smoke run) settles the single steady states only.
    """

    quick: bool = False
    n_omega: int = 200
    n_omega_rk: int = 100
    n_bifurcation: int = 200
    first_transient: int = 400
    transient: int = 120
    periods: int = 64
    per_period: int = 32
    single_transient: int = 800
    single_periods: int = 256
    single_per_period: int = 64
    n_keep: int = 64
    settle: int = 2000
    single_settle: int = 16000

    def __post_init__(self):
        for name in ("n_omega", "n_omega_rk", "n_bifurcation", "periods", "per_period",
                     "single_periods", "single_per_period", "n_keep"):  # fmt: skip
            check_int(name, getattr(self, name), minimum=1)
        for name in ("first_transient", "transient", "single_transient", "settle",
                     "single_settle"):  # fmt: skip
            check_int(name, getattr(self, name), minimum=0)

    @classmethod
    def full(cls) -> RunConfig:
        """The paper's resolution (>= 200 frequencies per curve)."""
        return cls()

    @classmethod
    def fast(cls) -> RunConfig:
        """``--quick``: every figure and check, coarse (about 10x cheaper)."""
        return cls(quick=True, n_omega=32, n_omega_rk=12, n_bifurcation=40,
                   first_transient=200, transient=60, periods=24, per_period=16,
                   single_transient=400, single_periods=128, single_per_period=32,
                   n_keep=24, settle=0, single_settle=2000)  # fmt: skip

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class CheckResult:
    """Outcome of one check of a statement of the paper.

    Attributes
    ----------
    verdict : {"agrees", "differs", "inconclusive"}
    measured : str
        What geardyn finds, with numbers (e.g. ``"jump at Omega = 0.352"``).
    explanation : str
        What was checked and how (thresholds, which sweep), and why it differs if it does.
    value : float
        The headline measured number (NaN when the check is qualitative), for tests.
    """

    verdict: str
    measured: str
    explanation: str
    value: float = math.nan

    def __post_init__(self):
        if self.verdict not in VERDICTS:
            raise ValueError(f"verdict must be one of {VERDICTS} (got {self.verdict!r})")


@dataclass(frozen=True)
class Check:
    """A statement of the paper with the function that checks it.

    ``func(data, cfg) -> CheckResult``, where ``data`` maps study keys to their results.
    ``quick`` marks checks cheap and robust enough for the default test tier.
    """

    key: str
    statement: str
    func: object
    quick: bool = False
    meta: dict = field(default_factory=dict, compare=False)


def verdict(ok: bool) -> str:
    """``"agrees"`` if ok else ``"differs"``."""
    return AGREES if ok else DIFFERS
