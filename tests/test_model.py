"""The model layer: eq. (3a) matrices, SI <-> dimensionless conversion, validation messages,
and the element laws (4)-(7)."""

import ast
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import geardyn
from geardyn import GearRotorSystem, MissingScaleError, ParameterError, PhysicalScale
from geardyn.model.elements import (
    APPROX_B_FACTOR,
    BALL,
    DEADZONE,
    HERTZ,
    LINEAR,
    ROLLER,
    RollingBearing,
    bearing_element,
    element_force,
    element_stiffness,
    mesh_element,
    tangent_clearance,
)

PAPER = dict(m_g1=1.0, m_g2=1.0, I_g1=0.0008, I_g2=0.0008, d_g1=0.08, d_g2=0.08, k_h=2e8)
M_C1 = 0.25  # eq. (1e) with the section 3 data
W_N = math.sqrt(2e8 / M_C1)


# -- eq. (3a) --------------------------------------------------------------------------------
def test_matrices_of_eq_3a():
    s = GearRotorSystem(kappa11=1.1, kappa22=1.2, kappa13=0.3, kappa23=0.4, zeta11=0.01,
                        zeta22=0.02, zeta13=0.03, zeta23=0.04, zeta33=0.05)  # fmt: skip
    M, C, K = s.matrices()
    np.testing.assert_array_equal(M, [[1, 0, 0], [0, 1, 0], [-1, 1, 1]])
    np.testing.assert_allclose(C, 2 * np.array([[0.01, 0, 0.03], [0, 0.02, -0.04], [0, 0, 0.05]]))
    np.testing.assert_allclose(K, [[1.1, 0, 0.3], [0, 1.2, -0.4], [0, 0, 1]])


def test_forcing_of_eq_3b():
    s = GearRotorSystem(Fm=1.5, Fah=0.5, FaT=0.2, Fb1=0.1, Fb2=0.3)
    F0, Fh, FT = s.forcing()
    np.testing.assert_array_equal(F0, [-0.1, 0.3, 1.5])
    np.testing.assert_array_equal(Fh, [0, 0, 0.5])
    np.testing.assert_array_equal(FT, [0, 0, 0.2])


def test_clamping_gives_eq_11_and_the_gear_pair():
    s = GearRotorSystem(clamp=("y_g1",), kappa22=0.64, kappa23=0.1, zeta22=0.01,
                        zeta23=0.0125, zeta33=0.05, Fm=2.0)  # fmt: skip
    M, C, K = s.matrices()
    assert s.dofs == ("y_g2", "p") and s.n_dof == 2
    assert s.state_names == ("y_g2", "p", "y_g2_dot", "p_dot")
    np.testing.assert_array_equal(M, [[1, 0], [1, 1]])  # eq. (11)
    np.testing.assert_allclose(C, 2 * np.array([[0.01, -0.0125], [0, 0.05]]))
    np.testing.assert_allclose(K, [[0.64, -0.1], [0, 1]])
    sdof = GearRotorSystem(clamp=("y_g2", "y_g1"))
    assert sdof.clamp == ("y_g1", "y_g2") and sdof.dofs == ("p",)
    assert GearRotorSystem(clamp="y_g1").clamp == ("y_g1",)


def test_elements_follow_clearances():
    s = GearRotorSystem(bh=1.0, bb1=0.0, bb2=2.0, bearing="B")
    kinds = [e.kind for e in s.elements]
    assert kinds == [LINEAR, DEADZONE, DEADZONE]
    assert s.elements[1].gap == pytest.approx(APPROX_B_FACTOR * 2.0)
    assert s.is_piecewise_linear and not s.is_linear
    assert GearRotorSystem().is_linear
    assert not GearRotorSystem(bb1=1.0, bearing="roller").is_piecewise_linear


# -- SI <-> dimensionless (eqs. 1d-g, 3c-k) --------------------------------------------------
@pytest.mark.parametrize("k_hat", [1.0, 5.0, 10.0])
def test_from_physical_table1_data(k_hat):
    s = GearRotorSystem.from_physical(**PAPER, k_hat=k_hat, zeta_h=0.05, zeta_b1=0.01,
                                      zeta_b2=0.01, backlash=2e-4)  # fmt: skip
    assert s.kappa11 == pytest.approx(0.25 * k_hat) and s.kappa22 == pytest.approx(0.25 * k_hat)
    assert s.kappa13 == pytest.approx(0.25) and s.kappa23 == pytest.approx(0.25)
    assert s.zeta11 == pytest.approx(0.01) and s.zeta22 == pytest.approx(0.01)
    assert s.zeta13 == pytest.approx(0.0125) and s.zeta23 == pytest.approx(0.0125)
    assert s.zeta33 == pytest.approx(0.05)
    assert s.bh == pytest.approx(1.0)
    sc = s.scale
    assert sc.m_c1 == pytest.approx(M_C1) and sc.omega_n == pytest.approx(W_N)
    assert sc.b_c == pytest.approx(1e-4) and sc.k_b1 == pytest.approx(k_hat * 2e8)


def test_from_physical_damping_coefficients_equal_ratios():
    c_h = 2 * 0.05 * M_C1 * W_N
    c_b = 2 * 0.01 * 1.0 * W_N
    a = GearRotorSystem.from_physical(**PAPER, k_hat=5, c_h=c_h, c_b1=c_b, c_b2=c_b, b_c=1e-5)
    b = GearRotorSystem.from_physical(**PAPER, k_hat=5, zeta_h=0.05, zeta_b1=0.01,
                                      zeta_b2=0.01, b_c=1e-5)  # fmt: skip
    for name in ("zeta11", "zeta22", "zeta13", "zeta23", "zeta33"):
        assert getattr(a, name) == pytest.approx(getattr(b, name), rel=1e-12)


def test_from_physical_forces_and_lengths():
    b_c = 1e-5
    T, e, F_b = 80.0, 5e-6, 2000.0
    s = GearRotorSystem.from_physical(**PAPER, k_hat=5, clearance1=2e-5, clearance2=2e-5,
                                      T_mean=T, F_b1=F_b, F_b2=F_b, e_amp=e)  # fmt: skip
    assert s.scale.b_c == pytest.approx(b_c)  # default b_c: the bearing clearance b_b
    assert s.bb1 == pytest.approx(1.0) and s.bb2 == pytest.approx(1.0) and s.bh == 0
    F_mean = 2 * T / 0.08  # eq. (1f): 2000 N
    assert s.scale.F_mean == pytest.approx(F_mean)
    assert s.Fm == pytest.approx(F_mean / (M_C1 * b_c * W_N**2))  # eq. (3i)
    assert s.Fm == pytest.approx(1.0)
    assert s.Fah == pytest.approx(e / b_c)  # eq. (3j)
    # section 5.3.2: a preload equal to the mean force is F_bi = 0.25 for F_m = 1.0
    assert s.Fb1 == pytest.approx(0.25) and s.Fb2 == pytest.approx(0.25)


def test_torque_fluctuation_is_the_equivalent_mesh_force():
    """Torque T on gear 1 alone accelerates x = d/2 theta_1 by (d/2) T / I; in eq. (1c) that
    is the force F_aT bar = m_c1 d T / (2 I) (eq. 1g with the missing d_g1 restored)."""
    T_alt = 10.0
    s = GearRotorSystem.from_physical(**PAPER, k_hat=1, T_alt=T_alt, backlash=2e-4)
    F_aT = M_C1 * 0.08 * T_alt / (2 * 0.0008)
    assert s.FaT == pytest.approx(F_aT / (M_C1 * 1e-4 * W_N**2))


def test_scale_conversions():
    s = GearRotorSystem.from_physical(**PAPER, k_hat=1, backlash=2e-4, teeth=25)
    sc = s.scale
    assert sc.frequency_hz(1.0) == pytest.approx(W_N / (2 * math.pi))
    assert sc.length_um(2.0) == pytest.approx(200.0)
    assert sc.time_s(W_N) == pytest.approx(1.0)
    assert sc.rpm(1.0) == pytest.approx(60 * W_N / (2 * math.pi) / 25)
    assert sc.mesh_force(1.0, 0.0) == pytest.approx(2e8 * 1e-4)


def test_missing_scale_is_named():
    s = geardyn.preset("table1-k5")  # physical system known, b_c not
    with pytest.raises(MissingScaleError, match="needs the physical quantity `b_c`"):
        s.scale.length_um(1.0)
    with pytest.raises(MissingScaleError, match="`teeth`"):
        s.scale.rpm(1.0)


# -- every rejection and its message ---------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(kappa11=-1.0), r"`kappa11` must be > 0 \(got -1.0\)"),
        (dict(kappa23=0.0), r"`kappa23` must be > 0 \(got 0.0\)"),
        (dict(bb1=-0.1), r"`bb1` must be >= 0 \(got -0.1\); use 0 for a linear bearing"),
        (dict(bh=-2), r"`bh` must be >= 0 \(got -2.0\); use 0 for a linear mesh"),
        (dict(zeta33=-0.01), r"`zeta33` must be >= 0 \(got -0.01\)"),
        (dict(Fah=-0.5), r"`Fah` must be >= 0 \(got -0.5\)"),
        (dict(Fm=float("nan")), r"`Fm` must be finite \(got nan\)"),
        (dict(kappa22=float("inf")), r"`kappa22` must be finite \(got inf\)"),
        (dict(Fb1=float("-inf")), r"`Fb1` must be finite \(got -inf\)"),
        (dict(zeta11="0.01"), r"`zeta11` must be a real number \(got '0.01'\)"),
        (dict(Fm=True), r"`Fm` must be a real number \(got True\)"),
        (dict(bearing="needle"), r"`bearing` must be one of 'A', 'B', 'roller', 'ball'.*'needle'"),
        (dict(bearing=3), r"`bearing` must be one of .*RollingBearing \(got 3\)"),
        (dict(clamp=("p",)), r"`clamp` may contain only 'y_g1' and 'y_g2' \(got 'p'\)"),
        (dict(clamp=("y_g3",)), r"`clamp` may contain only .*'y_g3'"),
        (dict(clamp=("y_g1",), Fb1=0.1), r"`Fb1` must be 0 when y_g1 is clamped \(got 0.1\)"),
        (dict(clamp=("y_g1", "y_g2"), Fb2=-0.2), r"`Fb2` must be 0 when y_g2 is clamped"),
        (dict(clamp=("y_g1",), bb1=1.0), r"`bb1` must be 0 when y_g1 is clamped \(got 1.0\)"),
        (dict(clamp=("y_g2",), bb2=0.5), r"`bb2` must be 0 when y_g2 is clamped"),
        (dict(scale="SI"), r"`scale` must be a PhysicalScale or None \(got 'SI'\)"),
    ],
)
def test_system_rejections(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        GearRotorSystem(**kwargs)


def test_unknown_parameter_names():
    with pytest.raises(ParameterError, match=r"unknown parameter `kapa11`; accepted: .*kappa11"):
        GearRotorSystem.from_dimensionless(kapa11=1.0)
    with pytest.raises(ParameterError, match=r"unknown parameter `Fa`; accepted:"):
        GearRotorSystem().replace(Fa=1.0)
    with pytest.raises(ParameterError, match=r"`kappa11` must be > 0"):
        GearRotorSystem().replace(kappa11=-1)  # replace validates again


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(k_hat=1.0), r"`b_c` \(characteristic length \[m\]\) is required when there is no "
         "backlash and no bearing clearance"),
        (dict(k_hat=1.0, k_b1=2e8, backlash=1e-4),
         r"give either `k_hat` or `k_b1`/`k_b2`, not both"),
        (dict(k_b1=2e8, backlash=1e-4), r"`k_b1` and `k_b2` \(or `k_hat`\) are required"),
        (dict(k_hat=1, c_h=10.0, zeta_h=0.05, backlash=1e-4), r"give either `c_h` or `zeta_h`"),
        (dict(k_hat=1, c_b2=1.0, zeta_b2=0.01, backlash=1e-4), r"give either `c_b2` or `zeta_b2`"),
        (dict(k_hat=1, backlash=-1e-4), r"`backlash` must be >= 0 \(got -0.0001\); use 0 for a "
         "linear mesh"),
        (dict(k_hat=1, clearance2=-1e-5, backlash=1e-4), r"`clearance2` must be >= 0"),
        (dict(k_hat=-1, backlash=1e-4), r"`k_hat` must be > 0 \(got -1.0\)"),
        (dict(k_hat=1, backlash=1e-4, b_c=0.0), r"`b_c` must be > 0 \(got 0.0\)"),
        (dict(k_hat=1, backlash=1e-4, e_amp=-1e-6), r"`e_amp` must be >= 0"),
        (dict(k_hat=1, backlash=1e-4, zeta_h=-0.1), r"`zeta_h` must be >= 0"),
        (dict(k_hat=1, backlash=1e-4, T_mean=float("nan")), r"`T_mean` must be finite"),
        (dict(k_hat=1, backlash=1e-4, teeth=0), r"`teeth` must be an integer >= 1 \(got 0\)"),
        (dict(k_hat=1, backlash=1e-4, spin=3), r"unknown parameter `spin`"),
    ],
)
def test_from_physical_rejections(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        GearRotorSystem.from_physical(**PAPER, **kwargs)


@pytest.mark.parametrize("name", ["m_g1", "I_g2", "d_g1", "k_h"])
def test_from_physical_rejects_non_positive_inertia_and_stiffness(name):
    with pytest.raises(ParameterError, match=rf"`{name}` must be > 0 \(got -1.0\)"):
        GearRotorSystem.from_physical(**{**PAPER, name: -1.0}, k_hat=1, backlash=1e-4)


def test_bearing_and_scale_rejections():
    with pytest.raises(ParameterError, match=r"`exponent` must be >= 1 \(got 0.5\); use 3/2"):
        RollingBearing(0.5, 10)
    with pytest.raises(ParameterError, match=r"`exponent` must be > 0 \(got -1.0\)"):
        RollingBearing(-1.0, 10)
    with pytest.raises(ParameterError, match=r"`elements` must be an integer >= 1 \(got 0\)"):
        RollingBearing(1.5, 0)
    with pytest.raises(ParameterError, match=r"`elements` must be an integer >= 1 \(got 9.5\)"):
        RollingBearing(1.5, 9.5)
    with pytest.raises(ParameterError, match=r"`b_c` must be > 0 \(got -1.0\)"):
        PhysicalScale(b_c=-1.0)
    with pytest.raises(ParameterError, match=r"`c_h` must be >= 0 \(got -2.0\)"):
        PhysicalScale(c_h=-2.0)


def test_unknown_preset_message():
    with pytest.raises(ParameterError, match=r"unknown preset 'fig99'; .*`geardyn presets`"):
        geardyn.preset("fig99")


# -- element laws (4)-(7) --------------------------------------------------------------------
_u = st.floats(-50.0, 50.0, allow_nan=False)
_gap = st.floats(0.0, 10.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(u=_u, gap=_gap)
def test_dead_zone_law_eq_4(u, gap):
    e = mesh_element(gap)
    f = float(e.force(np.array([u]))[0])
    assert float(e.force(np.array([-u]))[0]) == -f  # odd symmetry
    if abs(u) <= gap:
        assert f == 0.0  # no force inside the clearance
    else:
        assert f == pytest.approx(u - math.copysign(gap, u), abs=1e-12)
    k = float(e.stiffness(np.array([u]))[0])
    if gap == 0:
        assert e.kind == LINEAR and f == u and k == 1.0  # zero backlash: linear mesh
    else:
        assert e.kind == DEADZONE and k == (1.0 if abs(u) > gap else 0.0)


@settings(max_examples=100, deadline=None)
@given(u=_u, gap=st.floats(0.01, 5.0))
def test_approximations_a_and_b(u, gap):
    a, b = bearing_element(gap, "A"), bearing_element(gap, "B")
    assert a.kind == DEADZONE and a.gap == gap
    assert b.kind == DEADZONE and b.gap == pytest.approx(1.63 * gap)
    fa, fb = float(a.force(np.array([u]))[0]), float(b.force(np.array([u]))[0])
    assert abs(fb) <= abs(fa)  # B is A with a wider clearance
    assert bearing_element(0.0, "A").kind == LINEAR == bearing_element(0.0, "B").kind


def _eq6(y, gap, n, Z):
    """Independent NumPy evaluation of eq. (6), unscaled, for y >= 0."""
    c = np.cos(2 * np.pi * np.arange(Z) / Z)
    d = y * c - gap
    m = (c > 0) & (d > 0)
    return np.sum(d[m] ** n * c[m])


@pytest.mark.parametrize("law", [ROLLER, BALL, RollingBearing(1.5, 12)])
@pytest.mark.parametrize("gap", [0.0, 0.5, 1.0, 3.0])
def test_hertz_unit_tangent_slope_at_three_clearances(law, gap):
    e = bearing_element(gap, law)
    assert e.kind == HERTZ
    y_ref = 3 * gap if gap > 0 else 1.0
    k = element_stiffness(e.kind, e.gap, e.exponent, e.scale, e.elements, y_ref)
    assert k == pytest.approx(1.0, rel=1e-12)
    # the compiled derivative is the derivative of the compiled force (central difference)
    h = 1e-6 * max(y_ref, 1.0)
    fp = element_force(e.kind, e.gap, e.exponent, e.scale, e.elements, y_ref + h)
    fm = element_force(e.kind, e.gap, e.exponent, e.scale, e.elements, y_ref - h)
    assert (fp - fm) / (2 * h) == pytest.approx(1.0, rel=1e-7)


@settings(max_examples=150, deadline=None)
@given(u=_u, gap=st.floats(0.0, 5.0))
def test_hertz_law_eq_6(u, gap):
    e = bearing_element(gap, ROLLER)
    f = float(e.force(np.array([u]))[0])
    assert float(e.force(np.array([-u]))[0]) == -f  # odd symmetry
    if abs(u) <= gap:
        assert f == 0.0
    elif abs(u) - gap > 1e-200:  # (u - b)^n underflows to 0 for denormal penetrations
        assert f > 0 if u > 0 else f < 0
    assert f == pytest.approx(math.copysign(e.scale * _eq6(abs(u), gap, 10 / 9, 15), u),
                              rel=1e-12, abs=1e-300)  # fmt: skip
    assert float(e.stiffness(np.array([u]))[0]) >= 0.0  # monotone


def test_hertz_single_roller_just_beyond_clearance():
    """Only the roller at alpha = 0 is loaded for b < y < b / cos(2 pi / Z)."""
    e = bearing_element(1.0, ROLLER)
    y = 1.05  # < 1 / cos(24 deg) = 1.0946
    assert float(e.force(np.array([y]))[0]) == pytest.approx(e.scale * 0.05 ** (10 / 9))


def test_tangent_clearance_of_fig3_roller():
    """Axis intercept of the unit-slope tangent at 3 b: 1.35 b for n = 10/9, Z = 15, between
    approximation A (b) and the paper's B (1.63 b)."""
    n, Z = 10 / 9, 15
    h = 1e-6
    slope = (_eq6(3 + h, 1.0, n, Z) - _eq6(3 - h, 1.0, n, Z)) / (2 * h)
    expected = 3 - _eq6(3.0, 1.0, n, Z) / slope
    assert tangent_clearance(1.0, ROLLER) == pytest.approx(expected, rel=1e-8)
    assert 1.0 < tangent_clearance(1.0, ROLLER) < APPROX_B_FACTOR
    assert tangent_clearance(1.0, ROLLER) == pytest.approx(1.347, abs=1e-3)


def test_element_vectorised_shape():
    e = bearing_element(1.0, "roller")
    u = np.linspace(-4, 4, 12).reshape(3, 4)
    assert e.force(u).shape == (3, 4) and e.stiffness(u).shape == (3, 4)


# -- layering: imports point downwards only (DESIGN.md) --------------------------------------
LAYERS = ["model", "linear", "integrate", "analysis", "hb", "continuation", "study", "plot",
          "basins", "paper", "web", "cli"]  # fmt: skip


def _imported_layers(path: Path, pkg_root: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    rel = path.relative_to(pkg_root).parts
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level == 0:
                parts = (node.module or "").split(".")
                if parts[0] != "geardyn":
                    continue
                target = parts[1:]
            else:
                base = list(rel[:-1])[: len(rel) - node.level]
                target = base + (node.module.split(".") if node.module else [])
            names = [a.name for a in node.names]
            if target:
                out.add(target[0])
            else:  # "from .. import x": x is the subpackage
                out.update(names)
        elif isinstance(node, ast.Import):
            for a in node.names:
                parts = a.name.split(".")
                if parts[0] == "geardyn" and len(parts) > 1:
                    out.add(parts[1])
    return {t for t in out if t in LAYERS}


def test_layers_import_downwards_only():
    root = Path(geardyn.__file__).parent
    bad = []
    for layer in LAYERS:
        d = root / layer
        if d.is_dir():
            files = list(d.rglob("*.py"))
        else:  # a single-module layer, e.g. cli.py
            files = [d.with_suffix(".py")] if d.with_suffix(".py").exists() else []
        for f in files:
            for target in _imported_layers(f, root):
                if LAYERS.index(target) > LAYERS.index(layer):
                    bad.append(f"{f.relative_to(root)} imports {target}")
    assert not bad, "layer violations: " + "; ".join(bad)
