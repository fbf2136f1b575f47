"""SI both ways (issue 21 item 4): SI inputs swept and mapped, rpm / Hz axes, the physical
scale in every dataset, implausible SI inputs refused, the explorer's SI fields."""

from __future__ import annotations

import numpy as np
import pytest

import geardyn as gd
from geardyn import GearRotorSystem, ParameterError, PhysicalScale
from geardyn.model.si import ImplausibleInputWarning

#: the SI data of the paper's section 3 / 5.3 system, with a load, a TE and 25 teeth
PHYS = dict(m_g1=1.0, m_g2=1.0, I_g1=8e-4, I_g2=8e-4, d_g1=0.08, d_g2=0.08, k_h=2e8,
            k_hat=5.0, zeta_h=0.05, zeta_b1=0.01, zeta_b2=0.01, backlash=2e-4, T_mean=80.0,
            e_amp=5e-6, teeth=25)  # fmt: skip
FAST = dict(transient=20, periods=8, per_period=16, progress=False, workers=1)


@pytest.fixture(scope="module")
def si_system():
    return GearRotorSystem.from_physical(**PHYS)


# -- implausible SI inputs -----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("change", "match"),
    [
        (dict(e_amp=1.0), r"`e_amp` = 1 m is not a transmission error .*plausible: 0 to 1 mm"),
        (dict(e_amp=[5e-6, 2e-3]), r"`e_amp` = 0.002 m is not a transmission error"),
        (dict(backlash=1e-7, e_amp=1e-4), r"`e_amp` = 0.0001 m \(100 um\) is 1e\+03 times the "
         r"backlash 1e-07 m \(0.1 um\); plausible: up to 100 x the backlash"),
        (dict(backlash=0.02), r"`backlash` = 0.02 m is not a backlash .*0 to 10 mm"),
        (dict(clearance2=0.05), r"`clearance2` = 0.05 m is not a bearing clearance"),
        (dict(T_mean=1e5), r"`T_mean` = 100000 N m gives a static mesh deflection .* = "
         r"0.0125 m \(plausible: up to 1 mm"),
    ],
)
def test_implausible_si_inputs_are_refused_with_the_numbers(change, match):
    with pytest.raises(ParameterError, match=match):
        GearRotorSystem.from_physical(**{**PHYS, **change})


def test_strict_false_warns_and_builds():
    with pytest.warns(ImplausibleInputWarning, match=r"`e_amp` = 1 m"):
        s = GearRotorSystem.from_physical(**{**PHYS, "e_amp": 1.0}, strict=False)
    assert s.Fah == pytest.approx(1.0 / 1e-4)
    assert issubclass(ImplausibleInputWarning, gd.GeardynWarning)
    with pytest.raises(ParameterError, match=r"`strict` must be True or False"):
        GearRotorSystem.from_physical(**PHYS, strict="no")


# -- the SI inputs kept, identities unchanged ----------------------------------------------------
def test_scale_keeps_the_si_inputs_outside_equality_hash_and_repr(si_system):
    sc = si_system.scale
    assert sc.si_inputs["T_mean"] == 80.0 and sc.si_inputs["teeth"] == 25
    bare = PhysicalScale(**sc.known())
    assert bare == sc and hash(bare) == hash(sc) and repr(bare) == repr(sc)
    assert "inputs" not in sc.known() and bare.si_inputs == {}


def test_scale_rebuilt_from_attrs(si_system):
    sc = si_system.scale
    attrs = {**sc.to_attrs(), "param_Fm": 1.0, "scale_unknown": 3.0}
    back = PhysicalScale.from_attrs(attrs)
    assert back == sc and isinstance(back.teeth, int)
    assert PhysicalScale.from_attrs({"param_Fm": 1.0}) is None


# -- SI inputs swept and mapped --------------------------------------------------------------
def test_sweep_over_T_mean_rebuilds_with_from_physical(si_system):
    sw = gd.sweep(si_system, omega=1.2, T_mean=[40.0, 80.0, 160.0], direction="up", **FAST)
    want = [GearRotorSystem.from_physical(**{**PHYS, "T_mean": t}) for t in (40.0, 80.0, 160.0)]
    assert sw.systems == want  # the same dimensionless systems, bit for bit
    assert [s.Fm for s in sw.systems] == pytest.approx([0.05, 0.1, 0.2])
    assert [s.scale.F_mean for s in sw.systems] == pytest.approx([1000.0, 2000.0, 4000.0])
    ds = sw.to_xarray()
    np.testing.assert_array_equal(ds["T_mean"].values, [40.0, 80.0, 160.0])
    assert ds["T_mean"].attrs["units"] == "N m"


def test_backlash_sweep_keeps_one_characteristic_length(si_system):
    sw = gd.sweep(si_system, omega=1.2, backlash=[0.0, 2e-4, 4e-4], direction="up", **FAST)
    assert {s.scale.b_c for s in sw.systems} == {1e-4}  # b_c of the base system
    assert [s.bh for s in sw.systems] == pytest.approx([0.0, 1.0, 2.0])
    assert sw.to_xarray()["backlash"].attrs["units"] == "m"


def test_rpm_and_hz_set_omega_with_the_scale(si_system):
    sw = gd.sweep(si_system, rpm=[3000.0, 4000.0], direction="up", **FAST)
    ds = sw.to_xarray()
    assert ds["rpm"].attrs["units"] == "rpm"
    np.testing.assert_allclose(ds["omega"].values, si_system.omega_from_rpm(np.array(
        [3000.0, 4000.0])), rtol=1e-15)  # fmt: skip
    ref = gd.sweep(si_system, omega=ds["omega"].values, direction="up", **FAST)
    np.testing.assert_array_equal(sw.data["poincare"], ref.data["poincare"])
    sh = gd.sweep(si_system, hz=[1250.0, 1250.0 * 4 / 3], direction="up", **FAST)
    np.testing.assert_allclose(sh.to_xarray()["omega"].values, ds["omega"].values, rtol=1e-14)


def test_a_fixed_rpm_stays_a_speed_when_k_h_moves_omega_n(si_system):
    m = gd.regime_map(si_system, ("k_h", [1e8, 2e8]), ("T_mean", [40.0, 80.0]), rpm=3000.0,
                      **FAST)  # fmt: skip
    sw = gd.sweep(si_system, k_h=[1e8, 2e8], rpm=3000.0, direction="up", **FAST)
    w = sw.to_xarray()["omega"].values
    assert w[0] == pytest.approx(w[1] * np.sqrt(2.0))  # omega_n ~ sqrt(k_h)
    assert [s.scale.rpm(x) for s, x in zip(sw.systems, w)] == pytest.approx([3000.0] * 2)
    assert m.to_xarray()["k_h"].attrs["units"] == "N/m"


@pytest.mark.parametrize(
    ("system", "kw", "match"),
    [
        ("fig17", dict(omega=1.2, T_mean=[1.0, 2.0]), r"^`T_mean` needs a system built with "
         r"GearRotorSystem.from_physical\(...\)"),
        ("fig17-fm", dict(rpm=[1000.0, 2000.0]), r"`rpm` needs the tooth count of gear 1 "
         r".* or give the mesh frequency as `hz`"),
        ("bare", dict(hz=[1000.0, 2000.0]), r"`hz` needs a system with a physical scale"),
        ("changed", dict(omega=1.2, backlash=[1e-4, 2e-4]), r"`backlash` needs the SI inputs "
         r"of the system, but it was changed after"),
        ("si", dict(omega=1.2, rpm=3000.0, T_mean=[1.0, 2.0]), r"`rpm` and `omega` both set "
         r"the excitation frequency"),
        ("si", dict(T_mean=[1.0, 2.0]), r"sweeping `T_mean` needs a fixed `omega` \(or `rpm`"),
        ("si", dict(omega=1.2, backlash=[1e-4, 0.02]), r"`backlash` = 0.02 m: `backlash` = "
         r"0.02 m is not a backlash"),
        ("si", dict(rpm=[1e-3, 1.0]), r"`rpm` = 0.001 rpm is omega = .*, outside \[0.0001"),
    ],
)
def test_si_study_refusals(si_system, system, kw, match):
    s = {"si": si_system, "changed": si_system.replace(Fm=0.3),
         "bare": GearRotorSystem(Fm=0.1, bh=1.0)}.get(system)  # fmt: skip
    if s is None:
        s = gd.preset("fig17") if system == "fig17" else gd.preset("fig17").replace(
            scale=PhysicalScale(omega_n=2000.0))  # fmt: skip
    with pytest.raises(ParameterError, match=match):
        gd.sweep(s, direction="up", **FAST, **kw)


def test_unknown_parameter_message_is_short_with_a_did_you_mean(si_system):
    with pytest.raises(ParameterError) as e:
        gd.sweep(si_system, omega=1.2, T_men=[1.0, 2.0], **FAST)
    msg = str(e.value)
    assert msg.startswith("cannot vary parameter 'T_men'; did you mean the parameter `T_mean`?")
    assert len(msg) < 450 and "T_mean, backlash, clearance1, clearance2, e_amp" in msg


# -- the physical scale in every dataset --------------------------------------------------------
def test_a_saved_sweep_converts_back_to_rpm(si_system, tmp_path):
    import xarray as xr

    sw = gd.sweep(si_system, omega=[0.3, 0.4], direction="up", **FAST)
    path = tmp_path / "sweep.nc"
    sw.to_xarray().to_netcdf(path, engine="h5netcdf")
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        scale = PhysicalScale.from_attrs(ds.attrs)
        rpm = scale.rpm(ds["omega"].values)
    assert scale == si_system.scale and scale.teeth == 25
    np.testing.assert_allclose(rpm, si_system.rpm(np.array([0.3, 0.4])), rtol=1e-15)
    assert rpm[0] == pytest.approx(0.3 * si_system.scale.omega_n / (2 * np.pi) * 60 / 25)


def test_every_dataset_stores_the_scale(si_system):
    known = si_system.scale.to_attrs()
    dsets = {
        "map": gd.regime_map(si_system, ("omega", [0.3, 0.4]), ("T_mean", [40.0, 80.0]),
                             **FAST).to_xarray(),  # fmt: skip
        "bifurcation": gd.bifurcation_diagram(si_system, "rpm", [3000.0, 3500.0],
                                              direction="up", **FAST).to_xarray(),
        "trajectory": gd.simulate(si_system, 0.4, periods=4, transient=4).to_xarray(),
        "basins": gd.basins(si_system, 0.4, x=("p", -1.0, 1.0, 2), y=("p_dot", -1.0, 1.0, 2),
                            transient=10, max_periods=40, workers=1,
                            progress=False).to_xarray(),  # fmt: skip
    }
    for kind, ds in dsets.items():
        assert PhysicalScale.from_attrs(ds.attrs) == si_system.scale, kind
        assert {k: ds.attrs[k] for k in known} == known, kind
    assert "scale_b_c" not in gd.sweep(GearRotorSystem(bh=1.0), omega=[0.3, 0.4],
                                       direction="up", **FAST).to_xarray().attrs  # fmt: skip


# -- rpm / Hz axes on the plots -----------------------------------------------------------------
def _secondary(fig):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()  # (laid out and drawn: no warning, no error)
    return fig.axes[0].child_axes


def test_frequency_plots_get_an_rpm_axis(si_system):
    from geardyn.plot import plot_bifurcation, plot_response

    sw = gd.sweep(si_system, omega=[0.3, 0.4], direction="up", **FAST)
    (sec,) = _secondary(plot_response(sw))
    assert "rpm" in sec.get_xlabel()
    lo, hi = sw.values[0], sw.values[-1]
    fig = plot_response(sw)
    (sec,) = _secondary(fig)
    np.testing.assert_allclose(sec.get_xlim(), si_system.rpm(np.array(fig.axes[0].get_xlim())),
                               rtol=1e-12)  # fmt: skip
    assert fig.axes[0].get_xlim()[0] < lo < hi < fig.axes[0].get_xlim()[1]
    bd = gd.bifurcation_diagram(si_system, "omega", [0.3, 0.4], direction="up", **FAST)
    (sec,) = _secondary(plot_bifurcation(bd))
    assert "rpm" in sec.get_xlabel()


def test_plot_axis_hz_without_teeth_omega_over_rpm_and_none_without_scale(si_system):
    from geardyn.plot import plot_response

    no_teeth = GearRotorSystem.from_physical(**{**PHYS, "teeth": None})
    sw = gd.sweep(no_teeth, omega=[0.3, 0.4], direction="up", **FAST)
    (sec,) = _secondary(plot_response(sw))
    assert "Hz" in sec.get_xlabel()
    sw = gd.sweep(si_system, rpm=[3000.0, 3500.0], direction="up", **FAST)
    (sec,) = _secondary(plot_response(sw))
    assert "Omega" in sec.get_xlabel()
    bare = gd.sweep(GearRotorSystem(bh=1.0), omega=[0.3, 0.4], direction="up", **FAST)
    assert _secondary(plot_response(bare)) == []
    assert _secondary(plot_response(gd.sweep(si_system, omega=[0.3, 0.4], direction="up",
                                             **FAST), si_axis=False)) == []  # fmt: skip


# -- the explorer's SI mode ---------------------------------------------------------------------
@pytest.fixture
def web():
    pytest.importorskip("starlette")
    pytest.importorskip("httpx")
    import warnings

    with warnings.catch_warnings():  # starlette >= 1.x would rather have httpx2; httpx works
        warnings.filterwarnings("ignore", message="Using `httpx` with `starlette.testclient`")
        from starlette.testclient import TestClient
    from geardyn.web import create_app

    with TestClient(create_app(warmup=False), base_url="http://127.0.0.1:8765") as c:
        yield c


def test_explorer_si_fields_have_units_teeth_and_bearing(web):
    fields = {f["name"]: f for f in web.get("/api").json()["physical_fields"]}
    assert fields["backlash"]["unit"] == "m" and fields["T_mean"]["unit"] == "N m"
    assert fields["k_h"]["unit"] == "N/m" and fields["I_g1"]["unit"] == "kg m2"
    assert {"teeth", "bearing", "e_amp", "clearance1"} <= set(fields) and "strict" not in fields
    r = web.post("/api/system", json={"physical": {**PHYS, "bearing": "B", "clearance1": 2e-5}})
    assert r.status_code == 200, r.text
    got = r.json()
    assert got["parameters"]["bearing"] == "B" and got["scale"]["teeth"] == 25
    assert got["scale"]["omega_n"] == pytest.approx((2e8 / 0.25) ** 0.5)  # eq. (1e)
    js = web.get("/static/app.js").text
    assert 'teeth: ""' in js and 'bearing: "A"' in js and "physical_fields" in js


def test_explorer_refuses_an_implausible_si_input_naming_it(web):
    r = web.post("/api/system", json={"physical": {**PHYS, "e_amp": 1.0}})
    assert r.status_code == 422 and r.json()["field"] == "e_amp"
    assert "1 m is not a transmission error" in r.json()["error"]
    r = web.post("/api/system", json={"physical": {**PHYS, "strict": False}})
    assert r.status_code == 422 and r.json()["field"] == "strict"
