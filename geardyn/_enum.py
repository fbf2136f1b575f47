"""The one status family of geardyn results (issue 23).

Every result object has ``status``: a member of :class:`Status` for a single computation
(:class:`~geardyn.Trajectory`, :class:`~geardyn.HBSolution`, :class:`~geardyn.PeriodicOrbit`,
:class:`~geardyn.Branch`, ...), or an integer array of its codes for a result of many points
(a sweep, a regime map, basins), stored in a dataset as a CF flag variable
(:func:`status_flags`: ``flag_values`` and ``flag_meanings``). ``ok`` is ``status is
Status.SUCCESS`` (an array of bools for many points). The codes 0 to 6 are the compiled
kernels' own integer statuses, so a kernel's code is a :class:`Status` without translation;
the others are set in Python by the solver that ends with them.

A status prints as its name (``print(tr.status)`` shows ``SUCCESS``, ``f"{s:d}"`` the code)
and reads as a message (``status.message``).
"""

from __future__ import annotations

import enum

import numpy as np

__all__ = ["StatusCode", "Status", "status_flags"]

_NUMERIC = set("bcdoxXneEfFgG%")


class StatusCode(enum.IntEnum):
    """An ``IntEnum`` (compares and stores as its integer) whose text is its name."""

    def __str__(self) -> str:
        return self.name

    def __format__(self, spec: str) -> str:
        if spec and spec[-1] in _NUMERIC:  # f"{status:d}": the integer code
            return format(int(self), spec)
        return format(self.name, spec)


class Status(StatusCode):
    """Outcome of a geardyn computation: the one status family of every result.

    ======================  ====  ==========================================================
    member                  code  set by
    ======================  ====  ==========================================================
    ``ERROR``                 -1  a batch point whose computation raised (``throw=False``)
    ``SUCCESS``                0  every solver: finished, converged, reached the stop value
    ``MAX_EVENTS``             1  simulation: ``max_events`` contact switches
    ``CHATTER``                2  simulation: switches accumulate within one period
    ``RUNAWAY``                3  simulation: the state diverged
    ``STEP_TOO_SMALL``         4  RK step underflow; continuation below ``min_step``
    ``MAX_STEPS``              5  RK: step budget exhausted
    ``NUMERICAL_ERROR``        6  a floating-point exception in a solver
    ``MAX_ITER``               7  Newton (harmonic balance, shooting): ``max_iter`` reached
    ``SINGULAR``               8  Newton: singular Jacobian
    ``DIVERGED``               9  Newton: non-finite residual, or no convergence
    ``MAX_POINTS``            10  continuation: ``max_points`` before the stop value
    ``START_FAILED``          11  continuation: the start point did not converge
    ``NO_ATTRACTOR``          12  basins / attractor scan: the start reached no attractor
    ======================  ====  ==========================================================

    See Also
    --------
    status_flags : the CF flag attributes of a status array.
    geardyn.Trajectory : carries one as ``status``.

    Examples
    --------
    >>> import geardyn as gd
    >>> gd.Status.SUCCESS.value, gd.Status(1).name, f"{gd.Status.CHATTER:d}"
    (0, 'MAX_EVENTS', '2')
    >>> print(gd.Status.MAX_ITER)
    MAX_ITER
    >>> gd.Status.DIVERGED.message
    'Newton diverged (non-finite residual) or did not converge.'
    >>> tr = gd.simulate(gd.preset("fig17"), 1.58, periods=8, transient=50)
    >>> tr.status is gd.Status.SUCCESS
    True
    """

    ERROR = -1
    SUCCESS = 0
    MAX_EVENTS = 1  # more contact switches than `max_events`
    CHATTER = 2  # switches accumulate (Zeno): too many events in one forcing period
    RUNAWAY = 3  # the state left any physical range (|x| > 1e12 or NaN)
    STEP_TOO_SMALL = 4  # adaptive step size underflow (RK); continuation step < min_step
    MAX_STEPS = 5  # step budget exhausted (RK)
    NUMERICAL_ERROR = 6  # a floating-point exception in a solver (set by simulate, not a kernel)
    MAX_ITER = 7
    SINGULAR = 8
    DIVERGED = 9
    MAX_POINTS = 10
    START_FAILED = 11
    NO_ATTRACTOR = 12

    @property
    def message(self) -> str:
        """The status in words."""
        return _MESSAGES[self]


_MESSAGES = {
    Status.ERROR: "The computation of this point raised an error (see its `reason`).",
    Status.SUCCESS: "Finished successfully.",
    Status.MAX_EVENTS: "Stopped: the number of contact switches reached `max_events`.",
    Status.CHATTER: "Stopped: contact switches accumulate (chatter) within one forcing period.",
    Status.RUNAWAY: "Stopped: the state diverged (non-finite or larger than 1e12).",
    Status.STEP_TOO_SMALL: (
        "Stopped: the step size fell below its floor (RK: round-off; continuation: "
        "`min_step`, the corrector failed repeatedly)."
    ),
    Status.MAX_STEPS: "Stopped: the step budget `max_steps` was exhausted (RK).",
    Status.NUMERICAL_ERROR: (
        "Stopped: a floating-point exception (division by zero or overflow) in the solver; "
        "the parameters or the initial state are outside the range the solver handles."
    ),
    Status.MAX_ITER: "Newton did not converge within `max_iter` iterations.",
    Status.SINGULAR: "Newton stopped: singular Jacobian.",
    Status.DIVERGED: "Newton diverged (non-finite residual) or did not converge.",
    Status.MAX_POINTS: "Stopped: `max_points` points computed before the stop value.",
    Status.START_FAILED: "The start point did not converge.",
    Status.NO_ATTRACTOR: (
        "The start reached no attractor (it ran away, chattered, exhausted its event "
        "budget, or did not settle within `max_periods`)."
    ),
}


def status_flags(long_name: str = "status") -> dict:
    """CF flag attributes of an integer status array: ``flag_values`` (every
    :class:`Status` code), ``flag_meanings`` (their names, space-separated) and
    ``long_name``.

    See Also
    --------
    Status : the codes.

    Examples
    --------
    >>> from geardyn._enum import status_flags
    >>> a = status_flags()
    >>> a["flag_values"][:3].tolist(), a["flag_meanings"].split()[:3]
    ([-1, 0, 1], ['ERROR', 'SUCCESS', 'MAX_EVENTS'])
    """
    return {"flag_values": np.array([int(s) for s in Status], dtype=np.int64),
            "flag_meanings": " ".join(s.name for s in Status), "long_name": long_name}  # fmt: skip
