"""Spectra, measures, contact regimes, figures and the simulate command, against closed forms."""

import math

import numpy as np
import pytest
from click.testing import CliRunner

import geardyn
from geardyn._validate import GeardynError, ParameterError
from geardyn.analysis import (
    amplitude_spectrum,
    contact_regimes,
    harmonic_coefficients,
    harmonic_distortion,
    line_content,
    measures,
    regimes_from_events,
    spectrum,
)
from geardyn.analysis.regimes import drive_sides
from geardyn.integrate import simulate
from geardyn.linear import linear_response

N_DENSE = 256
OMEGA = 1.2


@pytest.fixture(scope="module")
def linear_traj():
    """Zero-clearance Fig. 17 system: linear, so the steady state is linear_response's."""
    s = geardyn.preset("fig17").replace(bh=0.0)
    # least-damped decay 0.052 per period at Omega = 1.2: 800 periods leave exp(-42)
    return simulate(s, OMEGA, periods=20, transient=800, method="exact", save=N_DENSE)


@pytest.fixture(scope="module")
def fig17_traj():
    return {
        w: simulate(geardyn.preset("fig17"), w, periods=64, transient=2000, method="exact",
                    save=128)
        for w in (1.5, 1.48)
    }  # fmt: skip


# -- spectra -------------------------------------------------------------------------------------
def test_amplitude_spectrum_lines_are_exact_bins():
    n, K = 32, 8
    t = 2 * np.pi * np.arange(n * K) / n  # Omega_h = 1, 8 whole periods
    x = 0.3 + 2.0 * np.sin(t) + 0.5 * np.cos(3 * t) + 0.25 * np.sin(0.5 * t)
    f, a = amplitude_spectrum(x, n)
    assert f[1] == pytest.approx(1 / K)
    expect = {0.0: 0.3, 0.5: 0.25, 1.0: 2.0, 3.0: 0.5}
    for fr, amp in expect.items():
        assert a[np.argmin(abs(f - fr))] == pytest.approx(amp, abs=1e-13)
    others = ~np.isin(np.round(f, 9), list(expect))
    assert np.max(a[others]) < 1e-13


def test_harmonic_coefficients_reconstruct_and_distortion_closed_form():
    n, K = 64, 5
    t = 2 * np.pi * np.arange(n * K) / n
    x = 1.0 + 3.0 * np.sin(t + 0.4) + 0.6 * np.sin(2 * t)
    c = harmonic_coefficients(x, n, 3)
    rec = c[0].real + sum((c[m] * np.exp(1j * m * t)).real for m in range(1, 4))
    np.testing.assert_allclose(rec, x, atol=1e-12)
    assert abs(c[1]) == pytest.approx(3.0, abs=1e-12)
    # D = sqrt(sum_{m>=2} A_m^2 / sum_{m>=1} A_m^2)
    assert harmonic_distortion(x, n) == pytest.approx(0.6 / math.hypot(3.0, 0.6), abs=1e-12)
    with pytest.raises(ParameterError, match="whole forcing periods"):
        harmonic_coefficients(x[:-3], n)


def test_line_content_discrete_versus_broadband():
    n, K = 32, 256
    t = 2 * np.pi * np.arange(n * K) / n
    lines, bb = line_content(np.sin(t) + 0.3 * np.sin(math.sqrt(2) * t), n)
    assert lines == 2 and bb < 1e-3
    noise = np.random.default_rng(1).standard_normal(n * K)
    lines, bb = line_content(noise, n)
    assert bb > 0.9


def test_trajectory_spectrum_of_period_two_has_half_order_lines(fig17_traj):
    sp = spectrum(fig17_traj[1.48], "p")
    assert sp.periods == 64 and sp.frequency[64] == pytest.approx(1.0)
    a = sp.amplitude
    half = a[32::32]  # orders 1/2, 1, 3/2, ...
    off = np.delete(a[1:], np.arange(31, a.size - 1, 32))
    assert half[0] > 1e-3 and half[1] > 1e-2
    assert off.max() < 1e-8 * half.max()


# -- measures ------------------------------------------------------------------------------------
def test_measures_equal_linear_response(linear_traj):
    s = linear_traj.system
    m = measures(linear_traj)
    lr = linear_response(s, OMEGA)
    sampling = (math.pi / N_DENSE) ** 2 / 2  # max relative shortfall of sampled extrema
    for coord, key in (("p", "p_a"), ("y_g1", "y_g1a"), ("y_g2", "y_g2a")):
        X = lr.of(coord)[0]
        i = s.dofs.index(coord)
        assert m[f"{coord}_h1"] == pytest.approx(X, rel=1e-9)
        assert m[f"{coord}_h1_phase"] == pytest.approx(lr.phase[0, i], abs=1e-8)
        assert m[f"{coord}_rms"] == pytest.approx(X / math.sqrt(2), rel=1e-9)
        assert m[f"{coord}_mean"] == pytest.approx(lr.mean[i], abs=1e-10)
        assert X * (1 - sampling) - 1e-12 <= m[key] <= X * (1 + 1e-12)
    assert m["dte_h1"] == pytest.approx(abs(lr.dte_complex[0]), rel=1e-9)
    # linear mesh force f = p + 2 zeta33 p': peak Fm + |X_p| sqrt(1 + (2 zeta33 Omega)^2)
    peak = s.Fm + lr.of("p")[0] * math.hypot(1, 2 * s.zeta33 * OMEGA)
    assert m["mesh_force_peak"] == pytest.approx(peak, rel=sampling + 1e-9)
    assert m["dynamic_factor"] == pytest.approx(m["mesh_force_peak"] / s.Fm, rel=1e-14)
    # physical units: b_c = 0.1 mm, k_h = 2e8 N/m (section 5.3)
    assert m["p_a_um"] == pytest.approx(m["p_a"] * 100.0, rel=1e-12)
    assert m["mesh_force_peak_N"] == pytest.approx(m["mesh_force_peak"] * 2e8 * 1e-4, rel=1e-9)


def test_measures_without_scale_are_nan_and_need_dense():
    s = geardyn.GearRotorSystem(Fm=0.1, Fah=0.05, bh=1.0)
    tr = simulate(s, 1.0, periods=4, transient=10, method="exact", save=16)
    m = measures(tr)
    assert math.isnan(m["p_a_um"]) and math.isnan(m["mesh_force_peak_N"])
    assert m["p_a"] > 0
    with pytest.raises(GeardynError, match=r"dense samples; simulate with save="):
        measures(simulate(s, 1.0, periods=4, method="exact", save=None, transient=0))


def test_default_simulate_result_serves_measures_and_classify_like_the_cli():
    """save="auto" and tangent="auto": 64 samples per period and the Jacobians, as the CLI."""
    from geardyn.integrate.simulate import AUTO_PER_PERIOD, AUTO_PERIODS

    s = geardyn.preset("fig17")
    tr = simulate(s, 1.4, periods=200, transient=1000)
    assert tr.dense.shape == (200 * AUTO_PER_PERIOD, 6) and tr.jacobians.shape == (200, 6, 6)
    cli = simulate(s, 1.4, periods=200, transient=1000, save=64, tangent=True)
    assert measures(tr) == measures(cli)
    st = geardyn.classify(tr)
    assert st.kind == "chaotic" and st.lyapunov > 0
    assert st.lyapunov == geardyn.classify(cli).lyapunov
    # beyond AUTO_PERIODS neither is kept, and measures names the argument to add
    big = simulate(s, 1.4, periods=AUTO_PERIODS + 1, method="exact", transient=0)
    assert big.dense.shape[0] == 0 and (big.jacobians is None or len(big.jacobians) == 0)
    with pytest.raises(GeardynError, match=r"save=SaveAt\(per_period=N\)"):
        measures(big)


# -- contact regimes -----------------------------------------------------------------------------
def _events(rows):
    dt = np.dtype([("t", "f8"), ("element", "i8"), ("from_zone", "i8"), ("to_zone", "i8")])
    return np.array(rows, dtype=dt)


def test_regime_fractions_are_exact_from_event_times():
    ev = _events([(1.0, 0, 1, 0), (1.5, 0, 0, -1), (2.0, 0, -1, 0), (2.5, 0, 0, 1),
                  (3.2, 1, 1, 0), (3.7, 1, 0, 1)])  # fmt: skip
    r0, r1, r2 = regimes_from_events(ev, n_elements=3, t0=0.0, t1=4.0, zone0=[1, 1, -1],
                                     drive=[1, 1, -1], periods=2)  # fmt: skip
    assert r0.regime == "double-sided impact"
    assert (r0.drive, r0.free, r0.back) == (2.5 / 4, 1.0 / 4, 0.5 / 4)
    assert r0.impacts_per_period == 1.0 and r0.back_impacts_per_period == 0.5
    assert r1.regime == "single-sided impact" and r1.free == 0.5 / 4
    assert r2.regime == "no impact" and r2.drive == 1.0 and r2.switches == 0


def test_drive_sides_follow_the_static_deflection():
    # K^-1 F0 with F0 = (0, 0, Fm): f_p = Fm > 0, y_g1 = -k13 Fm / k11 < 0, y_g2 > 0
    assert drive_sides(geardyn.preset("fig17")) == [-1, 1, 1]


def test_fig17_contact_regime_matches_dense_samples(fig17_traj):
    tr = fig17_traj[1.5]
    regs = contact_regimes(tr)
    assert list(regs) == ["p"]  # linear bearings have no clearance
    r = regs["p"]
    assert r.regime == "single-sided impact" and r.back == 0.0
    assert r.impacts_per_period == 1.0  # one tooth separation per period (period-one)
    assert r.drive + r.free == pytest.approx(1.0, abs=1e-14)
    # independent check on the dense samples: the fraction with |p| <= b_h is the free
    # fraction to within the sampling resolution (2 switches per period, 128 samples)
    free_dense = np.mean(np.abs(tr.p) <= tr.system.bh)
    assert free_dense == pytest.approx(r.free, abs=2 / 128)


# -- figure and command --------------------------------------------------------------------------
@pytest.mark.parametrize("omega, n", [(1.5, 1), (1.48, 2)])
def test_poincare_panel_of_a_period_n_orbit_shows_n_points_in_the_orbits_region(fig17_traj,
                                                                                 omega, n):
    """The Poincare points of a period-n orbit agree to round-off; the panel spans the
    orbit (the phase plane's region), not the 1e-13 spread of the points."""
    from geardyn.plot.trajectory import plot_trajectory

    tr = fig17_traj[omega]
    fig = plot_trajectory(tr)
    ax = fig.axes[2]
    assert "Poincaré map" in ax.get_title()
    span = ax.get_xlim()[1] - ax.get_xlim()[0]
    assert span >= 0.9 * np.ptp(tr.p)
    pts = np.unique(np.round(tr.poincare[:, tr.state_names.index("p")] / span, 6))
    assert len(pts) == n  # n points at the panel's resolution, not a cloud


def test_plot_trajectory_layout(fig17_traj, tmp_path):
    from geardyn.plot.trajectory import plot_trajectory

    fig = plot_trajectory(fig17_traj[1.48])
    assert len(fig.axes) == 12  # 3 coordinates x (time, phase, Poincare, spectrum)
    assert "subharmonic, period 2" in fig._suptitle.get_text()
    fig.savefig(tmp_path / "f.png")
    assert (tmp_path / "f.png").stat().st_size > 10_000
    with pytest.raises(ParameterError, match="observables"):
        plot_trajectory(fig17_traj[1.48], observables=("q",))


def test_simulate_command_prints_class_and_writes_netcdf(tmp_path):
    import xarray as xr

    from geardyn.cli.simulate_cmd import simulate_cmd

    out, png = tmp_path / "t.nc", tmp_path / "t.png"
    r = CliRunner().invoke(simulate_cmd, ["fig17", "--omega", "1.48", "--transient", "2000",
                                          "--periods", "40", "--out", str(out), "--plot",
                                          str(png)])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "class: (iii) subharmonic, period 2" in r.output
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        assert ds.sizes["period"] == 40 and ds.sizes["time"] == 40 * 64
        assert list(ds["state"].values) == list(geardyn.preset("fig17").state_names)
        assert ds.attrs["param_Fm"] == 0.1 and ds.attrs["omega"] == 1.48
        assert ds.attrs["class_kind"] == "subharmonic" and ds.attrs["class_period"] == 2
        assert ds["jacobians"].shape == (40, 6, 6)
    assert png.stat().st_size > 10_000


def test_simulate_command_errors():
    from geardyn.cli.simulate_cmd import simulate_cmd

    r = CliRunner().invoke(simulate_cmd, ["fig17", "--omega", "1.5", "--dense", "2"])
    assert r.exit_code == 2 and "--dense must be >= 4" in r.output
    r = CliRunner().invoke(simulate_cmd, ["no-such-preset", "--omega", "1.5"])
    assert isinstance(r.exception, ParameterError) and "no-such-preset" in str(r.exception)


def test_measures_and_dte_sections_take_a_multi_harmonic_te():
    """A second TE harmonic of zero amplitude is the scalar model (on the RK solver, which
    takes a multi-harmonic Fah): same measures, same DTE on the Poincare section."""
    s1 = geardyn.preset("fig17").replace(Fah=0.05, phi_h=0.3)
    s2 = s1.replace(Fah=(0.05, 0.0), phi_h=(0.3, 0.9))
    kw = dict(periods=16, transient=300, method="rk", rtol=1e-11, atol=1e-13)
    m1 = measures(simulate(s1, 1.5, **kw))
    m2 = measures(simulate(s2, 1.5, **kw))
    for k in ("p_a", "dte_a", "p_h1", "p_h1_phase", "dte_h1_phase", "dynamic_factor"):
        assert m2[k] == pytest.approx(m1[k], rel=1e-7, abs=1e-9), k
    w = np.array([1.45, 1.5])
    d1, d2 = (geardyn.sweep(s, w, transient=200, periods=8, method="rk", progress=False)
              .poincare("dte") for s in (s1, s2))  # fmt: skip
    np.testing.assert_allclose(d2, d1, atol=1e-7)
