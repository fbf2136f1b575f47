"""The registry of the paper's parameter sets (geardyn.model.presets)."""

import numpy as np
import pytest

import geardyn
from geardyn import GearRotorSystem, ParameterError, linear_modes, linear_response
from geardyn.model.presets import Preset, preset_record, presets

REGISTRY = presets()

# panel letters only where the panels differ in system parameters
EXPECTED = (
    ["table1-k1", "table1-k5", "table1-k10", "fig4", "fig5", "fig5-A", "fig5-B"]
    + [f"fig{n}{p}" for n in (6, 7, 8, 9) for p in "abc"]
    + ["fig10", "fig10-internal", "fig10-external"]
    + [f"fig{n}" for n in range(11, 19)]
    + [f"fig{n}{p}" for n in (19, 20) for p in "abc"]
    + [f"fig{n}{p}" for n in (21, 22) for p in "ab"]
    + [f"fig{n}{p}" for n in range(23, 29) for p in "abc"]
    + ["munro-1", "munro-0.75", "munro-0.5", "munro-0.25"]
)
#: beyond the paper (issue 15): the time-varying mesh stiffness, after the paper's sets
MESH = [f"mesh-{n}-{f}" for n in ("sdof", "3dof") for f in ("rectangular", "fourier")]
OBSERVABLES = {"y_g1", "y_g2", "p", "dte"}


def test_registry_is_exactly_the_expected_names_in_paper_order():
    assert list(REGISTRY) == EXPECTED + MESH


def test_every_figure_of_sections_4_and_5_has_a_preset():
    for n in range(4, 29):
        assert any(k == f"fig{n}" or k.startswith((f"fig{n}a", f"fig{n}-")) for k in REGISTRY), n


@pytest.mark.parametrize("name", EXPECTED + MESH)
def test_every_preset_builds_and_is_documented(name):
    rec = REGISTRY[name]
    assert isinstance(rec, Preset) and rec.name == name
    s = geardyn.preset(name)
    assert isinstance(s, GearRotorSystem) and s is rec.system and s.name == name
    assert s.description == rec.description and s.statement == rec.statement
    assert len(rec.description) > 20 and "\n" not in rec.description
    assert len(rec.statement) > 20 and "\n" not in rec.statement
    assert rec.figure
    lo, hi = rec.omega_range
    assert 0 < lo <= hi
    assert rec.observables and set(rec.observables) <= OBSERVABLES
    for ob in rec.observables:
        assert ob == "dte" or ob in s.dofs
    for w in rec.omegas:
        assert lo <= w <= hi
    m = linear_modes(s)  # a stable, well-posed linear model
    assert np.all(m.frequencies > 0) and m.least_damped_rate > 0
    assert rec.summary()["name"] == name


def test_two_dof_presets_clamp_y_g1():
    for name in EXPECTED[3:22]:  # fig4 ... fig10-external
        s = geardyn.preset(name)
        assert s.clamp == ("y_g1",) and s.n_dof == 2, name
        assert REGISTRY[name].figure.startswith(("Fig. 4", "Fig. 5", "Fig. 6", "Fig. 7",
                                                 "Fig. 8", "Fig. 9", "Fig. 10"))  # fmt: skip
    for name in EXPECTED[22:]:
        assert geardyn.preset(name).n_dof == 3, name


def test_section4_cases():
    """Section 4.4: (a) bh = 0, bb2 = 1; (b) bh = 10, bb2 = 0; (c) bh = 10, bb2 = 1."""
    for fig in (6, 7, 8, 9):
        a, b, c = (geardyn.preset(f"fig{fig}{p}") for p in "abc")
        assert (a.bh, a.bb2) == (0.0, 1.0)
        assert (b.bh, b.bb2) == (10.0, 0.0)
        assert (c.bh, c.bb2) == (10.0, 1.0)
        kap = (0.25, 0.25) if fig in (6, 7) else (0.64, 0.10)
        for s in (a, b, c):
            assert (s.kappa22, s.kappa23) == kap
            assert s.Fm == (1.0 if fig in (6, 7) else 2.0) and s.Fah == 0.5
            assert (s.zeta22, s.zeta23, s.zeta33) == (0.01, 0.0125, 0.05)
    np.testing.assert_allclose(linear_modes(geardyn.preset("fig6a")).frequencies,
                               [0.43702, 1.14412], atol=5e-6)  # fmt: skip
    np.testing.assert_allclose(linear_modes(geardyn.preset("fig8a")).frequencies,
                               [0.72670, 1.10087], atol=5e-6)  # fmt: skip


def test_fig5_laws_and_amplitude_reading():
    assert [geardyn.preset(n).bearing for n in ("fig5", "fig5-A", "fig5-B")] == ["roller", "A", "B"]
    assert REGISTRY["fig5"].extra["laws"] == ("roller", "A", "B")
    s = geardyn.preset("fig5-A")
    assert s.Fah == 0.5 and s.bb2 == 1.0 and s.bh == 0.0
    # the reason for F_ah = 0.5 (caption) over 0.05 (text): with 0.05 the linear y_g2a peak
    # stays inside the bearing clearance, so no jump could occur
    w = np.linspace(0.2, 2.0, 901)
    lin = s.replace(bb2=0.0)
    assert linear_response(lin.replace(Fah=0.05), w).of("y_g2").max() < s.bb2
    assert linear_response(lin, w).of("y_g2").max() > s.bb2


def test_fig10_excitations():
    both, internal, external = (geardyn.preset(n) for n in
                                ("fig10", "fig10-internal", "fig10-external"))  # fmt: skip
    assert (both.Fah, both.FaT) == (0.5, 0.5)
    assert (internal.Fah, internal.FaT) == (0.5, 0.0)
    assert (external.Fah, external.FaT) == (0.0, 0.5)
    assert "0.35" in REGISTRY["fig10"].statement
    # the paper: both excitations give the same amplitude at Omega = 1 (linear model too)
    ri = linear_response(internal.replace(bb2=0.0), 1.0, excitation="internal")
    re = linear_response(external.replace(bb2=0.0), 1.0, excitation="external")
    np.testing.assert_allclose(ri.amplitude, re.amplitude, rtol=1e-12)


@pytest.mark.parametrize("fig, omega", [(11, 0.6), (12, 0.85), (13, 1.0), (14, 0.65), (15, 0.85)])
def test_section51_single_omega_figures(fig, omega):
    rec = REGISTRY[f"fig{fig}"]
    assert rec.omega == omega and rec.omegas == (omega,) and not rec.is_sweep
    s = rec.system
    assert (s.kappa11, s.kappa22, s.kappa13, s.kappa23) == (1.25, 1.25, 0.25, 0.25)
    assert (s.Fm, s.Fah, s.bh, s.bb1, s.bb2) == (1.0, 0.5, 0.0, 1.0, 1.0)


def test_routes_to_chaos():
    f17, f18 = REGISTRY["fig17"], REGISTRY["fig18"]
    assert f17.omegas == (1.5, 1.48, 1.44, 1.402, 1.4)
    assert f18.omegas == (1.1, 1.2, 1.3, 1.4)
    s = f17.system  # section 5.2 text
    assert (s.kappa11, s.kappa22, s.kappa13, s.kappa23) == (1.25, 1.25, 0.25, 0.25)
    assert (s.Fm, s.Fah, s.bh, s.bb1, s.bb2, s.Fb1, s.Fb2) == (0.1, 0.05, 1.0, 0, 0, 0, 0)
    assert f18.system.kappa11 == 0.25 and f18.system.bh == 1.0
    np.testing.assert_array_equal(np.round(linear_modes(s).frequencies, 3), (0.758, 1.118, 1.475))


@pytest.mark.parametrize("name, k_hat, Fah, Fb, bh, bb", [
    ("fig19a", 1, 0.05, 0, 1, 0), ("fig19b", 5, 0.05, 0, 1, 0), ("fig20c", 10, 0.05, 0, 1, 0),
    ("fig21b", 1, 0.1, 0, 1, 0), ("fig22a", 1, 0.05, 0, 1, 0),
    ("fig23a", 1, 0.5, 0, 0, 1), ("fig24c", 10, 0.5, 0, 0, 1),
    ("fig25a", 5, 0.5, 0, 0, 1), ("fig25b", 5, 1.0, 0, 0, 1), ("fig25c", 5, 0.5, 0.25, 0, 1),
    ("fig26b", 5, 1.0, 0, 0, 1), ("fig26c", 5, 0.5, 0.25, 0, 1),
    ("fig27b", 5, 5.0, 0, 0, 1), ("fig28c", 10, 5.0, 0, 0, 1),
])  # fmt: skip
def test_section53_parameters(name, k_hat, Fah, Fb, bh, bb):
    s = geardyn.preset(name)
    assert s.kappa11 == s.kappa22 == 0.25 * k_hat and s.kappa13 == s.kappa23 == 0.25
    assert s.Fah == Fah and s.Fb1 == s.Fb2 == Fb and s.bh == bh and s.bb1 == s.bb2 == bb
    assert (s.zeta11, s.zeta13, s.zeta33) == (0.01, 0.0125, 0.05)


def test_preload_of_fig25c_is_the_mean_force():
    """Section 5.3.2: F_bi bar = F_m bar corresponds to F_bi = 0.25 for F_m = 1.0."""
    s = geardyn.preset("fig25c")
    sc = s.scale
    F_b_bar = s.Fb1 * sc.m_g1 * sc.b_c * sc.omega_n**2  # eq. (3h)
    assert F_b_bar == pytest.approx(sc.F_mean)


@pytest.mark.parametrize("names, b_c", [
    (("fig17", "fig18", "fig19a", "fig20b", "fig21a", "fig22b"), 1e-4),
    (("fig23a", "fig24b", "fig25c", "fig26a"), 1e-5),
    (("fig27a", "fig28c"), 1e-6),
])  # fmt: skip
def test_physical_scales(names, b_c):
    for name in names:
        sc = geardyn.preset(name).scale
        assert sc.b_c == pytest.approx(b_c) and sc.k_h == 2e8
        assert sc.m_c1 == pytest.approx(0.25) and sc.omega_n == pytest.approx((2e8 / 0.25) ** 0.5)
        k_hat = geardyn.preset(name).kappa11 / 0.25
        assert sc.k_b1 == pytest.approx(k_hat * 2e8)


def test_ball_and_roller_figures_carry_the_same_physical_load():
    """Figs 27-28 (F_m = 10, b_c = 0.001 mm) are the load of Figs 23-26 (F_m = 1, 0.01 mm)."""
    roller, ball = geardyn.preset("fig23b").scale, geardyn.preset("fig27b").scale
    assert ball.F_mean == pytest.approx(roller.F_mean)
    assert geardyn.preset("fig27b").Fah * ball.b_c == pytest.approx(
        geardyn.preset("fig23b").Fah * roller.b_c)  # the same static transmission error


TABLE2 = {  # Munro's rig, Table 2 (ERRATA.md): F_m, F_ah, k_h, kappa_ii
    "munro-1": (0.183, 0.0058, 3.44e8, 0.950),
    "munro-0.75": (0.146, 0.0178, 3.22e8, 0.966),
    "munro-0.5": (0.105, 0.0296, 3.01e8, 0.983),
    "munro-0.25": (0.0579, 0.0393, 2.72e8, 1.007),
}


@pytest.mark.parametrize("name", sorted(TABLE2))
def test_munro_table2(name):
    Fm, Fah, k_h, kappa = TABLE2[name]
    s = geardyn.preset(name)
    assert (s.Fm, s.Fah, s.kappa11, s.kappa22) == (Fm, Fah, kappa, kappa)
    assert s.kappa13 == s.kappa23 == 0.242
    assert (s.zeta11, s.zeta22, s.zeta13, s.zeta23, s.zeta33) == (0.01, 0.01, 0.00375,
                                                                  0.00375, 0.015)  # fmt: skip
    assert s.bh == 1.0 and s.bb1 == s.bb2 == 0.0 and s.n_dof == 3  # linear bearings
    assert s.scale.b_c == pytest.approx(0.06e-3)  # 2 b_h = 0.12 mm
    assert s.scale.k_h == k_h and s.scale.k_b1 == s.scale.k_b2 == 1.16e9
    assert s.scale.omega_n is None  # masses are not in the text
    assert REGISTRY[name].observables == ("dte",)
    assert REGISTRY[name].extra["load_fraction"] == float(name.split("-")[1])


def test_preset_lookup_and_overrides():
    assert geardyn.preset("FIG17") is geardyn.preset("fig17")
    s = geardyn.preset("fig17", Fm=0.2)
    assert s.Fm == 0.2 and geardyn.preset("fig17").Fm == 0.1
    with pytest.raises(ParameterError, match=r"`Fm` must be finite"):
        geardyn.preset("fig17", Fm=float("nan"))
    with pytest.raises(ParameterError, match=r"unknown parameter `Fmean`"):
        geardyn.preset("fig17", Fmean=1.0)
    with pytest.raises(ParameterError, match=r"unknown preset 'fig6'; did you mean .*'fig6a'"):
        geardyn.preset("fig6")
    assert preset_record("fig6A").name == "fig6a"


def test_presets_returns_a_copy():
    reg = presets()
    reg.pop("fig17")
    assert "fig17" in presets()
