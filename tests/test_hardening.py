"""Reproducers of issue 12 (hardening of the Python API and the kernels), one per class.

Each failed on the code before the fix: a traceback that is not a GeardynError, a hang, or
a silent SUCCESS on nonsense input.
"""

from __future__ import annotations

import numpy as np
import pytest

import geardyn as gd
from geardyn import GearRotorSystem, ParameterError, Status
from geardyn._validate import LIMITS, set_limits

G = GearRotorSystem.from_dimensionless


@pytest.fixture(scope="module")
def fig17():
    return gd.preset("fig17")


# -- constructors --------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"Fm": 10**400}, r"`Fm` must be finite"),
        ({"Fm": np.bool_(True)}, r"`Fm` must be a real number"),
        ({"Fm": np.str_("1")}, r"`Fm` must be a real number"),
        ({"Fm": np.complex128(1)}, r"`Fm` must be a real number"),
        ({"Fm": True}, r"`Fm` must be a real number"),
        ({"kappa11": 1e300}, r"`kappa11` must be in \[-1e\+06, 1e\+06\]"),
        ({"clamp": 5}, r"`clamp` must be a tuple"),
        ({"clamp": (5,)}, r"`clamp` may contain only"),
        ({"name": 3}, r"`name` must be a string"),
    ],
)
def test_constructor_refuses(kw, match):
    with pytest.raises(ParameterError, match=match):
        G(**kw)


def test_numpy_scalars_accepted_like_python_ones():
    s = G(Fm=np.float64(0.5), bh=np.float32(1.0), kappa11=np.int64(1))
    assert s == G(Fm=0.5, bh=1.0, kappa11=1)
    assert type(s.Fm) is float


def test_replace_and_from_physical_refuse(fig17):
    with pytest.raises(ParameterError, match=r"`bh` must be a real number"):
        fig17.replace(bh=np.str_("1"))
    phys = dict(m_g1=1.0, m_g2=1.0, I_g1=8e-4, I_g2=8e-4, d_g1=0.08, d_g2=0.08, k_h=2e8,
                k_hat=1.0, backlash=2e-4)  # fmt: skip
    assert GearRotorSystem.from_physical(**phys).bh == pytest.approx(1.0)
    with pytest.raises(ParameterError, match=r"`k_h` must be finite"):
        GearRotorSystem.from_physical(**{**phys, "k_h": 10**400})
    with pytest.raises(ParameterError, match=r"overflow or underflow"):
        GearRotorSystem.from_physical(**{**phys, "k_h": 1e300, "I_g1": 1e-300})


# -- simulate: arguments -------------------------------------------------------------------
@pytest.mark.parametrize(
    ("kw", "match"),
    [
        ({"y0": "abc"}, r"`y0` must be an array of numbers"),
        ({"y0": [1.0, 2.0]}, r"`y0` must have shape \(6,\)"),
        ({"y0": [np.nan] * 6}, r"`y0` must be finite"),
        ({"periods": 2**63}, r"`periods` must be <= 1,000,000 .*set_limits\(periods="),
        ({"transient": 2**63}, r"`transient` must be <= 100,000,000"),
        ({"save": 10**12}, r"`save` must be <= 4,096 .*set_limits\(per_period="),
        ({"save": 4096, "periods": 10**5}, r"dense samples must be <= 10,000,000"),
        ({"rtol": 10, "atol": 1e3}, r"`rtol` must be in \[1e-14, 0.01\] \(got 10\)"),
        ({"atol": 1e3}, r"`atol` must be in"),
        ({"periods": 2.5}, r"`periods` must be an integer"),
        ({"periods": np.str_("3")}, r"`periods` must be an integer"),
        ({"tangent": "yes"}, r"`tangent` must be True, False or 'auto'"),
        ({"method": np.array(["rk"])}, r"`method` must be one of"),
        ({"max_steps": 0}, r"`max_steps` must be an integer >= 1"),
    ],
)
def test_simulate_refuses(fig17, kw, match):
    kw = {"periods": 1, "transient": 0, **kw}
    with pytest.raises(ParameterError, match=match):
        gd.simulate(fig17, 1.4, **kw)


@pytest.mark.parametrize("omega", [1e300, 1e-320, 1e-5, 2e4])
def test_simulate_omega_bounds(fig17, omega):
    with pytest.raises(ParameterError, match=r"`omega` must be in \[0.0001, 10000\]"):
        gd.simulate(fig17, omega, periods=1, transient=0)


def test_simulate_omega_at_the_bounds_works(fig17):
    for w in (1e-4, 1e4):
        for method in ("exact", "rk"):
            tr = gd.simulate(fig17, w, periods=1, method=method, throw=False, transient=0)
            assert tr.ok or tr.status in Status
            assert np.all(np.isfinite(tr.final_state))


def test_numpy_integers_and_integral_floats_accepted(fig17):
    tr = gd.simulate(fig17, np.float64(1.4), periods=np.int64(2), save=np.int32(8), transient=3.0)
    assert tr.ok and tr.dense.shape == (16, 6)


def test_limits_can_be_raised(fig17):
    with set_limits(periods=5):
        with pytest.raises(ParameterError, match=r"`periods` must be <= 5"):
            gd.simulate(fig17, 1.4, periods=6, transient=0)
    assert LIMITS["periods"] == 10**6


# -- simulate: numerical failures are statuses ------------------------------------------------
def test_rk_tangent_tiny_error_estimate_is_not_a_zero_division():
    # was ZeroDivisionError from the RK kernel's error norm (at Omega 1e-5; 1e-4 now the bound)
    tr = gd.simulate(G(Fm=0.5), 1e-4, periods=1, tangent=True, method="rk", throw=False,
                     transient=0)
    assert tr.ok and np.all(np.isfinite(tr.monodromy))


@pytest.mark.parametrize("method", ["rk", "exact"])
def test_runaway_initial_state_is_a_status(fig17, method):
    # the roller bearing with RK never returned (NaN step size); exact: RUNAWAY already
    s = fig17.replace(bearing="roller", bb1=0.5, bb2=0.5) if method == "rk" else fig17
    tr = gd.simulate(s, 1.0, periods=1, method=method, y0=np.full(6, 1e300), throw=False,
                     transient=0)
    assert tr.status == Status.RUNAWAY and tr.n_periods == 0
    with pytest.raises(gd.SimulationError, match="diverged"):
        gd.simulate(s, 1.0, periods=1, method=method, y0=[1e300] * 6, transient=0)


def test_max_steps_is_public_and_ends_as_a_status(fig17):
    tr = gd.simulate(fig17, 1.4, periods=3, method="rk", max_steps=20, throw=False, transient=0)
    assert tr.status == Status.MAX_STEPS and "max_steps" in tr.message
    assert tr.settings["max_steps"] == 20


# -- classify, shoot, solve_hb, continue_branch ------------------------------------------------
def test_classify_refuses_non_trajectory_and_bad_options(fig17):
    with pytest.raises(ParameterError, match=r"`trajectory` must be a Trajectory"):
        gd.classify(None)
    failed = gd.simulate(fig17, 1.4, periods=3, method="rk", max_steps=20, throw=False, transient=0)
    with pytest.raises(ParameterError, match=r"`tol` must be"):
        gd.classify(failed, tol=-1)  # was not validated when the trajectory failed
    with pytest.raises(ParameterError, match=r"`max_period` must be <="):
        gd.classify(failed, max_period=2**63)


def test_shoot_refuses(fig17):
    with pytest.raises(ParameterError, match=r"`system` must be a GearRotorSystem"):
        gd.shoot(None, 1.48, y0=np.zeros(6))
    with pytest.raises(ParameterError, match=r"`max_iter` must be an integer >= 1 \(got 2.5\)"):
        gd.shoot(fig17, 1.48, max_iter=2.5)
    with pytest.raises(ParameterError, match=r"`tol` must be finite"):
        gd.shoot(fig17, 1.48, period=2, tol=float("inf"))  # was "ok" 2.64 off the orbit
    with pytest.raises(ParameterError, match=r"`y0` must be an array of numbers"):
        gd.shoot(fig17, 1.48, y0="abc")


def test_solve_hb_refuses(fig17):
    with pytest.raises(ParameterError, match=r"`system` must be a GearRotorSystem \(got str\)"):
        gd.solve_hb("fig17", 1.48)
    with pytest.raises(ParameterError, match=r"`harmonics` must be <= 200 .*set_limits"):
        gd.solve_hb(fig17, 1.48, harmonics=3000)  # hung
    with pytest.raises(ParameterError, match=r"`tol` must be finite"):
        gd.solve_hb(fig17, 1.48, tol=float("inf"))  # was SUCCESS with residual 0.045
    with pytest.raises(ParameterError, match=r"`y0` must be an array of numbers"):
        gd.solve_hb(fig17, 1.48, y0="abc")


def test_describing_function_refuses():
    s = G(clamp=("y_g1",), bb2=1.0, Fah=0.1, Fm=0.1)
    with pytest.raises(ParameterError, match=r"`omega` must be"):
        gd.hb.describing_function(s, [1.0, float("nan")])
    with pytest.raises(ParameterError, match=r"`n_scan` must be <="):
        gd.hb.describing_function(s, 1.0, n_scan=10**9)


def test_continue_branch_refuses(fig17):
    sol = gd.solve_hb(G(Fah=0.1, Fm=0.5, bh=1.0), 0.9, harmonics=3)
    with pytest.raises(ParameterError, match=r"`stop` must be finite"):
        gd.continue_branch(sol, "omega", float("nan"))  # was SUCCESS (reached the stop)
    with pytest.raises(ParameterError, match=r"`start` must be"):
        gd.continue_branch(None, "omega", 1.0)
    with pytest.raises(ParameterError, match=r"`max_iter` must be an integer"):
        gd.continue_branch(sol, "omega", 1.0, max_iter=2.5)
    with pytest.raises(ParameterError, match=r"`parameter` must be"):
        gd.continue_branch(sol, np.array(["omega"]), 1.0)
    with pytest.raises(ParameterError, match=r"`max_points` must be <="):
        gd.continue_branch(sol, "omega", 1.0, max_points=2**63)


def test_check_array_formats_its_value_only_for_a_message():
    """A valid array passes without being printed (the repr of the dense samples of a
    trajectory cost more than the whole analysis of a sweep point)."""
    from geardyn._validate import check_array

    class Loud(list):
        def __repr__(self):
            raise AssertionError("repr of a valid value")

    out = check_array("x", Loud([1.0, 2.0]))
    assert out.tolist() == [1.0, 2.0]
    a = np.ones((4, 3))
    assert check_array("dense", a) is a  # float64 passes as it is, not copied


def test_statuses_print_as_their_names_and_compare_as_codes():
    tr = gd.simulate(gd.preset("fig17"), 1.5, periods=2, save=None, tangent=False, transient=0)
    assert str(tr.status) == "SUCCESS" and f"{tr.status}" == "SUCCESS" and tr.status == 0
    assert f"{tr.status:d}" == "0" and f"[{tr.status:>8}]" == "[ SUCCESS]"
    assert str(gd.Status.MAX_ITER) == "MAX_ITER" and str(gd.Status(10)) == "MAX_POINTS"
