"""Continuation of periodic solutions: pseudo-arclength on harmonic balance and shooting,
Floquet stability, fold / period-doubling / Neimark-Sacker location, branch switching."""

from .arclength import continue_branch
from .branch import BIFURCATION_KINDS, Bifurcation, Branch
from .problems import HBProblem
from .shooting import PeriodicOrbit, ShootingProblem, shoot

__all__ = [
    "BIFURCATION_KINDS",
    "Bifurcation",
    "Branch",
    "HBProblem",
    "PeriodicOrbit",
    "ShootingProblem",
    "continue_branch",
    "shoot",
]
