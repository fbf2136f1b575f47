"""classify(): synthetic signals with known answers and the paper's Fig. 17 cases."""

import math

import numpy as np
import pytest

import geardyn
from geardyn._validate import ParameterError
from geardyn.analysis import CLASSES, classify, classify_samples, distinct_points, poincare_period
from geardyn.integrate import simulate

N_PER = 32


def _dense(x, v):
    d = np.column_stack([x, v])
    return d[::N_PER], d


def _t(K):
    return 2 * np.pi * np.arange(K * N_PER) / N_PER  # Omega_h = 1


def test_two_incommensurate_sines_are_quasi_periodic():
    t, r2 = _t(300), math.sqrt(2)
    pc, d = _dense(np.sin(t) + 0.5 * np.sin(r2 * t), np.cos(t) + 0.5 * r2 * np.cos(r2 * t))
    res = classify_samples(pc, dense=d, per_period=N_PER)
    assert res.kind == "quasi-periodic" and res.period is None
    assert res.spectral_lines == 2 and res.broadband < 1e-3
    assert "spectrum discrete" in res.reason
    # the Poincare sequence alone (a rotation by sqrt 2 on a circle) says the same
    assert classify_samples(pc).kind == "quasi-periodic"


def test_rotation_with_jacobians_has_zero_exponent():
    rho, N = (math.sqrt(5) - 1) / 2, 500
    a = 2 * np.pi * rho * np.arange(N)
    pc = np.column_stack([np.cos(a), np.sin(a)])
    c, s = math.cos(2 * np.pi * rho), math.sin(2 * np.pi * rho)
    J = np.broadcast_to(np.array([[c, -s], [s, c]]), (N, 2, 2))
    res = classify_samples(pc, jacobians=J)
    assert res.kind == "quasi-periodic"
    assert abs(res.lyapunov) < 1e-12 and "Lyapunov" in res.reason


def test_period_three_sequence_is_subharmonic_three():
    rng = np.random.default_rng(0)
    pts = rng.standard_normal((3, 4))
    pc = np.tile(pts, (40, 1)) + 1e-9 * rng.standard_normal((120, 4))
    res = classify_samples(pc)
    assert (res.kind, res.period, res.poincare_points) == ("subharmonic", 3, 3)
    assert poincare_period(pc) == 3 and distinct_points(pc) == 3
    # a noise level above the tolerance destroys the recurrence
    noisy = pc + 1e-3 * rng.standard_normal(pc.shape)
    assert poincare_period(noisy) is None


def test_short_window_is_undetermined():
    pc = np.tile(np.eye(3), (2, 1))  # period three seen twice only
    res = classify_samples(pc)
    assert res.kind == "undetermined" and "too short" in res.reason


def test_harmonic_threshold_on_distortion():
    t = _t(40)
    for a, kind in ((0.02, "harmonic"), (0.2, "period-one-nonharmonic")):
        x = np.sin(t) + a * np.sin(2 * t)
        pc, d = _dense(x, np.cos(t) + 2 * a * np.cos(2 * t))
        res = classify_samples(pc, dense=d, per_period=N_PER, columns=[0], switches=10)
        assert (res.kind, res.period) == (kind, 1)
        assert res.distortion == pytest.approx(a / math.hypot(1, a), abs=1e-12)
    # no contact switch: one linear regime, harmonic by construction
    res = classify_samples(pc, dense=d, per_period=N_PER, columns=[0], switches=0)
    assert res.kind == "harmonic" and "by construction" in res.reason
    # contact switches but no dense samples: cannot tell (i) from (ii)
    res = classify_samples(pc, switches=3)
    assert res.kind == "undetermined" and res.period == 1


def test_henon_sequence_is_chaotic_by_its_exponent():
    a, b, N = 1.4, 0.3, 2000
    x, y = 0.1, 0.1
    for _ in range(500):
        x, y = 1 - a * x * x + y, b * x
    pc, J = np.empty((N, 2)), np.zeros((N, 2, 2))
    for i in range(N):
        pc[i] = x, y
        J[i] = [[-2 * a * x, 1.0], [b, 0.0]]
        x, y = 1 - a * x * x + y, b * x
    res = classify_samples(pc, jacobians=J)
    assert res.kind == "chaotic" and res.lyapunov > 0.3
    assert res.broadband > 0.5 and "spectrum broadband" in res.reason
    assert classify_samples(pc).kind == "chaotic"  # the spectrum alone agrees


def test_undecayed_transient_is_undetermined_not_a_guess():
    k = np.arange(200)[:, None]
    pc = np.array([1.0, -2.0]) + 0.5 * np.array([1.0, 1.0]) * 0.9**k  # converging slowly
    res = classify_samples(pc)
    assert res.kind == "undetermined" and "transient" in res.reason


def test_contracting_but_not_recurring_is_undetermined():
    N = 300
    a = 2 * np.pi * np.arange(N) / 97  # period 97 > max_period
    pc = np.column_stack([np.cos(a), np.sin(a)])
    J = np.broadcast_to(0.5 * np.eye(2), (N, 2, 2))
    res = classify_samples(pc, jacobians=J, max_period=64)
    assert res.kind == "undetermined" and "contracting" in res.reason


def test_validation_messages():
    with pytest.raises(ParameterError, match="poincare"):
        classify_samples(np.zeros(5))
    with pytest.raises(ParameterError, match="dense"):
        classify_samples(np.zeros((10, 2)), dense=np.zeros((7, 2)), per_period=4)
    with pytest.raises(ParameterError, match=r"`tol` must be in \[1e-15, 1\] \(got 0\)"):
        classify_samples(np.zeros((10, 2)), tol=0)


def test_linear_system_is_harmonic_with_negative_exponent():
    s = geardyn.preset("fig17").replace(bh=0.0)
    tr = simulate(s, 1.2, periods=100, transient=800, method="exact", tangent=True)
    res = classify(tr)
    assert (res.kind, res.period) == ("harmonic", 1)
    assert res.lyapunov < 0 and res.regimes == {} and res.switches == 0


# -- the paper's period-doubling route, Fig. 17, zero initial conditions -----------------------
@pytest.fixture(scope="module")
def fig17():
    sys_ = geardyn.preset("fig17")
    return {
        w: classify(simulate(sys_, w, periods=400, transient=2000, method="exact", save=64,
                             tangent=True))
        for w in (1.5, 1.48, 1.44, 1.402, 1.40)
    }  # fmt: skip


@pytest.mark.parametrize("omega, period", [(1.5, 1), (1.48, 2), (1.44, 4)])
def test_fig17_period_doubling(fig17, omega, period):
    res = fig17[omega]
    assert res.period == period and res.poincare_points == period
    assert res.kind == ("harmonic" if period == 1 else "subharmonic")  # "t_p harmonic", 17(a)
    assert res.lyapunov < 0
    assert res.regimes["p"].regime == "single-sided impact"


def test_fig17_1402_is_deep_in_the_cascade(fig17):
    # the paper shows period eight at 1.402; the cascade accumulates just above 1.40, so the
    # period found there depends on the last digits of the model: assert the route (a stable
    # period 2^k >= 8), not the digit. Near the accumulation point the multiplier is close to
    # one, so the exponent (-0.011) is inside the zero band of 400 periods: stability
    # unknown, but certainly not unstable
    res = fig17[1.402]
    assert res.kind == "subharmonic" and res.period in (8, 16, 32, 64)
    assert res.lyapunov < 0 and res.stable is not False


def test_fig17_chaos_at_1_40(fig17):
    res = fig17[1.40]
    assert res.kind == "chaotic" and res.period is None
    assert res.lyapunov > 0.05 and res.lyapunov > 5 * res.lyapunov_stderr
    assert res.poincare_points == res.n_periods
    assert res.broadband > 0.02  # the broadband spectrum of Fig. 17(e)


def test_classes_are_the_papers():
    assert CLASSES[:5] == ("harmonic", "period-one-nonharmonic", "subharmonic",
                           "quasi-periodic", "chaotic")  # fmt: skip


def test_recurring_orbit_with_growing_tangent_is_flagged_unstable():
    N = 1000
    pc = np.tile([[1.0, 0.0], [-1.0, 0.0]], (N // 2, 1))
    J = np.broadcast_to(np.diag([1.2, 0.5]), (N, 2, 2))  # expanding transverse direction
    res = classify_samples(pc, jacobians=J)
    assert (res.kind, res.period, res.stable) == ("subharmonic", 2, False)
    assert "unstable" in res.reason
    # exact up to ln|projection of the random initial vector on the expanding axis| / N
    assert res.lyapunov == pytest.approx(math.log(1.2), abs=5.0 / N)


def test_fig13_period_six_is_symmetric_and_transversally_unstable():
    # From rest, the 1:1 pair with equal bearings keeps y_g1 = -y_g2 exactly; the period-six
    # motion of Fig. 13 lives in that subspace but is unstable across it (its exponent is
    # positive): an asymmetric perturbation of 1e-8 ends in chaos. (RK: both bearings switch
    # at the same instants, which the exact solver must handle too.)
    s = geardyn.preset("fig13")
    tr = simulate(s, 1.0, periods=120, transient=2000, method="rk", save=32, tangent=True)
    assert np.max(np.abs(tr.poincare[:, 0] + tr.poincare[:, 1])) == 0.0
    res = classify(tr)
    assert (res.kind, res.period, res.stable) == ("subharmonic", 6, False)
    y0 = np.zeros(6)
    y0[0] = 1e-8
    tr = simulate(s, 1.0, periods=300, transient=2000, method="rk", save=32, tangent=True,
                  y0=y0)  # fmt: skip
    res = classify(tr)
    assert res.kind == "chaotic" and res.stable is False
