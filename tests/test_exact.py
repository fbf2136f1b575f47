"""The exact event-driven solver against closed forms (issue: Simulation core)."""

import math

import numpy as np
import pytest
import scipy.linalg as sla
from _flow import fd_flow_jacobian
from scipy.optimize import brentq

import geardyn as g
from geardyn.integrate import SimulationError, Status
from geardyn.linear import state_matrix


def _augmented_flow(system, omega_h, omega_T, x0, t):
    """x(t) of the linear model by expm of the generator augmented with the forcing."""
    n = system.n_dof
    ns = 2 * n
    M, C, K = system.matrices()
    F0, Fh, FT = system.forcing()
    Mi = np.linalg.inv(M)
    A = np.zeros((ns + 5, ns + 5))
    A[:ns, :ns] = state_matrix(system)
    A[n:ns, ns] = Mi @ F0
    A[n:ns, ns + 1] = Mi @ Fh * omega_h**2  # sin(Om_h t + phi_h)
    A[n:ns, ns + 3] = Mi @ FT  # sin(Om_T t + phi_T)
    A[ns + 1, ns + 2], A[ns + 2, ns + 1] = omega_h, -omega_h
    A[ns + 3, ns + 4], A[ns + 4, ns + 3] = omega_T, -omega_T
    X0 = np.concatenate(
        [x0, [1.0, math.sin(system.phi_h), math.cos(system.phi_h)],
         [math.sin(system.phi_T), math.cos(system.phi_T)]]
    )  # fmt: skip
    return (sla.expm(A * t) @ X0)[:ns]


@pytest.mark.parametrize("clamp", [(), ("y_g1",), ("y_g1", "y_g2")])
def test_linear_case_matches_matrix_exponential(clamp):
    s = g.GearRotorSystem(
        Fm=0.1, Fah=0.05, FaT=0.03, Fb2=0.02 if "y_g2" not in clamp else 0.0,
        phi_h=0.3, phi_T=-0.7, clamp=clamp,
    )  # fmt: skip
    omega, omega_T = 1.3, 0.77  # independent frequencies
    x0 = np.linspace(0.1, -0.2, 2 * s.n_dof)
    tr = g.simulate(s, omega, omega_T=omega_T, periods=40, y0=x0, method="exact", transient=0)
    T = 2 * math.pi / omega
    for k in (1, 7, 39):
        ref = _augmented_flow(s, omega, omega_T, x0, k * T)
        assert np.max(np.abs(tr.poincare[k] - ref)) < 1e-12 * max(1.0, np.max(np.abs(ref)))
    ref = _augmented_flow(s, omega, omega_T, x0, 40 * T)
    assert np.max(np.abs(tr.final_state - ref)) < 1e-12
    assert tr.stats["events"] == 0


def test_free_flight_contact_time_closed_form():
    """Damped free flight across the backlash: p(t) = b - v (1 - exp(-2 z t)) / (2 z)."""
    z, v, b = 0.05, 1.0, 1.0
    s = g.GearRotorSystem(bh=b, zeta33=z, clamp=("y_g1", "y_g2"))
    tr = g.simulate(s, 1.0, periods=1, y0=[b, -v], method="exact", transient=0)
    t_star = -math.log(1.0 - 4.0 * z / v) / (2.0 * z)
    ev = tr.events
    assert ev[0]["from_zone"] == 0 and ev[0]["to_zone"] == -1
    assert abs(ev[0]["t"] - t_star) < 1e-12


def test_contact_time_under_mean_load_against_brentq():
    """Free flight with a mean load: root of the closed form found by an independent solver."""
    z, v0, b, F = 0.02, 0.3, 1.0, 0.1
    s = g.GearRotorSystem(bh=b, zeta33=z, Fm=F, clamp=("y_g1", "y_g2"))
    a = 2 * z

    def p(t):
        return b + F / a * t + (-v0 - F / a) * (1 - math.exp(-a * t)) / a

    t_turn = brentq(lambda t: -v0 * math.exp(-a * t) + F / a * (1 - math.exp(-a * t)), 0, 50)
    assert p(t_turn) > -b  # turns back before the far flank: re-contact at +b
    t_hit = brentq(lambda t: p(t) - b, t_turn, 100, xtol=1e-15, rtol=1e-15)
    tr = g.simulate(s, 0.2, periods=2, y0=[b, -v0], method="exact", transient=0)
    first = tr.events[0]
    assert (first["from_zone"], first["to_zone"]) == (0, 1)
    assert abs(first["t"] - t_hit) < 1e-12 * t_hit


B, F_PUSH, Z_FLY, EPS = 1.0, -0.5, 0.01, 1e-3


def _free_flight(t, p0, v0):
    """Closed form inside the gap: p'' + 2 z p' = F."""
    a = 2 * Z_FLY
    return p0 + F_PUSH / a * t + (v0 - F_PUSH / a) * (1 - math.exp(-a * t)) / a


def _peak(v0):
    a = 2 * Z_FLY
    t_peak = math.log((v0 - F_PUSH / a) / (-F_PUSH / a)) / a
    return t_peak, _free_flight(t_peak, B - EPS, v0)


def _overshoot_case(eta):
    """Start inside the gap, EPS below +b, with the speed whose free flight peaks at b + eta."""
    v0 = brentq(lambda v: _peak(v)[1] - (B + eta), 1e-6, 1.0, xtol=1e-16, rtol=1e-15)
    s = g.GearRotorSystem(bh=B, zeta33=Z_FLY, Fm=F_PUSH, clamp=("y_g1", "y_g2"))
    return s, [B - EPS, v0]


def test_double_crossing_inside_one_bracket_is_found():
    # overshoot 1e-6: out and back within ~6e-3 time units, far below the bracket step
    s, y0 = _overshoot_case(1e-6)
    tr = g.simulate(s, 1.0, periods=1, y0=y0, method="exact", transient=0)
    ev = tr.events
    assert len(ev) >= 2
    assert (ev[0]["from_zone"], ev[0]["to_zone"]) == (0, 1)
    assert (ev[1]["from_zone"], ev[1]["to_zone"]) == (1, 0)
    assert 0 < ev[1]["t"] - ev[0]["t"] < 1e-2
    t_peak, _ = _peak(y0[1])
    t1 = brentq(lambda t: _free_flight(t, *y0) - B, 0, t_peak, xtol=1e-15, rtol=1e-15)
    assert abs(ev[0]["t"] - t1) < 1e-9


def test_grazing_near_miss_and_touch():
    """Peaks 1e-9 below and above the flank: no contact, then a contact in and out."""

    def near_flank_events(eta):
        s, y0 = _overshoot_case(eta)
        ev = g.simulate(s, 1.0, periods=1, y0=y0, method="exact", transient=0).events
        return ev[(ev["from_zone"] == 1) | (ev["to_zone"] == 1)]

    assert len(near_flank_events(-1e-9)) == 0
    touch = near_flank_events(+1e-9)
    assert [(e["from_zone"], e["to_zone"]) for e in touch] == [(0, 1), (1, 0)]


def test_tangent_flow_matches_finite_differences():
    s = g.preset("fig17")
    base = g.simulate(s, 1.48, periods=1, transient=200)
    x0 = base.final_state
    tr = g.simulate(s, 1.48, periods=3, y0=x0, tangent=True, transient=0)
    fd = fd_flow_jacobian(s, 1.48, x0, 3, 1e-6)
    assert np.allclose(tr.monodromy, fd, rtol=1e-6, atol=1e-7)
    assert np.allclose(tr.monodromy, tr.jacobians[2] @ tr.jacobians[1] @ tr.jacobians[0])


def test_linear_floquet_multipliers_are_exp_lambda_T():
    s = g.GearRotorSystem(Fm=0.1, Fah=0.05)
    T = 2 * math.pi / 0.9
    tr = g.simulate(s, 0.9, periods=1, tangent=True, transient=0)
    mult = np.sort_complex(np.linalg.eigvals(tr.monodromy))
    ref = np.sort_complex(np.exp(np.linalg.eigvals(state_matrix(s)) * T))
    assert np.allclose(mult, ref, atol=1e-12)


@pytest.mark.parametrize("omega,n", [(1.5, 1), (1.48, 2)])
def test_fig17_period_one_and_two_from_rest(omega, n):
    tr = g.simulate(g.preset("fig17"), omega, periods=16, transient=1500)
    P = tr.poincare
    scale = np.max(np.abs(P))
    assert np.max(np.abs(P[n:] - P[:-n])) < 1e-9 * scale
    if n > 1:
        assert np.max(np.abs(P[1:] - P[:-1])) > 1e-3 * scale


def test_dense_samples_contain_the_poincare_samples():
    tr = g.simulate(g.preset("fig17"), 1.44, periods=5, transient=50, save=32)
    assert tr.dense.shape == (5 * 32, 6)
    assert np.array_equal(tr.dense[::32], tr.poincare)
    assert np.allclose(np.diff(tr.t), tr.T / 32)


def test_event_budget_and_chatter_statuses():
    s = g.preset("fig17")
    tr = g.simulate(s, 1.48, periods=50, max_events=5, throw=False, transient=0)
    assert tr.status == Status.MAX_EVENTS and not tr.ok
    with pytest.raises(SimulationError, match="max_events"):
        g.simulate(s, 1.48, periods=50, max_events=5, transient=0)
    tr = g.simulate(s, 1.48, periods=50, chatter=1, throw=False, transient=0)
    assert tr.status == Status.CHATTER


def test_undamped_free_flight_is_refused_by_exact_and_auto_falls_back():
    s = g.GearRotorSystem(bh=1.0, zeta33=0.0, clamp=("y_g1", "y_g2"), Fm=0.1, Fah=0.05)
    with pytest.raises(g.ParameterError, match="defective"):
        g.simulate(s, 1.3, periods=1, method="exact", transient=0)
    assert g.simulate(s, 1.3, periods=1, transient=0).method == "rk"


def test_bad_inputs_are_refused_before_any_kernel():
    s = g.preset("fig17")
    with pytest.raises(g.ParameterError, match=r"`omega` must be in \[0.0001, 10000\] \(got -1\)"):
        g.simulate(s, -1.0, periods=1, transient=0)
    with pytest.raises(g.ParameterError, match="`periods` must be an integer >= 1"):
        g.simulate(s, 1.0, periods=0, transient=0)
    with pytest.raises(g.ParameterError, match=r"`y0` must have shape \(6,\)"):
        g.simulate(s, 1.0, periods=1, y0=[0, 0], transient=0)
    with pytest.raises(g.ParameterError, match="`method` must be one of"):
        g.simulate(s, 1.0, periods=1, method="euler", transient=0)
    roller = g.GearRotorSystem(bb2=1.0, bearing="roller", clamp=("y_g1",))
    with pytest.raises(g.ParameterError, match="method='rk'"):
        g.simulate(roller, 1.0, periods=1, method="exact", transient=0)


def test_mirror_subspace_is_kept_like_the_exact_flow():
    """Identical bearings: y_g1 = -y_g2 is invariant. Fig. 12's period-two orbit lies on it
    and is transversally unstable (multiplier ~1.1), so round-off must not leave it: exact
    and RK (mirror-symmetric arithmetic) give the same orbit and exponent; a start off the
    subspace is not projected and leaves the unstable orbit."""
    s = g.preset("fig12")
    kw = dict(periods=64, transient=800, save=16, tangent=True)
    ex = g.simulate(s, 0.85, method="exact", **kw)
    rk = g.simulate(s, 0.85, method="rk", rtol=1e-11, atol=1e-14, **kw)
    for tr in (ex, rk):
        assert np.array_equal(tr.poincare[:, 0], -tr.poincare[:, 1])
        assert np.abs(tr.poincare[2:] - tr.poincare[:-2]).max() < 1e-9  # period two
    assert np.abs(ex.poincare - rk.poincare).max() < 1e-8
    lam_ex = g.lyapunov_from_jacobians(ex.jacobians).exponents[0]
    lam_rk = g.lyapunov_from_jacobians(rk.jacobians).exponents[0]
    assert lam_ex > 0.03 and abs(lam_ex - lam_rk) < 1e-6
    off = g.simulate(s, 0.85, periods=64, transient=800, y0=[1e-6, 0, 0, 0, 0, 0])
    assert np.abs(off.poincare[:, 0] + off.poincare[:, 1]).max() > 1e-3


@pytest.mark.parametrize("changes, omega", [
    (dict(zeta33=40.0, Fah=400.0, Fm=0.0), 0.3),  # heavy mesh damping
    (dict(zeta11=60.0, zeta22=60.0, Fah=20.0), 0.5),  # heavy bearing damping
])  # fmt: skip
def test_heavily_damped_regimes_without_grid_tables_match_rk(changes, omega):
    # |Re lambda| T > 600: exp(-lambda t_s) could overflow, so the kernel evaluates the closed
    # form directly instead of from its grid tables; the switches must still be exact
    from geardyn.integrate import exact
    from geardyn.model.core import core_arrays

    s = g.preset("fig17").replace(**changes)
    tab, _ = exact.regimes(core_arrays(s), omega, omega)
    assert np.max(np.abs(tab["lam"].real)) * 2 * np.pi / omega > 600.0
    a = g.simulate(s, omega, periods=20, method="exact", save=4, transient=0)
    b = g.simulate(s, omega, periods=20, method="rk", rtol=1e-12, atol=1e-14, save=4, transient=0)
    assert a.stats["events"] == b.stats["events"] > 40
    assert np.abs(a.poincare - b.poincare).max() < 1e-10
    assert np.abs(a.dense - b.dense).max() < 1e-10


def test_slow_crossing_bracket_verified_earliest_matches_rk():
    # fig8a at Omega 1.094 from rest meets a bracket in which the switching coordinate is not
    # provably monotone (a slow crossing): the root found there is checked to be the earliest
    # by the rigorous interval test; the switch sequence and the state must match RK
    s = g.preset("fig8a")
    a = g.simulate(s, 1.094, periods=20, method="exact", transient=0)
    b = g.simulate(s, 1.094, periods=20, method="rk", rtol=1e-12, atol=1e-14, transient=0)
    assert a.stats["events"] == b.stats["events"] == 27
    assert np.abs(a.poincare - b.poincare).max() < 1e-8
    ea, eb = a.events, b.events
    assert np.array_equal(ea["element"], eb["element"])
    assert np.abs(ea["t"] - eb["t"]).max() < 1e-8
