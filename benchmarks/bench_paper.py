"""Time and CPU of ``geardyn paper`` (the whole reproduction of Kahraman & Singh 1991), full and
``--quick``, split into jobs (the study engine's threads) / figures and checks (the forked
build processes) / the rest (start-up, loading job results, report), the serial critical path
of the jobs, the predicted wall time on an idle machine, and a rerun into the same folder
(every job loaded from ``OUT/store``: the figures alone).

Run: ``python benchmarks/bench_paper.py [--workers N] [--skip-full] [--cores 2]``. Each run is
a fresh process (as a user runs it); a warm-up run first fills Numba's on-disk cache so compile
time is reported apart.

CPU seconds (user + system of the whole process tree, ``getrusage(RUSAGE_CHILDREN)``) are what
to compare on a shared machine: wall times there measure the other users. The idle wall time
on ``--cores`` cores is predicted as

    max(critical path, (jobs + figures) / cores) + rest

where the critical path is the CPU of the longest single engine task (a warm-started sweep
branch runs serially), jobs is the CPU of every engine task (measured per task with
``time.thread_time`` in the thread that runs it), figures the CPU of the build processes,
and rest what the main thread spends outside both (start-up imports, Numba cache load,
loading job results, checks.json and report.html), counted as serial.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

#: the CLI in a process that records the thread CPU of every engine task (into $BENCH_TASKS)
CMD = """
import atexit, json, os, threading, time
import geardyn.study.executors as ex
_run, _cpu, _lock = ex.run_task, {}, threading.Lock()
def run_task(task, *a, **k):
    t = time.thread_time()
    try:
        return _run(task, *a, **k)
    finally:
        with _lock:
            _cpu[task.key] = time.thread_time() - t
ex.run_task = run_task
atexit.register(lambda: json.dump(_cpu, open(os.environ["BENCH_TASKS"], "w")))
from geardyn.cli.paper_cmd import paper_cmd
paper_cmd()
"""


def _tree_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run(args, out):
    """One ``geardyn paper`` process: (wall, CPU of its process tree, checks.json, task CPU)."""
    tasks = out.rstrip("/") + "-tasks.json"
    c, t = _tree_cpu(), time.perf_counter()
    subprocess.run([sys.executable, "-c", CMD, "--out", out, "--no-progress", *args],
                   check=True, stdout=subprocess.DEVNULL,
                   env=dict(os.environ, BENCH_TASKS=tasks))  # fmt: skip
    wall, cpu = time.perf_counter() - t, _tree_cpu() - c
    doc = json.load(open(os.path.join(out, "checks.json")))
    task_cpu = json.load(open(tasks)) if os.path.exists(tasks) else {}
    return wall, cpu, doc, task_cpu


def split(cpu, doc, task_cpu, cores):
    """CPU split and the predicted idle wall time (see the module docstring)."""
    t = doc["timings"]
    jobs = sum(task_cpu.values())
    crit = max(task_cpu.values(), default=0.0)
    # built in forked processes, or (one worker, no fork) in the main thread
    figs = t.get("build_processes_cpu_s", 0.0) or t["build_cpu_s"]
    rest = max(cpu - jobs - figs, 0.0)
    return {"total": cpu, "jobs": jobs, "critical": crit, "figures": figs, "rest": rest,
            "idle_wall": max(crit, (jobs + figs) / cores) + rest}  # fmt: skip


def show(name, wall, cpu, doc, task_cpu, cores):
    t = doc["timings"]
    counts = {}
    for item in doc["items"].values():
        for c in item["checks"]:
            counts[c["verdict"]] = counts.get(c["verdict"], 0) + 1
    s = split(cpu, doc, task_cpu, cores)
    print(
        f"{name:6s} CPU {s['total']:6.1f} s = jobs {s['jobs']:5.1f} (critical path "
        f"{s['critical']:4.1f}) + figures {s['figures']:5.1f} + rest {s['rest']:4.1f}; "
        f"predicted idle wall on {cores} cores {s['idle_wall']:5.1f} s; measured wall "
        f"{wall:5.1f} s ({t['workers']} workers, {t['jobs']} jobs: {t['jobs_computed']} "
        f"computed, {t['jobs_loaded']} loaded); checks {counts}"
    )
    last = sorted(task_cpu.items(), key=lambda kv: -kv[1])[:3]
    print("        longest tasks (CPU): " + ", ".join(f"{k[:40]} {v:.1f} s" for k, v in last))
    by = t.get("build_cpu_by_item_s") or t.get("build_s", {})
    build = sorted(by.items(), key=lambda kv: -kv[1])[:6]
    print("        costliest items (CPU): " + ", ".join(f"{k} {v:.1f} s" for k, v in build))
    return s


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", "-j", type=int, default=None)
    ap.add_argument("--cores", type=int, default=2, help="cores of the predicted idle wall")
    ap.add_argument("--skip-full", action="store_true")
    ap.add_argument("--keep", default=None, help="write the outputs here (a new folder)")
    a = ap.parse_args()
    extra = [] if a.workers is None else ["-j", str(a.workers)]
    print(
        f"cores available: {len(os.sched_getaffinity(0))}; load average "
        f"{os.getloadavg()[0]:.2f} (a shared machine: compare CPU seconds, not wall)"
    )
    with tempfile.TemporaryDirectory() as d:
        d = a.keep or d
        t = time.perf_counter()
        run(["--only", "table1,fig5,fig17", "--quick", *extra], os.path.join(d, "warm"))
        print(f"warm-up (compile or load the Numba cache): {time.perf_counter() - t:.1f} s")
        show("quick", *run(["--quick", *extra], os.path.join(d, "quick")), a.cores)
        show("rerun", *run(["--quick", *extra], os.path.join(d, "quick")), a.cores)
        if not a.skip_full:
            show("full", *run(extra, os.path.join(d, "full")), a.cores)


if __name__ == "__main__":
    main()
