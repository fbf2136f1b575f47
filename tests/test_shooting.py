"""Shooting: orbits equal simulated steady states, Floquet multipliers of a linear case are
exp(lambda_k T), and the period-doubling cascade of Fig. 17 located to 1e-6 in Omega."""

from __future__ import annotations

import numpy as np
import pytest

from geardyn import GearRotorSystem, ParameterError, simulate
from geardyn.continuation import continue_branch, shoot
from geardyn.hb import HBError
from geardyn.linear.modes import state_matrix
from geardyn.model.presets import preset

FIG4 = GearRotorSystem(
    clamp=("y_g1",), kappa22=0.25, kappa23=0.25, zeta22=0.01, zeta23=0.0125, zeta33=0.05,
    Fm=1.0, Fah=0.5, bb2=1.0,
)  # fmt: skip


@pytest.mark.parametrize(
    "system, omega, n",
    [(FIG4, 0.44, 1), (preset("fig17"), 1.48, 2), (preset("fig17"), 1.44, 4)],
    ids=["fig4-impacting", "fig17-P2", "fig17-P4"],
)
def test_orbit_equals_simulated_steady_state(system, omega, n):
    orb = shoot(system, omega, period=n, transient=50)
    assert orb.ok and orb.stable and orb.residual_norm < 1e-10
    # the paper's way: zero initial conditions and a long transient; the attractor is the
    # orbit (one of its n Poincare points, depending on the phase reached)
    tr = simulate(system, omega, periods=n, transient=1000)
    dist = np.abs(tr.poincare - orb.y0).max(axis=1)
    assert dist.min() < 1e-9
    # an orbit is not of a lower period: x(kT) != x(0) for k < n
    if n > 1:
        assert np.sort(dist)[1] > 1e-3
    # the multipliers are those of the simulated monodromy
    tr = simulate(system, omega, periods=n, y0=orb.y0, tangent=True, transient=0)
    mu = np.linalg.eigvals(tr.monodromy)
    assert np.abs(np.sort_complex(mu) - np.sort_complex(orb.multipliers)).max() < 1e-10


def test_linear_floquet_multipliers_are_exp_lambda_T():
    s = GearRotorSystem(Fm=0.1, Fah=0.05, FaT=0.02, kappa11=1.25, kappa22=1.25)
    for n in (1, 3):
        orb = shoot(s, 0.7, period=n, y0=np.zeros(6))
        T = n * 2 * np.pi / 0.7
        ref = np.exp(np.linalg.eigvals(state_matrix(s)) * T)
        assert np.abs(np.sort_complex(orb.multipliers) - np.sort_complex(ref)).max() < 1e-12
        assert orb.iterations <= 2  # linear: Newton converges in one step


def _check_pd(orb_branch_pd, n, delta=1e-6):
    """Multiplier of modulus 1 through -1 within +-delta of the located point."""
    pd = orb_branch_pd
    s, w = preset("fig17"), pd.value
    mods = []
    for side in (-delta, delta):
        o = shoot(s, w + side, period=n, y0=pd.state)
        k = np.argmin(np.abs(o.multipliers + 1))
        mods.append(abs(o.multipliers[k]))
    assert (mods[0] - 1) * (mods[1] - 1) < 0  # one side stable in that multiplier, other not


def test_fig17_period_doubling_cascade():
    """Fig. 17: P1 at 1.5, P2 at 1.48, P4 at 1.44, P8 at 1.402, chaos at 1.40 (the paper's
    samples, zero initial conditions). The located period doublings, decreasing Omega:
    1.4909148, 1.4633729, 1.4096696, 1.4029097, 1.4021440 (P16 -> P32)."""
    s = preset("fig17")
    br = continue_branch(shoot(s, 1.5), "omega", 1.40, max_step=0.02, measures=False)
    assert br.stable[0]
    pds, periods = [], [1]
    for _ in range(5):
        (pd,) = br.of("period-doubling")
        pds.append(pd)
        br = continue_branch(pd, "omega", 1.40, max_step=0.02, measures=False)
        periods.append(br.period)
    values = [p.value for p in pds]
    assert periods == [1, 2, 4, 8, 16, 32]
    assert np.all(np.diff(values) < 0)
    assert values == pytest.approx([1.4909148, 1.4633729, 1.4096696, 1.4029097, 1.4021440],
                                   abs=2e-7)  # fmt: skip
    # each located to better than 1e-6 in Omega: the multiplier crosses -1 within +-1e-6
    for pd, n in zip(pds[:3], (1, 2, 4)):
        assert np.min(np.abs(pd.multipliers + 1)) < 1e-7
        _check_pd(pd, n)
    # the paper's samples fall into the windows: P1 at 1.5, P2 at 1.48, P4 at 1.44, and the
    # cascade accumulates just above the chaotic 1.40. The paper's "P8 at 1.402" lies past
    # the P8 -> P16 and P16 -> P32 doublings (1.40291, 1.40214): a visual reading of a
    # period-32 Poincare map whose points cluster in 8 groups.
    assert values[0] < 1.5 and values[1] < 1.48 < values[0] and values[2] < 1.44 < values[1]
    assert 1.40 < 1.402 < values[-1] < values[3]


def test_shoot_errors():
    with pytest.raises(ParameterError, match="`period` must be an integer >= 1"):
        shoot(FIG4, 0.4, period=0)
    with pytest.raises(ParameterError, match=r"`y0` must have shape \(4,\)"):
        shoot(FIG4, 0.4, y0=np.zeros(3))
    with pytest.raises(ParameterError, match="`method` must be one of"):
        shoot(FIG4, 0.4, method="euler")
    with pytest.raises(HBError, match="shooting"):
        shoot(FIG4, 0.38, y0=np.array([2.0, 0.0, 3.0, 0.0]), max_iter=1, tol=1e-300)
