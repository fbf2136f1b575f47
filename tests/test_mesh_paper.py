"""Issue 15, the beyond-the-paper item of ``geardyn paper``: registered last, marked, and
its quick check (the damped Mathieu onset) agrees."""

from geardyn import presets
from geardyn.paper import AGREES, EntryData, RunConfig, entries, entry


def test_registered_last_and_marked():
    keys = [e.key for e in entries()]
    assert keys[-1] == "mesh-stiffness" and keys.count("mesh-stiffness") == 1
    e = entry("mesh-stiffness")
    assert e.title.startswith("Beyond the paper") and "Not in the paper" in e.caption
    assert set(e.presets) <= set(presets())
    assert all(c.statement.startswith("(Beyond the paper") for c in e.checks)
    quick = {lab: s.system.name for lab, s in e.specs(RunConfig.fast()).items()}
    assert not any(lab.startswith("fourier") for lab in quick)  # kept small at --quick
    assert any(lab.startswith("fourier") for lab in e.specs(RunConfig.full()))


def test_mathieu_check_agrees():
    e = entry("mesh-stiffness")
    c = next(c for c in e.checks if c.key == "mesh-mathieu")
    assert c.quick
    r = c.func(EntryData(e, RunConfig.fast(), {}))
    assert r.verdict == AGREES and abs(r.value - 1.0) < 1e-3
