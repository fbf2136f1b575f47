"""Resumable storage, kill-and-resume, and identical results for any executor or worker count."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from _kill import kill_after_tasks

import geardyn
from geardyn.study import LocalExecutor, Store, StoreMismatchError, sweep
from geardyn.study._task import Settings, Task, run_task

W17 = np.round(np.linspace(1.38, 1.52, 8), 4)  # Fig. 17: harmonic, period-n, chaos
COLD = dict(warm_start=False, direction="up", transient=300, periods=32, progress=False)


@pytest.fixture(scope="module")
def serial_cold():
    return sweep(geardyn.preset("fig17"), omega=W17, workers=1, **COLD).to_xarray()


def _task(omega=0.4, **kw):
    s = geardyn.preset("fig6a")
    return Task("t-1", ((s, omega, None),), Settings(transient=50, periods=16, **kw))


def test_store_round_trip_is_bit_exact(tmp_path):
    r = run_task(_task())
    st = Store(tmp_path)
    st.save(r)
    back = st.load("t-1", r.fingerprint)
    assert back.reason == r.reason and set(back.arrays) == set(r.arrays)
    for k, v in r.arrays.items():
        assert back.arrays[k].dtype == v.dtype
        np.testing.assert_array_equal(back.arrays[k], v)
    assert st.keys() == {"t-1"} and st.load("other", "x") is None


def test_store_refuses_results_of_another_study(tmp_path):
    st = Store(tmp_path)
    st.save(run_task(_task(0.4)))
    other = _task(0.41)  # same key, different frequency
    assert other.fingerprint() != _task(0.4).fingerprint()
    with pytest.raises(StoreMismatchError, match="holds task 't-1' of a different study"):
        st.load(other.key, other.fingerprint())


def test_stray_temporary_files_of_a_killed_run_are_removed(tmp_path):
    Store(tmp_path)
    stray = tmp_path / "tasks" / ".tmp-0123456789ab"  # the exact form of geardyn's own
    stray.write_bytes(b"half a file")
    other = tmp_path / "tasks" / ".tmp-abc"  # not a name geardyn makes: not provably ours
    other.write_bytes(b"someone's")
    st = Store(tmp_path)
    assert not stray.exists() and st.keys() == set()
    assert other.read_bytes() == b"someone's"


def test_rerun_computes_only_missing_tasks(tmp_path, serial_cold):
    s = geardyn.preset("fig17")
    first = sweep(s, omega=W17, workers=1, store=tmp_path, **COLD)
    assert first.stats["tasks_computed"] == W17.size
    for f in sorted((tmp_path / "tasks").glob("*.npz"))[::3]:
        f.unlink()
    again = sweep(s, omega=W17, workers=1, store=tmp_path, **COLD)
    missing = len(range(0, W17.size, 3))
    assert again.stats["tasks_computed"] == missing
    assert again.stats["tasks_loaded"] == W17.size - missing
    assert again.to_xarray().identical(serial_cold)
    assert (tmp_path / "manifest.json").exists()


# transient 2400: ~10 ms a point since the analysis is compiled, so the kill lands mid-study
_CHILD = """
import sys
import numpy as np
import geardyn
from geardyn.study import sweep

if __name__ == "__main__":
    sweep(geardyn.preset("fig17"), omega=np.linspace(1.38, 1.52, 24), warm_start=False,
          direction="up", transient=2400, periods=64, workers=1, store=sys.argv[1],
          progress=False)
"""


def test_sigkill_then_resume_gives_the_uninterrupted_result(tmp_path):
    store = tmp_path / "store"
    proc = subprocess.Popen([sys.executable, "-c", _CHILD, str(store)])
    done = kill_after_tasks(proc, store / "tasks")
    assert 3 <= done < 24, f"child finished {done} of 24 tasks before the kill"
    kw = dict(omega=np.linspace(1.38, 1.52, 24), warm_start=False, direction="up",
              transient=2400, periods=64, workers=1, progress=False)  # fmt: skip
    s = geardyn.preset("fig17")
    resumed = sweep(s, store=store, **kw)
    assert resumed.stats["tasks_loaded"] == done
    assert resumed.stats["tasks_computed"] == 24 - done
    reference = sweep(s, **kw)
    assert resumed.to_xarray().identical(reference.to_xarray())


def test_one_and_two_workers_give_identical_results(serial_cold):
    s = geardyn.preset("fig17")
    with LocalExecutor(2) as ex:
        two = sweep(s, omega=W17, executor=ex, **COLD).to_xarray()
        warm2 = sweep(geardyn.preset("fig6a"), omega=[0.36, 0.4, 0.44], direction="both",
                      transient=100, periods=32, executor=ex, progress=False)  # fmt: skip
    assert two.identical(serial_cold)
    warm1 = sweep(geardyn.preset("fig6a"), omega=[0.36, 0.4, 0.44], direction="both",
                  transient=100, periods=32, workers=1, progress=False)  # fmt: skip
    assert warm2.stats["workers"] == 2
    assert warm2.to_xarray().identical(warm1.to_xarray())


def test_dask_local_cluster_gives_identical_results(serial_cold):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:  # fmt: skip
        with distributed.Client(cluster) as client:
            by_client = sweep(geardyn.preset("fig17"), omega=W17, scheduler=client, **COLD)
            by_address = sweep(geardyn.preset("fig17"), omega=W17[:2],
                               scheduler=cluster.scheduler_address, **COLD)  # fmt: skip
    assert by_client.to_xarray().identical(serial_cold)
    assert by_address.to_xarray().identical(serial_cold.isel(omega=slice(0, 2)))


def test_executor_argument_is_checked():
    from geardyn._validate import ParameterError

    expected = "`executor` must be one of .serial., .threads., .processes."
    with pytest.raises(ParameterError, match=expected):
        sweep(geardyn.preset("fig6a"), omega=[0.4], executor="pool", progress=False)
    with pytest.raises(ParameterError, match="`scheduler` must be an address"):
        sweep(geardyn.preset("fig6a"), omega=[0.4], scheduler=42, progress=False)


def test_store_path_is_created(tmp_path):
    p = tmp_path / "a" / "b"
    Store(p)
    assert Path(p, "tasks").is_dir()


_CTRL_C_CHILD = """
import sys
from geardyn.cli import GeardynGroup
from geardyn.cli.run_cmd import run_cmd

if __name__ == "__main__":
    g = GeardynGroup("geardyn")
    g.add_command(run_cmd)
    g(["run", sys.argv[1], "--out", sys.argv[2], "--workers", "2", "--no-progress"])
"""

_CTRL_C_STUDY = """
kind = "sweep"
name = "ctrl-c"
[system]
preset = "fig17"
[sweep]
parameter = "omega"
values = {start = 1.38, stop = 1.52, num = 200}
warm_start = false
direction = "up"
[solver]
transient = 8000
periods = 64
"""
# (about 20 ms a point, 4 s in all: the Ctrl-C lands mid-study however loaded the machine;
# with 800 periods a loaded machine could finish the study before the signal reached it)


def test_ctrl_c_stops_cleanly_and_keeps_finished_tasks(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(_CTRL_C_STUDY)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-c", _CTRL_C_CHILD, str(study), str(out)],
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    tasks = out / "store" / "tasks"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if tasks.exists() and len(list(tasks.glob("*.npz"))) >= 2:
            break
        time.sleep(0.01)
    proc.send_signal(signal.SIGINT)  # Ctrl-C, to the child this test started
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        os.kill(proc.pid, signal.SIGKILL)
        raise
    assert proc.returncode == 130, err
    assert "interrupted: finished tasks are kept" in err and "Traceback" not in err
    kept = len(list(tasks.glob("*.npz")))
    assert 2 <= kept < 200
    assert not list(tasks.glob(".tmp-*"))


def test_results_stored_before_a_field_existed_still_assemble():
    # a store written by an older version lacks `settle_periods` in some results: maps and
    # sweeps assemble with the field's missing value instead of failing or reading garbage
    import importlib
    from types import SimpleNamespace

    maps = importlib.import_module("geardyn.study.maps")
    sweep = importlib.import_module("geardyn.study.sweep")  # (the package exports the function)

    def res(with_settle):
        arrays = {"kind": np.array([1, 2]), "lyapunov": np.array([0.1, 0.2])}
        if with_settle:
            arrays["settle_periods"] = np.array([5, 7])
        return SimpleNamespace(arrays=arrays, reason=np.array(["", ""], dtype=object))

    rows = {"row-00000": res(False), "row-00001": res(True)}
    data, _ = maps._assemble(rows, 2, 2, True)
    assert data["settle_periods"].tolist() == [[0, 0], [5, 7]]
    assert data["kind"].tolist() == [[1, 2], [1, 2]]
    pts = {"pt-00000": res(True), "pt-00001": res(False)}
    pts = {k: SimpleNamespace(arrays={a: v[:1] for a, v in r.arrays.items()}, reason=r.reason[:1])
           for k, r in pts.items()}  # fmt: skip
    data, _ = sweep.assemble(pts, 2, ["up"], False)
    assert data["settle_periods"].tolist() == [[5, 0]]
