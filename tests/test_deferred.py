"""Issue 21 item 5: the default simulate call costs what the lean call costs. On the exact
solver, save="auto" / tangent="auto" leave the dense samples and Jacobians to the first access
(the kept window re-run from the same start); they equal an eager run's bit for bit."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import geardyn as gd

CASES = [("fig17", 1.40), ("fig17", 1.30), ("fig4", 1.15), ("fig10", 0.42),
         ("mesh-3dof-rectangular", 1.4)]  # fmt: skip
FIELDS = ("poincare", "final_state", "events", "t", "dense", "jacobians", "monodromy")


def _eager(system, omega, **kw):
    return gd.simulate(system, omega, save=gd.SaveAt(per_period=64), tangent=True, **kw)


@pytest.mark.parametrize("name, omega", CASES)
def test_deferred_fields_equal_the_eager_run_bit_for_bit(name, omega):
    s = gd.preset(name)
    lazy = gd.simulate(s, omega, periods=48, transient=60)
    assert lazy.method == "exact" and lazy.deferred
    eager = _eager(s, omega, periods=48, transient=60)
    for f in FIELDS:
        assert np.array_equal(getattr(lazy, f), getattr(eager, f)), f
    assert not lazy.deferred
    assert gd.classify(lazy).to_dict() == gd.classify(eager).to_dict()


def test_pickle_carries_the_samples_and_rk_and_explicit_settings_are_eager():
    s = gd.preset("fig17")
    lazy = gd.simulate(s, 1.40, periods=16, transient=20)
    back = pickle.loads(pickle.dumps(lazy))
    assert not back.deferred and back.dense.shape == (16 * 64, 6)
    assert np.array_equal(back.jacobians, _eager(s, 1.40, periods=16, transient=20).jacobians)
    assert not gd.simulate(s, 1.40, periods=16, transient=20, method="rk").deferred
    assert not gd.simulate(s, 1.40, periods=16, transient=20, save=64).deferred
    assert not gd.simulate(s, 1.40, periods=16, transient=20, tangent=True).deferred
    # nothing to defer: no dense samples and no tangent by default past AUTO_PERIODS
    from geardyn.integrate.simulate import AUTO_PERIODS

    big = gd.simulate(gd.preset("fig4"), 1.15, periods=AUTO_PERIODS + 1, transient=0)
    assert not big.deferred and big.dense.shape == (0, 4) and big.jacobians is None


def test_a_failed_deferred_run_gives_the_samples_of_the_eager_failure():
    s = gd.preset("fig17")
    with pytest.raises(gd.SimulationError) as e:
        gd.simulate(s, 1.40, periods=64, transient=20, max_events=30)
    lazy = e.value.trajectory
    eager = gd.simulate(s, 1.40, periods=64, transient=20, max_events=30, throw=False,
                        save=gd.SaveAt(per_period=64), tangent=True)  # fmt: skip
    assert not lazy.ok and lazy.status == eager.status
    for f in FIELDS:
        assert np.array_equal(getattr(lazy, f), getattr(eager, f)), f


@pytest.mark.parametrize("first", ["jacobians", "monodromy", "t", "dense"])
def test_any_deferred_field_first_fills_them_all(first):
    s = gd.preset("fig17")
    lazy = gd.simulate(s, 1.40, periods=8, transient=20)
    eager = _eager(s, 1.40, periods=8, transient=20)
    assert np.array_equal(getattr(lazy, first), getattr(eager, first))
    assert not lazy.deferred and lazy.jacobians.shape == (8, 6, 6)


def test_unknown_attributes_still_raise():
    tr = gd.simulate(gd.preset("fig17"), 1.40, periods=4, transient=4)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        tr.nope  # noqa: B018
    assert tr.deferred
