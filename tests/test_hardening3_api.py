"""Hardening round 3, the Python API: each reproducer of the campaign is refused with one
line naming the field (a ParameterError), or works, and nothing hangs."""

from __future__ import annotations

import time

import numpy as np
import pytest
from click.testing import CliRunner

import geardyn as gd
from geardyn import ParameterError
from geardyn.cli import main

FIG6A = gd.preset("fig6a")


@pytest.mark.parametrize("call", [
    lambda: gd.sweep(FIG6A, omega=[0.4, 0.5], store=5, workers=1, progress=False),
    lambda: gd.basins(FIG6A, 0.5, x=("y_g2", -1, 1, 2), y=("p", -1, 1, 2), store=5,
                      workers=1, progress=False),
    lambda: gd.attractors(FIG6A, omega=[0.5], samples=2, store=5, workers=1, progress=False),
])  # fmt: skip
def test_a_store_that_is_not_a_path_is_named(call):
    with pytest.raises(ParameterError, match=r"`store` must be a directory path .*got int 5"):
        call()


def test_sweep_y0_that_is_not_numbers_is_named():
    with pytest.raises(ParameterError, match=r"`y0` must be 4 finite numbers"):
        gd.sweep(FIG6A, omega=[0.4, 0.5], y0="abc", workers=1, progress=False)
    with pytest.raises(ParameterError, match=r"`y0` must be 4 finite numbers"):
        gd.sweep(FIG6A, omega=[0.4, 0.5], y0=[[1, 2], [3]], workers=1, progress=False)


def test_a_label_is_not_an_override():
    with pytest.raises(ParameterError, match=r"`name` is the preset's label, not a parameter"):
        gd.preset("fig17", name="x")
    with pytest.raises(ParameterError, match=r"`description` is the preset's label"):
        gd.preset("fig17", description="x")
    with pytest.raises(ParameterError) as e:
        gd.preset("fig17", bhh=1.0)
    msg = str(e.value)
    assert "did you mean bh?" in msg and "name" not in msg.split("accepted:")[1].split(", ")
    r = CliRunner().invoke(main, ["simulate", "fig17", "-w", "1.4", "--set", "name=evil",
                                  "--periods", "8"])  # fmt: skip
    assert r.exit_code == 2 and "`name` is the preset's label" in r.output
    assert "Traceback" not in r.output and "internal error" not in r.output


def test_branch_in_fah_of_a_multi_harmonic_te():
    """Continuation in `Fah` with a three-harmonic TE follows harmonic 1 (the others kept):
    it was a TypeError from float(tuple)."""
    s = gd.preset("fig17").replace(Fah=[0.1, 0.05, 0.02], phi_h=[0, 0.5, 1])
    orbit = gd.shoot(s, 1.48, period=1)
    br = gd.continue_branch(orbit, "Fah", 0.2, max_points=3)
    lam = np.asarray(br.values)
    assert br.parameter == "Fah" and lam.size >= 2
    assert lam[0] == pytest.approx(0.1) and np.all(np.diff(lam) > 0)


def test_sweep_fah_of_a_multi_harmonic_te_and_a_typo_hint():
    s = gd.preset("fig17").replace(Fah=[0.1, 0.05], phi_h=[0, 1])
    sw = gd.sweep(s, omega=1.4, Fah=[0.1, 0.2], workers=1, progress=False, periods=8,
                  transient=10)  # fmt: skip
    assert sw.ok.all()
    with pytest.raises(ParameterError, match=r"did you mean the setting `transient`\?"):
        gd.sweep(gd.preset("fig17"), omega=[1.4], transiet=100, workers=1, progress=False)


@pytest.mark.parametrize("args, match", [
    ((1 + 1e-15, 9e14), r"`contact_ratio` must be in \[1.001, 1.999\]"),
    ((1.9995, 0.1), r"`contact_ratio` must be in \[1.001, 1.999\]"),
    ((1.05, 11.0), r"`amplitude` must be <= 10"),
])  # fmt: skip
def test_rectangular_stiffness_bounds(args, match):
    with pytest.raises(ParameterError, match=match):
        gd.MeshStiffness.rectangular(*args)


def test_fourier_stiffness_summing_past_one_is_accepted_as_documented():
    ks = gd.MeshStiffness.fourier([0.5, 0.5])
    assert ks.minimum() > 0.4
    assert "fourier([0.5, 0.5])" in gd.MeshStiffness.fourier.__doc__


def test_parametric_stability_checks_omega_and_its_work():
    s = gd.preset("fig17").replace(mesh_stiffness=gd.MeshStiffness.fourier([0.1]))
    t0 = time.monotonic()
    with pytest.raises(ParameterError, match=r"`omega` must be in \[0.0001, 10000\]"):
        gd.parametric_stability(s, [1e-300], [0.1, 0.2], steps=64)
    with pytest.raises(ParameterError, match=r"monodromy steps exceed"):
        gd.parametric_stability(s, np.linspace(0.1, 3, 100_000), np.linspace(0, 0.2, 100),
                                steps=64)  # fmt: skip
    assert time.monotonic() - t0 < 5


def test_attractors_caps_checked_before_planning():
    t0 = time.monotonic()
    with pytest.raises(ParameterError, match=r"`omega` must hold at most 100,000 values"):
        gd.attractors(gd.preset("fig17"), omega=np.linspace(0.5, 1.5, 100_001), progress=False)
    with pytest.raises(ParameterError, match=r"`omega` x `samples`"):
        gd.attractors(gd.preset("fig17"), omega=np.linspace(0.5, 1.5, 2000), progress=False)
    assert time.monotonic() - t0 < 5


def test_basin_files_are_identical_on_one_and_two_workers():
    """Fig. 4 at 1.15 (a harmonic orbit and a period-three one): the cells are shared
    differently between the workers, so the period-three orbit was first met at another
    phase, its points cyclically shifted and 2e-13 apart; each orbit is now shot again from
    its canonical point, so the datasets are the same."""
    kw = dict(x=("p", -6, 6, 8), y=("p_dot", -6, 6, 8), progress=False)
    one = gd.basins(gd.preset("fig4"), 1.15, workers=1, **kw).to_xarray()
    two = gd.basins(gd.preset("fig4"), 1.15, workers=2, **kw).to_xarray()
    drop = [k for k in one.attrs if "time" in k or k.endswith("_s") or "worker" in k]
    for ds in (one, two):
        for k in drop:
            ds.attrs.pop(k, None)
    assert sorted(one.data_vars) == sorted(two.data_vars)
    # (``periods``, the work per cell, depends on which attractors were known when a cell
    # ran, so on the schedule: a cost, not a result)
    def same(a, b):
        return np.array_equal(a, b, equal_nan=a.dtype.kind in "fc")

    bad = [name for name in one.data_vars
           if name != "periods" and not same(one[name].values, two[name].values)]
    assert not bad, bad
