"""SI both ways (issue 21 item 4): SI inputs swept and mapped, rpm / Hz axes, the physical
scale in every dataset, implausible SI inputs refused, the explorer's SI fields."""

from __future__ import annotations

import pytest

import geardyn as gd
from geardyn import GearRotorSystem, ParameterError, PhysicalScale
from geardyn.model.si import ImplausibleInputWarning

#: the SI data of the paper's section 3 / 5.3 system, with a load, a TE and 25 teeth
PHYS = dict(m_g1=1.0, m_g2=1.0, I_g1=8e-4, I_g2=8e-4, d_g1=0.08, d_g2=0.08, k_h=2e8,
            k_hat=5.0, zeta_h=0.05, zeta_b1=0.01, zeta_b2=0.01, backlash=2e-4, T_mean=80.0,
            e_amp=5e-6, teeth=25)  # fmt: skip
FAST = dict(transient=20, periods=8, per_period=16, progress=False, workers=1)


@pytest.fixture(scope="module")
def si_system():
    return GearRotorSystem.from_physical(**PHYS)


# -- implausible SI inputs -----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("change", "match"),
    [
        (dict(e_amp=1.0), r"`e_amp` = 1 m is not a transmission error .*plausible: 0 to 1 mm"),
        (dict(e_amp=[5e-6, 2e-3]), r"`e_amp` = 0.002 m is not a transmission error"),
        (dict(backlash=1e-7, e_amp=1e-4), r"`e_amp` = 0.0001 m \(100 um\) is 1e\+03 times the "
         r"backlash 1e-07 m \(0.1 um\); plausible: up to 100 x the backlash"),
        (dict(backlash=0.02), r"`backlash` = 0.02 m is not a backlash .*0 to 10 mm"),
        (dict(clearance2=0.05), r"`clearance2` = 0.05 m is not a bearing clearance"),
        (dict(T_mean=1e5), r"`T_mean` = 100000 N m gives a static mesh deflection .* = "
         r"0.0125 m \(plausible: up to 1 mm"),
    ],
)
def test_implausible_si_inputs_are_refused_with_the_numbers(change, match):
    with pytest.raises(ParameterError, match=match):
        GearRotorSystem.from_physical(**{**PHYS, **change})


def test_strict_false_warns_and_builds():
    with pytest.warns(ImplausibleInputWarning, match=r"`e_amp` = 1 m"):
        s = GearRotorSystem.from_physical(**{**PHYS, "e_amp": 1.0}, strict=False)
    assert s.Fah == pytest.approx(1.0 / 1e-4)
    assert issubclass(ImplausibleInputWarning, gd.GeardynWarning)
    with pytest.raises(ParameterError, match=r"`strict` must be True or False"):
        GearRotorSystem.from_physical(**PHYS, strict="no")


# -- the SI inputs kept, identities unchanged ----------------------------------------------------
def test_scale_keeps_the_si_inputs_outside_equality_hash_and_repr(si_system):
    sc = si_system.scale
    assert sc.si_inputs["T_mean"] == 80.0 and sc.si_inputs["teeth"] == 25
    bare = PhysicalScale(**sc.known())
    assert bare == sc and hash(bare) == hash(sc) and repr(bare) == repr(sc)
    assert "inputs" not in sc.known() and bare.si_inputs == {}


def test_scale_rebuilt_from_attrs(si_system):
    sc = si_system.scale
    attrs = {**sc.to_attrs(), "param_Fm": 1.0, "scale_unknown": 3.0}
    back = PhysicalScale.from_attrs(attrs)
    assert back == sc and isinstance(back.teeth, int)
    assert PhysicalScale.from_attrs({"param_Fm": 1.0}) is None
