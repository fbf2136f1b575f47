"""Issue 24, the model: geardyn.LumpedSystem, Clearance, Harmonic; LumpedSystem.from_system of
every preset against the paper's own equations; the linear modes with the modal energy per
element; the independent SciPy reference (tests/_lumped_reference.py) against the exact
solver and closed forms, and the random systems of the issue's check."""

from __future__ import annotations

import dataclasses
import math
from fractions import Fraction

import numba
import numpy as np
import pytest
import scipy.linalg as sla
from _lumped_reference import lumped_reference, random_system, reference_rhs, transformed

import geardyn as gd
from geardyn._validate import GeardynError, ParameterError
from geardyn.linear import lumped_modes
from geardyn.model.core import core_arrays
from geardyn.model.lumped import ONESIDED
from geardyn.model.presets import presets

PRESETS = sorted(presets())
OMEGAS = (0.5, 1.0, 1.5)


def _simple(**kw):
    args = dict(elements=[gd.Clearance([1.0, -1.0], 1.0, 0.5, name="mesh")])
    args.update(kw)
    return gd.LumpedSystem(np.eye(2), 0.02 * np.eye(2), [[2.0, -1.0], [-1.0, 2.0]], **args)


# -- the paper's equations, written from core_arrays (the kernels' own arrays) ---------------------
def paper_rhs(system, t, y, omega, omega_T):
    c = core_arrays(system)
    n = c.n
    q, v = y[:n], y[n:]
    f = np.array([float(system.elements[i].force(q[i])) for i in range(n)])
    ks = system.mesh_stiffness
    k = 1.0 if ks is None else float(ks(t, omega))
    acc = -c.Ci @ v - c.Ki @ f - (k - 1.0) * c.kt_col * f[-1] + c.F0i
    for r, ell in enumerate(c.te_l):
        acc = acc + c.Fhl[r] * (ell * omega) ** 2 * math.sin(ell * omega * t + c.phi_hl[r])
    acc = acc + c.FTi * math.sin(omega_T * t + c.phi_T)
    return np.concatenate([v, acc])


def _close(a, b, tol=1e-13):
    return float(np.max(np.abs(a - b) / (1.0 + np.abs(b))))


@numba.njit
def _cubic(u):
    return u + 0.1 * u**3


@numba.njit
def _cubic_slope(u):
    return 1.0 + 0.3 * u**2


@numba.njit
def _stiff_gap(u):  # a dead zone of half-width 0.3 hardening beyond it
    if u > 0.3:
        return (u - 0.3) + 0.1 * (u - 0.3) ** 3
    if u < -0.3:
        return (u + 0.3) + 0.1 * (u + 0.3) ** 3
    return 0.0


EXTRA = {  # beyond the presets: every feature of GearRotorSystem
    "three-harmonic-te": dict(Fm=0.1, bh=1.0, bb1=0.5, bb2=0.3, Fb1=0.02,
                              Fah=(0.1, 0.03, 0.01), phi_h=(0.0, 0.4, 1.1)),
    "torque": dict(Fm=0.2, bb1=0.5, bb2=0.5, Fah=0.1, FaT=0.3, phi_T=0.7, phi_h=0.2,
                   bearing="B"),
    "torque-only": dict(Fm=0.2, bh=0.5, FaT=0.3),
    "ball": dict(Fm=0.2, bb1=0.5, bb2=0.5, Fah=0.1, bearing="ball"),
    "custom-mesh": dict(Fm=0.1, Fah=0.1, mesh=gd.CompiledLaw(_cubic, _cubic_slope)),
    "custom-bearing": dict(Fm=0.1, Fah=0.1, bh=0.5,
                           bearing=gd.CompiledLaw(_stiff_gap, gap=0.3, name="hard")),
    "rolling-8": dict(Fm=0.1, Fah=0.2, bb1=0.3, bb2=0.4, Fb2=0.05,
                      bearing=gd.RollingBearing(1.5, 8, "b8")),
    "rect-phase": dict(Fm=0.1, bh=1.0, Fah=0.1, clamp=("y_g1",),
                       mesh_stiffness=gd.MeshStiffness.rectangular(1.35, 0.5, phase=0.3)),
    "fourier-2": dict(Fm=0.1, bh=1.0, Fah=0.1,
                      mesh_stiffness=gd.MeshStiffness.fourier([0.1, 0.05], [0.2, 0.4])),
}  # fmt: skip


@pytest.mark.parametrize("name", PRESETS)
def test_from_system_has_the_equations_of_every_preset(name):
    p = gd.preset(name)
    s = gd.LumpedSystem.from_system(p)
    assert s.dof_names == p.dofs and s.state_names == p.state_names
    assert s.n_elements == p.n_dof and s.period_ratio == 1
    assert np.array_equal(s.M, s.M.T)
    rng = np.random.default_rng(abs(hash(name)) % 2**32)
    for w in OMEGAS:
        for _ in range(8):
            y = rng.normal(scale=2.0, size=2 * p.n_dof)  # (every zone of every element)
            t = rng.uniform(0.0, 60.0)
            assert _close(s.rhs(t, y, w), paper_rhs(p, t, y, w, w)) <= 1e-13


@pytest.mark.parametrize("case", list(EXTRA))
def test_from_system_has_the_equations_beyond_the_presets(case):
    p = gd.GearRotorSystem(**EXTRA[case])
    rng = np.random.default_rng(7)
    for ratio_T in (1, Fraction(3, 2)):
        s = gd.LumpedSystem.from_system(p, ratio_T=ratio_T)
        for w in OMEGAS:
            for _ in range(8):
                y, t = rng.normal(scale=2.0, size=2 * p.n_dof), rng.uniform(0.0, 60.0)
                want = paper_rhs(p, t, y, w, float(ratio_T) * w)
                assert _close(s.rhs(t, y, w), want) <= 1e-13


def test_from_system_of_a_physical_system_is_symmetric():
    """Built from SI quantities, the damping of eq. (3a) is consistent (zeta13 / kappa13 =
    zeta33): the Lagrangian form has symmetric M, C and element stiffnesses on the
    identity rows."""
    p = gd.GearRotorSystem.from_physical(
        m_g1=1.2, m_g2=0.8, I_g1=0.001, I_g2=0.0006, d_g1=0.09, d_g2=0.07, k_h=2e8,
        k_b1=6e8, k_b2=9e8, zeta_h=0.05, zeta_b1=0.01, zeta_b2=0.02, backlash=2e-4,
        clearance1=1e-4, T_mean=50.0, e_amp=2e-5)  # fmt: skip
    s = gd.LumpedSystem.from_system(p)
    assert np.array_equal(s.M, s.M.T)
    assert np.abs(s.C - s.C.T).max() <= 1e-15 * np.abs(s.C).max()
    assert all(c.symmetric and c.row == tuple(np.eye(3)[i]) for i, c in enumerate(s.elements))
    m_c1 = p.scale.m_c1  # element stiffnesses k_bi / k_h and 1, masses m_gi / m_c1 (+ w w^T)
    assert [c.stiffness for c in s.elements] == pytest.approx([3.0, 4.5, 1.0], rel=1e-14)
    assert np.diag(s.M)[:2] == pytest.approx([1.2 / m_c1 + 1, 0.8 / m_c1 + 1], rel=1e-14)


def test_from_system_elements_excitations_and_period():
    p = gd.GearRotorSystem(**EXTRA["three-harmonic-te"])
    s = gd.LumpedSystem.from_system(p)
    assert [e.name for e in s.elements] == ["bearing1", "bearing2", "mesh"]
    assert [e.gap for e in s.elements] == [0.5, 0.3, 1.0]
    assert [h.name for h in s.excitations] == ["te1", "te2", "te3"]
    assert [h.ratio for h in s.excitations] == [1, 2, 3] and s.period_ratio == 1
    assert all(h.power == 2 for h in s.excitations)
    assert s.n_regimes == 27 and s.is_piecewise_linear
    # approximation B: the dead zone of 1.63 b_b; the torque fluctuation alone at ratio_T
    b = gd.LumpedSystem.from_system(gd.GearRotorSystem(**EXTRA["torque"]))
    assert [e.gap for e in b.elements[:2]] == [1.63 * 0.5] * 2
    t = gd.LumpedSystem.from_system(gd.GearRotorSystem(**EXTRA["torque-only"]), ratio_T=(1, 3))
    assert [h.name for h in t.excitations] == ["torque"] and t.period_ratio == 3
    r = gd.LumpedSystem.from_system(gd.preset("fig5"))  # the exact roller law
    assert r.elements[0].law == "roller" and r.elements[0].code == 2
    assert not r.is_piecewise_linear
    c = gd.LumpedSystem.from_system(gd.GearRotorSystem(**EXTRA["custom-mesh"]))
    assert c.elements[-1].code == 3 and c.tables().laws[-1] is c.elements[-1].law
    with pytest.raises(ParameterError, match=r"`system` must be a GearRotorSystem \(got 3\)"):
        gd.LumpedSystem.from_system(3)


# -- frequency ratios and the common period --------------------------------------------------------
def test_ratios_fraction_pair_int_and_float():
    assert gd.Harmonic([1.0], ratio=(3, 2)).ratio == Fraction(3, 2)
    assert gd.Harmonic([1.0], ratio=Fraction(2, 6)).ratio == Fraction(1, 3)
    assert isinstance(gd.Harmonic([1.0], ratio=2).ratio, Fraction)
    assert gd.Harmonic([1.0], ratio=1 / 3).ratio == Fraction(1, 3)
    assert gd.Harmonic([1.0], ratio=0.1 + 0.2).ratio == Fraction(3, 10)  # round-off
    irr = gd.Harmonic([1.0], ratio=math.sqrt(2)).ratio
    assert isinstance(irr, float) and irr == math.sqrt(2)
    assert isinstance(gd.Harmonic([1.0], ratio=0.3 + 1e-9).ratio, float)
    for bad, msg in ((0, r"`ratio` must be > 0 \(got 0\)"), (-1.5, r"`ratio` must be > 0"),
                     ((1, 0), r"`ratio\[1\]` must be an integer >= 1 \(got 0\)"),
                     (math.inf, r"`ratio` must be finite"),
                     ("1", r"`ratio` must be a real number \(got '1'\)")):  # fmt: skip
        with pytest.raises(ParameterError, match=msg):
            gd.Harmonic([1.0], ratio=bad)


@pytest.mark.parametrize("ratios, period", [
    ((1,), 1), ((2, 3), 1), ((2, 4), Fraction(1, 2)), (((1, 2), (1, 3)), 6),
    (((3, 2), 1), 2), ((Fraction(2, 3), Fraction(3, 4)), 12), ((), 1),
])  # fmt: skip
def test_period_ratio_is_the_least_common_multiple(ratios, period):
    s = _simple(excitations=[gd.Harmonic([0.0, 1.0], ratio=r) for r in ratios])
    assert s.period_ratio == period and s.commensurate and s.period_reason == ""
    assert s.period(2.0) == pytest.approx(2 * math.pi * float(period) / 2.0, rel=1e-15)


def test_period_counts_time_varying_elements_only():
    rect = gd.MeshStiffness.rectangular(1.6, 0.2)
    el = gd.Clearance([1.0, -1.0], 1.0, 0.5, name="mesh", mesh_stiffness=rect, ratio=(1, 3))
    assert _simple(elements=[el]).period_ratio == 3
    flat = el.replace(mesh_stiffness=gd.MeshStiffness.rectangular(1.6, 0.0))
    assert _simple(elements=[flat]).period_ratio == 1  # a constant stiffness: no period
    te = flat.replace(te=[0.01, (0.002, 0.5)])
    assert te.te == ((0.01, 0.0), (0.002, 0.5)) and _simple(elements=[te]).period_ratio == 3
    both = _simple(elements=[te], excitations=[gd.Harmonic([1.0, 0.0], ratio=(1, 2))])
    assert both.period_ratio == 6


def test_incommensurate_ratios_are_stated():
    s = _simple(excitations=[gd.Harmonic([0.0, 1.0]),
                             gd.Harmonic([1.0, 0.0], ratio=math.sqrt(2), name="torque")])
    assert not s.commensurate and s.period_ratio is None
    assert s.period_reason == (
        "the frequency ratio 1.4142135623730951 of excitation torque is incommensurate (it "
        "is no fraction p/q with q <= 64 to round-off); the excitations have no common period")
    assert s.period(1.0) == 2 * math.pi  # sections at the reference period
    big = _simple(excitations=[gd.Harmonic([0.0, 1.0], ratio=Fraction(1, 101))])
    assert not big.commensurate and "denominator 101 is above 64" in big.period_reason
    assert math.isnan(big.tables().period_ratio)


# -- regimes, laws ---------------------------------------------------------------------------------
def test_regime_counts():
    row = [1.0, 0.0, 0.0]

    def system(laws):
        els = [gd.Clearance(row, 1.0, 0.0 if law == "linear" else 0.1, law=law) for law in laws]
        return gd.LumpedSystem(np.eye(3), np.zeros((3, 3)), np.eye(3), elements=els)

    assert system(["deadzone"] * 4).n_regimes == 3**4
    assert system(["one-sided"] * 5).n_regimes == 2**5
    assert system(["deadzone", "one-sided", "linear"]).n_regimes == 6
    assert system(["linear"]).n_regimes == 1 and system(["linear"]).is_linear
    zero = gd.Clearance(row, 1.0, 0.0)  # a dead zone of zero gap is linear (as b_h = 0)
    assert zero.zones == 1 and zero.code == 0
    assert gd.Clearance(row, 1.0, 0.0, law="one-sided").zones == 2
    assert gd.Clearance(row, 1.0, 0.2, law=gd.ROLLER).zones == 3
    assert gd.Clearance(row, 1.0, 0.0, law="ball").zones == 1


def test_clearance_replace_keeps_symmetry():
    c = gd.Clearance([1.0, 0.0], 1.0, 0.1)
    assert c.replace(row=[0.0, 2.0]).direction == (0.0, 2.0)
    d = gd.Clearance([1.0, 0.0], 1.0, 0.1, direction=[1.0, 0.5])
    assert d.replace(row=[0.0, 2.0]).direction == (1.0, 0.5) and not d.symmetric
    assert c.replace(row=[0.0, 2.0], direction=[1.0, 1.0]).direction == (1.0, 1.0)
    assert c.replace(gap=0.3).gap == 0.3 and c.replace(gap=0.3) != c
    with pytest.raises(ParameterError, match=r"unknown field `width` of Clearance; accepted: "):
        c.replace(width=1.0)
    with pytest.raises(ParameterError, match=r"`gap` must be >= 0 \(got -1.0\)"):
        c.replace(gap=-1.0)


def test_law_forces():
    u = np.array([-2.0, -0.5, 0.0, 0.3, 2.0])
    dz = gd.Clearance([1.0], 1.0, 0.5)
    assert dz.force(u).tolist() == [-1.5, 0.0, 0.0, 0.0, 1.5]
    one = gd.Clearance([1.0], 1.0, 0.5, law="one-sided")
    assert one.force(u).tolist() == [0.0, 0.0, 0.0, 0.0, 1.5] and one.code == ONESIDED
    assert one.slope(u).tolist() == [0.0, 0.0, 0.0, 0.0, 1.0]
    assert gd.Clearance([1.0], 1.0, 0.0, law="linear").force(u).tolist() == u.tolist()
    law = gd.CompiledLaw(_cubic, _cubic_slope)
    assert np.allclose(gd.Clearance([1.0], 1.0, 0.0, law=law).force(u), u + 0.1 * u**3)
    # the rolling law is the paper's bearing element, normalised alike
    from geardyn.model.elements import bearing_element
    assert np.array_equal(gd.Clearance([1.0], 1.0, 0.4, law="roller").force(u),
                          bearing_element(0.4, "roller").force(u))  # fmt: skip


# -- validation: one line naming the field, the value and what is allowed --------------------------
@pytest.mark.parametrize("kw, msg", [
    (dict(M=[[1.0, 0.5], [0.0, 1.0]]), r"`M` must be symmetric \(got max \|M - M\^T\| = 0.5\)"),
    (dict(M=[[1.0, 2.0], [2.0, 1.0]]), r"`M` must be positive definite \(Cholesky fails; "
     r"its smallest eigenvalue is -1\)"),
    (dict(M=np.ones((2, 3))), r"`M` must be a square n x n matrix, n >= 1 \(got shape \(2, 3\)\)"),
    (dict(M=[[np.nan, 0], [0, 1]]), r"`M` must be finite"),
    (dict(C=np.eye(3)), r"`C` must be 2 x 2 like `M` \(got shape \(3, 3\)\)"),
    (dict(K="stiff"), r"`K` must be an array of numbers \(an n x n matrix\) \(got 'stiff'\)"),
    (dict(loads=[1.0]), r"`loads` must have shape \(2,\)"),
    (dict(dof_names=["a"]), r"`dof_names` must hold 2 names, one per coordinate \(got 1\)"),
    (dict(dof_names=["a", "a"]), r"dof_names must be unique \(got 'a' twice\)"),
    (dict(dof_names=["a", "b c"]), r"`dof_names\[1\]` must be a Python identifier"),
    (dict(elements=[gd.Clearance([1.0, 0.0], 1.0, 0.1, name="x"),
                    gd.Clearance([0.0, 1.0], 1.0, 0.1, name="x")]),
     r"element names must be unique \(got 'x' twice\)"),
    (dict(elements=[gd.Clearance([1.0, 0.0, 0.0], 1.0, 0.1)]),
     r"`elements\[0\].row` must have 2 entries, one per coordinate \(got 3\)"),
    (dict(elements=gd.Clearance([1.0, 0.0], 1.0, 0.1)),
     r"`elements` must be a sequence of a Clearance \(got Clearance"),
    (dict(elements=[3]), r"`elements\[0\]` must be a Clearance \(got 3\)"),
    (dict(excitations=[gd.Harmonic([1.0])]),
     r"`excitations\[0\].vector` must have 2 entries, one per coordinate \(got 1\)"),
    (dict(units="imperial"), r"`units` must be one of 'dimensionless', 'SI' \(got 'imperial'\)"),
    (dict(name=3), r"`name` must be a string \(got 3\)"),
])  # fmt: skip
def test_system_validation_messages(kw, msg):
    args = dict(M=np.eye(2), C=np.zeros((2, 2)), K=np.eye(2),
                elements=[gd.Clearance([1.0, -1.0], 1.0, 0.5)])  # fmt: skip
    args.update(kw)
    M, C, K = args.pop("M"), args.pop("C"), args.pop("K")
    with pytest.raises(ParameterError, match=msg):
        gd.LumpedSystem(M, C, K, **args)


@pytest.mark.parametrize("kw, msg", [
    (dict(row=[0.0, 0.0]), r"`row` must have a non-zero entry \(got all zeros\)"),
    (dict(row=[1.0, math.inf]), r"`row` must be finite"),
    (dict(direction=[1.0]), r"`direction` must have as many entries as `row` \(2\) \(got 1\)"),
    (dict(stiffness=0.0), r"`stiffness` must be > 0 \(got 0.0\)"),
    (dict(gap=-0.1), r"`gap` must be >= 0 \(got -0.1\); use 0 for no clearance"),
    (dict(law="hertz"), r"`law` must be one of 'deadzone', 'one-sided', 'linear', 'roller', "
     r"'ball', a RollingBearing or a CompiledLaw \(got 'hertz'\)"),
    (dict(law="linear"), r"`gap` must be 0 with law 'linear' \(got 0.5\)"),
    (dict(law=gd.CompiledLaw(_cubic, _cubic_slope, gap=0.2)),
     r"`gap` must equal the gap of the law CompiledLaw\('custom', gap=0.2\) \(got 0.5\)"),
    (dict(mesh_stiffness=1.0), r"`mesh_stiffness` must be None or a MeshStiffness"),
    (dict(te=np.ones((2, 3))), r"`te\[0\]` must be an amplitude or an \(amplitude, phase\) pair"),
    (dict(te=np.ones(65)), r"`te` must hold 1 to 64 harmonics"),
    (dict(name="mesh.1"), r"`name` must be a Python identifier such as 'mesh1'"),
    (dict(ratio=(2, -1)), r"`ratio\[1\]` must be an integer >= 1 \(got -1\)"),
])  # fmt: skip
def test_clearance_validation_messages(kw, msg):
    args = dict(row=[1.0, -1.0], stiffness=1.0, gap=0.5) | kw
    with pytest.raises(ParameterError, match=msg):
        gd.Clearance(**args)


def test_harmonic_validation_messages():
    with pytest.raises(ParameterError, match=r"`power` must be 0 \(a fixed amplitude\) or 2"):
        gd.Harmonic([1.0], power=1)
    with pytest.raises(ParameterError, match=r"`vector` must have at least one entry"):
        gd.Harmonic([])
    with pytest.raises(ParameterError, match=r"`phase` must be finite"):
        gd.Harmonic([1.0], phase=math.nan)


# -- immutability, equality, replace ---------------------------------------------------------------
def test_frozen_hashable_and_replace():
    a, b = _simple(), _simple()
    assert a == b and hash(a) == hash(b) and len({a, b}) == 1
    assert a.replace(name="other") == a  # labels aside, like GearRotorSystem
    c = a.replace(loads=[0.0, 0.1])
    assert c != a and c.loads.tolist() == [0.0, 0.1]
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.name = "x"
    with pytest.raises(ValueError, match="read-only"):
        a.M[0, 0] = 2.0
    M, _, _ = a.matrices()
    M[0, 0] = 5.0  # a copy
    assert a.M[0, 0] == 1.0
    assert a.elements[0].name == "mesh" and _simple(elements=[
        gd.Clearance([1.0, 0.0], 1.0, 0.1)]).element_names == ("e1",)
    with pytest.raises(ParameterError, match=r"unknown field `mass` of LumpedSystem; accepted: "):
        a.replace(mass=1.0)
    import pickle
    a.tables()
    b = pickle.loads(pickle.dumps(a))
    assert b == a and not b.M.flags.writeable and not b.tables().B.flags.writeable


def test_tables_layout():
    rect = gd.MeshStiffness.rectangular(1.4, 0.3, phase=0.25)
    four = gd.MeshStiffness.fourier([0.1, 0.02], [0.0, 1.0])
    els = [gd.Clearance([1.0, -1.0, 0.0], 2.0, 0.1, mesh_stiffness=rect, ratio=2, te=[0.01]),
           gd.Clearance([0.0, 1.0, -1.0], 1.5, 0.2, direction=[0.0, 1.0, -0.9], law="one-sided",
                        mesh_stiffness=four, ratio=(1, 2)),
           gd.Clearance([0.0, 0.0, 1.0], 3.0, 0.0, law="linear")]  # fmt: skip
    exc = [gd.Harmonic([1.0, 0.0, 0.0], ratio=1, phase=0.3),
           gd.Harmonic([0.0, 0.0, 0.2], ratio=(3, 2), power=2)]  # fmt: skip
    M = np.diag([1.0, 2.0, 3.0])
    s = gd.LumpedSystem(M, 0.1 * M, np.eye(3), elements=els, excitations=exc, loads=[0, 0, 1.0])
    t = s.tables()
    assert (t.n, t.m) == (3, 3) and t is s.tables()
    assert t.B.tolist() == [list(c.row) for c in els] and t.D[1].tolist() == [0.0, 1.0, -0.9]
    assert t.law.tolist() == [1, ONESIDED, 0] and t.zones.tolist() == [3, 2, 1]
    assert t.kt_kind.tolist() == [2, 1, 0] and t.kt_amp.shape == (3, 2)
    assert t.kt_cr.tolist() == [1.4, 0.0, 0.0] and t.kt_phase0.tolist() == [0.25, 0.0, 0.0]
    assert t.te_amp.tolist() == [[0.01], [0.0], [0.0]] and t.ratio.tolist() == [2.0, 0.5, 3.0 / 3]
    assert t.exc_power.tolist() == [0, 2] and t.exc_ratio.tolist() == [1.0, 1.5]
    assert np.allclose(t.Gi, np.linalg.inv(M) @ t.D.T) and np.allclose(t.F0i, [0, 0, 1 / 3])
    assert t.period_ratio == 2.0 and not t.Gi.flags.writeable
    # the arrays say what rhs computes
    rng = np.random.default_rng(3)
    for _ in range(5):
        y, tt, w = rng.normal(size=6), rng.uniform(0, 20), 1.3
        q, v = y[:3], y[3:]
        u = t.B @ q - np.array([0.01 * math.sin(2 * w * tt), 0.0, 0.0])
        k = t.k * np.array([rect(tt, 2 * w), four(tt, 0.5 * w), 1.0])
        f = k * np.array([els[e].force(u[e]) for e in range(3)])
        F = t.F0i + t.exci[0] * math.sin(w * tt + 0.3) + t.exci[1] * (1.5 * w) ** 2 * math.sin(
            1.5 * w * tt)
        acc = F - t.Ci @ v - t.Ki @ q - t.Gi @ f
        assert _close(s.rhs(tt, y, w)[3:], acc) <= 1e-13


def test_contact_zones_are_the_regime():
    els = [gd.Clearance([1.0, 0.0], 1.0, 0.5), gd.Clearance([0.0, 1.0], 1.0, 0.2, law="one-sided"),
           gd.Clearance([1.0, 1.0], 1.0, 0.0, law="linear"),
           gd.Clearance([1.0, -1.0], 1.0, 0.1, te=[0.3])]  # fmt: skip
    s = gd.LumpedSystem(np.eye(2), np.zeros((2, 2)), np.eye(2), elements=els)
    assert s.contact_zones(0.0, [0.7, 0.1], 1.0) == (1, 0, 0, 1)
    assert s.contact_zones(0.0, [-0.7, 0.3], 1.0) == (-1, 1, 0, -1)
    assert s.contact_zones(0.0, [0.0, 0.0], 1.0) == (0, 0, 0, 0)
    # the transmission error shifts the deflection: u = q1 - q2 - 0.3 sin(t)
    t = math.pi / 2
    assert s.contact_zones(t, [0.0, 0.0], 1.0)[3] == -1
    assert s.deflections(t, [0.0, 0.0], 1.0)[3] == pytest.approx(-0.3, abs=1e-15)


def test_str_and_units():
    s = gd.LumpedSystem.from_system(gd.preset("fig17"))
    assert str(s) == ("fig17 (3 coordinates, 3 elements: bearing1 (linear), bearing2 (linear), "
                      "mesh (deadzone))")  # fmt: skip
    assert s.units == "dimensionless" and s.scale is gd.preset("fig17").scale
    assert _simple(units="SI").units == "SI"
    assert lumped_modes(_simple(units="SI")).frequencies_hz == pytest.approx(
        lumped_modes(_simple()).frequencies / (2 * math.pi), rel=1e-15)
    paper = lumped_modes(gd.LumpedSystem.from_system(gd.preset("fig17")))
    assert paper.frequencies_hz == pytest.approx(
        paper.frequencies * gd.preset("fig17").scale.omega_n / (2 * math.pi), rel=1e-15)
    with pytest.raises(ParameterError, match=r"the frequencies in Hz need a system in SI"):
        _ = lumped_modes(_simple()).frequencies_hz
    assert lumped_modes(_simple()).to_dict()["energy_names"] == ["mesh", "K"]


# -- linear modes ----------------------------------------------------------------------------------
def _random_spd(rng, n):
    A = rng.normal(size=(n, n))
    return A @ A.T / n + 0.5 * np.eye(n)


@pytest.mark.parametrize("seed", range(8))
def test_modes_against_eigh_on_random_spd_systems(seed):
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(2, 10)), int(rng.integers(1, 6))
    M, K = _random_spd(rng, n), 0.2 * _random_spd(rng, n)
    els = [gd.Clearance(rng.normal(size=n), float(rng.uniform(0.5, 2.0)), 0.1,
                        law=("deadzone", "one-sided")[e % 2]) for e in range(m)]  # fmt: skip
    s = gd.LumpedSystem(M, 0.01 * M, K, elements=els)
    for contact in ("closed", "open", [e % 2 == 0 for e in range(m)]):
        modes = lumped_modes(s, contact=contact)
        on = [True] * m if contact == "closed" else (
            [False] * m if contact == "open" else contact)
        Kt = K + sum(c.stiffness * np.outer(c.row, c.row) for c, o in zip(els, on) if o)
        w2 = sla.eigh(Kt, M, eigvals_only=True)
        assert np.allclose(modes.frequencies, np.sqrt(w2), rtol=1e-10, atol=0)
        assert np.allclose(modes.energy.sum(axis=1), 1.0, rtol=0, atol=1e-12)
        assert modes.energy.min() >= -1e-12  # strain energies of a symmetric system
        for r in range(n):  # each share is the element's strain energy over the mode's
            psi = modes.shapes[:, r]
            total = psi @ Kt @ psi
            for e, (c, o) in enumerate(zip(els, on)):
                want = c.stiffness * (np.asarray(c.row) @ psi) ** 2 / total if o else 0.0
                assert modes.energy[r, e] == pytest.approx(want, abs=1e-12)
        assert np.allclose(Kt @ modes.shapes, M @ modes.shapes * modes.frequencies**2,
                           atol=1e-9)  # fmt: skip
        assert np.allclose(modes.left.T @ M @ modes.shapes, np.eye(n), atol=1e-9)


def test_modes_of_non_symmetric_directions():
    rng = np.random.default_rng(11)
    n = 4
    M = _random_spd(rng, n)
    rows = [rng.normal(size=n) for _ in range(2)]
    els = [gd.Clearance(r, 1.0, 0.1, direction=r + 0.05 * rng.normal(size=n)) for r in rows]
    s = gd.LumpedSystem(M, 0.01 * M, 0.5 * np.eye(n), elements=els)
    assert not any(c.symmetric for c in s.elements)
    modes = lumped_modes(s)
    Kt = 0.5 * np.eye(n) + sum(c.stiffness * np.outer(c.direction, c.row) for c in els)
    w2 = np.sort(sla.eigvals(Kt, M).real)
    assert np.allclose(modes.frequencies, np.sqrt(w2), rtol=1e-10)
    assert np.allclose(modes.energy.sum(axis=1), 1.0, atol=1e-12)
    assert np.allclose(Kt @ modes.shapes, M @ modes.shapes * modes.frequencies**2, atol=1e-9)
    assert np.allclose(modes.left.T @ M @ modes.shapes, np.eye(n), atol=1e-9)


@pytest.mark.parametrize("name", PRESETS)
def test_modes_of_every_preset_equal_linear_modes(name):
    p = gd.preset(name)
    mine, paper = lumped_modes(gd.LumpedSystem.from_system(p)), gd.linear_modes(p)
    assert np.allclose(mine.frequencies, paper.frequencies, rtol=1e-12, atol=0)
    assert np.allclose(mine.energy.sum(axis=1), 1.0, atol=1e-12)
    assert mine.dofs == paper.dofs


def test_modes_rigid_body_contact_choice_and_refusals():
    s = gd.LumpedSystem.from_system(gd.preset("fig17"))
    open_ = lumped_modes(s, contact="open")
    assert open_.rigid.tolist() == [True, False, False] and open_.frequencies[0] == 0.0
    assert open_.energy[0].tolist() == [0.0] * 4 and open_.contact == (True, True, False)
    assert lumped_modes(s, contact={"mesh": False}).contact == (True, True, False)
    assert np.allclose(open_.energy_of("bearing1") + open_.energy_of("bearing2"),
                       [0.0, 1.0, 1.0])  # fmt: skip
    free = gd.LumpedSystem(np.eye(2), np.zeros((2, 2)), np.zeros((2, 2)),
                           elements=[gd.Clearance([1.0, -1.0], 1.0, 0.5)])
    assert lumped_modes(free).rigid.tolist() == [True, False]
    assert lumped_modes(free, contact="open").rigid.tolist() == [True, True]
    for bad, msg in (("shut", r"`contact` must be 'closed', 'open', a sequence of bools"),
                     ({"gear": True}, r"`contact` names an unknown element 'gear'"),
                     ([True], r"`contact` must hold one bool per element \(3\) \(got 1\)"),
                     ([True, True, 1], r"`contact\['mesh'\]` must be True or False \(got 1\)"),
                     ({"bearing1": False}, r"element 'bearing1' has no clearance and cannot be "
                      r"open")):  # fmt: skip
        with pytest.raises(ParameterError, match=msg):
            lumped_modes(s, contact=bad)
    with pytest.raises(ParameterError, match=r"`name` must be one of bearing1, bearing2, mesh, K"):
        open_.energy_of("gear")
    neg = gd.LumpedSystem(np.eye(2), np.zeros((2, 2)), -np.eye(2), elements=[])
    with pytest.raises(GeardynError, match=r"negative eigenvalue omega\^2 = -1"):
        lumped_modes(neg)
    flutter = gd.LumpedSystem(np.eye(2), np.zeros((2, 2)), [[1.0, 2.0], [-2.0, 1.0]],
                              elements=[])
    with pytest.raises(GeardynError, match=r"complex eigenvalues omega\^2"):
        lumped_modes(flutter)


# -- the independent reference ---------------------------------------------------------------------
def _period_ends(tr):
    return np.vstack([tr.poincare[1:], tr.final_state])


@pytest.mark.parametrize("omega", [1.5, 1.4])
def test_reference_on_fig17_agrees_with_the_exact_solver(omega):
    p = gd.preset("fig17")
    s = gd.LumpedSystem.from_system(p)
    y0 = np.zeros(6)
    tr = gd.simulate(p, omega, periods=30, transient=0, y0=y0, method="exact", save=None)
    ref = lumped_reference(s, omega, 30, y0)
    assert ref.T == 2 * math.pi / omega
    assert np.abs(_period_ends(tr) - ref.states).max() <= 1e-8
    assert ref.counts.tolist() == [0, 0, len(tr.events)] and ref.counts[2] > 0


COMBINED = dict(Fm=0.1, bh=1.0, bb1=0.5, bb2=0.3, Fb1=0.02, Fah=0.1,
                mesh_stiffness=gd.MeshStiffness.rectangular(1.6, 0.3, phase=0.1))  # fmt: skip


def test_reference_with_general_rows_and_non_symmetric_directions():
    """The paper's system with three clearances and a rectangular stiffness, in random
    coordinates z (q = P z) with the equations premultiplied by P^T M^-1: rows b P and
    directions P^T M^-1 d are dense and differ; the motion is the exact solver's."""
    p = gd.GearRotorSystem(**COMBINED)
    rng = np.random.default_rng(5)
    P = np.eye(3) + 0.4 * rng.normal(size=(3, 3))
    s = transformed(gd.LumpedSystem.from_system(p), P)
    assert not any(c.symmetric for c in s.elements) and s.n_regimes == 27
    y0 = np.zeros(6)
    tr = gd.simulate(p, 0.8, periods=30, transient=0, y0=y0, method="exact", save=None)
    ref = lumped_reference(s, 0.8, 30, y0)
    q = np.hstack([ref.states[:, :3] @ P.T, ref.states[:, 3:] @ P.T])
    assert np.abs(_period_ends(tr) - q).max() <= 1e-8
    assert all(ref.counts > 0)
    assert ref.counts.tolist() == np.bincount(tr.events["element"], minlength=3).tolist()


@pytest.mark.parametrize("seed", range(20))
def test_reference_rhs_equals_the_model_rhs_on_random_systems(seed):
    s = random_system(seed)
    f = reference_rhs(s, 0.9)
    rng = np.random.default_rng(seed)
    for _ in range(5):
        y, t = rng.normal(scale=0.5, size=2 * s.n_dof), rng.uniform(0.0, 30.0)
        assert _close(s.rhs(t, y, 0.9), f(t, y)) <= 1e-13


def test_random_systems_span_the_issue_ranges():
    cases = [random_system(seed) for seed in range(20)]
    assert all(2 <= s.n_dof <= 12 and 1 <= s.n_elements <= 8 for s in cases)
    assert all(1 <= len(s.excitations) <= 3 for s in cases) and all(s.commensurate for s in cases)
    assert all(not s.is_linear for s in cases)
    meshes = [[c for c in s.elements if c.mesh_stiffness is not None] for s in cases]
    assert {len(m) for m in meshes} == {0, 1, 2}
    assert all(len({c.mesh_stiffness.phase for c in m}) == len(m) for m in meshes)
    laws = {c.law for s in cases for c in s.elements}
    assert laws == {"deadzone", "one-sided", "linear"}
    sym = {c.symmetric for s in cases for c in s.elements}
    assert sym == {True, False}
    assert {len(s.excitations) for s in cases} == {1, 2, 3}
    assert min(s.n_dof for s in cases) <= 3 and max(s.n_dof for s in cases) >= 11
    assert max(s.n_elements for s in cases) == 8


def _switches(seed):
    s = random_system(seed)
    ref = lumped_reference(s, 0.9, 30, np.zeros(2 * s.n_dof))
    switching = [e for e, c in enumerate(s.elements) if c.zones > 1]
    assert ref.counts.sum() > 0 and all(ref.counts[e] > 0 for e in switching)
    assert np.all(np.isfinite(ref.states)) and np.abs(ref.states).max() < 100
    assert ref.T == pytest.approx(2 * math.pi * float(s.period_ratio) / 0.9, rel=1e-15)


@pytest.mark.parametrize("seed", [8, 11])
def test_reference_switches_on_random_systems(seed):
    _switches(seed)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [s for s in range(20) if s not in (8, 11)])
def test_reference_switches_on_every_random_system(seed):
    _switches(seed)


@pytest.mark.parametrize("seed", [0, 3, 12])
def test_reference_against_the_closed_form_of_linear_systems(seed):
    """Every element linear, transmission errors on them and an inertial excitation: the
    motion is expm(A t) (x0 - x_p(0)) + x_p(t) (a check of the excitation, direction, row
    and transmission-error terms of the general equation)."""
    base = random_system(seed, meshes=0)
    els = [c.replace(law="linear", gap=0.0, te=[(0.05, 0.3), 0.02], ratio=(1, 2))
           for c in base.elements]  # fmt: skip
    exc = list(base.excitations) + [gd.Harmonic(0.1 * np.ones(base.n_dof), ratio=2, power=2)]
    s = base.replace(elements=els, excitations=exc)
    w, n = 0.9, s.n_dof
    M, C, K = s.matrices()
    Mi = np.linalg.inv(M)
    Kt = K + sum(c.stiffness * np.outer(c.direction, c.row) for c in els)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ Kt, -Mi @ C]])
    waves = [(Mi @ np.asarray(h.vector) * (float(h.ratio) * w) ** h.power, float(h.ratio) * w,
              h.phase) for h in exc]  # fmt: skip
    for c in els:
        for ell, (a, ph) in enumerate(c.te, start=1):
            waves.append((Mi @ np.asarray(c.direction) * c.stiffness * a, ell * 0.5 * w, ph))
    xc = -np.linalg.solve(A, np.concatenate([np.zeros(n), Mi @ s.loads]))
    X = [(np.linalg.solve(1j * wj * np.eye(2 * n) - A, np.concatenate([np.zeros(n), g])), wj, ph)
         for g, wj, ph in waves]  # fmt: skip

    def xp(t):
        return xc + sum((Xj * np.exp(1j * (wj * t + ph))).imag for Xj, wj, ph in X)

    x0 = np.zeros(2 * n)
    ref = lumped_reference(s, w, 6, x0)
    for k in range(6):
        t = (k + 1) * ref.T
        exact = xp(t) + sla.expm(A * t) @ (x0 - xp(0.0))
        assert np.abs(ref.states[k] - exact).max() <= 1e-9 * (1 + np.abs(exact).max())
    assert ref.counts.sum() == 0
