"""``geardyn basins``: basins of attraction from the shell, resumable with --store."""

from __future__ import annotations

import json

import xarray as xr
from click.testing import CliRunner

from geardyn.cli import main

GRID = ("--x", "p:-6:6:6", "--y", "p_dot:-6:6:5")


def _run(*args):
    return CliRunner().invoke(main, ["basins", *args])


def test_basins_writes_files_and_resumes(tmp_path):
    nc, png, st = tmp_path / "b.nc", tmp_path / "b.png", tmp_path / "store"
    r = _run("fig4", "--omega", "1.15", *GRID, "--store", str(st), "--out", str(nc),
             "--plot", str(png), "--no-progress")  # fmt: skip
    assert r.exit_code == 0, r.output
    assert "harmonic" in r.output and "period-3 subharmonic" in r.output
    assert "0 of 5 rows loaded" in r.output
    with xr.open_dataset(nc) as ds:
        assert ds["label"].dims == ("p_dot", "p") and ds.sizes["attractor"] == 2
        assert ds.attrs["study_kind"] == "basins"
    assert png.stat().st_size > 10_000
    r2 = _run("fig4", "--omega", "1.15", *GRID, "--store", str(st), "--no-progress", "--json")
    assert r2.exit_code == 0, r2.output
    doc = json.loads(r2.output)
    assert sorted((a["kind"], a["period"]) for a in doc["attractors"]) == [
        ("harmonic", 1), ("subharmonic", 3)]  # fmt: skip
    # another computation in the same store is refused, the store left as it was
    r3 = _run("fig4", "--omega", "1.2", *GRID, "--store", str(st), "--no-progress")
    assert r3.exit_code == 2 and "different study" in r3.output, r3.output


def test_basins_refuses_bad_input_in_one_line(tmp_path):
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "mine.txt").write_text("not geardyn's")
    for args, text in (
        (["--x", "p:-6:6", "--y", "p_dot:-6:6:4"], "is not NAME:LO:HI:N"),
        (["--x", "q:-6:6:4", "--y", "p_dot:-6:6:4"], "`x` coordinate must be one of"),
        (["--x", "p:6:-6:4", "--y", "p_dot:-6:6:4"], "`x` low must be < high"),
        ([*GRID, "--fix", "y_g2"], "is not NAME=VALUE"),
        ([*GRID, "--fix", "p=1"], "an axis of the grid"),
        ([*GRID, "--out", str(tmp_path / "b.txt")], "must end in .nc"),
        ([*GRID, "--plot", str(tmp_path / "b.nc")], "must end in .png, .pdf or .svg"),
        ([*GRID, "--store", str(foreign)], "is not a geardyn store"),
    ):
        r = _run("fig4", "--omega", "1.15", *args, "--no-progress")
        assert r.exit_code == 2, (args, r.output)
        assert text in r.output and "Traceback" not in r.output, (args, r.output)
        assert len(r.output.strip().splitlines()) == 1, r.output
    assert (foreign / "mine.txt").read_text() == "not geardyn's"
    assert sorted(p.name for p in foreign.iterdir()) == ["mine.txt"]


def test_basins_exit_3_when_starts_escape(tmp_path):
    # starts beyond the runaway limit (1e12) end at once: label -1, exit status 3
    nc = tmp_path / "e.nc"
    r = _run("fig4", "--omega", "1.15", "--x", "p:1e13:2e13:2", "--y", "p_dot:0:1:2",
             "--out", str(nc), "--no-progress")  # fmt: skip
    assert r.exit_code == 3, r.output
    assert "4 start(s) escaped or failed" in r.output and "escape / failed: 100.0 %" in r.output
    with xr.open_dataset(nc) as ds:
        assert (ds["label"].values == -1).all() and ds.sizes["attractor"] == 0


# -- study files: kind = "basins" / "attractors" ------------------------------------------
def _basins_doc(**plan):
    import tomllib
    from pathlib import Path

    doc = tomllib.loads((Path(__file__).resolve().parents[1] / "examples" /
                         "basins.toml").read_text())  # fmt: skip
    doc["basins"]["x"]["num"] = doc["basins"]["y"]["num"] = 4
    doc["basins"].update(plan)
    return doc


def test_basins_study_file_runs_and_resumes(tmp_path):
    from geardyn.study import parse_study, run_study

    study = parse_study(_basins_doc())
    r1 = run_study(study, out=tmp_path / "r", progress=False)
    assert r1.status_line() == "points: 16 SUCCESS" and r1.failed == 0
    assert {"harmonic", "period-3 subharmonic"} == set(r1.result.counts())
    r2 = run_study(study, out=tmp_path / "r", progress=False)
    assert r2.stats["tasks_loaded"] == 4 and r2.stats["tasks_computed"] == 0
    with xr.open_dataset(r2.files["netcdf"]) as ds:
        assert ds.attrs["study_kind"] == "basins" and ds.attrs["study_name"] == "fig4-basins"
        assert (ds["label"].values == r1.result.labels).all()


def test_attractors_study_file_runs(tmp_path):
    from geardyn.study import parse_study, run_study

    doc = {"kind": "attractors", "system": {"preset": "fig4"},
           "attractors": {"omega": [1.15], "samples": 8, "box": {"p": [-6, 6]}}}
    r = run_study(parse_study(doc), out=tmp_path / "a", progress=False)
    assert r.result.count.tolist() == [2] and r.failed == 0
    assert {(a.kind, a.period) for a in r.result.attractors[0]} == {("harmonic", 1),
                                                                   ("subharmonic", 3)}
    assert r.dataset.attrs["box_p"] == "-6 6"


def test_basins_study_file_errors_name_the_key():
    import pytest

    from geardyn.study import StudyFileError, parse_study

    for plan, text in (
        ({"x": {"coordinate": "q", "start": -1, "stop": 1, "num": 4}},
         r"`basins.x.coordinate` must be one of y_g2, p, y_g2_dot, p_dot \(got 'q'\)"),
        ({"x": {"coordinate": "p_dot", "start": -1, "stop": 1, "num": 4}},
         "`basins.y.coordinate` must differ from x's"),
        ({"x": {"coordinate": "p", "start": 1, "stop": -1, "num": 4}},
         "`basins.x.stop` must be > start"),
        ({"x": {"coordinate": "p", "start": -1, "stop": 1, "num": 1}},
         "`basins.x.num` must be between 2 and 2,000"),
        ({"x": {"coordinate": "p", "start": -1, "stop": 1}}, "`basins.x` needs coordinate"),
        ({"fixed": {"p": 1.0}}, "`basins.fixed.p`: 'p' is an axis of the grid"),
        ({"fixed": {"y_g1": 1.0}}, "`basins.fixed.y_g1`: not a state coordinate"),
        ({"tol": 0.5}, r"`basins.tol` must be in \(0, 0.1\]"),
        ({"max_periods": 10}, "`basins.max_periods` must be between 500"),
        ({"omega": -1.0}, "basins.omega"),
    ):  # fmt: skip
        with pytest.raises(StudyFileError, match=text):
            parse_study(_basins_doc(**plan))
