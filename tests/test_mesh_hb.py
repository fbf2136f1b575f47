"""Issue 15, harmonic balance and shooting with a time-varying mesh stiffness: HB (AFT) vs
shooting vs simulation on a periodic orbit, Floquet multipliers of both, refusals."""

import numpy as np
import pytest

import geardyn as gd
from geardyn import MeshStiffness, ParameterError
from geardyn.hb import describing_function

STIFFNESS = {
    "rectangular": MeshStiffness.rectangular(1.6, 0.2, phase=0.1),
    "fourier": MeshStiffness.fourier([0.15, 0.04], [0.3, 1.0]),
}
BASE = dict(Fm=0.1, bh=1.0, kappa11=1.25, kappa22=1.25)
OMEGA = 1.5


def _orbit(s):
    tr = gd.simulate(s, OMEGA, periods=2, transient=400)
    return tr, gd.shoot(s, OMEGA, y0=tr.final_state)


def _sorted(mu):
    return mu[np.lexsort((mu.imag, np.round(np.abs(mu), 8)))]


@pytest.mark.parametrize(
    "form, fah", [("rectangular", 0.05), ("fourier", 0.05), ("rectangular", (0.05, 0.01, 0.005))]
)
def test_hb_shooting_and_simulation_agree(form, fah):
    s = gd.GearRotorSystem.from_dimensionless(**BASE, Fah=fah, mesh_stiffness=STIFFNESS[form])
    tr, orb = _orbit(s)
    assert orb.ok and tr.stats["events_kept"] > 0  # an impacting period-one orbit
    # simulation settles onto the shooting orbit
    assert np.abs(tr.poincare[-1] - orb.y0).max() <= 1e-8
    # the stiffness variation moves the orbit well beyond the tolerances below
    _, orb0 = _orbit(s.replace(mesh_stiffness=None))
    assert np.abs(orb0.y0 - orb.y0).max() > 1e-3
    hb = gd.solve_hb(s, OMEGA, harmonics=40)
    assert hb.ok
    # truncation of an impacting orbit at H = 40: a few 1e-6 (1e-5 at most)
    assert np.abs(hb.y0 - orb.y0).max() <= 2e-5
    assert np.allclose(_sorted(hb.multipliers), _sorted(orb.multipliers), atol=1e-4)
    assert hb.stable == orb.stable


@pytest.mark.parametrize("form", list(STIFFNESS))
def test_hb_of_the_linear_time_periodic_system_is_spectrally_exact(form):
    """No clearance: the response of the linear time-periodic system is smooth (Fourier
    form) or has only kinks in its acceleration (rectangular); HB converges to shooting."""
    s = gd.GearRotorSystem.from_dimensionless(
        Fm=0.1, Fah=(0.05, 0.01), clamp=("y_g1", "y_g2"), mesh_stiffness=STIFFNESS[form]
    )
    orb = gd.shoot(s, 0.8, method="rk")
    hb = gd.solve_hb(s, 0.8, harmonics=60)
    tol = 1e-9 if form == "fourier" else 1e-5
    assert np.abs(hb.y0 - orb.y0).max() <= tol
    assert np.allclose(_sorted(hb.multipliers), _sorted(orb.multipliers), atol=10 * tol)


def test_refusals():
    s = gd.GearRotorSystem.from_dimensionless(
        Fm=1.0, Fah=0.5, bb2=1.0, clamp=("y_g1",), mesh_stiffness=STIFFNESS["rectangular"]
    )
    with pytest.raises(ParameterError, match="describing_function needs a constant mesh"):
        describing_function(s, [0.5, 1.0])
    with pytest.raises(ParameterError, match="describing_function balances one harmonic"):
        describing_function(s.replace(mesh_stiffness=None, Fah=(0.5, 0.1)), [0.5, 1.0])
    with pytest.raises(ParameterError, match=r"`harmonics` must be >= 3 \(the 3 harmonics"):
        gd.solve_hb(s.replace(Fah=(0.5, 0.1, 0.1)), 1.0, harmonics=2)


def _pd_system():
    k = MeshStiffness.rectangular(1.6, 0.05)
    return gd.GearRotorSystem.from_dimensionless(**BASE, Fah=0.05, mesh_stiffness=k)


def test_shooting_continuation_in_the_stiffness_amplitude():
    """Growing the stiffness variation at Omega_h = 1.5 period-doubles the Fig. 17 orbit:
    the branch ends on a directly shot orbit and the located point has a multiplier -1."""
    s = _pd_system()
    tr = gd.simulate(s, OMEGA, periods=1, transient=300)
    orb = gd.shoot(s, OMEGA, y0=tr.final_state)
    br = gd.continue_branch(orb, "stiffness_amplitude", stop=0.4, max_step=0.05)
    assert br.values[-1] == pytest.approx(0.4)
    end = gd.shoot(s.replace(mesh_stiffness=MeshStiffness.rectangular(1.6, 0.4)), OMEGA,
                   y0=br.states[-1])  # fmt: skip
    assert np.abs(br.states[-1] - end.y0).max() <= 1e-9
    (pd,) = [b for b in br.bifurcations if b.kind == "period-doubling"]
    assert 0.2 < pd.value < 0.4
    at = gd.shoot(s.replace(mesh_stiffness=MeshStiffness.rectangular(1.6, pd.value)), OMEGA,
                  y0=pd.state)  # fmt: skip
    assert np.min(np.abs(at.multipliers + 1.0)) <= 1e-5
    with pytest.raises(ParameterError, match="needs a system with a `mesh_stiffness`"):
        gd.continue_branch(gd.shoot(s.replace(mesh_stiffness=None), OMEGA, y0=orb.y0),
                           "stiffness_amplitude", stop=0.4)  # fmt: skip


@pytest.mark.slow
def test_hb_continuation_locates_the_same_period_doubling():
    s = _pd_system()
    tr = gd.simulate(s, OMEGA, periods=1, transient=300)
    orb = gd.shoot(s, OMEGA, y0=tr.final_state)
    pd_s = gd.continue_branch(orb, "stiffness_amplitude", stop=0.4, max_step=0.05).bifurcations
    br = gd.continue_branch(gd.solve_hb(s, OMEGA, harmonics=20), "stiffness_amplitude",
                            stop=0.4, max_step=0.05)  # fmt: skip
    (a,) = [b.value for b in br.bifurcations if b.kind == "period-doubling"]
    (b,) = [b.value for b in pd_s if b.kind == "period-doubling"]
    assert a == pytest.approx(b, abs=1e-4)  # measured: 0.327942 (HB, H = 20) vs 0.327949
