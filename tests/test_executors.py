"""The study engine's executors: GIL-free threads by default, the same numbers for any
executor, no main-module guard, no orphaned workers, and a default that never runs a small
study on a pool that would slow it down."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import geardyn
from geardyn.study import sweep
from geardyn.study._task import Cancelled, Settings, Task, run_task
from geardyn.study.executors import (
    ProcessExecutor,
    SerialExecutor,
    ThreadExecutor,
    estimate_seconds,
    make_executor,
)
from geardyn.study.sweep import sweep_tasks

COLD = dict(warm_start=False, direction="up", transient=60, periods=16, progress=False)
W = np.linspace(1.38, 1.52, 6)


def test_threads_give_the_numbers_of_one_thread():
    s = geardyn.preset("fig17")
    one = sweep(s, omega=W, workers=1, **COLD).to_xarray()
    with ThreadExecutor(2) as ex:
        two = sweep(s, omega=W, executor=ex, **COLD)
        warm2 = sweep(geardyn.preset("fig6a"), omega=[0.36, 0.4, 0.44], direction="both",
                      transient=40, periods=16, executor=ex, progress=False)  # fmt: skip
    assert two.stats["workers"] == 2
    assert two.to_xarray().identical(one)
    warm1 = sweep(geardyn.preset("fig6a"), omega=[0.36, 0.4, 0.44], direction="both",
                  transient=40, periods=16, workers=1, progress=False)  # fmt: skip
    assert warm2.to_xarray().identical(warm1.to_xarray())
    by_name = sweep(s, omega=W, workers=2, executor="threads", **COLD)
    assert by_name.stats["workers"] == 2 and by_name.to_xarray().identical(one)


def test_kernels_release_the_gil():
    """Two threads in the exact kernel run side by side: a Python thread counting while
    one long simulation runs gets most of a core (it would get none under the GIL)."""
    s = geardyn.preset("fig17")
    geardyn.simulate(s, 1.48, periods=2, transient=0)  # compiled / loaded
    count = [0]
    done = threading.Event()

    def spin():
        while not done.is_set():
            count[0] += 1

    t = threading.Thread(target=spin)
    t0 = time.perf_counter()
    t.start()
    geardyn.simulate(s, 1.48, periods=60_000, transient=0)
    dt = time.perf_counter() - t0
    done.set()
    t.join()
    t1 = time.perf_counter()
    base = 0
    while time.perf_counter() - t1 < dt:
        base += 1
    # held GIL: the spinner only runs at the switch interval (~1 % of the time or less)
    assert count[0] > 0.25 * base, (count[0], base)


_SCRIPT = textwrap.dedent("""
    import numpy as np, geardyn
    sw = geardyn.sweep(geardyn.preset("fig17"), omega=np.linspace(1.4, 1.5, 4), workers=2,
                       warm_start=False, direction="up", transient=40, periods=16,
                       progress=False)
    print("points", int(sw.ok.sum()), "workers", sw.stats["workers"])
""")


@pytest.mark.parametrize("how", ["file", "stdin"])
def test_plain_script_without_main_guard(tmp_path, how):
    """A sweep at the top level of a script, as the README shows it, with 2 workers: runs
    once (the spawn pool ran the body three times and failed) and from standard input."""
    f = tmp_path / "script.py"
    f.write_text(_SCRIPT)
    if how == "file":
        r = subprocess.run([sys.executable, str(f)], capture_output=True, text=True, timeout=120)
    else:
        r = subprocess.run([sys.executable, "-"], input=_SCRIPT, capture_output=True,
                           text=True, timeout=120)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["points", "4", "workers", "2"]


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/status") as fh:
            return "\nState:\tZ" not in fh.read()
    except FileNotFoundError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_process_workers_end_with_a_killed_parent(tmp_path):
    """SIGKILL of the main process leaves no process-pool worker alive."""
    pids = tmp_path / "pids"
    code = textwrap.dedent(f"""
        import os, time
        from geardyn.study.executors import ProcessExecutor
        ex = ProcessExecutor(2)
        pool = ex._get_pool()
        for f in [pool.submit(time.sleep, 0.2) for _ in range(4)]:
            f.result()
        open({str(pids)!r}, "w").write(" ".join(map(str, pool._processes)))
        time.sleep(120)
    """)
    child = subprocess.Popen([sys.executable, "-c", code])
    try:
        t0 = time.monotonic()
        while not pids.exists() or not pids.read_text():
            assert time.monotonic() - t0 < 90, "the pool did not start"
            time.sleep(0.1)
        workers = [int(p) for p in pids.read_text().split()]
        assert len(workers) == 2 and all(_alive(p) for p in workers)
        os.kill(child.pid, signal.SIGKILL)
        child.wait()
        t0 = time.monotonic()
        while any(_alive(p) for p in workers) and time.monotonic() - t0 < 10:
            time.sleep(0.1)
        assert not any(_alive(p) for p in workers)
    finally:
        child.kill()


def test_default_stays_serial_where_threads_do_not_pay():
    s = geardyn.preset("fig17")
    w = np.linspace(1.3, 1.6, 200)

    def chosen(**kw):
        st = Settings(**kw)
        _, _, _, tasks = sweep_tasks(s, "omega", w, {}, st, "up", False)
        ex = make_executor(None, None, len(tasks), "threads", estimate_seconds(tasks))
        return type(ex)

    assert chosen() is SerialExecutor  # default settings: the Python part dominates a point
    assert chosen(transient=3000) is ThreadExecutor  # long transients: the kernel does
    few = sweep_tasks(s, "omega", w[:2], {}, Settings(transient=3000), "up", False)[3]
    assert make_executor(None, None, 2, "threads", estimate_seconds(few)).__class__ is \
        SerialExecutor  # 35 ms of work  # fmt: skip
    assert isinstance(make_executor(2, None, 10, "processes"), ProcessExecutor)
    assert isinstance(make_executor(2, None, 1), SerialExecutor)  # one task


def test_a_cancelled_task_stops_before_its_next_point():
    s = geardyn.preset("fig6a")
    task = Task("up", tuple((s, w, None) for w in (0.3, 0.4, 0.5)),
                Settings(transient=10, periods=8), True)  # fmt: skip
    cancel = threading.Event()
    seen = []

    def after_point():
        seen.append(1)
        cancel.set()

    with pytest.raises(Cancelled):
        run_task(task, after_point, cancel)
    assert len(seen) == 1
