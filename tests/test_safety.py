"""The study layer's outputs cannot escape or destroy, and `geardyn run` exits honestly.

Every test here failed on the code before the safety rules (issue 11 items 3-4, issue 12
item 3): escaping output names, deleting or overwriting what geardyn did not create, two
runs in one directory, unwritable locations found after the work, exit status 0 with failed
points, tracebacks for odd study files.
"""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import geardyn
from geardyn.cli import main
from geardyn.study import parse_study, run_study, sweep
from geardyn.study.safety import (
    LOCK,
    MARKER,
    DirectoryBusyError,
    DirLock,
    ForeignDirectoryError,
    OutputLocationError,
    claim_results_dir,
    safe_output_path,
)
from geardyn.study.storage import Store, StoreMismatchError, study_fingerprint

TINY = """
kind = "sweep"
name = "tiny"
[system]
preset = "fig6a"
[sweep]
parameter = "omega"
values = [0.38, 0.42, 0.46]
direction = "up"
warm_start = false
[solver]
transient = 20
periods = 8
[output]
figures = []
"""


def _study(tmp_path, text=TINY, name="s.toml") -> Path:
    f = tmp_path / name
    f.write_bytes(text.encode() if isinstance(text, str) else text)
    return f


def _with_output(line: str) -> str:
    return TINY.replace("[output]\n", f"[output]\n{line}\n")


def _run(*args):
    return CliRunner().invoke(main, ["run", *map(str, args), "--no-progress"])


def _one_error_line(r, code=2) -> str:
    assert r.exit_code == code, r.output
    assert "Traceback" not in r.output
    err = r.stderr.strip()
    assert err.startswith("error:") and "\n" not in err, err
    return err


def _snapshot(root: Path) -> dict:
    return {p.relative_to(root).as_posix(): (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted(root.rglob("*")) if p.is_file() and p.name != LOCK}  # fmt: skip


# -- 1. the deleted parent, the wiped store ---------------------------------------------------
def test_zarr_dotdot_does_not_delete_the_parent_of_the_results_directory(tmp_path):
    work = tmp_path / "work"
    work.mkdir()
    (work / "precious.txt").write_text("keep me")
    f = _study(work, _with_output('zarr = ".."'))
    err = _one_error_line(_run(f, "--out", work / "out"))
    assert "`output.zarr` must be a file name inside the results directory (got '..')" in err
    assert (work / "precious.txt").read_text() == "keep me" and f.exists()
    assert not (work / "out").exists()  # refused before the first byte


def test_zarr_named_store_does_not_wipe_the_store(tmp_path):
    out = tmp_path / "out"
    assert _run(_study(tmp_path), "--out", out).exit_code == 0
    tasks = sorted((out / "store" / "tasks").glob("*.npz"))
    assert len(tasks) == 3
    err = _one_error_line(_run(_study(tmp_path, _with_output('zarr = "store"'), "z.toml"),
                               "--out", out))  # fmt: skip
    assert "reserved by geardyn" in err
    assert sorted((out / "store" / "tasks").glob("*.npz")) == tasks


# -- 2. every escape form ---------------------------------------------------------------------
@pytest.mark.parametrize(
    "line, field",
    [
        ('netcdf = "../x.nc"', "output.netcdf"),
        ('netcdf = "sub/../../x.nc"', "output.netcdf"),
        ('netcdf = "ABS/x.nc"', "output.netcdf"),
        ('zarr = "ABS/z.zarr"', "output.zarr"),
        ('zarr = "."', "output.zarr"),
        ('netcdf = "a\\tb.nc"', "output.netcdf"),
        ('netcdf = ".tmp-x.nc"', "output.netcdf"),
        ('dir = "../d"', "output.dir"),
        ('dir = "ABS/d"', "output.dir"),
        ('dir = ""', "output.dir"),
        ('dir = "d\\n"', "output.dir"),
    ],
)
def test_output_names_that_escape_are_refused_before_anything_runs(tmp_path, line, field):
    line = line.replace("ABS", str(tmp_path / "abs"))
    f = _study(tmp_path, _with_output(line))
    err = _one_error_line(_run(f, "--out", tmp_path / "out"))
    assert f"`{field}`" in err
    assert not (tmp_path / "out").exists() and not (tmp_path / "abs").exists()
    assert not list(tmp_path.glob("*.nc")) and not (tmp_path / "d").exists()


def test_figure_names_that_escape_are_refused(tmp_path):
    for figs in ('["../f.png"]', f'["{tmp_path}/f.png"]', '[""]'):
        f = _study(tmp_path, TINY.replace("figures = []", f"figures = {figs}"))
        err = _one_error_line(_run(f, "--out", tmp_path / "out"))
        assert "`output.figures`" in err
    assert not (tmp_path / "f.png").exists() and not (tmp_path / "out").exists()


def test_a_name_with_a_newline_is_refused(tmp_path):
    f = _study(tmp_path, TINY.replace('name = "tiny"', 'name = "abc\\n"'))
    err = _one_error_line(_run(f))
    assert "`name` must be letters, digits" in err and "'abc\\n'" in err


def test_a_symlink_that_leads_out_is_refused(tmp_path):
    out, elsewhere = tmp_path / "out", tmp_path / "elsewhere"
    out.mkdir()
    elsewhere.mkdir()
    (out / "link").symlink_to(elsewhere)
    f = _study(tmp_path, _with_output('netcdf = "link/x.nc"'))
    for extra in ((), ("--overwrite",)):
        err = _one_error_line(_run(f, "--out", out, *extra))
        assert "leads out of the results directory" in err
    assert not list(elsewhere.iterdir())
    with pytest.raises(OutputLocationError, match="leads out"):
        safe_output_path(out, "link/y.png", "output.figures")


# -- 3. foreign directories, other studies, overwrite -----------------------------------------
def test_a_foreign_directory_is_refused_and_overwrite_keeps_unknown_files(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    f = _study(tmp_path)
    err = _one_error_line(_run(f, "--out", out))
    assert "not made by geardyn" in err and "--overwrite" in err
    assert [p.name for p in out.iterdir()] == ["notes.txt"]  # nothing written
    r = _run(f, "--out", out, "--overwrite")
    assert r.exit_code == 0, r.output
    assert (out / "notes.txt").read_text() == "mine" and (out / "tiny.nc").exists()
    assert (out / MARKER).exists()


def test_a_different_study_is_refused_before_the_first_byte(tmp_path):
    out = tmp_path / "out"
    assert _run(_study(tmp_path), "--out", out).exit_code == 0
    before = _snapshot(out)
    assert "store/manifest.json" in before
    other = _study(tmp_path, TINY.replace("0.46]", "0.47]"), "other.toml")
    err = _one_error_line(_run(other, "--out", out))
    assert "holds the results of study 'tiny' (sweep)" in err
    assert _snapshot(out) == before  # manifest.json and the NetCDF untouched
    r = _run(other, "--out", out, "--overwrite")
    assert r.exit_code == 0 and "3 computed, 0 loaded" in r.stdout


def test_a_map_into_a_bifurcation_directory_does_not_replace_its_netcdf(tmp_path):
    common = {"system": {"preset": "fig6a"}, "solver": {"transient": 20, "periods": 8},
              "output": {"netcdf": "result.nc"}}  # fmt: skip
    bif = parse_study({**common, "kind": "bifurcation", "name": "b", "bifurcation": {
        "parameter": "omega", "values": [0.4, 0.45], "warm_start": False, "direction": "up"}})
    mp = parse_study({**common, "kind": "map", "name": "m", "map": {
        "x": {"parameter": "omega", "values": [0.4, 0.45]},
        "y": {"parameter": "Fm", "values": [0.1, 0.2]}}})  # fmt: skip
    out = tmp_path / "out"
    run_study(bif, out=out, workers=1, progress=False)
    before = _snapshot(out)
    with pytest.raises(StoreMismatchError, match="holds the results of study 'b'"):
        run_study(mp, out=out, workers=1, progress=False)
    assert _snapshot(out) == before
    res = run_study(mp, out=out, workers=1, progress=False, overwrite=True)
    assert res.files["netcdf"] == out / "result.nc"


def test_an_existing_file_the_study_did_not_write_is_not_overwritten(tmp_path):
    out = tmp_path / "out"
    assert _run(_study(tmp_path), "--out", out).exit_code == 0
    (out / "fig.png").write_text("user's own")
    f = _study(tmp_path, TINY.replace("figures = []", 'figures = ["fig.png"]'), "f.toml")
    err = _one_error_line(_run(f, "--out", out))
    assert "`output.figures` = 'fig.png'" in err and "not written by this study" in err
    assert (out / "fig.png").read_text() == "user's own"


def test_zarr_folder_is_replaced_only_with_geardyns_marker(tmp_path):
    out = tmp_path / "out"
    f = _study(tmp_path, _with_output('zarr = "t.zarr"'))
    assert _run(f, "--out", out).exit_code == 0
    assert (out / "t.zarr" / MARKER).exists()
    assert _run(f, "--out", out).exit_code == 0  # our own folder, this study: replaced
    foreign = _study(tmp_path, _with_output('zarr = "mine"'), "g.toml")
    (out / "mine").mkdir()
    (out / "mine" / "data.bin").write_text("x")
    for extra in ((), ("--overwrite",)):
        err = _one_error_line(_run(foreign, "--out", out, *extra))
        assert "was not made by geardyn" in err
    assert (out / "mine" / "data.bin").read_text() == "x"


def test_fingerprint_covers_the_physical_scale_and_the_plan():
    s = geardyn.preset("fig17")
    settings = geardyn.study.Settings()
    base = study_fingerprint("sweep", s, {"values": np.array([1.0, 1.1])}, settings)
    assert base == study_fingerprint("sweep", s, {"values": np.array([1.0, 1.1])}, settings)
    assert base != study_fingerprint("sweep", s, {"values": np.array([1.0, 1.2])}, settings)
    assert base != study_fingerprint("map", s, {"values": np.array([1.0, 1.1])}, settings)
    other = s.replace(Fm=s.Fm * (1 + 1e-15))
    assert base != study_fingerprint("sweep", other, {"values": np.array([1.0, 1.1])}, settings)
    assert base != study_fingerprint("sweep", s, {"values": np.array([1.0, 1.1])},
                                     geardyn.study.Settings(periods=65))  # fmt: skip


# -- sweep(store=...) / regime_map(store=...) ---------------------------------------------------
def test_sweep_store_of_another_study_is_refused_before_its_manifest(tmp_path):
    s = geardyn.preset("fig6a")
    kw = dict(warm_start=False, direction="up", transient=20, periods=8, workers=1,
              progress=False)  # fmt: skip
    sweep(s, omega=[0.4, 0.45], store=tmp_path, **kw)
    manifest = (tmp_path / "manifest.json").read_bytes()
    with pytest.raises(StoreMismatchError, match="holds a different study"):
        sweep(s, omega=[0.4, 0.46], store=tmp_path, **kw)
    assert (tmp_path / "manifest.json").read_bytes() == manifest
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "x.txt").write_text("x")
    with pytest.raises(ForeignDirectoryError, match="not a geardyn store"):
        geardyn.study.regime_map(s, ("omega", [0.4]), ("Fm", [0.1]), transient=20, periods=8,
                                 store=foreign, workers=1, progress=False)  # fmt: skip
    assert [p.name for p in foreign.iterdir()] == ["x.txt"]


# -- 4. the lock --------------------------------------------------------------------------------
_HOLDER = """
import sys, time
from geardyn.study.safety import DirLock
lock = DirLock(sys.argv[1], command="holder-of-the-lock").acquire()
print("locked", flush=True)
time.sleep(60)
"""


def test_a_second_run_is_refused_while_another_holds_the_lock(tmp_path):
    out = tmp_path / "out"
    f = _study(tmp_path)
    assert _run(f, "--out", out).exit_code == 0
    proc = subprocess.Popen([sys.executable, "-c", _HOLDER, str(out)], stdout=subprocess.PIPE,
                            text=True)  # fmt: skip
    try:
        assert proc.stdout.readline().strip() == "locked"
        err = _one_error_line(_run(f, "--out", out))
        assert f"in use by another run (pid {proc.pid}" in err and "holder-of-the-lock" in err
    finally:
        os.kill(proc.pid, signal.SIGKILL)  # the child this test started
        proc.wait()
        proc.stdout.close()
    # the killed holder's lock file stays, but the kernel released its lock
    assert (out / LOCK).exists()
    r = _run(f, "--out", out)
    assert r.exit_code == 0 and "0 computed, 3 loaded" in r.stdout


def test_dirlock_in_process(tmp_path):
    with DirLock(tmp_path, command="first"):
        with pytest.raises(DirectoryBusyError, match="in use by another run .*first"):
            DirLock(tmp_path).acquire()
    DirLock(tmp_path).acquire().release()
    rd = claim_results_dir(tmp_path / "r", "f" * 64, study="x")
    with rd, pytest.raises(DirectoryBusyError):
        claim_results_dir(tmp_path / "r", "f" * 64)


# -- 5. unwritable locations, up front ----------------------------------------------------------
def test_a_results_directory_under_a_regular_file_is_refused_up_front(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    err = _one_error_line(_run(_study(tmp_path), "--out", blocker / "out"))
    assert "is not a directory" in err
    err = _one_error_line(_run(_study(tmp_path), "--out", blocker))
    assert "is a file" in err  # click's own check of --out
    with pytest.raises(OutputLocationError, match="not a directory"):
        sweep(geardyn.preset("fig6a"), omega=[0.4], transient=20, periods=8, progress=False,
              store=blocker / "store")  # fmt: skip


@pytest.mark.skipif(os.geteuid() == 0, reason="root ignores permission bits; the "
                    "regular-file variant above covers the up-front check")  # fmt: skip
def test_read_only_locations_are_refused_before_any_work(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        err = _one_error_line(_run(_study(tmp_path), "--out", ro / "out"))
        assert "not writable" in err
    finally:
        ro.chmod(0o700)
    out = tmp_path / "out"
    assert _run(_study(tmp_path), "--out", out).exit_code == 0
    tasks = out / "store" / "tasks"
    tasks.chmod(0o500)
    try:
        f = _study(tmp_path, TINY.replace("0.46]", "0.47]"), "o.toml")
        err = _one_error_line(_run(f, "--out", out, "--overwrite"))
        assert "not writable" in err or "Permission denied" in err
    finally:
        tasks.chmod(0o700)


# -- 6. honest exit status ------------------------------------------------------------------------
def test_failed_points_exit_3_with_a_status_line_and_keep_every_point(tmp_path):
    out = tmp_path / "out"
    f = _study(tmp_path, TINY.replace("periods = 8", "periods = 8\nmax_events = 1"))
    r = _run(f, "--out", out)
    assert r.exit_code == 3, r.output
    assert "points: 3 MAX_EVENTS" in r.stdout and "Traceback" not in r.output
    import xarray as xr

    with xr.open_dataset(out / "tiny.nc", engine="h5netcdf") as ds:
        assert ds.sizes["omega"] == 3
    assert len(list((out / "store" / "tasks").glob("*.npz"))) == 3
    ok = _run(_study(tmp_path), "--out", tmp_path / "ok")
    assert ok.exit_code == 0 and "points: 3 SUCCESS" in ok.stdout


def test_run_help_documents_the_exit_statuses():
    r = CliRunner().invoke(main, ["run", "--help"])
    assert r.exit_code == 0
    for line in ("0    done", "2    user error", "3    done, but some points", "130  interr"):
        assert line in r.stdout
    assert "--overwrite" in r.stdout


# -- 7. no traceback for any study file --------------------------------------------------------
_MAP_HUGE = """
kind = "map"
[system]
preset = "fig6a"
[map]
x = {parameter = "omega", values = {start = 0.3, stop = 0.6, num = 100000}}
y = {parameter = "Fm", values = {start = 0.1, stop = 0.6, num = 100000}}
"""
_RANGE = "values = {start = 0.3, stop = 0.6, num = NUM}"


@pytest.mark.parametrize(
    "body, words",
    [
        (b'kind = "sweep"\nname = "\xff\xfe"\n', "not UTF-8"),
        ("x = " + "[" * 5000 + "]" * 5000, "too deeply"),
        (TINY.replace("values = [0.38, 0.42, 0.46]", _RANGE.replace("NUM", str(10**20))),
         "cap of 100,000 points"),
        (TINY.replace("values = [0.38, 0.42, 0.46]", _RANGE.replace("NUM", str(2**63 - 1))),
         "cap of 100,000 points"),
        (TINY.replace("values = [0.38, 0.42, 0.46]", _RANGE.replace("NUM", "200000000")),
         "cap of 100,000 points"),
        (_MAP_HUGE, "cap of 100,000 cells"),
        (TINY.replace("warm_start = false", 'warm_start = false\ny0 = ["a", 0, 0, 0]'),
         "`sweep.y0`"),
        (TINY.replace("0.46]", "1e300]"), "must be in [0.0001, 10000]"),
        ('kind = "simulate"\n[system]\npreset = "fig6a"\n[simulate]\nomega = 1e300\n',
         "`simulate.omega` must be in"),
        (TINY.replace("transient = 20", "transient = 1e23"), "`solver.transient`"),
        (TINY.replace("transient = 20", f"transient = {10**23}"), "must be <= 100,000,000"),
        (TINY.replace("periods = 8", f"periods = {2**63 - 1}"), "`solver.periods` must be <="),
        (TINY.replace("periods = 8", "periods = 1000000\nper_period = 4096"), "samples"),
        (TINY.replace("[output]", '[run]\nworkers = "x"\n[output]'), "`run.workers`"),
    ],
)
def test_odd_study_files_give_one_error_line_fast(tmp_path, body, words):
    f = _study(tmp_path, body)
    t0 = time.perf_counter()
    err = _one_error_line(_run(f, "--out", tmp_path / "out"))
    assert time.perf_counter() - t0 < 10
    assert words in err
    assert not (tmp_path / "out").exists()


def test_an_unexpected_exception_is_one_internal_error_line(tmp_path, monkeypatch):
    def boom(*a, **k):
        raise RuntimeError("boom")

    monkeypatch.setattr(geardyn.study, "run_study", boom)
    monkeypatch.delenv("GEARDYN_DEBUG", raising=False)
    r = _run(_study(tmp_path))
    assert r.exit_code == 1 and "Traceback" not in r.output
    err = r.stderr.strip()
    assert err.startswith("internal error: RuntimeError: boom; please report") and "\n" not in err


# -- simulate --out / --plot ------------------------------------------------------------------
def test_simulate_refuses_to_overwrite_without_overwrite_and_checks_paths_first(tmp_path):
    target = tmp_path / "t.nc"
    target.write_text("user's file")
    args = ["simulate", "fig17", "--omega", "1.5", "--periods", "8", "--transient", "20"]
    r = CliRunner().invoke(main, [*args, "--out", str(target)])
    assert r.exit_code == 2 and "exists; pass --overwrite" in r.stderr
    assert target.read_text() == "user's file"
    r = CliRunner().invoke(main, [*args, "--plot", str(tmp_path / "no" / "f.png")])
    assert r.exit_code == 2 and "does not exist" in r.stderr and "class:" not in r.stdout
    r = CliRunner().invoke(main, [*args, "--out", str(target), "--overwrite"])
    assert r.exit_code == 0, r.output
    assert target.read_bytes()[:4] == b"\x89HDF"
    assert not list(tmp_path.glob(".tmp-*"))


def test_store_api_still_works_for_a_shared_store(tmp_path):
    # geardyn paper shares one store between jobs: a Store opened without a fingerprint
    st = Store(tmp_path / "shared")
    s = geardyn.preset("fig6a")
    kw = dict(warm_start=False, direction="up", transient=20, periods=8, workers=1,
              progress=False)  # fmt: skip
    sweep(s, omega=[0.4], store=st, **kw)
    kw["warm_start"] = True
    sweep(s, omega=[0.41, 0.42], store=st, **kw)  # another study, other task keys: fine
    assert st.keys() == {"pt-00000", "up"}


def test_zarr_output_without_the_zarr_package_is_refused_before_any_work(tmp_path, monkeypatch):
    """zarr is an optional extra: without it, `output.zarr` is one error line up front."""
    monkeypatch.setitem(sys.modules, "zarr", None)  # `import zarr` raises ImportError
    f = _study(tmp_path, _with_output('zarr = "tiny.zarr"'))
    err = _one_error_line(_run(f, "--out", tmp_path / "out"))
    assert "pip install 'geardyn[zarr]'" in err
    assert not (tmp_path / "out").exists()


def test_a_dead_scheduler_fails_before_the_results_directory_is_made(tmp_path):
    pytest.importorskip("distributed")
    f = _study(tmp_path)
    t0 = time.monotonic()
    r = _run(f, "--out", tmp_path / "out", "--scheduler", "tcp://127.0.0.1:9")
    _one_error_line(r)
    assert "no Dask scheduler answered" in r.stderr
    assert time.monotonic() - t0 < 30
    assert not (tmp_path / "out").exists()
