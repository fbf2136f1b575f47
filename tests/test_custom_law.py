"""Element laws given as Numba-compiled functions (:class:`geardyn.CompiledLaw`)."""

from __future__ import annotations

import math
import pickle

import numba
import numpy as np
import pytest
from _flow import fd_flow_jacobian
from scipy.integrate import solve_ivp

from geardyn import CompiledLaw, ParameterError, simulate, solve_hb
from geardyn.model.core import core_arrays
from geardyn.model.elements import CUSTOM
from geardyn.model.presets import preset
from geardyn.model.system import GearRotorSystem

B = 1.0  # clearance of the dead-zone replica (fig17's bh, fig4's bb2)


@numba.njit
def dead_zone(u):
    if u > B:
        return u - B
    if u < -B:
        return u + B
    return 0.0


@numba.njit
def dead_zone_slope(u):
    return 1.0 if (u > B or u < -B) else 0.0


@numba.njit
def hardening(u):
    return u + 0.5 * u**3


@numba.njit
def hardening_slope(u):
    return 1.0 + 1.5 * u**2


@numba.njit
def cubic_dead_zone(u):  # kinks at +-B, cubic pieces beyond
    if u > B:
        d = u - B
        return d + 0.3 * d**3
    if u < -B:
        d = u + B
        return d + 0.3 * d**3
    return 0.0


@numba.njit
def cubic_dead_zone_slope(u):
    if u > B:
        return 1.0 + 0.9 * (u - B) ** 2
    if u < -B:
        return 1.0 + 0.9 * (u + B) ** 2
    return 0.0


DZ = CompiledLaw(dead_zone, dead_zone_slope, gap=B, name="dead zone replica")
RK = dict(method="rk", rtol=1e-11)


# -- agreement with the builtin laws ------------------------------------------------------
def test_dead_zone_replica_on_the_mesh_matches_builtin_and_exact():
    s0 = preset("fig17")
    s1 = s0.replace(bh=0.0, mesh=DZ)
    assert s1.elements[2].kind == CUSTOM and s1.elements[2].switches
    kw = dict(periods=50, transient=0)
    a = simulate(s0, 1.48, **kw, **RK)
    c = simulate(s1, 1.48, **kw, **RK)
    e = simulate(s0, 1.48, **kw, method="exact")
    assert c.method == "rk" and c.stats["events"] > 50
    assert np.abs(c.poincare - a.poincare).max() <= 1e-8
    assert np.abs(c.poincare - e.poincare).max() <= 1e-8
    # "auto" picks RK for a custom law (the exact solver refuses it)
    assert simulate(s1, 1.48, periods=1, transient=0).method == "rk"


def test_dead_zone_replica_on_the_bearings_matches_builtin_and_exact():
    s0 = preset("fig4")
    assert s0.clamp == ("y_g1",) and s0.bb2 == B and s0.bearing == "A"
    s1 = s0.replace(bb2=0.0, bearing=DZ)
    kw = dict(periods=50, transient=0, save=16)
    a = simulate(s0, 0.6, **kw, **RK)
    c = simulate(s1, 0.6, **kw, **RK)
    e = simulate(s0, 0.6, periods=50, method="exact", transient=0)
    assert c.stats["events"] >= 10
    assert np.abs(c.poincare - a.poincare).max() <= 1e-8
    assert np.abs(c.poincare - e.poincare).max() <= 1e-8
    # observables go through the user's function
    assert np.abs(c.bearing_force(2) - a.bearing_force(2)).max() <= 1e-8
    assert np.abs(c.mesh_force - a.mesh_force).max() <= 1e-8


@numba.njit
def identity(u):
    return u


@numba.njit
def one(u):
    return 1.0


def test_three_custom_elements_and_their_tangent_match_the_builtin_model():
    """Every function slot of the kernel: custom bearings (linear, as fig17's) and mesh."""
    s0 = preset("fig17")
    s1 = s0.replace(bh=0.0, mesh=DZ, bearing=CompiledLaw(identity, one, name="linear"))
    assert all(e.kind == CUSTOM for e in s1.elements)
    kw = dict(periods=3, transient=10, tangent=True, **RK)
    a = simulate(s0, 1.48, **kw)
    c = simulate(s1, 1.48, **kw)
    assert np.abs(c.poincare - a.poincare).max() <= 1e-10
    assert np.abs(c.monodromy - a.monodromy).max() <= 1e-8 * np.abs(a.monodromy).max()


def test_smooth_hardening_mesh_matches_scipy():
    law = CompiledLaw(hardening, hardening_slope, name="hardening")
    s = preset("fig17").replace(bh=0.0, mesh=law)
    assert not s.elements[2].switches
    w, periods = 1.48, 5
    tr = simulate(s, w, periods=1, transient=periods - 1, method="rk", rtol=1e-12, atol=1e-14)
    c = core_arrays(s)
    n = c.n

    def rhs(t, y):
        q, v = y[:n], y[n:]
        f = np.array([q[0], q[1], q[2] + 0.5 * q[2] ** 3])  # linear bearings, hardening mesh
        a = (-c.Ci @ v - c.Ki @ f + c.F0i + c.Fhi * w**2 * math.sin(w * t + c.phi_h)
             + c.FTi * math.sin(w * t + c.phi_T))  # fmt: skip
        return np.concatenate([v, a])

    T = 2 * math.pi / w
    ref = solve_ivp(rhs, (0.0, periods * T), np.zeros(2 * n), method="DOP853", rtol=1e-12,
                    atol=1e-14).y[:, -1]  # fmt: skip
    assert np.abs(tr.final_state - ref).max() <= 1e-8
    assert np.abs(tr.final_state).max() > 0.05  # a real response, not zeros


def test_tangent_with_a_kinked_custom_law_matches_finite_differences():
    law = CompiledLaw(cubic_dead_zone, cubic_dead_zone_slope, gap=B, name="cubic dead zone")
    s = preset("fig17").replace(bh=0.0, mesh=law)
    w = 1.48
    kw = dict(method="rk", rtol=1e-13, atol=1e-15)
    x0 = simulate(s, w, periods=1, transient=20, method="rk").poincare[0]
    tr = simulate(s, w, periods=2, y0=x0, tangent=True, **kw, transient=0)
    assert tr.stats["events_kept"] > 0  # the Jacobian crosses the kinks
    Jfd = fd_flow_jacobian(s, w, x0, 2, 1e-6, **kw)
    assert np.abs(tr.monodromy - Jfd).max() < 5e-8 * np.abs(Jfd).max()


def test_harmonic_balance_with_a_custom_law_matches_the_builtin_dead_zone():
    s0 = preset("fig4")
    s1 = s0.replace(bb2=0.0, bearing=DZ)
    kw = dict(harmonics=9, aft="sampled", stability=False)
    h0 = solve_hb(s0, 0.6, **kw)
    h1 = solve_hb(s1, 0.6, **kw)
    assert h0.ok and h1.ok
    assert np.abs(h1.coefficients - h0.coefficients).max() < 1e-9


# -- the law object and the system -------------------------------------------------------
def test_law_values_equality_hash_pickle_and_labels():
    law = CompiledLaw(cubic_dead_zone, cubic_dead_zone_slope, gap=B, name="cubic")
    u = np.linspace(-3, 3, 13)
    s = GearRotorSystem(mesh=law)
    el = s.elements[2]
    assert np.allclose(el.force(u), [cubic_dead_zone(x) for x in u], rtol=0, atol=0)
    assert np.allclose(el.stiffness(u), [cubic_dead_zone_slope(x) for x in u], rtol=0, atol=0)
    assert el.force(np.ones((2, 2))).shape == (2, 2)
    # edges: f(-b), f(b), inner slopes, outer slopes (one-sided)
    assert np.allclose(law.edges, [0, 0, 0, 0, 1, 1])
    same = CompiledLaw(cubic_dead_zone, cubic_dead_zone_slope, gap=B, name="cubic")
    assert same == law and hash(same) == hash(law)
    assert GearRotorSystem(mesh=same) == s and hash(GearRotorSystem(mesh=same)) == hash(s)
    assert CompiledLaw(cubic_dead_zone, gap=B, name="cubic") != law
    assert GearRotorSystem(mesh=law) != GearRotorSystem()
    assert pickle.loads(pickle.dumps(s)) == s
    assert s.parameters()["mesh"] == "CompiledLaw('cubic', gap=1.0)"
    assert "mesh law 'cubic'" in str(s)
    sb = GearRotorSystem(bearing=law)
    assert sb.parameters()["bearing"] == "CompiledLaw('cubic', gap=1.0)"
    assert "bearing law 'cubic'" in str(sb)
    assert "mesh" not in GearRotorSystem().parameters()  # default systems unchanged
    assert str(GearRotorSystem()) == "GearRotorSystem (3-DOF: y_g1, y_g2, p)"
    # without a stiffness the slopes of the zone extensions come from finite differences
    nos = CompiledLaw(cubic_dead_zone, gap=B)
    assert np.allclose(nos.edges, law.edges, atol=1e-8)


def test_law_without_stiffness_simulates_and_matches():
    nos = CompiledLaw(dead_zone, gap=B)
    s0 = preset("fig17")
    a = simulate(s0, 1.48, periods=10, **RK, transient=0)
    c = simulate(s0.replace(bh=0.0, mesh=nos), 1.48, periods=10, **RK, transient=0)
    assert np.abs(c.poincare - a.poincare).max() <= 1e-8


# -- rejections --------------------------------------------------------------------------
def _python_law(u):
    return u


@numba.njit
def _not_finite(u):
    return u + math.inf


@numba.njit
def _tuple_law(u):
    return (u, u)


@numba.njit
def _jump(u):
    return 1.0 if u > 0.5 else 0.0


@pytest.mark.parametrize(
    "args, kwargs, match",
    [
        ((_python_law,), {}, r"`force` must be a Numba-compiled function .*@numba\.njit"),
        ((dead_zone, _python_law), {}, r"`stiffness` must be a Numba-compiled function"),
        ((_not_finite,), {}, r"`force` \('_not_finite'\) must return a finite float; "
                             r"_not_finite\(0\.0\) = inf"),
        ((_tuple_law,), {}, r"`force` \('_tuple_law'\) must compile for one float64 argument"),
        ((dead_zone,), dict(gap=-1.0), r"`gap` must be >= 0 \(got -1\.0\)"),
        ((dead_zone,), dict(gap=math.nan), r"`gap` must be finite"),
        ((_jump,), dict(gap=0.5), r"`force` must be continuous at u = 0\.5"),
        ((dead_zone,), dict(name=""), r"`name` must be a non-empty string"),
    ],
)
def test_law_rejections(args, kwargs, match):
    with pytest.raises(ParameterError, match=match):
        CompiledLaw(*args, **kwargs)


def test_system_rejections():
    with pytest.raises(ParameterError, match=r"`bb2` must be 0 with the custom bearing law "
                                             r"CompiledLaw\('dead zone replica', gap=1\.0\) "
                                             r"\(got 1\.0\)"):  # fmt: skip
        preset("fig4").replace(bearing=DZ)
    with pytest.raises(ParameterError, match=r"`bh` must be 0 with the custom mesh law"):
        preset("fig17").replace(mesh=DZ)
    with pytest.raises(ParameterError, match=r"`mesh` must be None .* or a CompiledLaw "
                                             r"\(got 'deadzone'\)"):  # fmt: skip
        GearRotorSystem(mesh="deadzone")
    with pytest.raises(ParameterError, match=r"`bearing` must be one of .*CompiledLaw"):
        GearRotorSystem(bearing=dead_zone)


def test_solver_rejections():
    s = preset("fig17").replace(bh=0.0, mesh=DZ)
    with pytest.raises(ParameterError, match=r"`method`='exact' needs piecewise-linear "
                                             r"elements, but the mesh law CompiledLaw\("
                                             r"'dead zone replica', gap=1\.0\) is a compiled "
                                             r"custom law; use method='rk'"):  # fmt: skip
        simulate(s, 1.48, periods=1, method="exact", transient=0)
    roller = GearRotorSystem(bearing="roller", bb1=1.0, bb2=1.0)
    with pytest.raises(ParameterError, match=r"the bearing law 'roller' is the exact "
                                             r"rolling-element law; use method='rk'"):  # fmt: skip
        simulate(roller, 1.0, periods=1, method="exact", transient=0)
    nos = s.replace(mesh=CompiledLaw(dead_zone, gap=B, name="no slope"))
    with pytest.raises(ParameterError, match=r"`tangent`=True needs the slope df/du .* "
                                             r"CompiledLaw\('no slope', gap=1\.0\) has no "
                                             r"`stiffness`"):  # fmt: skip
        simulate(nos, 1.48, periods=1, tangent=True, method="rk", transient=0)
    with pytest.raises(ParameterError, match=r"harmonic balance needs the slope df/du"):
        solve_hb(nos, 1.48)
    with pytest.raises(ParameterError, match=r"`aft`='exact' needs piecewise-linear elements "
                                             r"\(dead zones\), but the mesh law"):  # fmt: skip
        solve_hb(s, 1.48, aft="exact")
    with pytest.raises(ParameterError, match=r"the custom law 'no slope' has no `stiffness`"):
        nos.elements[2].stiffness(0.0)


def test_describing_function_refuses_a_custom_mesh():
    from geardyn.hb import describing_function

    s = preset("fig4").replace(mesh=CompiledLaw(hardening, hardening_slope))
    with pytest.raises(ParameterError, match=r"describing_function needs the linear mesh"):
        describing_function(s, [0.6])


def test_study_fingerprint_tells_laws_with_one_name_apart():
    # stored study results are found by fingerprint: two different laws that share a name
    # and a gap must not be confused, and a system without custom laws keeps its fingerprint
    from geardyn.study._task import Settings, Task

    soft = CompiledLaw(hardening, hardening_slope, name="law")
    dz = CompiledLaw(dead_zone, dead_zone_slope, name="law")
    assert soft.digest != dz.digest
    assert soft.digest == CompiledLaw(hardening, hardening_slope, name="other").digest
    base = preset("fig17")

    def fp(system):
        return Task("a", ((system, 1.4, None),), Settings()).fingerprint()

    assert fp(base.replace(bh=0.0, mesh=soft)) != fp(base.replace(bh=0.0, mesh=dz))
    assert "laws" not in str(base.parameters())
