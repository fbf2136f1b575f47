"""Issue 23, item 2: one parameter registry and one system reader (system_from_spec).

Every name a user can set or vary is defined once (geardyn.model.parameters.PARAMETERS),
and TOML, JSON and --set are syntaxes of one mapping read by geardyn.system_from_spec, so a
name works everywhere with one message. And (item 3) settings= with a conflicting solver
keyword is refused, never silently ignored.
"""

import numpy as np
import pytest

import geardyn as gd
from geardyn import ParameterError
from geardyn.cli._common import system_from as cli_system
from geardyn.model.parameters import (
    PARAMETERS,
    allowed_parameters,
    apply,
    continuable_parameters,
    value_of,
)
from geardyn.study import Settings
from geardyn.study.studyfile import StudyFileError, parse_study
from geardyn.web.api import system_from as json_system

FIG17 = gd.preset("fig17")
TINY = dict(transient=4, periods=2, per_period=16, tangent=False, classify=False,
            progress=False, workers=1)  # fmt: skip
PHYS = dict(m_g1=1.0, m_g2=1.0, I_g1=8e-4, I_g2=8e-4, d_g1=0.08, d_g2=0.08, k_h=2e8,
            k_hat=5.0, zeta_h=0.05, backlash=2e-4, T_mean=80.0, e_amp=5e-6)  # fmt: skip


def _toml_system(system: dict):
    """The system of a study file whose [system] table is ``system`` (a dict)."""
    doc = {"kind": "simulate", "system": system, "simulate": {"omega": 1.2}}
    return parse_study(doc).system


def _message(call) -> str:
    with pytest.raises(ParameterError) as e:
        call()
    return str(e.value)


# -- the registry ---------------------------------------------------------------------------
def test_every_name_is_defined_once_with_its_meaning():
    for name in ("omega", "omega_T", "k_hat", "bb", "Fah_ratio", "Fah2", "Fah3",
                 "stiffness_amplitude", "contact_ratio", "stiffness_phase", "T_mean",
                 "backlash", "clearance1", "e_amp", "kappa11", "zeta33", "bh"):  # fmt: skip
        p = PARAMETERS[name]
        assert p.name == name and p.description and p.numeric
    assert set(allowed_parameters()) == {k for k, p in PARAMETERS.items() if p.numeric}
    assert PARAMETERS["stiffness_amplitude"].requires == "a `mesh_stiffness`"
    assert "from_physical" in PARAMETERS["backlash"].requires
    assert {"omega", "k_hat", "bb", "stiffness_amplitude", "backlash"} <= set(
        continuable_parameters())
    assert "omega_T" not in continuable_parameters() and "rpm" not in continuable_parameters()


@pytest.mark.parametrize("name, value", [("kappa11", 0.0), ("zeta33", -0.1), ("bh", -1.0),
                                         ("Fm", float("nan")), ("kappa13", 2e6)])
def test_the_system_checks_its_fields_with_the_registry_bounds(name, value):
    assert _message(lambda: gd.GearRotorSystem(**{name: value})) == \
        _message(lambda: PARAMETERS[name].check(value))  # fmt: skip


@pytest.mark.parametrize("name, value", [("m_g1", 0.0), ("k_h", -1.0), ("backlash", -1e-4),
                                         ("clearance2", -1e-4), ("T_mean", float("inf"))])
def test_from_physical_checks_its_inputs_with_the_registry_bounds(name, value):
    assert _message(lambda: gd.GearRotorSystem.from_physical(**{**PHYS, name: value})) == \
        _message(lambda: PARAMETERS[name].check(value))  # fmt: skip


def test_a_derived_name_reads_back_what_it_set():
    rect = gd.preset("mesh-3dof-rectangular")
    for system, name, value in [(FIG17, "k_hat", 3.0), (FIG17, "bb", 0.5),
                                (FIG17.replace(Fm=0.2), "Fah_ratio", 0.5), (FIG17, "Fah2", 0.01),
                                (rect, "stiffness_amplitude", 0.3), (rect, "contact_ratio", 1.4),
                                (rect, "stiffness_phase", 0.25), (FIG17, "zeta33", 0.07)]:
        got = apply(system, 1.0, None, name, value)[0]
        assert value_of(got, name) == pytest.approx(value, rel=1e-15), name
    si = gd.GearRotorSystem.from_physical(**PHYS)
    assert value_of(apply(si, 1.0, None, "backlash", 3e-4)[0], "backlash") == 3e-4
    with pytest.raises(ParameterError, match=r"`k_hat` of the system is not defined"):
        value_of(FIG17.replace(kappa11=0.3), "k_hat")


# -- the same name everywhere ---------------------------------------------------------------
def test_k_hat_is_one_name_for_sweep_regime_map_and_continue_branch():
    sw = gd.sweep(FIG17, omega=1.5, k_hat=[4.0, 5.0], direction="up", **TINY)
    assert [s.kappa11 for s in sw.systems] == [4.0 * FIG17.kappa13, 5.0 * FIG17.kappa13]
    rm = gd.regime_map(FIG17, ("omega", [1.5, 1.6]), ("k_hat", [4.0, 5.0]), n_keep=2, **TINY)
    assert rm.kinds.shape == (2, 2)
    orb = gd.shoot(FIG17, 1.58)
    assert value_of(FIG17, "k_hat") == 5.0
    br = gd.continue_branch(orb, "k_hat", 5.05, max_points=6, max_step=0.02, stability=False,
                            detect=False, measures=False)  # fmt: skip
    assert br.parameter == "k_hat" and br.values[0] == 5.0 and br.values.size >= 2
    end = gd.shoot(FIG17.replace(kappa11=br.values[-1] * FIG17.kappa13,
                                 kappa22=br.values[-1] * FIG17.kappa23), 1.58,
                   y0=br.states[-1])  # fmt: skip
    assert np.abs(end.y0 - br.states[-1]).max() <= 1e-7


def test_k_hat_is_one_name_for_toml_json_set_and_preset():
    want = FIG17.replace(kappa11=2.0 * FIG17.kappa13, kappa22=2.0 * FIG17.kappa23)
    assert _toml_system({"preset": "fig17", "set": {"k_hat": 2.0}}) == want
    assert json_system({"preset": "fig17", "set": {"k_hat": 2.0}}) == want
    assert cli_system("fig17", ["k_hat=2"]) == want
    assert gd.preset("fig17", k_hat=2.0) == want
    assert gd.system_from_spec({"preset": "fig17", "set": {"k_hat": 2.0}}) == want
    dimensionless = {"kappa11": 1.0, "kappa22": 1.0, "bh": 1.0, "k_hat": 2.0}
    assert _toml_system({"dimensionless": dimensionless}).kappa11 == 0.5
    assert json_system({"system": dimensionless}).kappa11 == 0.5


def test_si_inputs_of_set_are_merged_into_the_physical_source():
    want = gd.GearRotorSystem.from_physical(**{**PHYS, "backlash": 3e-4})
    spec = {"physical": PHYS, "set": {"backlash": 3e-4}}
    assert gd.system_from_spec(spec) == want and json_system(spec) == want
    assert _toml_system(spec) == want
    assert gd.system_from_spec(spec).scale.si_inputs["backlash"] == 3e-4


def test_parametric_stability_takes_the_registry_name():
    s = gd.preset("mesh-sdof-fourier")
    a = gd.parametric_stability(s, [1.0, 2.0], [0.0, 0.4], steps=32,
                                parameter="stiffness_amplitude")  # fmt: skip
    b = gd.parametric_stability(s, [1.0, 2.0], [0.0, 0.4], steps=32, parameter="amplitude")
    assert np.array_equal(a.multipliers, b.multipliers)
    with pytest.raises(ParameterError, match=r"did you mean `stiffness_amplitude`\?"):
        gd.parametric_stability(s, [1.0], [0.1], parameter="stifness_amplitude")


# -- one message ----------------------------------------------------------------------------
@pytest.mark.parametrize("name, value, words", [
    ("kappa11", -1.0, "`kappa11` must be > 0 (got -1.0)."),
    ("k_hat", -2.0, "`k_hat` must be > 0 (got -2.0)."),
    ("bh", -0.5, "`bh` must be >= 0 (got -0.5); use 0 for a linear mesh."),
    ("contact_ratio", 1.5, "cannot vary `contact_ratio`: the system has no `mesh_stiffness`"),
])  # fmt: skip
def test_one_message_for_a_bad_value_in_toml_json_and_set(name, value, words):
    json_msg = _message(lambda: json_system({"preset": "fig17", "set": {name: value}}))
    cli_msg = _message(lambda: cli_system("fig17", [f"{name}={value}"]))
    with pytest.raises(StudyFileError) as e:
        _toml_system({"preset": "fig17", "set": {name: value}})
    assert json_msg == cli_msg and json_msg.startswith(words), json_msg
    assert str(e.value) == f"study file: `system.set`: {json_msg}"


def test_typos_get_a_suggestion_everywhere():
    for call in (lambda: json_system({"preset": "fig17", "set": {"k_hta": 2.0}}),
                 lambda: cli_system("fig17", ["k_hta=2"]),
                 lambda: _toml_system({"preset": "fig17", "set": {"k_hta": 2.0}}),
                 lambda: gd.preset("fig17", k_hta=2.0)):  # fmt: skip
        assert "unknown parameter `k_hta`; did you mean k_hat? accepted:" in _message(call)
    msg = _message(lambda: gd.sweep(FIG17, omega=1.5, k_hta=[1.0, 2.0], **TINY))
    assert msg.startswith("cannot vary parameter 'k_hta'; did you mean the parameter `k_hat`?")
    orb = gd.shoot(FIG17, 1.58)
    msg = _message(lambda: gd.continue_branch(orb, "k_hta", 5.1))
    assert msg.startswith("`parameter` must be 'omega' or one of the continuable") and \
        msg.endswith("did you mean `k_hat`?")  # fmt: skip
    msg = _message(lambda: gd.continue_branch(orb, "omega_T", 1.2))
    assert msg.startswith("`parameter` 'omega_T' cannot be continued")
    msg = _message(lambda: json_system({"physical": {**PHYS, "backlsh": 1e-4}}))
    assert msg.startswith("`backlsh` is not an argument of from_physical; did you mean "
                          "`backlash`?")
    msg = _message(lambda: gd.system_from_spec({"presett": "fig17"}))
    assert msg.startswith("unknown key `presett` of a system; did you mean `preset`?")


def test_a_frequency_or_a_label_is_not_a_system_change():
    msg = _message(lambda: gd.system_from_spec({"preset": "fig17", "set": {"omega": 1.2}}))
    assert msg.startswith("`omega` is a frequency of the run, not a parameter of the system")
    msg = _message(lambda: cli_system("fig17", ["description=x"]))
    assert msg.startswith("`description` is the preset's label, not a parameter")


# -- settings= and a conflicting keyword ----------------------------------------------------
def test_settings_with_a_conflicting_keyword_is_refused():
    s = Settings(transient=4, periods=2, per_period=16, tangent=False, classify=False)
    run = dict(progress=False, workers=1)
    with pytest.raises(ParameterError, match=r"`transient`=5000 conflicts with "
                                             r"`settings.transient`=4"):
        gd.sweep(FIG17, [1.5, 1.6], settings=s, transient=5000, **run)
    with pytest.raises(ParameterError, match=r"`periods`=9 conflicts with `settings.periods`=2"):
        gd.regime_map(FIG17, ("omega", [1.5, 1.6]), ("Fm", [0.1, 0.2]), settings=s, periods=9,
                      **run)  # fmt: skip
    with pytest.raises(ParameterError, match=r"`periods`=32 conflicts"):
        gd.bifurcation_diagram(FIG17, "omega", [1.5, 1.6], settings=s, periods=32, **run)
    # the same value twice, or a keyword left at its default, is no conflict
    sw = gd.sweep(FIG17, [1.5, 1.6], settings=s, transient=4, **run)
    assert sw.settings == s
    assert gd.bifurcation_diagram(FIG17, "omega", [1.5, 1.6], settings=s, **run).sweep \
        .settings == s  # fmt: skip
