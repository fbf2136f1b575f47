"""The paper reproduction (geardyn.paper): the registry, the checks of the paper's statements
and the ``geardyn paper`` command.

Default tier: the cheap checks (Table 1, section 4.4, Fig. 3, Table 2, Fig. 17 classes at
the five Omega_h) run through the registry's own check functions with ``--quick``-sized
settings, and a small end-to-end run of the command. Slow tier: the full reproduction once,
then every check's verdict against the one recorded (differences from the paper are asserted
on the measured value, so a regression shows).
"""

from __future__ import annotations

import json
import math

import pytest
from click.testing import CliRunner

from geardyn import ParameterError, presets
from geardyn.cli.paper_cmd import paper_cmd
from geardyn.paper import AGREES, DIFFERS, EntryData, RunConfig, entries, entry, select
from geardyn.paper.studies import run_study

QUICK = RunConfig.fast()


def _data(e, cfg, labels=None):
    """Run the jobs of the given panel labels of an entry (in this process)."""
    D = EntryData(e, cfg, {})
    for lab, spec in D.specs.items():
        if labels is None or lab in labels:
            D.data[spec.key] = run_study(spec, cfg)
    return D


def _check(e, key):
    return next(c for c in e.checks if c.key == key)


# -- registry --------------------------------------------------------------------------------
def test_every_table_and_figure_has_one_entry():
    keys = [e.key for e in entries()]
    assert len(keys) == len(set(keys))
    figs = {int(k[3:]) for k in keys if k.startswith("fig")}
    assert figs == set(range(3, 34)), sorted(set(range(3, 34)) - figs)
    assert {"table1", "sec4.4"} <= set(keys)


def test_checks_are_unique_and_presets_exist():
    ck = [c.key for e in entries() for c in e.checks]
    assert len(ck) == len(set(ck))
    known = set(presets())
    for e in entries():
        assert set(e.presets) <= known, e.key
        assert e.checks or e.key in ("fig3",), e.key


def test_select_names_and_rejects():
    assert [e.key for e in select("17,table1")] == ["fig17", "table1"]
    with pytest.raises(ParameterError, match="unknown paper item 'fig99'"):
        select("fig99")
    with pytest.raises(ParameterError, match="names no paper item"):
        select(",")


def test_runconfig_validates():
    with pytest.raises(ParameterError, match="`n_omega` must be"):
        RunConfig(n_omega=0)
    assert RunConfig.full().n_omega >= 200  # the paper's resolution
    assert QUICK.quick and QUICK.n_omega < RunConfig.full().n_omega


# -- quick checks: linear model --------------------------------------------------------------
@pytest.mark.parametrize("key", ["table1-k1", "table1-k5", "table1-k10", "table1-fem",
                                 "table1-transverse", "table1-not-excited"])  # fmt: skip
def test_table1_agrees(key):
    r = _check(entry("table1"), key).func(_data(entry("table1"), QUICK))
    assert r.verdict == AGREES, r


def test_two_dof_frequencies():
    e = entry("sec4.4")
    D = _data(e, QUICK)
    assert _check(e, "sec44-uncoupled").func(D).verdict == AGREES
    r = _check(e, "sec44-coupled").func(D)
    # the printed 0.720 does not follow from eq. (11) (ERRATA.md): we find 0.727
    assert r.verdict == DIFFERS
    assert "0.727, 1.101" in r.measured
    assert r.value == pytest.approx(0.007, abs=6e-4)


def test_fig3_bearing_law():
    e = entry("fig3")
    D = _data(e, QUICK)
    assert _check(e, "fig3-linear").func(D).verdict == AGREES
    r = _check(e, "fig3-B").func(D)
    # the unit-slope tangent at 3 b meets the axis at 1.35 b, not at B's 1.63 b
    assert r.verdict == DIFFERS and r.value == pytest.approx(1.35, abs=0.01)


def test_table2_kappa_inconsistent():
    r = _check(entry("fig29"), "table2-kappa").func(EntryData(entry("fig29"), QUICK, {}))
    # (k_b/k_h) kappa_13 = (1.16e9 / 3.44e8) 0.242 = 0.816, not Table 2's 0.950
    assert r.verdict == DIFFERS and r.value == pytest.approx(1.16e9 / 3.44e8 * 0.242)


# -- quick checks: Fig. 17 classes from rest --------------------------------------------------
@pytest.fixture(scope="module")
def fig17():
    e = entry("fig17")
    return e, _data(e, QUICK, labels={"1.5", "1.48", "1.44", "1.402", "1.4"})


@pytest.mark.parametrize("key", ["fig17-1.5", "fig17-1.48", "fig17-1.44", "fig17-1.4"])
def test_fig17_classes(fig17, key):
    e, D = fig17
    r = _check(e, key).func(D)
    assert r.verdict == AGREES, r


def test_fig17_period_eight(fig17):
    e, D = fig17
    st = D.single("1.402")["steady"]
    # 1.402 is past the period-8 band of our cascade: the short quick window sees a long
    # period (32 at full resolution) or no recurrence, never a period below 8
    assert st.kind in ("subharmonic", "quasi-periodic", "chaotic", "undetermined")
    assert st.period is None or st.period >= 8


# -- the command -----------------------------------------------------------------------------
def test_paper_command_writes_report_figures_data(tmp_path):
    out = tmp_path / "po"
    res = CliRunner().invoke(paper_cmd, ["--out", str(out), "--only", "table1,sec4.4,fig3",
                                         "--quick", "--no-progress", "-j", "1"])  # fmt: skip
    assert res.exit_code == 0, res.output
    html = (out / "report.html").read_text()
    for text in ("Table 1", "0.727", "differs", "agrees", "figures/fig3.png"):
        assert text in html
    assert (out / "figures" / "fig3.png").stat().st_size > 1000
    xr = pytest.importorskip("xarray")
    ds = xr.open_dataset(out / "data" / "fig3-fig3.nc", engine="h5netcdf")
    assert float(ds["A"].sel(y=2.0, method="nearest")) == pytest.approx(1.0, abs=0.01)
    doc = json.loads((out / "checks.json").read_text())
    assert doc["items"]["sec4.4"]["checks"][1]["verdict"] == DIFFERS
    # the verdicts at the top, each difference linked to its row in the item's section
    import re

    top = html[html.index("<h2 id=verdicts>"):html.index("<h2 id='table1'>")]
    differing = doc["items"]["sec4.4"]["checks"][1]["key"]
    assert f"href='#sec4.4--{differing}'" in top
    ids = set(re.findall(r"id='([^']+)'", html)) | {"verdicts"}
    assert all(h in ids for h in re.findall(r"href='#([^']+)'", html))


def test_paper_command_list():
    res = CliRunner().invoke(paper_cmd, ["--list"])
    assert res.exit_code == 0 and "fig17" in res.output and "table1" in res.output


# -- slow tier: the full reproduction -----------------------------------------------------------
#: verdicts of the full reproduction; for a "differs" the measured value (check.value) and
#: a tolerance, with why geardyn differs. Keys absent here are asserted to agree.
DIFFERENT = {
    "sec44-coupled": (0.007, 6e-4),  # 0.727, not the printed 0.720 (ERRATA.md)
    "fig3-B": (1.35, 0.01),  # unit-slope tangent at 3 b meets the axis at 1.35 b
    "table2-kappa": (0.816, 0.001),  # Table 2's kappa_ii do not follow from k_b/k_h
    # our cascade: period 32 at 1.402 (period 8 lies just above it, see the bifurcation
    # diagram); the paper's period-eight value is past our 8 -> 16 doubling
    "fig17-1.402": (32.0, 0.0),
    # the internal-excitation jump into single-sided impact is at 0.41, not 0.35
    "fig10-internal": (0.41, 0.01),
    # from rest at 1.1 geardyn finds a period-one non-harmonic orbit, not period three
    "fig18-1.1": (1.0, 0.0),
    # at 1.3 the orbit contracts by only 0.5 % per period: after 800 periods it still looks
    # quasi-periodic, settled (6000+ periods more, as a 20000-period run) it is period one
    "fig18-1.3": (1.0, 0.0),
    # k-hat = 1 (Figs 23/24 (a)): settled, 97 % harmonic, the rest period-one non-harmonic
    # (distortion > 5 %) near the first-peak jump; "all" is not met
    "fig23a-harm": (0.97, 0.01),
    # beyond the second peak at 1/4 load the settled points are harmonic (10000-period runs
    # from the same warm states agree); the short window read them as quasi-periodic
    "fig33-chaos": (0.05, 0.05),
}


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    from geardyn.paper import reproduce

    return reproduce(tmp_path_factory.mktemp("paper"), progress=False)


@pytest.mark.slow
def test_full_reproduction_has_no_errors(full):
    for k, v in full.results.items():
        assert not v["errors"], (k, v["errors"])


@pytest.mark.slow
@pytest.mark.parametrize("key", sorted(DIFFERENT))
def test_full_recorded_differences(full, key):
    r = next(r for _, ck, _, r in full.checks() if ck == key)
    value, tol = DIFFERENT[key]
    assert r.verdict == DIFFERS and math.isclose(r.value, value, abs_tol=tol), r


@pytest.mark.slow
@pytest.mark.parametrize("key", ["fig4-y", "fig4-p", "fig6a-jumps", "fig6b-jumps",
                                 "fig7a-jumps", "fig7b-jumps", "fig6c-both", "fig10-equal",
                                 "fig10-order", "fig16-ratio", "fig17-1.5", "fig17-1.48",
                                 "fig17-1.44", "fig17-1.4", "fig19a-peaks", "fig20a-peaks",
                                 "fig19-sym", "fig27a-linear", "fig27b-double",
                                 "fig30a", "fig30b", "fig21a-harm", "fig22a-harm"])  # fmt: skip
def test_full_agreements(full, key):
    r = next(r for _, ck, _, r in full.checks() if ck == key)
    assert r.verdict == AGREES, r
