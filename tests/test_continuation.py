"""Pseudo-arclength continuation: folds against the jumps of up/down sweeps, HB against
shooting branches, exact location of every kind of bifurcation, results and plots."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import geardyn
from geardyn import GearRotorSystem, ParameterError, simulate
from geardyn.continuation import Branch, continue_branch, shoot
from geardyn.hb import solve_hb
from geardyn.model.presets import preset
from geardyn.plot.branch import plot_branches

FIG4 = GearRotorSystem(
    clamp=("y_g1",), kappa22=0.25, kappa23=0.25, zeta22=0.01, zeta23=0.0125, zeta33=0.05,
    Fm=1.0, Fah=0.5, bb2=1.0,
)  # fmt: skip


@pytest.fixture(scope="module")
def hb_branch():
    return continue_branch(solve_hb(FIG4, 0.34, harmonics=9), "omega", 0.44)


@pytest.fixture(scope="module")
def shooting_branch():
    return continue_branch(shoot(FIG4, 0.34, transient=100), "omega", 0.44)


def _sweep(omegas):
    amp, y0 = [], None
    for w in omegas:
        tr = simulate(FIG4, w, periods=2, transient=150, y0=y0, save=64)
        y0 = tr.final_state
        y = tr.coordinate("y_g2")
        amp.append(0.5 * (y.max() - y.min()))
    return np.array(amp)


def test_folds_match_sweep_jumps(hb_branch):
    """Fig. 4's softening jump: the up sweep jumps up at the upper fold, the down sweep
    down at the lower fold; the folds lie inside the sweep step where each jump happens."""
    w = np.round(np.arange(0.34, 0.4301, 0.005), 4)
    up, down = _sweep(w), _sweep(w[::-1])[::-1]
    k_up = int(np.argmax(np.diff(up)))  # jump between w[k] and w[k+1]
    k_dn = int(np.argmax(np.diff(down)))
    assert np.diff(up)[k_up] > 0.4 and np.diff(down)[k_dn] > 1.5
    folds = sorted(b.value for b in hb_branch.folds)
    assert len(folds) == 2
    assert w[k_up] < folds[1] <= w[k_up + 1]
    assert w[k_dn] <= folds[0] < w[k_dn + 1]


def test_hb_and_shooting_branches_agree(hb_branch, shooting_branch):
    fh = np.array(sorted(b.value for b in hb_branch.folds))
    fs = np.array(sorted(b.value for b in shooting_branch.folds))
    # H = 9 fold frequencies within 2e-6 of the exact (shooting) ones; measured 1e-6, 4e-7
    assert fs == pytest.approx([0.3566280, 0.4161305], abs=1e-6)
    assert np.abs(fh - fs).max() < 2e-6
    # stability: the middle branch, between the folds, is unstable for both methods
    for br in (hb_branch, shooting_branch):
        i0, i1 = sorted(b.index for b in br.folds)
        assert br.stable[: min(i0, i1) + 1].all()
        mid = br.stable[min(i0, i1) + 2 : max(i0, i1)]
        assert mid.size > 5 and not mid.any()
        assert br.stable[max(i0, i1) + 2 :].all()
        assert br.status.name == "SUCCESS" and br.values[-1] == pytest.approx(0.44, abs=1e-14)
    # a multiplier through +1 at the folds (shooting: exactly)
    for b in shooting_branch.folds:
        assert np.min(np.abs(b.multipliers - 1)) < 1e-5


class _Toy:
    """R = (u0^2 - (lam - 0.3), u1 - lam): a fold at 0.3; monodromy with a complex pair of
    modulus exp(lam - 0.5) (Neimark-Sacker at 0.5) and a real multiplier -(lam + 0.3) (period
    doubling at 0.7)."""

    kind, period, parameter = "toy", 1, "lam"
    base = SimpleNamespace(n_dof=2)

    def residual(self, u, lam):
        return np.array([u[0] ** 2 - (lam - 0.3), u[1] - lam]), np.array([[2 * u[0], 0], [0, 1.0]])

    def dlam(self, u, lam):
        return np.array([-1.0, -1.0])

    def monodromy(self, u, lam):
        r, th = np.exp(lam - 0.5), 0.9
        M = np.zeros((4, 4))
        M[:2, :2] = r * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        M[2, 2], M[3, 3] = -(lam + 0.3), 0.2
        return M

    def omega(self, lam):
        return float(lam)

    def measures(self, u, lam):
        return {"u0": float(u[0])}


def test_every_bifurcation_kind_is_located_exactly():
    from geardyn.continuation.arclength import _run

    p = _Toy()
    z0 = np.array([np.sqrt(0.6), 0.9, 0.9])
    t0 = np.array([-1.0, -1.0, -1.0])
    br = _run(p, z0, t0 / np.linalg.norm(t0), 0.2, 0.9, 0.01, 1e-8, 0.05, 1000, 1e-12, 8,
              True, True, 1e-12, True)  # fmt: skip
    kinds = [b.kind for b in br.bifurcations]
    assert kinds == ["period-doubling", "neimark-sacker", "fold", "neimark-sacker",
                     "period-doubling"]  # fmt: skip
    ref = [0.7, 0.5, 0.3, 0.5, 0.7]
    assert np.abs(np.array([b.value for b in br.bifurcations]) - ref).max() < 1e-10
    assert br.status.name == "SUCCESS"
    # stable only where all multipliers are inside: lam < 0.5 and the PD multiplier > -1
    assert np.array_equal(br.stable, (br.values < 0.5) & (br.values + 0.3 < 1))


def test_continuation_in_a_system_parameter():
    h = solve_hb(FIG4, 0.44, harmonics=9)
    br = continue_branch(h, "Fm", 1.6, max_step=0.05)
    assert br.parameter == "Fm" and br.values[-1] == pytest.approx(1.6, abs=1e-14)
    assert np.all(br.omega == 0.44)
    for i in (len(br) // 2, len(br) - 1):
        ref = solve_hb(FIG4.replace(Fm=float(br.values[i])), 0.44, harmonics=9, y0=br.solution(i))
        assert np.abs(ref.vector - br.states[i]).max() < 1e-9
        assert ref.amplitude("y_g2") == pytest.approx(br.measures["y_g2_a"][i], rel=1e-6)
    # the mean bearing deflection follows the mean balance kappa22 <f> = kappa23 Fm
    assert np.all(np.diff(br.measures["y_g2_m"]) > 0)


def test_branch_results_xarray_and_plot(hb_branch, tmp_path):
    ds = hb_branch.to_xarray()
    assert ds.sizes["point"] == len(hb_branch) and ds.sizes["multiplier"] == 4
    assert list(ds["bifurcation_kind"].values) == ["fold", "fold"]
    assert ds.attrs["param_bb2"] == 1.0 and ds.attrs["parameter"] == "omega"
    ds.to_netcdf(tmp_path / "b.nc", engine="h5netcdf")
    fig = plot_branches([hb_branch], "y_g2_a")
    styles = {line.get_linestyle() for line in fig.axes[0].get_lines()}
    assert {"-", "--"} <= styles
    assert isinstance(hb_branch, Branch) and "fold@" in repr(hb_branch)


def test_continue_branch_errors(hb_branch):
    h = solve_hb(FIG4, 0.34, harmonics=3)
    with pytest.raises(ParameterError, match="`parameter` must be 'omega' or one of"):
        continue_branch(h, "stiffness", 1.0)
    with pytest.raises(ParameterError, match="`start` must be an HBSolution"):
        continue_branch(np.zeros(3), "omega", 1.0)
    with pytest.raises(ParameterError, match="`stop`"):
        continue_branch(h, "omega")
    with pytest.raises(ParameterError, match="needs a period-doubling point"):
        continue_branch(hb_branch.folds[0], "omega", 0.5)
    with pytest.raises(ParameterError, match="`measure` 'q_a' is not on this branch"):
        plot_branches(hb_branch, "q_a")


def test_hb_period_doubling_converges_to_shooting():
    """The first period doubling of Fig. 17 on the HB branch (Floquet along the HB orbit):
    measured 1.4909183 (H = 10), 1.4909152 (H = 20), 1.49091483 (H = 40) against the
    shooting value 1.49091478: errors 3.6e-6, 3.4e-7, 5.3e-8."""
    s = preset("fig17")
    exact = continue_branch(shoot(s, 1.5), "omega", 1.48, measures=False)
    (pd_s,) = exact.of("period-doubling")
    errs = []
    for H in (10, 40):
        br = continue_branch(solve_hb(s, 1.55, harmonics=H), "omega", 1.48, measures=False)
        (pd,) = br.of("period-doubling")
        errs.append(abs(pd.value - pd_s.value))
        assert np.min(np.abs(pd.multipliers + 1)) < 1e-8
    assert errs[1] < errs[0] / 20 and errs[1] < 1e-7


def test_branch_measures_also_carry_the_sweep_names():
    """A branch and a sweep overlay with one measure name (y_g2a, p_mean as in measures())."""
    orb = geardyn.shoot(geardyn.preset("fig17"), 1.5, period=1)
    br = geardyn.continue_branch(orb, "omega", 1.51, max_points=4)
    for alias, own in (("y_g1a", "y_g1_a"), ("y_g2a", "y_g2_a"), ("p_mean", "p_m")):
        np.testing.assert_array_equal(br.measures[alias], br.measures[own])
    ds = br.to_xarray()
    assert "y_g2_a" in ds and "y_g2a" not in ds  # one variable per quantity in the file
    sw = geardyn.sweep(geardyn.preset("fig17"), [1.5], transient=400, periods=16,
                       progress=False)  # fmt: skip
    # the same quantity: half peak-to-peak of sampled signals (64 vs 128 samples per period,
    # so the peaks agree to the sampling's (pi/64)^2 / 2 ~ 1e-3)
    assert sw.measure("y_g2a", "up")[0] == pytest.approx(br.measures["y_g2a"][0], rel=1e-3)
