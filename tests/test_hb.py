"""Harmonic balance: the paper's describing-function HBM (section 4.2, Fig. 4) and the
multi-harmonic AFT solver, against closed forms, each other and time integration."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from geardyn import GearRotorSystem, ParameterError, simulate
from geardyn.continuation import shoot
from geardyn.hb import (
    HBError,
    deadzone_df,
    describing_function,
    impact_regime,
    solve_hb,
)
from geardyn.linear.modes import state_matrix
from geardyn.model.presets import preset

# Fig. 4: 2-DOF model (11), no backlash, bearing dead zone b_b2 = b_c, k-hat = 1
FIG4 = GearRotorSystem(
    clamp=("y_g1",), kappa22=0.25, kappa23=0.25, zeta22=0.01, zeta23=0.0125, zeta33=0.05,
    Fm=1.0, Fah=0.5, Fb2=0.0, bh=0.0, bb2=1.0,
)  # fmt: skip


def _dz(x, b):
    return np.where(x > b, x - b, np.where(x < -b, x + b, 0.0))


# -- describing functions ----------------------------------------------------------------------
@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    ym=st.floats(-4.0, 4.0), ya=st.floats(0.01, 5.0), b=st.floats(0.05, 2.0)
)  # fmt: skip
def test_deadzone_df_equals_fourier_integrals(ym, ya, b):
    # 2^16-point trapezoid on the kinked periodic integrand: error ~ 1e-9
    th = 2 * np.pi * np.arange(2**16) / 2**16
    f = _dz(ym + ya * np.sin(th), b)
    mean, Na = deadzone_df(ym, ya, b)
    assert mean == pytest.approx(f.mean(), abs=1e-8)
    assert Na == pytest.approx(2 * np.mean(f * np.sin(th)) / ya, abs=1e-8)
    assert 0.0 <= Na <= 1.0


def test_deadzone_df_regime_closed_forms():
    # no impact (permanent contact): N_m = 1 - b/|y_m|, N_a = 1
    mean, Na = deadzone_df(3.0, 1.5, 1.0)
    assert mean / 3.0 == pytest.approx(1 - 1 / 3.0, abs=1e-15) and Na == 1.0
    mean, Na = deadzone_df(-3.0, 1.5, 1.0)
    assert mean / -3.0 == pytest.approx(1 - 1 / 3.0, abs=1e-15) and Na == 1.0
    # no contact: zero output
    assert tuple(map(float, deadzone_df(0.2, 0.5, 1.0))) == (0.0, 0.0)
    # symmetric double-sided impact: odd law, zero mean, the classic dead-zone DF
    # 1 - (2/pi)(asin s + s sqrt(1 - s^2)), s = b / y_a
    s = 1.0 / 2.5
    mean, Na = deadzone_df(0.0, 2.5, 1.0)
    assert mean == 0.0
    assert Na == pytest.approx(1 - 2 / np.pi * (np.arcsin(s) + s * np.sqrt(1 - s * s)), abs=1e-15)
    assert impact_regime(3.0, 1.5, 1.0) == "no-impact"
    assert impact_regime(0.2, 0.5, 1.0) == "no-contact"
    assert impact_regime(1.5, 1.0, 1.0) == "single-sided"
    assert impact_regime(0.0, 2.5, 1.0) == "double-sided"


# -- the paper's HBM ----------------------------------------------------------------------------
def test_describing_function_all_solutions_in_jump_region():
    r = describing_function(FIG4, [0.3, 0.38, 0.44])
    assert list(r.n_solutions) == [1, 3, 1]
    low, mid, high = r[1]
    assert low.regime == "no-impact" and mid.regime == "single-sided" == high.regime
    assert low.ya < mid.ya < high.ya
    for s in (low, mid, high):  # mean balance (14g) with p_m = F_m (14e): <f> = kappa23 Fm/kappa22
        assert s.pm == FIG4.Fm
        assert s.Nm * s.ym == pytest.approx(FIG4.kappa23 * FIG4.Fm / FIG4.kappa22, rel=1e-12)
    # the no-impact solution is the linear response (N_a = 1) about the shifted mean y_m = 2 b
    assert low.Na == 1.0 and low.ym == pytest.approx(2.0, abs=1e-14)
    ds = r.to_xarray()
    assert ds.sizes["solution"] == 5 and set(ds["regime"].values) == {"no-impact", "single-sided"}


def test_describing_function_equals_multiharmonic_h1():
    r = describing_function(FIG4, [0.38, 0.44, 1.0])
    for sols in r.solutions:
        for d in sols:
            # q = q_m + Im(X e^{j theta}) = q_m + Im(X) cos + Re(X) sin
            C = np.array([[d.ym, d.Y.imag, d.Y.real], [d.pm, d.P.imag, d.P.real]])
            h = solve_hb(FIG4, d.omega, harmonics=1, y0=C, tol=1e-13, stability=False)
            assert np.abs(h.coefficients - C).max() <= 1e-12 * (1 + np.abs(C).max())
            assert h.iterations <= 2  # already a solution


def test_describing_function_against_time_integration_fig4():
    # away from the jump region the single-harmonic y_g2a agrees with simulation (Fig. 4a)
    w = [0.2, 0.3, 0.6, 1.0, 1.4]
    r = describing_function(FIG4, w)
    for k, om in enumerate(w):
        (d,) = r[k]
        tr = simulate(FIG4, om, periods=2, transient=300, save=256)
        y = tr.coordinate("y_g2")
        assert d.ya == pytest.approx(0.5 * (y.max() - y.min()), rel=2e-3)
        assert d.pa == pytest.approx(0.5 * (tr.p.max() - tr.p.min()), rel=2e-3)
    # on the impacting resonant branch the one-harmonic amplitude is within 0.2 %, p_a within 20 %
    (d,) = describing_function(FIG4, 0.44)[0]
    tr = simulate(FIG4, 0.44, periods=2, transient=300, save=256)
    y = tr.coordinate("y_g2")
    assert d.ya == pytest.approx(0.5 * (y.max() - y.min()), rel=2e-3)
    assert d.pa == pytest.approx(0.5 * (tr.p.max() - tr.p.min()), rel=0.2)


def test_describing_function_rejects_other_models():
    with pytest.raises(ParameterError, match=r"clamp=\('y_g1',\)"):
        describing_function(FIG4.replace(clamp=()), 0.4)
    with pytest.raises(ParameterError, match="`bh` = 0"):
        describing_function(FIG4.replace(bh=0.5), 0.4)
    with pytest.raises(ParameterError, match="dead-zone bearing"):
        describing_function(FIG4.replace(bb2=0.0), 0.4)
    with pytest.raises(ParameterError, match=r"`omega` must be in \[0.0001, 10000\] \(got -1\)"):
        describing_function(FIG4, [0.3, -1.0])


# -- multi-harmonic AFT -------------------------------------------------------------------------
def _orbit_error(system, h, periods=1):
    tr = simulate(system, h.omega, periods=periods, y0=h.y0, save=64, method="exact",
                  transient=0)
    return np.abs(tr.dense - h.evaluate(tr.t - tr.t0)).max() / np.abs(tr.dense).max()


def test_hb_matches_time_integration_and_converges_in_H():
    errs = []
    for H in (5, 15, 45):
        h = solve_hb(FIG4, 0.44, harmonics=H)
        errs.append(_orbit_error(FIG4, h))
    # the dead-zone force is C0 with kinks: the truncation error falls like H^-2
    # (measured 7.0e-4, 9.0e-5, 8.1e-6 relative to the orbit size)
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-5
    assert errs[0] / errs[2] > (45 / 5) ** 1.8


def test_convergence_in_H_of_the_response_measure():
    """How many harmonics a user needs: half peak-to-peak y_g2a and p_a on the impacting
    branch of Fig. 4 (Omega = 0.44) against a 61-harmonic reference. Measured (relative
    error of y_g2a / p_a): H = 1: 7.8e-4 / 0.17, H = 3: 1.6e-4 / 2.3e-3, H = 5: 2.3e-4 /
    4.6e-5, H = 9: 2.7e-5 / 7.8e-5, H = 15: 3.8e-6 / 3.0e-5, H = 25: 4.3e-7 / 2.1e-7.
    So H >= 5 for 1e-3 and H >= 15 for 1e-4 in both measures; one harmonic (the paper's
    HBM) gets y_g2a right but misses 17 % of p_a."""
    ref = solve_hb(FIG4, 0.44, harmonics=61)
    ry, rp = ref.amplitude("y_g2"), ref.amplitude("p")
    ey, ep = [], []
    for H in (1, 3, 5, 9, 15):
        h = solve_hb(FIG4, 0.44, harmonics=H, y0=ref, stability=False)
        ey.append(abs(h.amplitude("y_g2") / ry - 1))
        ep.append(abs(h.amplitude("p") / rp - 1))
    assert ep[0] > 0.1  # one harmonic misses the impact-generated harmonics in p
    assert max(ey[2], ep[2]) < 1e-3
    assert max(ey[4], ep[4]) < 1e-4
    assert ey[0] > ey[3] > ey[4] and ep[0] > ep[1] > ep[2]


def test_hb_3dof_backlash_equals_shooting():
    s = preset("fig17")
    orb = shoot(s, 1.5)
    h = solve_hb(s, 1.5, harmonics=40, y0=None)
    assert h.stable and orb.stable
    assert np.abs(h.y0 - orb.y0).max() < 1e-4 * np.abs(orb.y0).max()
    # multipliers of the HB orbit converge to the shooting multipliers
    mu_h = np.sort(np.abs(h.multipliers))
    mu_s = np.sort(np.abs(orb.multipliers))
    assert np.abs(mu_h - mu_s).max() < 1e-3


def _coefficients_of(orbit, H):
    """HB coefficients (mean, cos, sin of k Omega / n) of a shooting orbit, by FFT."""
    tr = orbit.trajectory(per_period=128)
    nd = orbit.system.n_dof
    X = np.fft.rfft(tr.dense[:, :nd], axis=0) / tr.dense.shape[0]
    C = np.zeros((nd, 2 * H + 1))
    C[:, 0] = X[0].real
    C[:, 1::2] = 2 * X[1 : H + 1].real.T
    C[:, 2::2] = -2 * X[1 : H + 1].imag.T
    return C


def test_fig4_period_three_subharmonic_coexists_with_harmonic_solution():
    """Fig. 4's system at Omega = 1.14 (second peak): from rest the response is a stable
    period-3 subharmonic with bearing impacts (y_g2a = 2.31), beside the stable harmonic
    no-impact solution (0.997) that the paper's HBM (and the sweep) finds. The
    describing-function balance cannot see it; the subharmonic ansatz nu = 3 can."""
    (d,) = describing_function(FIG4, 1.14)[0]
    assert d.regime == "no-impact" and d.ya == pytest.approx(0.99670, abs=1e-5)
    p1 = shoot(FIG4, 1.14, y0=solve_hb(FIG4, 1.14))
    p3 = shoot(FIG4, 1.14, period=3, transient=300)
    assert p1.stable and p3.stable
    assert p1.amplitude("y_g2") == pytest.approx(d.ya, rel=1e-4)
    assert p3.amplitude("y_g2") == pytest.approx(2.3126, abs=1e-3)
    h3 = solve_hb(FIG4, 1.14, harmonics=45, subharmonic=3, y0=_coefficients_of(p3, 45))
    assert h3.stable
    assert np.abs(h3.y0 - p3.y0).max() < 1e-3 * np.abs(p3.y0).max()


def test_subharmonic_ansatz_period_two():
    s = preset("fig17")
    orb = shoot(s, 1.48, period=2)
    assert orb.stable
    # coefficients of the period-2 orbit as the initial guess: FFT of one orbit
    h = solve_hb(s, 1.48, harmonics=40, subharmonic=2, y0=_coefficients_of(orb, 40))
    assert h.period == 2 and h.T == pytest.approx(2 * 2 * np.pi / 1.48)
    assert np.abs(h.y0 - orb.y0).max() < 1e-3 * np.abs(orb.y0).max()
    # the period-2 content is real: the harmonic at Omega/2 is not small
    assert h.amplitude("p", "first-harmonic") > 0 and np.abs(h.coefficients[2, 1:3]).max() > 1e-2


def test_linear_hb_floquet_equals_exp_eigenvalues():
    s = GearRotorSystem(Fm=0.1, Fah=0.05)
    h = solve_hb(s, 0.9, harmonics=3)
    lam = np.linalg.eigvals(state_matrix(s))
    T = 2 * np.pi / 0.9
    ref = np.sort_complex(np.exp(lam * T))
    assert np.abs(np.sort_complex(h.multipliers) - ref).max() < 1e-12
    # and the linear HB is the linear response: mean K^-1 F0, harmonic from linear_response
    from geardyn import linear_response

    lr = linear_response(s, 0.9)
    X = lr.complex[0]
    assert np.allclose(h.coefficients[:, 1], X.imag, atol=1e-13)
    assert np.allclose(h.coefficients[:, 2], X.real, atol=1e-13)


def test_sampled_aft_agrees_with_exact_integrals():
    e = solve_hb(FIG4, 0.44, harmonics=9, aft="exact", stability=False)
    s = solve_hb(FIG4, 0.44, harmonics=9, aft="sampled", n_time=2**14, y0=e, stability=False)
    # trapezoid on the kinked force: O(N^-2) aliasing
    assert np.abs(s.coefficients - e.coefficients).max() < 1e-6


def test_exact_bearing_law_against_rk():
    # Fig. 5's exact roller bearing on the impacting branch of the first peak
    s = FIG4.replace(bearing="roller")
    h = solve_hb(s, 0.44, harmonics=24)
    assert h.settings["aft"] == "sampled" and h.stable
    tr = simulate(s, 0.44, periods=1, y0=h.y0, save=64, method="rk", rtol=1e-11, atol=1e-13,
                  transient=0)
    err = np.abs(tr.dense - h.evaluate(tr.t - tr.t0)).max() / np.abs(tr.dense).max()
    assert err < 1e-5  # measured 3.5e-6 (truncation of the HB at H = 24)


def test_solve_hb_errors():
    with pytest.raises(ParameterError, match="`harmonics` must be >= `subharmonic`"):
        solve_hb(FIG4, 0.4, harmonics=1, subharmonic=2)
    with pytest.raises(ParameterError, match="must be an integer"):
        solve_hb(FIG4.replace(FaT=0.1), 0.4, omega_T=0.5)
    with pytest.raises(ParameterError, match="`aft`='exact' needs piecewise-linear"):
        solve_hb(FIG4.replace(bearing="roller"), 0.4, aft="exact")
    with pytest.raises(ParameterError, match=r"`y0` must have shape \(2, 7\)"):
        solve_hb(FIG4, 0.4, harmonics=3, y0=np.zeros(5))
    with pytest.raises(HBError, match="did not converge"):
        solve_hb(FIG4, 0.38, harmonics=5, max_iter=1, tol=1e-300)


def test_external_torque_excitation_at_a_multiple_frequency():
    # F_aT sin(Omega_T t) with Omega_T = 2 Omega_h besides the internal excitation
    s = FIG4.replace(FaT=0.1, phi_T=0.3)
    h = solve_hb(s, 0.5, harmonics=30, omega_T=1.0)
    orb = shoot(s, 0.5, y0=h, omega_T=1.0)
    assert np.abs(h.y0 - orb.y0).max() < 1e-4 * np.abs(orb.y0).max()
    assert np.abs(h.coefficients[:, 3:5]).max() > 1e-3  # the 2 Omega_h harmonic is driven
    # torque excitation alone: the period is that of Omega_T
    s = FIG4.replace(Fah=0.0, FaT=0.1)
    h = solve_hb(s, 0.7, harmonics=20)
    orb = shoot(s, 0.7, y0=h)
    assert np.abs(h.y0 - orb.y0).max() < 1e-4 * np.abs(orb.y0).max()


@pytest.mark.slow
def test_fig4_describing_function_against_up_down_sweeps():
    """Fig. 4 over 0.1-1.6: wherever the warm-started sweep settles on a period-one orbit,
    one of the DF solutions has its y_g2a within 4 % (measured worst 3.1 %, at 0.36 on the
    resonant branch); p_a carries impact harmonics the single harmonic misses (worst 42 %
    at 0.38). The up sweep locks onto the period-3 subharmonic from 1.12 on."""
    w = np.round(np.arange(0.1, 1.6001, 0.01), 4)
    r = describing_function(FIG4, w)

    def sweep(ws):
        out, y0 = [], None
        for x in ws:
            tr = simulate(FIG4, x, periods=3, transient=200, y0=y0, save=128)
            y0 = tr.final_state
            y = tr.coordinate("y_g2")
            p1 = np.abs(tr.poincare[1:] - tr.poincare[0]).max() < 1e-6
            out.append((0.5 * (y.max() - y.min()), p1))
        return out

    up, down = sweep(w), sweep(w[::-1])[::-1]
    worst, n_p1 = 0.0, 0
    for k in range(w.size):
        ya = np.array([d.ya for d in r[k]])
        for amp, p1 in (up[k], down[k]):
            if p1:
                n_p1 += 1
                worst = max(worst, float(np.min(np.abs(ya / amp - 1))))
    assert n_p1 > 200 and worst < 0.04
    assert not up[-1][1]  # the subharmonic branch of the up sweep
