"""Continuation problems: the zero sets R(u, lambda) = 0 that the arclength engine follows.

A problem provides ``residual(u, lam) -> (R, dR/du)``, ``dlam(u, lam)`` (dR/dlambda, by
central differences), ``monodromy(u, lam)``, ``measures(u, lam)`` and ``solution(u, lam)``.
The parameter is any continuable name of the parameter registry
(:func:`geardyn.model.parameters.continuable_parameters`): "omega", a dimensionless field of
:class:`GearRotorSystem`, a derived name (``k_hat``, ``bb``, ``Fah_ratio``,
``stiffness_amplitude``, ``contact_ratio``, ``stiffness_phase``, ``Fah2``, ``Fah3``) or an SI
input of a system built with from_physical; the same names, applied the same way, as a sweep.
"""

from __future__ import annotations

import math

import numpy as np

from .._enum import Status
from ..hb.aft import HBModel, HBSolution
from ..hb.floquet import hb_monodromy
from ..model.parameters import apply, lookup, value_of
from .branch import with_sweep_names

__all__ = ["HBProblem", "check_parameter", "parameter_value", "system_at"]


def check_parameter(parameter, system) -> str:
    """``parameter`` if a branch of ``system`` can follow it (a continuable name of the
    registry whose precondition the system meets), else a ParameterError."""
    p = lookup(parameter, continuable=True)
    if system is not None:
        p.require(system)
    return p.name


def system_at(system, parameter: str, lam: float):
    """The system with ``parameter`` set to ``lam`` (unchanged for "omega")."""
    if parameter == "omega":
        return system
    return apply(system, None, None, parameter, lam)[0]


def parameter_value(system, parameter: str, omega: float) -> float:
    """The current value of ``parameter`` (``omega`` for "omega")."""
    return value_of(system, parameter, omega)


class _Cached:
    """Memo of the last few (u, lam) evaluations (the engine asks twice for some)."""

    def __init__(self):
        self._memo = {}

    def _key(self, u, lam, tag):
        return (tag, float(lam), np.asarray(u, dtype=float).tobytes())

    def _get(self, key):
        return self._memo.get(key)

    def _put(self, key, value):
        if len(self._memo) > 8:
            self._memo.pop(next(iter(self._memo)))
        self._memo[key] = value
        return value


class HBProblem(_Cached):
    """Harmonic balance of eq. (3a) as a continuation problem in ``parameter``."""

    kind = "hb"

    def __init__(self, start: HBSolution, parameter: str):
        super().__init__()
        self.parameter = check_parameter(parameter, start.system)
        self.base = start.system
        self.omega0 = start.omega
        self.H, self.nu = start.harmonics, start.subharmonic
        self.ratio_T = start.omega_T / start.omega
        self.n_time = start.settings.get("n_time")
        self.aft = start.settings.get("aft", "auto")
        self.period = self.nu
        self._models: dict[float | None, HBModel] = {}
        self.u0 = start.vector.copy()
        self.lam0 = parameter_value(start.system, parameter, start.omega)

    # -- model -----------------------------------------------------------------------------
    def omega(self, lam):
        return float(lam) if self.parameter == "omega" else self.omega0

    def system(self, lam):
        return system_at(self.base, self.parameter, lam)

    def model(self, lam) -> HBModel:
        key = None if self.parameter == "omega" else float(lam)
        m = self._models.get(key)
        if m is None:
            m = HBModel(self.system(lam), self.H, self.nu, self.ratio_T, self.n_time, self.aft)
            if len(self._models) > 6:
                self._models.pop(next(iter(self._models)))
            self._models[key] = m
        return m

    # -- interface -------------------------------------------------------------------------
    def residual(self, u, lam):
        return self.model(lam).residual(u, self.omega(lam))

    def residual_only(self, u, lam):
        return self.model(lam).residual(u, self.omega(lam), jacobian=False)[0]

    def dlam(self, u, lam):
        if self.parameter == "omega":  # exact: the element terms do not depend on omega
            return self.model(lam).domega(u, lam)
        h = 1e-6 * max(1.0, abs(lam))
        return (self.residual_only(u, lam + h) - self.residual_only(u, lam - h)) / (2 * h)

    def monodromy(self, u, lam):
        key = self._key(u, lam, "mono")
        got = self._get(key)
        if got is None:
            got = self._put(key, hb_monodromy(self.model(lam), u, self.omega(lam)))
        return got

    def solution(self, u, lam) -> HBSolution:
        m = self.model(lam)
        w = self.omega(lam)
        sol = HBSolution(
            system=m.system, omega=w, harmonics=self.H, subharmonic=self.nu,
            coefficients=np.asarray(u, dtype=float).reshape(m.n, m.m).copy(),
            residual_norm=float(np.linalg.norm(self.residual_only(u, lam))), iterations=0,
            status=Status.SUCCESS, omega_T=w * self.ratio_T,
            settings={"aft": m.aft, "n_time": m.n_time},
        )  # fmt: skip
        sol.multipliers = np.linalg.eigvals(self.monodromy(u, lam))
        return sol

    def measures(self, u, lam) -> dict:
        m = self.model(lam)
        sol = self.solution(u, lam)
        # the coordinates at 256 points per forcing period (HBSolution.samples' grid; the
        # velocities it also evaluates are not needed here)
        w = self.omega(lam)
        n_t = 256 * self.nu
        t = np.arange(n_t) * ((2.0 * math.pi * self.nu / w) / n_t)
        X = m.basis(w).matrix(t) @ sol.coefficients.T
        out = {}
        for i, name in enumerate(m.system.dofs):
            x = X[:, i]
            Q = sol.coefficients[i]
            lo_, hi_ = sol.extremes(name)
            out[f"{name}_a"] = 0.5 * (hi_ - lo_)
            out[f"{name}_rms"] = float(np.sqrt(np.mean((x - x.mean()) ** 2)))
            out[f"{name}_h1"] = float(np.hypot(Q[2 * self.nu - 1], Q[2 * self.nu]))
            out[f"{name}_m"] = float(Q[0])
        if "p" in m.system.dofs:
            lo_, hi_ = sol.extremes("dte")
            out["dte_a"] = 0.5 * (hi_ - lo_)
        return with_sweep_names(out)
