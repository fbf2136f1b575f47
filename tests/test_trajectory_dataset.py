"""One trajectory schema: ``Trajectory.to_xarray()``, used by ``geardyn simulate --out``,
``geardyn run`` and ``geardyn paper``, with CF ``units`` and ``long_name`` everywhere."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

import geardyn
from geardyn._io import write_netcdf


@pytest.fixture(scope="module")
def tr():
    return geardyn.simulate(geardyn.preset("fig17"), 1.48, periods=16, transient=200, save=16,
                            tangent=True)  # fmt: skip


def test_to_xarray_holds_the_trajectory_with_cf_attributes(tr, tmp_path):
    ds = tr.to_xarray()
    assert ds["dense"].dims == ("time", "state") and ds.sizes["period"] == 16
    assert list(ds["state"].values) == list(tr.state_names)
    np.testing.assert_array_equal(ds["dense"].values, tr.dense)
    np.testing.assert_array_equal(ds["poincare"].values, tr.poincare)
    np.testing.assert_array_equal(ds["jacobians"].values, tr.jacobians)
    np.testing.assert_array_equal(ds["static_te"].values, tr.static_te)
    assert ds.sizes["event"] == len(tr.events) > 0
    for name in list(ds.variables):
        assert ds[name].attrs.get("units") and ds[name].attrs.get("long_name"), name
    assert ds.attrs["param_bh"] == 1.0 and ds.attrs["omega"] == 1.48
    assert ds.attrs["geardyn_version"] == geardyn.__version__
    f = tmp_path / "t.nc"
    write_netcdf(ds, f)
    with xr.open_dataset(f) as back:
        np.testing.assert_array_equal(back["poincare"].values, tr.poincare)
        assert back["event_to_zone"].attrs["flag_meanings"].startswith("-1=negative")


def test_every_writer_uses_the_one_schema(tr):
    from geardyn.analysis import classify, measures
    from geardyn.paper.studies import trajectory_dataset as paper_dataset
    from geardyn.study._dataset import trajectory_dataset

    base = tr.to_xarray()
    st = classify(tr)
    cli = trajectory_dataset(tr, st, measures(tr))
    paper = paper_dataset(tr, st)
    for ds in (cli, paper):
        assert set(ds.variables) == set(base.variables)
        assert dict(ds.sizes) == dict(base.sizes)
    assert cli.attrs["class_kind"] == "subharmonic" and cli.attrs["class_period"] == 2
    assert cli.attrs["measure_p_a"] == pytest.approx(measures(tr)["p_a"])


def test_sweep_map_and_bifurcation_datasets_carry_cf_attributes():
    s = geardyn.preset("fig6a")
    kw = dict(transient=20, periods=8, progress=False, workers=1)
    sets = [
        geardyn.sweep(s, omega=[0.3, 0.4], **kw).to_xarray(),
        geardyn.regime_map(s, ("omega", [0.3, 0.4]), ("Fm", [0.1, 0.2]), **kw).to_xarray(),
        geardyn.bifurcation_diagram(s, "omega", [0.3, 0.4], **kw).to_xarray(),
    ]
    for ds in sets:
        for name in ds.variables:
            a = ds[name].attrs
            assert a.get("long_name"), name
            if ds[name].dtype.kind not in "USO":  # text has no units in CF
                assert a.get("units"), name
    sw = sets[0]
    assert sw["p_a_um"].attrs["units"] == "um" and sw["p_h1_phase"].attrs["units"] == "rad"
    assert "half peak-to-peak of p" in sw["p_a"].attrs["long_name"]


def _cf_complete(ds):
    for name in ds.variables:
        assert ds[name].attrs.get("long_name"), name
        if ds[name].dtype.kind not in "USO":
            assert ds[name].attrs.get("units"), name


def test_branch_and_describing_function_datasets_carry_cf_attributes():
    orbit = geardyn.shoot(geardyn.preset("fig17"), 1.48, period=2)
    _cf_complete(geardyn.continue_branch(orbit, "omega", 1.47, max_points=4).to_xarray())
    df = geardyn.hb.describing_function(geardyn.preset("fig4"), np.linspace(0.5, 1.5, 5))
    _cf_complete(df.to_xarray())
