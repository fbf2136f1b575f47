"""Sweeps (up/down with jumps, any parameter, failed points), bifurcation diagrams, regime maps,
their datasets and figures (geardyn.study, geardyn.plot.response)."""

import math

import numpy as np
import pytest
import xarray as xr

import geardyn
from geardyn._validate import ParameterError
from geardyn.analysis import CLASSES, MEASURE_NAMES, classify, measures
from geardyn.integrate import Status
from geardyn.study import Settings, bifurcation_diagram, regime_map, sweep

FAST = dict(transient=200, periods=50, per_period=64, workers=1, progress=False)
# Fig. 6(a): 2-DOF, bearing clearance bb2 = 1, first peak near omega_I = 0.437 (section 4.4)
W6 = np.round(np.arange(0.30, 0.561, 0.02), 2)


@pytest.fixture(scope="module")
def fig6a_sweep():
    return sweep(geardyn.preset("fig6a"), omega=W6, direction="both", **FAST)


def test_up_down_hysteresis_at_the_first_peak(fig6a_sweep):
    sw = fig6a_sweep
    up, down = sw.measure("y_g2a", "up"), sw.measure("y_g2a", "down")
    band = sw.hysteresis("y_g2a")
    # two coexisting period-one solutions below the linear peak: the down sweep stays on the
    # large-amplitude (contact-losing) branch, the up sweep on the small one
    assert band.any() and np.all((W6[band] > 0.35) & (W6[band] < 0.43))
    assert np.all(down[band] > 2 * up[band])
    # outside the band both sweeps reach the same, unique attractor
    out = ~band
    np.testing.assert_allclose(up[out], down[out], rtol=1e-6)
    kinds_down = sw.kinds("down")
    assert set(kinds_down[band]) == {"period-one-nonharmonic"}
    jumps = sw.jumps("y_g2a")
    assert {j.direction for j in jumps} == {"up", "down"}
    for j in jumps:
        assert (j.after > j.before) if j.direction == "up" else (j.after < j.before)
        assert j.at[0] > j.at[1] if j.direction == "down" else j.at[0] < j.at[1]


def test_no_contact_points_match_the_linear_model(fig6a_sweep):
    # y_g2 never reaches the clearance at the ends of the range: the system is linear there,
    # so the amplitude is the linear response |X| (eqs. 9-10) to the sampling bound of the
    # half-range measure, 1 - cos(pi/64) = 1.2e-3 (measures.py)
    sw = fig6a_sweep
    lin = geardyn.linear_response(sw.system, W6).of("y_g2")
    harmonic = (sw.kinds("up") == "harmonic") & (sw.data["switches"][0] == 0)
    assert harmonic.sum() >= 5
    y = sw.measure("y_g2a", "up")[harmonic]
    rel = (lin[harmonic] - y) / lin[harmonic]
    assert np.all(rel >= -1e-9) and np.all(rel <= 1 - math.cos(math.pi / 64) + 1e-9)


def test_cold_sweep_is_one_task_per_point_and_direction_independent():
    s = geardyn.preset("fig6a")
    sw = sweep(s, omega=[0.36, 0.4, 0.44], warm_start=False, direction="both", **FAST)
    assert sw.stats["tasks"] == 3 and sw.stats["points_computed"] == 3
    np.testing.assert_array_equal(sw.data["measures"][0], sw.data["measures"][1])
    # a cold point is exactly simulate() from zeros
    tr = geardyn.simulate(s, 0.4, periods=50, transient=200, save=64, tangent=True)
    m = measures(tr)
    got = sw.data["measures"][0, 1]
    assert [m[k] for k in MEASURE_NAMES if not math.isnan(m[k])] == [
        got[i] for i, k in enumerate(MEASURE_NAMES) if not math.isnan(m[k])
    ]
    assert CLASSES[sw.data["kind"][0, 1]] == classify(tr).kind


def test_sweep_of_a_system_parameter():
    s = geardyn.preset("fig6a")
    Fm = [0.6, 1.0, 1.4]
    sw = sweep(s, omega=0.4, Fm=Fm, warm_start=False, direction="up", **FAST)
    assert sw.parameter == "Fm" and sw.fixed == {"omega": 0.4}
    assert [x.Fm for x in sw.systems] == Fm
    for i, f in enumerate(Fm):
        tr = geardyn.simulate(s.replace(Fm=f), 0.4, periods=50, transient=200, save=64,
                              tangent=True)  # fmt: skip
        assert sw.measure("p_mean")[i] == measures(tr)["p_mean"]
    # the mean mesh deflection follows the load: p_mean = Fm for this contact regime
    assert np.all(np.diff(sw.measure("p_mean")) > 0)


def test_derived_parameter_k_hat_sets_both_bearing_stiffnesses():
    s = geardyn.preset("fig19a")  # k-hat = 1
    sw = sweep(s, omega=0.5, k_hat=[1.0, 5.0], warm_start=False, direction="up",
               transient=50, periods=16, workers=1, progress=False)  # fmt: skip
    assert [(x.kappa11, x.kappa22) for x in sw.systems] == [(0.25, 0.25), (1.25, 1.25)]
    assert sw.systems[1] == geardyn.preset("fig19b").replace(Fm=s.Fm)  # same model as k-hat=5


def test_failed_point_is_a_status_not_an_abort():
    # the transients from rest switch contact about 10 times; a budget of 100 switches
    # lets them finish, while the point on the impacting branch (2 switches per period over
    # 250 periods) exhausts it
    s = geardyn.preset("fig6a")
    sw = sweep(s, omega=[0.3, 0.42, 0.6], direction="up", workers=1, progress=False,
               settings=Settings(transient=200, periods=50, max_events=100))  # fmt: skip
    st = sw.data["status"][0]
    assert st.tolist() == [Status.SUCCESS, Status.MAX_EVENTS, Status.SUCCESS]
    assert np.isnan(sw.measure("p_a")[1]) and sw.kinds()[1] == "undetermined"
    assert "max_events" in sw.reason[0, 1]
    assert sw.ok[0].tolist() == [True, False, True] and sw.counts()["up"]["failed"] == 1
    ds = sw.to_xarray()
    assert "MAX_EVENTS" in ds["status"].attrs["flag_meanings"].split()


def test_dataset_round_trips_through_netcdf(fig6a_sweep, tmp_path):
    ds = fig6a_sweep.to_xarray()
    assert dict(ds.sizes) == {"direction": 2, "omega": W6.size, "sample": 50, "state": 6}
    for k in MEASURE_NAMES:
        assert ds[k].dims == ("direction", "omega")
    for k, v in fig6a_sweep.system.parameters().items():
        assert ds.attrs[f"param_{k}"] == v
    assert ds.attrs["geardyn_version"] == geardyn.__version__
    assert ds.attrs["setting_transient"] == 200 and ds.attrs["swept"] == "omega"
    meanings = ds["class"].attrs["flag_meanings"].split()
    assert meanings == [c.replace(" ", "_") for c in CLASSES]
    f = tmp_path / "sweep.nc"
    ds.to_netcdf(f, engine="h5netcdf")
    with xr.open_dataset(f, engine="h5netcdf") as back:
        assert back.load().identical(ds)


def test_bad_sweep_calls_are_refused_before_running():
    s = geardyn.preset("fig6a")
    with pytest.raises(ParameterError, match="exactly one parameter must be given an array"):
        sweep(s, omega=[0.3, 0.4], Fm=[1, 2], progress=False)
    with pytest.raises(ParameterError, match="exactly one parameter .* none"):
        sweep(s, omega=0.3, progress=False)
    with pytest.raises(ParameterError, match="cannot vary parameter 'Fx'; allowed: omega"):
        sweep(s, omega=0.3, Fx=[1, 2], progress=False)
    with pytest.raises(ParameterError, match="sweeping `Fm` needs a fixed `omega`"):
        sweep(s, Fm=[1, 2], progress=False)
    with pytest.raises(ParameterError, match="`omega` values must be > 0"):
        sweep(s, omega=[-0.1, 0.3], progress=False)
    with pytest.raises(ParameterError, match="`zeta22` must be >= 0"):
        sweep(s, omega=0.3, zeta22=[-0.1, 0.1], progress=False)
    with pytest.raises(ParameterError, match="`direction` must be one of"):
        sweep(s, omega=[0.3, 0.4], direction="sideways", progress=False)
    with pytest.raises(ParameterError, match="`y0` must be 4 finite numbers"):
        sweep(s, omega=[0.3, 0.4], y0=[0, 0], progress=False)


def test_bifurcation_diagram_of_the_period_doubling_route():
    # Fig. 17 from zero initial conditions: period one at 1.5, two at 1.48, four at 1.44
    d = bifurcation_diagram(geardyn.preset("fig17"), "omega", [1.44, 1.48, 1.5],
                            direction="up", warm_start=False, transient=2000, periods=64,
                            workers=1, progress=False)  # fmt: skip
    x, y = d.points("up")
    assert x.size == 3 * 64
    for w, n in ((1.44, 4), (1.48, 2), (1.5, 1)):
        pts = y[x == w]
        distinct = np.unique(np.round(pts / 1e-6)).size
        assert distinct == n
    ds = d.to_xarray()
    assert ds["section"].dims == ("direction", "omega", "sample")
    assert ds.attrs["observable"] == "p"


def test_regime_map_cells_equal_single_point_runs_and_warm_rows_equal_sweeps():
    s = geardyn.preset("fig6a")
    xs, ys = [0.38, 0.42, 0.5], [0.8, 1.0]
    kw = dict(transient=150, periods=40, workers=1, progress=False)
    m = regime_map(s, x=("omega", xs), y=("Fm", ys), **kw)
    assert m.kinds.shape == (2, 3) and m.regime("y_g2").shape == (2, 3)
    assert set(m.regime("p").ravel()) == {"n/a"}  # no backlash in Fig. 6(a)
    for iy, f in enumerate(ys):
        cold = sweep(s, omega=xs, Fm=f, warm_start=False, direction="up", **kw)
        np.testing.assert_array_equal(m.data["measures"][iy], cold.data["measures"][0])
    rows = regime_map(s, x=("omega", xs), y=("Fm", ys), warm_start="rows", **kw)
    warm = sweep(s, omega=xs, Fm=1.0, direction="up", **kw)
    np.testing.assert_array_equal(rows.data["measures"][1], warm.data["measures"][0])
    ds = m.to_xarray()
    assert ds["class"].dims == ("Fm", "omega") and ds.attrs["study_kind"] == "map"
    with pytest.raises(ParameterError, match="`x` and `y` must be different parameters"):
        regime_map(s, x=("omega", xs), y=("omega", ys), progress=False)
    with pytest.raises(ParameterError, match="needs a fixed `omega`"):
        regime_map(s, x=("Fm", xs), y=("k_hat", ys), progress=False)


def test_figures(fig6a_sweep, tmp_path):
    from geardyn.plot.response import plot_bifurcation, plot_regime_map, plot_response

    fig = plot_response(fig6a_sweep, "y_g2a")
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"linear model", "up sweep", "down sweep", "harmonic",
            "period-one non-harmonic"} <= set(labels)  # fmt: skip
    dashed = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(dashed) == 1  # the linear response
    fig.savefig(tmp_path / "r.png")
    s = geardyn.preset("fig6a")
    m = regime_map(s, x=("omega", [0.4, 0.5]), y=("Fm", [1.0]), transient=50, periods=16,
                   workers=1, progress=False)  # fmt: skip
    for layer in ("class", "lyapunov", "regime_y_g2"):
        plot_regime_map(m, layer).savefig(tmp_path / f"{layer}.png")
    with pytest.raises(ParameterError, match="`layer` must be"):
        plot_regime_map(m, "colour")
    d = bifurcation_diagram(s, "omega", [0.4, 0.5], transient=50, periods=16, workers=1,
                            progress=False)  # fmt: skip
    plot_bifurcation(d).savefig(tmp_path / "b.png")


def test_settle_classifies_a_slow_transient_as_a_long_simulation_does():
    # Fig. 18 at Omega_h = 1.3 from rest: the period-one orbit contracts by only ~0.5 % per
    # period (largest exponent -0.005), so after 800 periods the Poincare samples do not yet
    # recur to the classification tolerance and the window reads as quasi-periodic; a
    # 20000-period transient shows the converged motion. Adaptive settling must find it too.
    s, w = geardyn.preset("fig18"), 1.3
    opts = dict(transient=800, periods=256, per_period=32, warm_start=False, workers=1,
                progress=False)  # fmt: skip
    long = classify(geardyn.simulate(s, w, periods=256, transient=20000, save=32, tangent=True))
    fixed = sweep(s, omega=[w], **opts)
    settled = sweep(s, omega=[w], settle=16000, **opts)
    assert fixed.kinds()[0] == "quasi-periodic" and fixed.data["settle_periods"][0, 0] == 0
    assert settled.kinds()[0] == long.kind == "harmonic"
    assert settled.data["period"][0, 0] == long.period == 1
    assert 800 < settled.data["settle_periods"][0, 0] <= 16000
    # a converged point is not integrated further: Fig. 17 at 1.5 (period one, exponent -0.04)
    quick = sweep(geardyn.preset("fig17"), omega=[1.5], settle=16000, **opts)
    assert quick.data["settle_periods"][0, 0] == 0 and quick.kinds()[0] == "harmonic"


def test_settle_is_validated_and_part_of_the_task_fingerprint():
    from geardyn.study._task import Task

    with pytest.raises(ParameterError, match="`settle` must be"):
        Settings(settle=-1)
    # a store must not hand back results computed with another settling cap
    pts = ((geardyn.preset("fig6a"), 0.4, None),)
    assert Task("a", pts, Settings()).fingerprint() != Task("a", pts, Settings(settle=100)) \
        .fingerprint()  # fmt: skip


def test_jumps_of_branches_whose_points_all_failed_are_none():
    """Every point failed (a tiny event budget): no jump, and no All-NaN warning (an error
    under the test settings) from the jump search."""
    from geardyn.study import Settings

    s = Settings(transient=20, periods=8, max_events=1)
    sw = sweep(geardyn.preset("fig17"), omega=[1.4, 1.45, 1.5], direction="both",
               settings=s, workers=1, progress=False)  # fmt: skip
    assert not sw.ok.any()
    assert sw.jumps("p_a") == []
    cold = sweep(geardyn.preset("fig17"), omega=[1.4, 1.45, 1.5], warm_start=False,
                 direction="up", settings=s, workers=1, progress=False)  # fmt: skip
    assert cold.jumps("p_a") == []


def test_the_first_point_of_a_warm_branch_is_settled_like_the_others():
    """The first point of a down sweep starts from rest, not from a neighbour's attractor:
    it settles adaptively, so it agrees with a long run (Fig. 5, exact roller law, Omega
    2.0: 0.0506 after the 300 periods of the others, 0.04933 settled)."""
    s = geardyn.preset("fig5")
    ref = geardyn.measures(geardyn.simulate(s, 2.0, periods=64, transient=8000, save=64))
    sw = sweep(s, omega=[1.9, 2.0], direction="down", classify=False, tangent=False,
               workers=1, progress=False)  # fmt: skip
    first = sw.measure("y_g2a", "down")[-1]  # values ascending: 2.0 is the down start
    assert first == pytest.approx(ref["y_g2a"], rel=1e-4)
    assert sw.data["settle_periods"][0, -1] > 0 and sw.data["settle_periods"][0, 0] == 0
