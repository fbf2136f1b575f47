"""Lyapunov exponents: published values, exact identities, independence of the method."""

import math

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import solve_ivp

import geardyn
from geardyn._validate import ParameterError
from geardyn.analysis import lyapunov, lyapunov_from_jacobians
from geardyn.linear import linear_modes
from geardyn.linear.modes import state_matrix


def henon_jacobians(n, a=1.4, b=0.3):
    x, y = 0.1, 0.1
    for _ in range(1000):  # onto the attractor
        x, y = 1 - a * x * x + y, b * x
    xs = np.empty(n)
    for i in range(n):
        xs[i] = x
        x, y = 1 - a * x * x + y, b * x
    J = np.zeros((n, 2, 2))
    J[:, 0, 0], J[:, 0, 1], J[:, 1, 0] = -2 * a * xs, 1.0, b
    return J


def test_henon_published_exponent():
    # J. C. Sprott, "Chaos and Time-Series Analysis", Oxford UP (2003), Appendix A:
    # Henon map a = 1.4, b = 0.3, largest exponent 0.41922 per iteration (natural log).
    res = lyapunov_from_jacobians(henon_jacobians(200_000), spectrum=True)
    assert res.stderr < 2e-3
    assert abs(res.exponent - 0.41922) < 4 * res.stderr
    # exact identity: the exponents sum to the mean log |det J| = log b
    assert res.exponents.sum() == pytest.approx(math.log(0.3), abs=1e-10)
    assert res.running[-1] == res.exponent
    assert math.isnan(res.per_time)  # no period given for a map


def test_renormalization_interval_does_not_matter():
    J = henon_jacobians(3000)
    ref = lyapunov_from_jacobians(J, spectrum=True)
    gap = ref.exponents[0] - ref.exponents[1]
    for r in (2, 7, 25):  # 7 and 25 leave a partial last block
        res = lyapunov_from_jacobians(J, spectrum=True, renormalize=r)
        assert res.exponent == pytest.approx(ref.exponent, abs=1e-12)
        # the lower exponent loses about eps * exp(r * gap) per block to round-off (the
        # columns of the product align at that rate), the largest one never
        if r < 25:  # at r = 25 that is everything: exp(25 gap) = 1e22
            tol = 1e-15 * math.exp(r * gap)
            assert res.exponents[1] == pytest.approx(ref.exponents[1], abs=tol)


def test_linear_map_exponents_are_the_eigenvalue_real_parts():
    s = geardyn.preset("fig17").replace(bh=0.0)
    A, T = state_matrix(s), 2 * math.pi / 1.2
    lam, V = np.linalg.eig(A)
    N = 5000
    J = np.broadcast_to(sla.expm(A * T), (N, 6, 6))
    res = lyapunov_from_jacobians(J, T=T, spectrum=True)
    assert res.exponents.sum() == pytest.approx(np.trace(A) * T, abs=1e-10)
    # finite-N bias of a constant non-normal map: |error| <= (ln cond(V) + ln of the
    # initial-vector projection) / N; cond(V) = 2.6 here
    bound = (math.log(np.linalg.cond(V)) + 2.0) / N
    assert abs(res.per_time + linear_modes(s).least_damped_rate) * T < bound
    np.testing.assert_allclose(res.exponents, np.sort(lam.real)[::-1] * T, atol=3 * bound)


def _duffing_period_jacobians(n_periods, k=0.05, B=7.5):
    """Ueda's oscillator x'' + k x' + x^3 = B cos t with its variational equations (SciPy)."""

    def rhs(t, z):
        x, v = z[0], z[1]
        Phi = z[2:].reshape(2, 2)
        A = np.array([[0.0, 1.0], [-3 * x * x, -k]])
        return np.concatenate([[v, -k * v - x**3 + B * math.cos(t)], (A @ Phi).ravel()])

    z = np.array([2.5, 0.0])
    T = 2 * math.pi
    out = np.empty((n_periods, 2, 2))
    for i in range(-50, n_periods):  # 50 transient periods
        y0 = np.concatenate([z, np.eye(2).ravel()])
        sol = solve_ivp(rhs, (i * T, (i + 1) * T), y0, method="DOP853", rtol=1e-10, atol=1e-12)
        z = sol.y[:2, -1]
        if i >= 0:
            out[i] = sol.y[2:, -1].reshape(2, 2)
    return out, T


def test_ueda_duffing_is_chaotic_and_contracts_at_rate_k():
    J, T = _duffing_period_jacobians(100)
    res = lyapunov_from_jacobians(J, T=T, spectrum=True)
    # Liouville: the flow contracts areas at rate k, so lambda1 + lambda2 = -k per unit time
    assert res.exponents_per_time.sum() == pytest.approx(-0.05, abs=1e-7)
    assert res.exponent > 0.2 and res.exponent > 5 * res.stderr  # chaotic (~0.1 per time)


def test_validation_messages():
    with pytest.raises(ParameterError, match="shape"):
        lyapunov_from_jacobians(np.zeros((3, 2, 3)))
    with pytest.raises(ParameterError, match="finite"):
        lyapunov_from_jacobians(np.full((3, 2, 2), np.nan))
    with pytest.raises(ParameterError, match="renormalize"):
        lyapunov_from_jacobians(np.ones((3, 2, 2)), renormalize=0)
    with pytest.raises(ParameterError, match="`k` must be <= the state dimension 2"):
        lyapunov_from_jacobians(np.ones((3, 2, 2)), k=3)
    with pytest.raises(ParameterError, match="tangent"):
        lyapunov(geardyn.preset("fig17"), 1.5, tangent=False)


def test_linear_gear_system_exponent_is_the_least_damped_rate():
    s = geardyn.preset("fig17").replace(bh=0.0)
    N = 2000
    res = lyapunov(s, 1.2, periods=N, transient=0, spectrum=True, method="exact")
    T = 2 * math.pi / 1.2
    assert res.T == pytest.approx(T)
    assert res.exponents.sum() == pytest.approx(np.trace(state_matrix(s)) * T, abs=1e-9)
    assert res.exponent < 0
    assert abs(res.per_time + linear_modes(s).least_damped_rate) * T < 3.0 / N
    assert res.per_time == res.exponent / T


def test_fig17_chaos_exponent_positive_and_renormalization_free():
    s = geardyn.preset("fig17")
    a = lyapunov(s, 1.40, periods=400, transient=2000, method="exact")
    b = lyapunov(s, 1.40, periods=400, transient=2000, method="exact", renormalize=5)
    assert a.exponent > 0.05 and a.exponent > 5 * a.stderr
    assert b.exponent == pytest.approx(a.exponent, abs=1e-10)


def test_exponent_independent_of_solver_on_a_periodic_orbit():
    # period-four orbit of Fig. 17(c): the tangent maps of both solvers must agree, and the
    # exponent is (1/4) ln |largest Floquet multiplier| up to an O(1/N) bias
    s = geardyn.preset("fig17")
    ex = lyapunov(s, 1.44, periods=400, transient=2000, method="exact")
    rk = lyapunov(s, 1.44, periods=400, transient=2000, method="rk")
    assert rk.exponent == pytest.approx(ex.exponent, abs=1e-6)
    J = ex.trajectory.jacobians
    mono4 = J[3] @ J[2] @ J[1] @ J[0]
    floquet = math.log(np.max(np.abs(np.linalg.eigvals(mono4)))) / 4
    assert ex.exponent < 0
    assert abs(ex.exponent - floquet) < 5.0 / 400
