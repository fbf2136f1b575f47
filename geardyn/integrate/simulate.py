"""The one verb of the simulation layer: :func:`simulate`."""

from __future__ import annotations

import math
import time

import numpy as np

from .._validate import ParameterError, check_choice, check_int, check_positive
from ..model.core import core_arrays
from ..model.system import GearRotorSystem
from ._common import Job
from .result import SaveAt, SimulationError, Status, Trajectory

__all__ = ["simulate", "forcing_period"]

METHODS = ("auto", "exact", "rk")
_EVENT_DTYPE = np.dtype([("t", "f8"), ("element", "i8"), ("from_zone", "i8"), ("to_zone", "i8")])


def forcing_period(system: GearRotorSystem, omega: float, omega_T: float) -> float:
    """Sampling period: 2 pi / omega, or 2 pi / omega_T with torque excitation only."""
    if system.has_external and not system.has_internal:
        return 2.0 * math.pi / omega_T
    return 2.0 * math.pi / omega


def simulate(
    system: GearRotorSystem,
    omega: float,
    *,
    periods: int,
    transient: int = 0,
    y0=None,
    omega_T: float | None = None,
    method: str = "auto",
    save: SaveAt | int | None = None,
    tangent: bool = False,
    max_events: int = 10_000_000,
    chatter: int = 10_000,
    rtol: float = 1e-9,
    atol: float = 1e-12,
    throw: bool = True,
) -> Trajectory:
    """Integrate eq. (3a) from ``y0`` and keep ``periods`` forcing periods after ``transient``.

    Parameters
    ----------
    system : GearRotorSystem
    omega : float
        Internal excitation frequency Omega_h (> 0).
    periods : int
        Forcing periods kept (>= 1).
    transient : int
        Forcing periods integrated and discarded first (>= 0).
    y0 : array_like, shape (n_state,), optional
        Initial state (displacements then velocities, ``system.state_names``); zeros, as
        in the paper, by default.
    omega_T : float, optional
        External (torque) excitation frequency Omega_T; equals ``omega`` when not given.
    method : {"auto", "exact", "rk"}
        ``"exact"``: event-driven closed-form solver, piecewise-linear laws only (no
        truncation error). ``"rk"``: adaptive Dormand-Prince 8(5,3) with event location, any
        law (the exact rolling-element law, a :class:`~geardyn.CompiledLaw`). ``"auto"``:
        exact where it applies, else rk.
    save : SaveAt or int, optional
        Dense output; an int n means ``SaveAt(per_period=n)``.
    tangent : bool
        Integrate the variational equations and return per-period map Jacobians and the
        monodromy matrix of the kept window.
    max_events : int
        Budget of contact switches over the whole run.
    chatter : int
        Switches allowed within one forcing period before the run stops with CHATTER.
    rtol, atol : float
        Tolerances of the RK solver (ignored by the exact solver).
    throw : bool
        Raise :class:`SimulationError` on failure (default); ``False`` returns the partial
        trajectory with its status (what batch callers want).

    Returns
    -------
    Trajectory
    """
    job, method, save = _validate(
        system, omega, periods, transient, y0, omega_T, method, save, tangent, max_events,
        chatter, rtol, atol,
    )  # fmt: skip
    core = core_arrays(system)
    t_start = time.perf_counter()
    if method in ("auto", "exact"):
        from . import exact

        tables = exact.prepare(core, job.omega_h, job.omega_T)
        problem = tables[1]
        if problem and method == "exact":
            raise ParameterError(f"the exact solver does not apply: {problem}; use method='rk'.")
        method = "rk" if problem else "exact"
    if method == "exact":
        out = exact.run(core, job, tables)
    else:
        from . import rk

        out = rk.run(core, job)
    run_s = time.perf_counter() - t_start
    traj = _assemble(system, job, method, save, out, run_s, rtol, atol)
    if throw and not traj.ok:
        raise SimulationError(traj)
    return traj


def _validate(system, omega, periods, transient, y0, omega_T, method, save, tangent,
              max_events, chatter, rtol, atol):  # fmt: skip
    if not isinstance(system, GearRotorSystem):
        raise ParameterError(f"`system` must be a GearRotorSystem (got {type(system).__name__}).")
    omega = check_positive("omega", omega)
    omega_T = omega if omega_T is None else check_positive("omega_T", omega_T)
    periods = check_int("periods", periods, minimum=1)
    transient = check_int("transient", transient, minimum=0)
    check_choice("method", method, METHODS)
    if method == "exact" and not system.is_piecewise_linear:
        raise ParameterError(
            f"`method`='exact' needs piecewise-linear elements, but {system.law_description()}; "
            "use method='rk'."
        )
    if save is None:
        save = SaveAt()
    elif isinstance(save, int) and not isinstance(save, bool):
        save = SaveAt(per_period=save)
    elif not isinstance(save, SaveAt):
        raise ParameterError(f"`save` must be a SaveAt or an int (got {save!r}).")
    ns = 2 * system.n_dof
    if y0 is None:
        x0 = np.zeros(ns)
    else:
        x0 = np.asarray(y0, dtype=float).reshape(-1)
        if x0.shape != (ns,):
            raise ParameterError(
                f"`y0` must have {ns} entries ({', '.join(system.state_names)}) "
                f"(got shape {np.shape(y0)})."
            )
        if not np.all(np.isfinite(x0)):
            raise ParameterError(f"`y0` must be finite (got {x0}).")
    max_events = check_int("max_events", max_events, minimum=1)
    chatter = check_int("chatter", chatter, minimum=1)
    rtol = check_positive("rtol", rtol)
    atol = check_positive("atol", atol)
    if rtol < 1e-15:
        raise ParameterError(f"`rtol` must be >= 1e-15 (got {rtol}).")
    if not isinstance(tangent, bool):
        raise ParameterError(f"`tangent` must be True or False (got {tangent!r}).")
    if tangent:
        for el in system.elements:
            if el.law is not None and el.law.stiffness is None:
                raise ParameterError(
                    f"`tangent`=True needs the slope df/du of every element, but the custom law "
                    f"{el.law.describe()} has no `stiffness`; pass it as "
                    "CompiledLaw(..., stiffness=...)."
                )
    T = forcing_period(system, omega, omega_T)
    # no run can log more than this: at most chatter + n_dof switches per kept period
    max_log = min(save.max_log, max_events, periods * (chatter + system.n_dof))
    max_log = max_log if save.events else 0
    job = Job(
        omega_h=omega, omega_T=omega_T, T=T, x0=np.ascontiguousarray(x0),
        n_transient=transient, n_periods=periods, n_dense=save.per_period,
        max_events=max_events, max_log=max_log, chatter=chatter,
        tangent=tangent, rtol=rtol, atol=atol, h0=0.0, max_steps=2**62,
    )  # fmt: skip
    return job, method, save


def _assemble(system, job, method, save, out, run_s, rtol, atol) -> Trajectory:
    k = out.periods_done
    n_log = len(out.ev_t)
    events = np.empty(n_log, dtype=_EVENT_DTYPE)
    events["t"], events["element"] = out.ev_t, out.ev_el
    events["from_zone"], events["to_zone"] = out.ev_from, out.ev_to
    n = job.n_dense
    t0 = job.n_transient * job.T
    if n:
        tk = t0 + job.T * (np.arange(k)[:, None] + np.arange(n)[None, :] / n)
        t = tk.reshape(-1)
    else:
        t = np.empty(0)
    c = out.counters
    stats = {
        "steps": int(c[0]), "rejected": int(c[1]), "events": int(c[2]),
        "grazings": int(c[3]), "events_kept": int(c[4]), "run_s": run_s,
    }  # fmt: skip
    jac = out.jac[:k] if job.tangent else None
    mono = None
    if job.tangent:
        mono = np.eye(2 * system.n_dof)
        for J in jac:
            mono = J @ mono
    return Trajectory(
        system=system, omega=job.omega_h, omega_T=job.omega_T, period=job.T, t0=t0,
        poincare=out.poincare[:k], t=t, dense=out.dense[: k * n], final_state=out.final,
        events=events, stats=stats, status=Status(out.status), method=method,
        jacobians=jac, monodromy=mono,
        settings={"rtol": rtol, "atol": atol, "transient": job.n_transient,
                  "periods": job.n_periods, "max_events": job.max_events},
    )  # fmt: skip
