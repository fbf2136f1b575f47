"""Issue 22 (hardening round 3), results directory safety: each test failed on the code
before the fix it names.

1. a symbolic link (or hard link) in the place of the lock file or a marker is refused, its
   target left byte for byte as it was;
2. a symbolic link under the results directory that leads out (``store``, ``store/tasks``,
   the paper's ``figures`` / ``data`` / ``checks.json``) is refused before anything is
   computed;
3. the temporary files of a killed run are removed by the next run of the same study, and
   nothing else is;
4. a name too long to be a file name is refused up front, naming the field;
5. a full disk (or a read-only one) while results are written is one error line, exit 2;
6. a float where the study file wants an integer, and a nested list of values, are refused
   naming the key.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from click.testing import CliRunner

from geardyn.cli import main
from geardyn.study.safety import LOCK, MARKER, DirLock, OutputLocationError
from geardyn.study.storage import Store

TINY = """
kind = "sweep"
name = "tiny"
[system]
preset = "fig6a"
[sweep]
parameter = "omega"
values = [0.38, 0.42]
direction = "up"
warm_start = false
[solver]
transient = 20
periods = 8
[output]
figures = []
"""
PAPER = ["paper", "--quick", "--only", "table1", "--no-progress"]


def _study(tmp_path, text=TINY, name="s.toml") -> Path:
    f = tmp_path / name
    f.write_text(text)
    return f


def _run(*args):
    return CliRunner().invoke(main, ["run", *map(str, args), "--no-progress"])


def _one_error_line(r, code=2) -> str:
    assert r.exit_code == code, r.output
    assert "Traceback" not in r.output
    err = r.stderr.strip()
    assert err.startswith("error:") and "\n" not in err, err
    return err


def _victim(tmp_path) -> Path:
    v = tmp_path / "v.txt"
    v.write_bytes(b"data\n")
    return v


# -- 1. the lock file and the markers are never opened through a link ---------------------------
@pytest.mark.parametrize("name", [LOCK, MARKER])
def test_run_refuses_a_symlinked_lock_or_marker_and_leaves_its_target(tmp_path, name):
    v, d = _victim(tmp_path), tmp_path / "d"
    d.mkdir()
    (d / name).symlink_to(v)
    err = _one_error_line(_run(_study(tmp_path), "--out", d))
    assert f"{str(d / name)!r} is a symbolic link" in err and "`--out`" in err
    assert v.read_bytes() == b"data\n"
    assert os.path.islink(d / name) and sorted(p.name for p in d.iterdir()) == [name]


def test_paper_refuses_a_symlinked_lock_and_leaves_its_target(tmp_path):
    v, d = _victim(tmp_path), tmp_path / "p"
    d.mkdir()
    (d / LOCK).symlink_to(v)
    err = _one_error_line(CliRunner().invoke(main, [*PAPER, "--out", str(d)]))
    assert f"{str(d / LOCK)!r} is a symbolic link" in err
    assert v.read_bytes() == b"data\n" and [p.name for p in d.iterdir()] == [LOCK]


def test_a_hard_linked_lock_file_is_refused(tmp_path):
    v, d = _victim(tmp_path), tmp_path / "d"
    d.mkdir()
    os.link(v, d / LOCK)
    err = _one_error_line(_run(_study(tmp_path), "--out", d))
    assert "other hard link" in err and str(d / LOCK) in err
    assert v.read_bytes() == b"data\n"


def test_dirlock_never_follows_a_link_put_there_after_the_checks(tmp_path):
    v = _victim(tmp_path)
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / LOCK).symlink_to(v)
    with pytest.raises(OutputLocationError, match="is a symbolic link"):
        DirLock(tmp_path / "d").acquire()
    assert v.read_bytes() == b"data\n"


def test_a_store_with_a_symlinked_lock_is_refused(tmp_path):
    v = _victim(tmp_path)
    Store(tmp_path / "s")
    (tmp_path / "s" / LOCK).unlink(missing_ok=True)
    (tmp_path / "s" / LOCK).symlink_to(v)
    with pytest.raises(OutputLocationError, match="is a symbolic link"):
        Store(tmp_path / "s")
    assert v.read_bytes() == b"data\n"


# -- 2. no link under the results directory leads out -------------------------------------------
def _listing(d: Path) -> list:
    return sorted((p.relative_to(d).as_posix(), p.read_bytes() if p.is_file() else None)
                  for p in d.rglob("*"))  # fmt: skip


def test_a_store_link_that_leads_out_is_refused_before_any_task(tmp_path):
    d, elsewhere = tmp_path / "d", tmp_path / "elsewhere"
    f = _study(tmp_path)
    assert _run(f, "--out", d).exit_code == 0
    (d / "store").rename(elsewhere)
    for p in (elsewhere / "tasks").glob("*.npz"):  # the finished dir lost a task
        p.unlink()
        break
    (elsewhere / LOCK).unlink()
    (d / "store").symlink_to(elsewhere)
    before = _listing(elsewhere)
    for extra in ((), ("--overwrite",)):
        err = _one_error_line(_run(f, "--out", d, *extra))
        assert f"{str(d / 'store')!r} leads out of the results directory" in err
    assert _listing(elsewhere) == before and not (elsewhere / LOCK).exists()


def test_a_tasks_link_that_leads_out_of_a_store_is_refused(tmp_path):
    import geardyn
    from geardyn.study import sweep

    st, elsewhere = tmp_path / "st", tmp_path / "elsewhere"
    elsewhere.mkdir()
    Store(st)
    (st / "tasks").rmdir()
    (st / "tasks").symlink_to(elsewhere)
    with pytest.raises(OutputLocationError, match="tasks' leads out of the results directory"):
        sweep(geardyn.preset("fig6a"), omega=[0.4], transient=20, periods=8, progress=False,
              workers=1, store=st)  # fmt: skip
    assert not list(elsewhere.iterdir())


@pytest.mark.parametrize("rel", ["data", "figures", "store", "checks.json", "report.html"])
def test_paper_refuses_links_that_lead_out(tmp_path, rel):
    out, elsewhere = tmp_path / "p", tmp_path / "elsewhere"
    args = [*PAPER, "--out", str(out)]
    assert CliRunner().invoke(main, args).exit_code == 0
    v = _victim(tmp_path)
    target = out / rel
    if target.is_dir():
        target.rename(elsewhere)
        target.symlink_to(elsewhere)
    else:
        target.unlink()
        target.symlink_to(v)
    before = _listing(elsewhere) if elsewhere.exists() else None
    err = _one_error_line(CliRunner().invoke(main, args))
    assert f"{str(target)!r} leads out of the results directory" in err
    assert v.read_bytes() == b"data\n" and target.is_symlink()
    if before is not None:
        assert _listing(elsewhere) == before


def test_paper_refuses_a_data_file_link_that_leads_out(tmp_path):
    out = tmp_path / "p"
    args = ["paper", "--quick", "--only", "fig17", "--no-progress", "-j", "1", "--out", str(out)]
    assert CliRunner().invoke(main, args).exit_code == 0
    v = _victim(tmp_path)
    data = sorted((out / "data").glob("*.nc"))[0]
    data.unlink()
    data.symlink_to(v)
    err = _one_error_line(CliRunner().invoke(main, args))
    assert f"{str(data)!r} leads out of the results directory" in err
    assert v.read_bytes() == b"data\n"


# -- 3. a killed run's temporary files go at the next run of the same study ------------------------
OURS = (".tmp-0123456789ab.nc", ".tmp-abcdefabcdef", "store/.tmp-ffffffffffff",
        "store/tasks/.tmp-00112233aabb")  # fmt: skip
NOT_OURS = (".tmp-notmine.nc", ".tmp-0123456789ab.nc.bak", ".tmp-0123456789AB.nc",
            "store/tasks/.tmp-abc", "keep.txt")  # fmt: skip


def _plant(d: Path, names) -> None:
    for n in names:
        (d / n).write_bytes(b"half a file")


def test_temporary_files_of_a_killed_run_are_removed_by_the_next_run(tmp_path):
    d, f = tmp_path / "d", _study(tmp_path)
    assert _run(f, "--out", d).exit_code == 0
    v = _victim(tmp_path)
    _plant(d, OURS + NOT_OURS)
    (d / ".tmp-aaaaaaaaaaaa.nc").symlink_to(v)  # the right name, but a link: not ours
    (d / ".tmp-bbbbbbbbbbbb").mkdir()  # a folder: not removed either
    (d / ".tmp-bbbbbbbbbbbb" / "x").write_bytes(b"x")
    r = _run(f, "--out", d)
    assert r.exit_code == 0 and "0 computed, 2 loaded" in r.stdout, r.output
    assert not [n for n in OURS if (d / n).exists()]
    assert all((d / n).read_bytes() == b"half a file" for n in NOT_OURS)
    assert (d / ".tmp-aaaaaaaaaaaa.nc").is_symlink() and v.read_bytes() == b"data\n"
    assert (d / ".tmp-bbbbbbbbbbbb" / "x").read_bytes() == b"x"


def test_temporary_files_are_kept_in_a_directory_the_study_does_not_own(tmp_path):
    d = tmp_path / "d"
    d.mkdir()
    _plant(d, [".tmp-0123456789ab.nc", "notes.txt"])  # someone else's directory
    r = _run(_study(tmp_path), "--out", d, "--overwrite")
    assert r.exit_code == 0, r.output
    assert (d / ".tmp-0123456789ab.nc").read_bytes() == b"half a file"


def test_a_store_removes_temporary_files_only_under_its_lock(tmp_path):
    Store(tmp_path)
    stray = tmp_path / "tasks" / ".tmp-0123456789ab"
    stray.write_bytes(b"being written by the run that holds the lock")
    with DirLock(tmp_path, command="a run writing its tasks"):
        Store(tmp_path)
        assert stray.exists()
    Store(tmp_path)
    assert not stray.exists()


def test_paper_removes_temporary_files_of_a_killed_reproduction(tmp_path):
    out = tmp_path / "p"
    args = [*PAPER, "--out", str(out)]
    assert CliRunner().invoke(main, args).exit_code == 0
    names = (".tmp-0123456789ab", "figures/.tmp-0123456789ab.png", "data/.tmp-0123456789ab.nc",
             "store/tasks/.tmp-0123456789ab")  # fmt: skip
    (out / "data").mkdir(exist_ok=True)
    _plant(out, names + ("figures/.tmp-x.png",))
    assert CliRunner().invoke(main, args).exit_code == 0
    assert not [n for n in names if (out / n).exists()]
    assert (out / "figures/.tmp-x.png").exists()


# -- 4. names too long to be file names, refused up front --------------------------------------
def test_a_study_name_too_long_for_a_file_name_is_refused_up_front(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the default results directory is the name
    f = _study(tmp_path, TINY.replace('name = "tiny"', f'name = "{"a" * 300}"'))
    err = _one_error_line(_run(f))
    assert "`name` = 'aaaa" in err and "is 300 characters long" in err
    assert "at most 252 characters" in err and "a" * 100 not in err  # the value shortened
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


def test_the_longest_study_name_that_fits_runs(tmp_path):
    from geardyn.study import parse_study
    from geardyn.study.studyfile import StudyFileError

    doc = {"kind": "sweep", "system": {"preset": "fig6a"},
           "sweep": {"parameter": "omega", "values": [0.4]}}  # fmt: skip
    assert parse_study({**doc, "name": "a" * 252}).name == "a" * 252
    with pytest.raises(StudyFileError, match="`name` = .* is 253 characters long"):
        parse_study({**doc, "name": "a" * 253})


@pytest.mark.parametrize("line, field, size", [
    (f'netcdf = "{"b" * 300}.nc"', "output.netcdf", 303),
    (f'zarr = "{"z" * 250}"', "output.zarr", 250),
    (f'figures = ["sub/{"f" * 260}.png"]', "output.figures", 264),
    (f'dir = "{"d" * 256}"', "output.dir", 256),
])  # fmt: skip
def test_output_names_too_long_are_refused_naming_the_field(tmp_path, line, field, size):
    text = TINY.replace("figures = []\n", "") if "figures" in line else TINY
    f = _study(tmp_path, text.replace("[output]\n", f"[output]\n{line}\n"))
    err = _one_error_line(_run(f, "--out", tmp_path / "d"))
    assert f"`{field}` = " in err and f"is {size} bytes long" in err and "at most 2" in err
    assert not (tmp_path / "d").exists()


@pytest.mark.parametrize("cmd", ["run", "paper"])
def test_an_out_too_long_is_one_error_line(tmp_path, cmd):
    out = str(tmp_path / ("o" * 300))
    args = ["run", str(_study(tmp_path)), "--no-progress"] if cmd == "run" else PAPER
    err = _one_error_line(CliRunner().invoke(main, [*args, "--out", out]))
    assert "`--out` = " in err and "is 300 bytes long" in err and "at most 255 bytes" in err


# -- 5. a full disk while writing results: one error line, exit 2, the store kept -------------
def _enospc(*a, **k):
    import errno

    raise OSError(errno.ENOSPC, "No space left on device")


def test_a_full_disk_while_writing_the_netcdf_is_one_error_line(tmp_path, monkeypatch):
    import geardyn.study.run as run

    d, f = tmp_path / "d", _study(tmp_path)
    monkeypatch.setattr(run, "write_netcdf", _enospc)
    err = _one_error_line(_run(f, "--out", d))
    assert f"cannot write {str(d / 'tiny.nc')!r}: No space left on device (ENOSPC)" in err
    assert "run the same command again" in err
    assert len(list((d / "store" / "tasks").glob("*.npz"))) == 2  # the store is kept
    assert not list(d.glob(".tmp-*")) and not (d / "tiny.nc").exists()
    monkeypatch.undo()
    r = _run(f, "--out", d)
    assert r.exit_code == 0 and "0 computed, 2 loaded" in r.stdout, r.output


def test_a_full_disk_while_saving_a_task_keeps_the_tasks_saved_before(tmp_path, monkeypatch):
    import geardyn.study.storage as storage

    d, f = tmp_path / "d", _study(tmp_path)
    real, saved = storage._atomic, []

    def atomic(target, data):
        if target.parent.name == "tasks" and saved:
            _enospc()
        real(target, data)
        if target.parent.name == "tasks":
            saved.append(target)

    monkeypatch.setattr(storage, "_atomic", atomic)
    err = _one_error_line(_run(f, "--out", d, "-j", "1"))
    assert "No space left on device (ENOSPC)" in err and str(d / "store" / "tasks") in err
    assert [p.name for p in (d / "store" / "tasks").glob("*.npz")] == [saved[0].name]
    monkeypatch.undo()
    r = _run(f, "--out", d)
    assert r.exit_code == 0 and "1 computed, 1 loaded" in r.stdout, r.output


@pytest.mark.parametrize("code", ["EDQUOT", "EROFS", "EACCES"])
def test_an_environment_oserror_reaching_the_cli_is_exit_2(tmp_path, monkeypatch, code):
    import errno

    import geardyn.study.run as run

    def fail(*a, **k):
        raise OSError(getattr(errno, code), os.strerror(getattr(errno, code)), "d/x.nc")

    monkeypatch.setattr(run, "_write", fail)
    err = _one_error_line(_run(_study(tmp_path), "--out", tmp_path / "d"))
    assert f"cannot write 'd/x.nc': {os.strerror(getattr(errno, code))} ({code})" in err


def test_any_other_oserror_is_still_an_internal_error(tmp_path, monkeypatch):
    import errno

    import geardyn.study.run as run

    def fail(*a, **k):
        raise OSError(errno.EBADF, "Bad file descriptor")

    monkeypatch.setattr(run, "_write", fail)
    monkeypatch.delenv("GEARDYN_DEBUG", raising=False)
    r = _run(_study(tmp_path), "--out", tmp_path / "d")
    assert r.exit_code == 1 and r.stderr.startswith("internal error: OSError")


# -- 6. a float for an integer key, nested lists of values: refused naming the key ---------------
@pytest.mark.parametrize("old, new, words", [
    ("periods = 8", "periods = 16.0", "`solver.periods` must be an integer (got 16.0); write 16"),
    ("periods = 8", "periods = 16.5", "`solver.periods` must be an integer (got 16.5)"),
    ("transient = 20", "transient = 20.0", "`solver.transient` must be an integer (got 20.0)"),
    ("periods = 8", "periods = 8\nn_keep = 4.0", "`solver.n_keep` must be an integer (got 4.0)"),
    ("values = [0.38, 0.42]", "values = [[0.38, 0.42]]",
     "`sweep.values` must be a flat list of numbers, not nested lists"),
    ("values = [0.38, 0.42]", "values = [0.38, [0.42]]", "`sweep.values` must be a flat list"),
])  # fmt: skip
def test_study_file_integers_and_flat_lists(tmp_path, old, new, words):
    f = _study(tmp_path, TINY.replace(old, new))
    err = _one_error_line(_run(f, "--out", tmp_path / "d"))
    assert words in err
    assert not (tmp_path / "d").exists()
    r = CliRunner().invoke(main, ["run", str(f), "--check"])
    assert r.exit_code == 2 and words in r.stderr


def test_a_map_axis_with_nested_values_is_refused():
    from geardyn.study import parse_study
    from geardyn.study.studyfile import StudyFileError

    doc = {"kind": "map", "system": {"preset": "fig6a"},
           "map": {"x": {"parameter": "omega", "values": [[0.4, 0.5]]},
                   "y": {"parameter": "Fm", "values": [0.1]}}}  # fmt: skip
    with pytest.raises(StudyFileError, match=r"`map\.x\.values` must be a flat list"):
        parse_study(doc)


def test_a_writer_error_on_a_full_disk_is_one_line(tmp_path, monkeypatch):
    """The NetCDF C library reports a full disk as its own error ("NetCDF: HDF error"), no
    errno: when the disk is in fact full, that is an OutputWriteError, not an internal
    error; on a disk with room the writer's error is left as it is."""
    import shutil as _sh
    from collections import namedtuple

    from geardyn.study import safety as storage

    def failing(tmp):
        raise RuntimeError("NetCDF: HDF error")

    with pytest.raises(RuntimeError, match="HDF error"):
        storage.replace_file(tmp_path / "a.nc", failing)
    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(_sh, "disk_usage", lambda p: usage(10**9, 10**9 - 1000, 1000))
    with pytest.raises(storage.OutputWriteError, match=r"the disk is full \(1,000 bytes free\)"):
        storage.replace_file(tmp_path / "a.nc", failing)
    assert not [p for p in tmp_path.iterdir()]  # no half file left
