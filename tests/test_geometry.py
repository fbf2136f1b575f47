"""Gear geometry and ISO 6336-1 method B stiffness (issue 25 item 1): the published test
vector, a helical and a profile-shifted pair against an independent statement of the
formulas written here, the two mistakes seen in public code, limits and one-line refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import geardyn as gd
from geardyn.geometry import BasicRack, GearPair

C = (0.04723, 0.15551, 0.25791, -0.00635, -0.11654, -0.00193, -0.24188, 0.00529, 0.00182)


def test_python_gearbox_worked_example_to_four_digits():
    g = GearPair(22, 40, 2.5e-3, 34e-3, pressure_angle=20.0)
    assert round(g.transverse_contact_ratio, 3) == 1.647
    assert round(g.single_stiffness, 2) == 12.84
    assert round(g.mesh_stiffness, 2) == 19.07
    assert round(g.mesh_stiffness_beta, 2) == 16.21
    assert g.k_mesh == pytest.approx(6.48e8, rel=1e-3)
    assert g.center_distance == pytest.approx(77.5e-3, rel=1e-12)
    assert g.overlap_ratio == 0.0
    assert g.C_B == pytest.approx(0.975) and g.C_R == 1.0 and g.C_M == 0.8


def _independent(z1, z2, mn, b, an_deg, beta_deg, x1, x2, ha=1.0, hf=1.25):
    """ISO 21771 / ISO 6336-1 method B written again: the contact ratio by the tangent form
    of the path of contact, alpha_wt by a bracketing root, q' term by term."""
    an, beta = math.radians(an_deg), math.radians(beta_deg)
    at = math.atan(math.tan(an) / math.cos(beta))
    inv = lambda a: math.tan(a) - a  # noqa: E731
    target = inv(at) + 2 * math.tan(an) * (x1 + x2) / (z1 + z2)
    awt = brentq(lambda a: inv(a) - target, 1e-3, 1.5, xtol=1e-15)
    mt = mn / math.cos(beta)
    d1, d2 = z1 * mt, z2 * mt
    da1, da2 = d1 + 2 * mn * (ha + x1), d2 + 2 * mn * (ha + x2)
    aa1, aa2 = math.acos(d1 * math.cos(at) / da1), math.acos(d2 * math.cos(at) / da2)
    eps = (z1 * (math.tan(aa1) - math.tan(awt)) + z2 * (math.tan(aa2) - math.tan(awt))) / (
        2 * math.pi)
    bb = math.asin(math.sin(beta) * math.cos(an))
    zn1, zn2 = z1 / (math.cos(bb) ** 2 * math.cos(beta)), z2 / (math.cos(bb) ** 2 * math.cos(beta))
    q = (C[0] + C[1] / zn1 + C[2] / zn2 + C[3] * x1 + C[4] * x1 / zn1 + C[5] * x2 + C[6] * x2 / zn2
         + C[7] * x1 * x1 + C[8] * x2 * x2)  # fmt: skip
    cb = (1 + 0.5 * (1.2 - hf)) * (1 - 0.02 * (20 - an_deg))
    c1 = 0.8 * cb * math.cos(beta) / q
    cga = c1 * (0.75 * eps + 0.25)
    a_w = (d1 + d2) / 2 * math.cos(at) / math.cos(awt)
    return dict(eps=eps, c1=c1, cga=cga, aw=a_w, epsb=b * math.sin(beta) / (math.pi * mn))


@pytest.mark.parametrize("case", [
    dict(z1=19, z2=57, mn=3e-3, b=40e-3, an_deg=20.0, beta_deg=15.0, x1=0.0, x2=0.0),
    dict(z1=21, z2=47, mn=2e-3, b=25e-3, an_deg=20.0, beta_deg=0.0, x1=0.35, x2=-0.1),
    dict(z1=27, z2=33, mn=4e-3, b=50e-3, an_deg=22.5, beta_deg=22.0, x1=0.2, x2=0.3),
])  # fmt: skip
def test_helical_and_profile_shifted_pairs_match_an_independent_statement(case):
    g = GearPair(case["z1"], case["z2"], case["mn"], case["b"], pressure_angle=case["an_deg"],
                 helix_angle=case["beta_deg"], x1=case["x1"], x2=case["x2"])  # fmt: skip
    ref = _independent(**case)
    assert g.transverse_contact_ratio == pytest.approx(ref["eps"], rel=1e-12)
    assert g.single_stiffness == pytest.approx(ref["c1"], rel=1e-12)
    assert g.mesh_stiffness == pytest.approx(ref["cga"], rel=1e-12)
    assert g.center_distance == pytest.approx(ref["aw"], rel=1e-12)
    assert g.overlap_ratio == pytest.approx(ref["epsb"], rel=1e-12)
    assert g.k_mesh == pytest.approx(ref["cga"] * case["b"] * 1e9, rel=1e-12)


def test_c9_multiplies_x2_squared_and_c8_x1_squared():
    # (the mistake seen in public code: C9 x1^2). Equal and opposite-signed shifts separate
    # the terms; each q' term is checked against its own coefficient.
    base = GearPair(30, 30, 2e-3, 20e-3)
    only1 = GearPair(30, 30, 2e-3, 20e-3, x1=0.5)
    only2 = GearPair(30, 30, 2e-3, 20e-3, x2=0.5)
    q0 = 1 / base.theoretical_single_stiffness
    zn = 30.0
    assert 1 / only1.theoretical_single_stiffness - q0 == pytest.approx(
        C[3] * 0.5 + C[4] * 0.5 / zn + C[7] * 0.25, rel=1e-12)
    assert 1 / only2.theoretical_single_stiffness - q0 == pytest.approx(
        C[5] * 0.5 + C[6] * 0.5 / zn + C[8] * 0.25, rel=1e-12)


def test_basic_rack_factor_takes_the_pressure_angle_in_degrees():
    # C_B = [1 + 0.5 (1.2 - h_fP/m)] [1 - 0.02 (20 - alpha_Pn / deg)]: 0.975 * 1.1 at 25 deg
    # (with alpha in radians inside, the mistake seen in public code, it would be ~0.71)
    g = GearPair(30, 40, 2e-3, 20e-3, pressure_angle=25.0)
    assert g.C_B == pytest.approx(0.975 * 1.1, rel=1e-14)
    g = GearPair(30, 40, 2e-3, 20e-3, rack=BasicRack(dedendum=1.4))
    assert g.C_B == pytest.approx(1 + 0.5 * (1.2 - 1.4), rel=1e-14)


def test_monotonicity_and_limits():
    eps = [GearPair(z, 2 * z, 2e-3, 20e-3).transverse_contact_ratio for z in (18, 25, 40, 80)]
    assert np.all(np.diff(eps) > 0)
    k = [GearPair(25, 50, 2e-3, b).k_mesh for b in (10e-3, 20e-3, 40e-3)]
    assert k[1] == pytest.approx(2 * k[0], rel=1e-14) and k[2] == pytest.approx(4 * k[0])
    # a softer material: c' scales by E / E_st with E = 2 E1 E2 / (E1 + E2)
    steel = GearPair(25, 50, 2e-3, 20e-3)
    mixed = GearPair(25, 50, 2e-3, 20e-3, E2=110e9)
    e = 2 * 206e9 * 110e9 / (206e9 + 110e9)
    assert mixed.single_stiffness == pytest.approx(steel.single_stiffness * e / 206e9)
    # the internal ring has z_n2 = inf and a larger contact ratio than the external pair
    ring = GearPair(22, 60, 2.5e-3, 34e-3, internal=True)
    ext = GearPair(22, 60, 2.5e-3, 34e-3)
    assert ring.virtual_teeth[1] == math.inf
    assert ring.transverse_contact_ratio > ext.transverse_contact_ratio
    assert ring.center_distance == pytest.approx((60 - 22) * 2.5e-3 / 2)
    # solid discs of the reference diameter
    m1 = 7850 * math.pi * (22 * 2.5e-3 / 2) ** 2 * 34e-3
    assert GearPair(22, 40, 2.5e-3, 34e-3).masses[0] == pytest.approx(m1, rel=1e-12)
    assert GearPair(22, 40, 2.5e-3, 34e-3).inertias[0] == pytest.approx(
        m1 * (22 * 2.5e-3 / 2) ** 2 / 2, rel=1e-12)


def test_blank_factor_formula_86():
    g = GearPair(25, 50, 2e-3, 20e-3, web_width=10e-3, rim_thickness=6e-3)
    assert g.C_R == pytest.approx(1 + math.log(0.5) / (5 * math.exp(6e-3 / (5 * 2e-3))))
    assert g.single_stiffness < GearPair(25, 50, 2e-3, 20e-3).single_stiffness


def test_mesh_stiffness_variation_has_the_contact_ratio_and_the_iso_mean():
    g = GearPair(22, 40, 2.5e-3, 34e-3)
    k = g.mesh_stiffness_variation(phase=0.25)
    assert isinstance(k, gd.MeshStiffness) and k.kind == "rectangular"
    assert k.contact_ratio == pytest.approx(g.transverse_contact_ratio, rel=1e-14)
    # one-pair level c'/c_gamma_alpha, mean 1 (the form's normalisation)
    assert k.minimum() == pytest.approx(g.single_stiffness / g.mesh_stiffness, rel=1e-12)
    two = 1 + k.amplitude * (2 - k.contact_ratio)
    one = 1 - k.amplitude * (k.contact_ratio - 1)
    mean = two * (k.contact_ratio - 1) + one * (2 - k.contact_ratio)
    assert mean == pytest.approx(1.0, rel=1e-14)
    assert 1 < two / one < 2  # less than twice one pair (ISO's 0.75 eps + 0.25 < eps)


@pytest.mark.parametrize("kwargs, match", [
    (dict(z1=12, z2=40), r"gear 1 is undercut: `x1` = 0 is below x_min = 0\.298"),
    (dict(x1=1.5, x2=0.4), r"gear 1 has pointed teeth"),
    (dict(z1=16, z2=16, pressure_angle=30.0, rack=BasicRack(addendum=0.6, dedendum=0.85)),
     r"contact ratio eps_alpha = 0\.80\d+ is below 1"),
    (dict(x1=-0.4, x2=-0.3, z1=40), r"`x1` \+ `x2` = -0\.7 is outside -0\.5 <= x1 \+ x2 <= 2"),
    (dict(module=2.5), r"`module` must be in \[0\.0002, 0\.1\] \(got 2\.5\); in metres"),
    (dict(pressure_angle=0.35),
     r"`pressure_angle` must be in \[10, 35\] \(got 0\.35\); in degrees"),
    (dict(z1=3), r"`z1`"),
    (dict(z1=40, z2=30, internal=True), r"`z2` \(the ring\) must exceed `z1` = 40"),
    (dict(web_width=10e-3), r"`web_width` and `rim_thickness` go together"),
])  # fmt: skip
def test_one_line_refusals(kwargs, match):
    a = dict(z1=22, z2=40, module=2.5e-3, face_width=34e-3)
    a.update(kwargs)
    with pytest.raises(gd.ParameterError, match=match) as e:
        GearPair(**a)
    assert "\n" not in str(e.value)
