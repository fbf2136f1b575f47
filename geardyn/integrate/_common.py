"""Contract between :func:`geardyn.simulate` and the solver back ends.

The back ends (``exact``, ``rk``) are driven by one caller only, the stroboscopic map
(:class:`geardyn.integrate.map.StroboscopicMap`), which builds a :class:`Job` per chunk of
forcing periods and gets a :class:`KernelOutput` back; they never validate (the map and
:func:`geardyn.simulate` have done that).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..model.core import CoreArrays  # noqa: F401  (re-exported for back ends)

# integer status codes, mirrored by result.Status
SUCCESS, MAX_EVENTS, CHATTER, RUNAWAY, STEP_TOO_SMALL, MAX_STEPS = range(6)
#: a floating-point exception in a back end (set by the map's guard, never by a kernel)
NUMERICAL_ERROR = 6
#: state magnitude treated as divergence
RUNAWAY_LIMIT = 1e12


class Job(NamedTuple):
    omega_h: float  # internal excitation frequency
    omega_T: float  # external excitation frequency
    T: float  # sampling (forcing) period
    x0: np.ndarray  # (2n,) initial state at t = 0
    n_transient: int  # periods integrated and discarded
    n_periods: int  # periods kept
    n_dense: int  # dense samples per kept period
    max_events: int  # total switch budget
    max_log: int  # logged switches cap (kept window)
    chatter: int  # max switches within one forcing period before CHATTER
    tangent: bool  # integrate the variational equations
    rtol: float  # RK only
    atol: float  # RK only
    h0: float  # RK only: initial step (0 = automatic)
    max_steps: int  # RK only


class KernelOutput(NamedTuple):
    status: int
    poincare: np.ndarray  # (n_periods, 2n) states at t = (n_transient + k) T
    dense: np.ndarray  # (n_periods * n_dense, 2n)
    final: np.ndarray  # (2n,) state at t = (n_transient + n_periods) T
    ev_t: np.ndarray  # (n_log,) switch times (kept window only)
    ev_el: np.ndarray  # (n_log,) int element index
    ev_from: np.ndarray  # (n_log,) int zone before (-1, 0, 1)
    ev_to: np.ndarray  # (n_log,) int zone after
    counters: np.ndarray  # int64 [steps, rejected, events, grazings, events_kept]
    jac: np.ndarray  # (n_periods, 2n, 2n) per-period map Jacobians (or (0, 2n, 2n))
    periods_done: int  # kept periods completed (< n_periods when stopped early)
