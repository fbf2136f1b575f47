"""Tests of the compiled DOP853 back end (``method="rk"``) against closed forms and physics."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg as sla
from _flow import fd_flow_jacobian

from geardyn.integrate import Status, simulate
from geardyn.integrate._common import Job
from geardyn.integrate.rk import run
from geardyn.model.core import core_arrays
from geardyn.model.presets import preset
from geardyn.model.system import GearRotorSystem

SDOF = dict(clamp=("y_g1", "y_g2"))


def closed_form(system, omega, omega_T, y0, t):
    """Linear response from expm of the state matrix augmented by the forcing oscillators."""
    c = core_arrays(system)
    n, ns = c.n, 2 * c.n
    A = np.zeros((ns + 5, ns + 5))
    A[:n, n:ns] = np.eye(n)
    A[n:ns, :n] = -c.Ki
    A[n:ns, n:ns] = -c.Ci
    A[n:ns, ns] = c.F0i  # z[ns] = 1
    A[n:ns, ns + 1] = c.Fhi * omega**2  # z[ns+1] = sin(omega t)
    A[n:ns, ns + 3] = c.FTi  # z[ns+3] = sin(omega_T t)
    A[ns + 1, ns + 2], A[ns + 2, ns + 1] = omega, -omega
    A[ns + 3, ns + 4], A[ns + 4, ns + 3] = omega_T, -omega_T
    z0 = np.concatenate([y0, [1.0, 0.0, 1.0, 0.0, 1.0]])
    return np.array([(sla.expm(A * ti) @ z0)[:ns] for ti in np.atleast_1d(t)])


LINEAR = GearRotorSystem(Fm=0.1, Fah=0.05, FaT=0.03)
Y0 = np.array([0.01, -0.02, 0.3, 0.0, 0.05, -0.1])


@pytest.mark.parametrize("rtol", [1e-8, 1e-11])
def test_linear_matches_expm(rtol):
    tr = simulate(LINEAR, 0.8, omega_T=1.3, periods=6, y0=Y0, save=8, method="rk",
                  rtol=rtol, atol=1e-3 * rtol, transient=0)  # fmt: skip
    assert tr.ok and tr.stats["events"] == 0
    ref = closed_form(LINEAR, 0.8, 1.3, Y0, tr.t)
    scale = np.abs(ref).max()
    assert np.abs(tr.dense - ref).max() <= 5 * rtol * scale
    # Poincare samples are the dense samples j = 0, at exactly t = k T
    assert np.array_equal(tr.poincare, tr.dense[::8])
    end = closed_form(LINEAR, 0.8, 1.3, Y0, 6 * tr.T)[0]
    assert np.abs(tr.final_state - end).max() <= 5 * rtol * scale


def test_error_proportional_to_tolerance_and_order_8():
    errs, steps = [], []
    tols = [1e-6, 1e-8, 1e-10, 1e-12]
    for rtol in tols:
        tr = simulate(LINEAR, 0.8, omega_T=1.3, periods=4, y0=Y0, method="rk", rtol=rtol,
                      atol=1e-3 * rtol, transient=0)  # fmt: skip
        end = closed_form(LINEAR, 0.8, 1.3, Y0, 4 * tr.T)[0]
        errs.append(np.abs(tr.final_state - end).max())
        steps.append(tr.stats["steps"])
    ratio = np.array(errs) / np.array(tols)
    # tolerance proportionality: the global error per unit tolerance stays within a band
    assert ratio.max() / ratio.min() < 20 and ratio.max() < 5
    # order: error ~ steps^-8 (tolerance-driven steps), fitted slope over 6 decades
    slope = np.polyfit(np.log(steps), np.log(errs), 1)[0]
    assert -9.5 < slope < -6.5


def test_period_boundaries_keep_phase_over_long_runs():
    """The phase is 2 pi k + Omega tau: a linear run of many periods reaches the periodic
    linear response (the closed-form particular solution) to round-off of the tolerance."""
    s = GearRotorSystem(Fm=0.1, Fah=0.05)
    tr = simulate(s, 0.8, periods=2, transient=400, method="rk", rtol=1e-11, atol=1e-14)
    c = core_arrays(s)
    n = c.n
    # periodic solution at t = 0 mod T: solve (expm(A T) - I) z = -particular over one period
    A = np.zeros((2 * n + 3, 2 * n + 3))
    A[:n, n : 2 * n] = np.eye(n)
    A[n : 2 * n, :n], A[n : 2 * n, n : 2 * n] = -c.Ki, -c.Ci
    A[n : 2 * n, 2 * n], A[n : 2 * n, 2 * n + 1] = c.F0i, c.Fhi * 0.8**2
    A[2 * n + 1, 2 * n + 2], A[2 * n + 2, 2 * n + 1] = 0.8, -0.8
    E = sla.expm(A * tr.T)
    Phi, g = E[: 2 * n, : 2 * n], E[: 2 * n, 2 * n :] @ np.array([1.0, 0.0, 1.0])
    x_per = np.linalg.solve(np.eye(2 * n) - Phi, g)
    assert np.abs(tr.poincare - x_per).max() < 1e-9


def test_backlash_free_flight_switch_times():
    """SDOF, undamped, unforced: free flight across 2b at speed v, then a half-period pi of
    unit-frequency contact, and so on; switch times are 2b/v, 2b/v + pi, 4b/v + pi, ..."""
    b, v = 1.0, 0.3
    s = GearRotorSystem(zeta33=0.0, bh=b, **SDOF)
    tr = simulate(s, 0.5, periods=3, y0=[b, -v], method="rk", rtol=1e-12, atol=1e-15, transient=0)
    tf = 2 * b / v
    ref = [tf, tf + math.pi, 2 * tf + math.pi, 2 * tf + 2 * math.pi, 3 * tf + 2 * math.pi]
    ev = tr.events
    assert len(ev) >= 5
    assert abs(ev["t"][0] - tf) < 1e-12  # free flight: polynomial, located to round-off
    assert np.abs(ev["t"][:5] - ref).max() < 1e-10
    assert list(ev["from_zone"][:4]) == [0, -1, 0, 1]
    assert list(ev["to_zone"][:4]) == [-1, 0, 1, 0]
    # elastic, undamped: every flight has the same speed
    assert np.allclose(np.abs(tr.poincare[:, 1][np.abs(tr.poincare[:, 0]) < b]), v, atol=1e-10)


@pytest.mark.parametrize("depth, rtol, t_tol", [(1e-6, 1e-9, 1e-7), (1e-7, 1e-12, 1e-9)])
def test_crossing_and_return_inside_one_step_is_found(depth, rtol, t_tol):
    """Contact zone +1 with preload: p = b + Fm + A cos t dips below b by ``depth`` for a
    time far shorter than one step (and than its sampling sub-intervals) and returns; both
    switches of each dip must be found (by the interior-minimum check of the interpolant)."""
    b, Fm = 1.0, 0.5
    A = Fm + depth
    s = GearRotorSystem(zeta33=0.0, bh=b, Fm=Fm, **SDOF)
    # state-only step control (tangent=False): the tangent part would choose other steps
    tr = simulate(s, 0.5, periods=1, y0=[b + Fm + A, 0.0], method="rk", rtol=rtol,
                  atol=1e-3 * rtol, tangent=False, transient=0)  # fmt: skip
    t1 = math.acos(-Fm / A)
    t2 = t1 + 2 * A * math.sin(t1) / Fm  # constant acceleration Fm in the free zone
    ev = tr.events
    assert len(ev) == 4  # two dips in one forcing period (T = 4 pi, unit frequency)
    assert list(ev["from_zone"]) == [1, 0, 1, 0] and list(ev["to_zone"]) == [0, 1, 0, 1]
    # the exit speed is only sqrt(2 Fm depth): the times are conditioned by 1 / v
    assert abs(ev["t"][0] - t1) < t_tol and abs(ev["t"][1] - t2) < t_tol
    assert abs(ev["t"][2] - (2 * math.pi + t1)) < 20 * t_tol  # after a further contact arc
    mean_step = tr.T / tr.stats["steps"]
    assert t2 - t1 < 0.1 * mean_step


def test_exact_roller_bearing_runs_and_logs_events():
    s = GearRotorSystem(bearing="roller", bb2=1.0, clamp=("y_g1",), Fm=1.0, Fah=0.5,
                        kappa22=0.25, kappa23=0.25)  # fmt: skip
    tr = simulate(s, 0.6, periods=3, save=64, method="rk", transient=0)
    assert tr.ok and tr.method == "rk"
    ev = tr.events
    assert len(ev) >= 1 and tr.stats["events_kept"] == len(ev)
    assert set(ev["element"]) <= {0, 1}
    # zones chain consistently per element
    for el in np.unique(ev["element"]):
        e = ev[ev["element"] == el]
        assert np.all(e["to_zone"][:-1] == e["from_zone"][1:])
    # the y_g2 element starts in the free zone (zero initial state)
    first = ev[ev["element"] == 0][0]
    assert first["from_zone"] == 0 and first["to_zone"] in (-1, 1)
    # self-convergence: tighter tolerance changes the result by about the tolerance
    tr2 = simulate(s, 0.6, periods=3, save=64, method="rk", rtol=1e-12, atol=1e-15, transient=0)
    assert np.abs(tr.dense - tr2.dense).max() < 1e-6
    assert np.abs(ev["t"] - tr2.events["t"]).max() < 1e-6


def test_tangent_matches_finite_differences():
    s = preset("fig17")
    w = 1.44
    x0 = simulate(s, w, periods=1, transient=30, method="rk").poincare[0]
    kw = dict(method="rk", rtol=1e-13, atol=1e-15)  # FD noise ~ rtol / eps
    tr = simulate(s, w, periods=2, y0=x0, tangent=True, **kw, transient=0)
    assert tr.stats["events_kept"] > 0  # the Jacobian crosses contact switches
    assert tr.jacobians.shape == (2, 6, 6)
    Jfd = fd_flow_jacobian(s, w, x0, 2, 1e-6, **kw)
    assert np.abs(tr.monodromy - Jfd).max() < 5e-8 * np.abs(Jfd).max()
    # the per-period Jacobians compose: second period maps the first period's end
    tr1 = simulate(s, w, periods=1, y0=tr.poincare[1], tangent=True, **kw, transient=0)
    assert np.abs(tr1.jacobians[0] - tr.jacobians[1]).max() < 1e-9


def test_tangent_of_linear_system_is_expm():
    s = GearRotorSystem(Fm=0.1, Fah=0.05)
    tr = simulate(s, 0.8, periods=2, transient=1, tangent=True, method="rk", rtol=1e-11,
                  atol=1e-14)  # fmt: skip
    c = core_arrays(s)
    n = c.n
    Asys = np.block([[np.zeros((n, n)), np.eye(n)], [-c.Ki, -c.Ci]])
    Phi = sla.expm(Asys * tr.T)
    for J in tr.jacobians:
        assert np.abs(J - Phi).max() < 1e-9


def test_max_events_stops_with_partial_trajectory():
    s = preset("fig17")
    tr = simulate(s, 1.5, periods=20, max_events=5, method="rk", save=4, throw=False, transient=0)
    assert tr.status == Status.MAX_EVENTS and not tr.ok
    assert tr.stats["events"] == 5  # the run stops at the switch that uses up the budget
    # ... at the same point as the exact solver: the 5th switch, p on the boundary
    ex = simulate(s, 1.5, periods=20, max_events=5, method="exact", throw=False, transient=0)
    assert ex.status == Status.MAX_EVENTS and ex.n_periods == tr.n_periods
    assert np.abs(tr.final_state - ex.final_state).max() < 1e-7
    assert abs(abs(tr.final_state[2]) - s.bh) < 1e-12
    assert tr.n_periods < 20 and tr.dense.shape == (4 * tr.n_periods, 6)
    assert np.all(np.isfinite(tr.final_state))


def test_chatter_status_and_throw():
    from geardyn.integrate import SimulationError

    s = preset("fig17")
    tr = simulate(s, 1.5, periods=10, transient=5, chatter=1, method="rk", throw=False)
    assert tr.status == Status.CHATTER
    with pytest.raises(SimulationError, match="chatter"):
        simulate(s, 1.5, periods=10, transient=5, chatter=1, method="rk")


def test_max_steps_status_via_job():
    s = preset("fig17")
    core = core_arrays(s)
    T = 2 * math.pi / 1.5
    job = Job(omega_h=1.5, omega_T=1.5, T=T, x0=np.zeros(6), n_transient=0, n_periods=5,
              n_dense=0, max_events=100, max_log=10, chatter=100, tangent=False, rtol=1e-9,
              atol=1e-12, h0=1e-3, max_steps=20)  # fmt: skip
    out = run(core, job)
    assert out.status == Status.MAX_STEPS
    assert out.counters[0] + out.counters[1] == 20
    assert out.periods_done < 5


# -- cross-checks against the exact event-driven solver (independent method) ---------------
_FIG17 = preset("fig17")
_FIG4 = preset("fig4")  # 2-DOF, bearing clearance bb2 = 1 only (approximation A)
_BOTH = _FIG17.replace(bb1=1.0, bb2=0.7, Fm=1.0, Fah=0.5)  # backlash and both bearings
CROSS = {
    "backlash-internal": (_FIG17, 1.5, {}),
    "backlash-external": (_FIG17.replace(Fah=0.0, FaT=0.05), 1.5, {}),
    "backlash-combined": (_FIG17.replace(FaT=0.05), 1.5, dict(omega_T=0.75)),
    "bearing-internal": (_FIG4, 0.6, {}),
    "bearing-external": (_FIG4.replace(Fah=0.0, FaT=0.5), 0.6, {}),
    "bearing-combined": (_FIG4.replace(FaT=0.5), 0.6, {}),
    "both-internal": (_BOTH, 1.3, {}),
    "both-external": (_BOTH.replace(Fah=0.0, FaT=0.5), 1.5, {}),
    "both-combined": (_BOTH.replace(FaT=0.3), 1.35, dict(omega_T=2.7)),
}


@pytest.mark.parametrize("case", list(CROSS))
def test_rk_agrees_with_exact_solver(case):
    system, omega, kw = CROSS[case]
    ex = simulate(system, omega, periods=200, save=8, method="exact", **kw, transient=0)
    rk = simulate(system, omega, periods=200, save=8, method="rk", rtol=1e-11, atol=1e-14,
                  **kw, transient=0)  # fmt: skip
    assert ex.ok and rk.ok
    # every clearance element switches in the kept window, so switching is what is tested
    switching = [i for i, e in enumerate(system.elements) if e.switches]
    assert set(np.unique(rk.events["element"])) == set(switching)
    assert len(rk.events) == len(ex.events)
    assert np.array_equal(rk.events["element"], ex.events["element"])
    assert np.array_equal(rk.events["to_zone"], ex.events["to_zone"])
    assert np.abs(rk.events["t"] - ex.events["t"]).max() < 1e-8
    assert np.abs(rk.dense - ex.dense).max() <= 1e-8
    assert np.abs(rk.final_state - ex.final_state).max() <= 1e-8


def test_bearing_clearance_case_is_periodic_in_both_solvers():
    """Fig. 4/5 system at Omega = 0.6: after the impacting start-up (13 switches of the
    bearing element) the response settles to period one in permanent bearing contact."""
    kw = dict(periods=50, transient=450, save=32)
    ex = simulate(_FIG4, 0.6, method="exact", **kw)
    rk = simulate(_FIG4, 0.6, method="rk", rtol=1e-11, atol=1e-14, **kw)
    for tr in (ex, rk):
        assert tr.stats["events"] > 0 and tr.stats["events_kept"] == 0
        assert np.abs(tr.poincare - tr.poincare[-1]).max() < 1e-10
        assert tr.y_g2.min() > _FIG4.bb2  # in contact throughout the kept window
    assert np.abs(ex.poincare[-1] - rk.poincare[-1]).max() < 1e-9


@pytest.mark.parametrize("method", ["rk", "exact"])
def test_symmetric_bearings_keep_y_g1_equal_minus_y_g2(method):
    """Identical bearings, no preload: y_g2 = -y_g1 is an invariant subspace of eq. (3a)
    (the element laws are odd), so both bearing elements switch at the same instants."""
    s = _FIG17.replace(bb1=1.0, bb2=1.0, Fm=1.0, Fah=0.5)
    tr = simulate(s, 0.8, periods=10, method=method, rtol=1e-11, atol=1e-14, transient=0)
    assert tr.stats["events"] > 10
    x = tr.poincare
    assert np.abs(x[:, 0] + x[:, 1]).max() < 1e-8 and np.abs(x[:, 3] + x[:, 4]).max() < 1e-8


def test_tangent_with_exact_roller_law_matches_finite_differences():
    """The tangent uses element_stiffness of the Hertz law (6) (several rolling elements
    loaded, none at its contact onset in this window)."""
    s = GearRotorSystem(bearing="roller", bb2=1.0, clamp=("y_g1",), Fm=1.0, Fah=0.5,
                        kappa22=0.25, kappa23=0.25)  # fmt: skip
    x0 = simulate(s, 0.6, periods=1, transient=50, method="rk").poincare[0]
    kw = dict(method="rk", rtol=1e-13, atol=1e-15)
    J = simulate(s, 0.6, periods=1, y0=x0, tangent=True, **kw, transient=0).monodromy
    Jfd = fd_flow_jacobian(s, 0.6, x0, 1, 1e-5, **kw)
    assert np.abs(J - Jfd).max() < 1e-8 * np.abs(Jfd).max()
