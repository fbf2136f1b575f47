"""Issue 15, exact solver: the rectangular mesh stiffness (its switches as time events)
against the SciPy reference and RK; tangent dynamics across the switches against finite
differences; a zero amplitude is today's model bit for bit; the Fourier form is refused."""

import numpy as np
import pytest
from _reference import reference

import geardyn as gd
from geardyn import MeshStiffness
from geardyn._validate import ParameterError

CASES = {
    "backlash": dict(Fm=0.1, bh=1.0),
    "bearing": dict(Fm=0.5, bb1=0.5, bb2=0.3, Fb1=0.05, Fb2=0.02),
    "combined": dict(Fm=0.1, bh=1.0, bb1=0.5, bb2=0.3, Fb1=0.02),
}
#: the elements whose clearances the case must cross (0 y_g1, 1 y_g2, 2 p)
CROSSED = {"backlash": (2,), "bearing": (0, 1), "combined": (0, 1, 2)}
RECT = MeshStiffness.rectangular(1.6, 0.3, phase=0.1)
OMEGA = 0.8
PERIODS = 20


def _system(case, stiffness=RECT, **kw):
    kw = dict(Fah=0.1) | kw
    return gd.GearRotorSystem.from_dimensionless(**CASES[case], mesh_stiffness=stiffness, **kw)


def _period_ends(tr):
    """States at T, 2T, ..., like the reference."""
    return np.vstack([tr.poincare[1:], tr.final_state])


@pytest.mark.parametrize("case", list(CASES))
def test_exact_matches_solve_ivp_reference(case):
    s = _system(case)
    y0 = np.zeros(6)
    tr = gd.simulate(s, OMEGA, periods=PERIODS, y0=y0, transient=0)
    assert tr.method == "exact"  # "auto" picks it for the rectangular form
    ref = reference(s, OMEGA, PERIODS, y0)
    assert np.abs(_period_ends(tr) - ref).max() <= 1e-8
    crossed = np.bincount(tr.events["element"], minlength=3)
    assert all(crossed[i] > 0 for i in CROSSED[case])
    # the stiffness variation matters here: the constant stiffness is far from it
    const = gd.simulate(s.replace(mesh_stiffness=None), OMEGA, periods=PERIODS, y0=y0,
                        method="exact", transient=0)  # fmt: skip
    assert np.abs(const.final_state - ref[-1]).max() > 1e-3


THREE = dict(Fah=(0.1, 0.03, 0.01), phi_h=(0.0, 0.4, 1.1))  # a three-harmonic TE


@pytest.mark.parametrize("stiffness", [None, RECT], ids=["constant", "rectangular"])
@pytest.mark.parametrize("case", list(CASES))
def test_three_harmonic_te_matches_solve_ivp_reference(case, stiffness):
    s = _system(case, stiffness, **THREE)
    y0 = np.zeros(6)
    tr = gd.simulate(s, OMEGA, periods=PERIODS, y0=y0, save=8, transient=0)
    assert tr.method == "exact"
    ref = reference(s, OMEGA, PERIODS, y0)
    assert np.abs(_period_ends(tr) - ref).max() <= 1e-8
    crossed = np.bincount(tr.events["element"], minlength=3)
    assert all(crossed[i] > 0 for i in CROSSED[case])
    # the higher harmonics matter here: the first harmonic alone is far from it
    first = gd.simulate(s.replace(Fah=0.1, phi_h=0.0), OMEGA, periods=PERIODS, y0=y0, transient=0)
    assert np.abs(first.final_state - ref[-1]).max() > 1e-3
    # dense output (the particular solution of every harmonic at the samples) vs RK
    rk = gd.simulate(s, OMEGA, periods=PERIODS, y0=y0, save=8, method="rk", rtol=1e-12,
                     atol=1e-14, transient=0)  # fmt: skip
    assert np.abs(tr.dense - rk.dense).max() <= 1e-8


@pytest.mark.parametrize("phase", [0.0, 0.6, 0.999])
def test_switch_at_the_period_start_and_late_phases(phase):
    """phase 0: a switch to two pairs at every period boundary (t = kT exactly), the level
    is then set at the period start and the carried segment restarted."""
    s = _system("combined", MeshStiffness.rectangular(1.35, 0.5, phase=phase))
    y0 = np.zeros(6)
    tr = gd.simulate(s, OMEGA, periods=PERIODS, y0=y0, method="exact", transient=0)
    assert np.abs(_period_ends(tr) - reference(s, OMEGA, PERIODS, y0)).max() <= 1e-8


@pytest.mark.parametrize("case", list(CASES))
def test_exact_matches_rk_on_the_rectangular_form(case):
    s = _system(case)
    kw = dict(periods=PERIODS, save=8)
    ex = gd.simulate(s, OMEGA, method="exact", **kw, transient=0)
    rk = gd.simulate(s, OMEGA, method="rk", rtol=1e-12, atol=1e-14, **kw, transient=0)
    assert len(ex.events) == len(rk.events) > 0
    assert np.array_equal(ex.events["element"], rk.events["element"])
    assert np.abs(ex.poincare - rk.poincare).max() <= 1e-9
    assert np.abs(ex.dense - rk.dense).max() <= 1e-9
    assert np.abs(ex.events["t"] - rk.events["t"]).max() <= 1e-9


def test_stiffness_not_commensurate_with_the_forcing_period_matches_rk():
    """Torque excitation only: the forcing period is 2 pi / Omega_T, and the stiffness
    switches (at the mesh frequency Omega_h) fall at other times in every period."""
    s = _system("combined", Fah=0.0, FaT=0.2)
    kw = dict(periods=15, save=8, omega_T=0.55)
    ex = gd.simulate(s, OMEGA, method="exact", **kw, transient=0)
    rk = gd.simulate(s, OMEGA, method="rk", rtol=1e-12, atol=1e-14, **kw, transient=0)
    assert ex.T == pytest.approx(2 * np.pi / 0.55)
    assert ex.stats["events"] == rk.stats["events"] > 0
    assert np.abs(ex.dense - rk.dense).max() <= 1e-8
    const = gd.simulate(s.replace(mesh_stiffness=None), OMEGA, method="exact", **kw, transient=0)
    assert np.abs(const.dense - ex.dense).max() > 1e-2


def test_no_impact_motion_with_the_stiffness_matches_rk():
    """Far from the clearances every stiffness interval is proven contact-free by the range
    bound (one evaluation per interval): the parametric excitation alone, vs RK."""
    s = gd.GearRotorSystem.from_dimensionless(Fm=1.0, Fah=0.01, bh=0.1,
                                              mesh_stiffness=RECT)  # fmt: skip
    kw = dict(periods=10, transient=200, save=16, y0=[0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    ex = gd.simulate(s, 0.5, method="exact", **kw)
    rk = gd.simulate(s, 0.5, method="rk", rtol=1e-12, atol=1e-14, **kw)
    assert ex.stats["events"] == 0 and rk.stats["events"] == 0
    assert np.abs(ex.dense - rk.dense).max() <= 1e-9
    assert ex.stats["steps"] <= 3 * (200 + 10)  # (a period: two stiffness intervals)


def test_tangent_across_stiffness_switches_matches_finite_differences():
    s = _system("combined")
    x0 = gd.simulate(s, OMEGA, periods=1, transient=3, method="exact").final_state
    tr = gd.simulate(s, OMEGA, periods=2, y0=x0, method="exact", tangent=True, transient=0)
    assert tr.stats["events"] > 0
    eps = 1e-6
    fd = np.empty((6, 6))
    for j in range(6):
        d = np.zeros(6)
        d[j] = eps
        plus = gd.simulate(s, OMEGA, periods=2, y0=x0 + d, method="exact", transient=0).final_state
        minus = gd.simulate(s, OMEGA, periods=2, y0=x0 - d, method="exact", transient=0).final_state
        fd[:, j] = (plus - minus) / (2 * eps)
    assert np.abs(tr.monodromy - fd).max() <= 1e-6 * max(1.0, np.abs(fd).max())
    # the same flow on RK (an independent tangent integration)
    rk = gd.simulate(s, OMEGA, periods=2, y0=x0, method="rk", tangent=True, rtol=1e-12,
                     atol=1e-14, transient=0)  # fmt: skip
    assert np.abs(tr.monodromy - rk.monodromy).max() <= 1e-7 * max(1.0, np.abs(fd).max())


@pytest.mark.parametrize(
    "stiffness", [None, MeshStiffness.rectangular(1.5, 0.0, phase=0.3)], ids=["none", "zero"]
)
def test_zero_amplitude_is_todays_exact_solver_bit_for_bit(stiffness):
    base = gd.preset("fig17")
    kw = dict(periods=8, transient=20, save=16, tangent=True, method="exact")
    today = gd.simulate(base, 1.48, **kw)
    tr = gd.simulate(base.replace(mesh_stiffness=stiffness), 1.48, **kw)
    for a, b in ((tr.dense, today.dense), (tr.poincare, today.poincare),
                 (tr.final_state, today.final_state), (tr.monodromy, today.monodromy)):  # fmt: skip
        assert np.array_equal(a, b)
    assert np.array_equal(tr.events, today.events)
    assert tr.stats["events"] == today.stats["events"] > 0


def test_fourier_form_is_refused_by_exact_and_runs_on_rk():
    s = _system("backlash", MeshStiffness.fourier([0.2]))
    with pytest.raises(ParameterError, match=r"`method`='exact' .*Fourier mesh stiffness"):
        gd.simulate(s, OMEGA, periods=1, method="exact", transient=0)
    assert gd.simulate(s, OMEGA, periods=1, transient=0).method == "rk"
    from geardyn.integrate import exact
    from geardyn.model.core import core_arrays

    assert "Fourier" in exact.applicable(core_arrays(s), OMEGA, OMEGA)
