"""Wall time of ``geardyn paper`` (the whole reproduction of Kahraman & Singh 1991), full and
``--quick``, with the per-phase split (jobs on the study engine's threads / figures and checks
on forked processes), the last jobs to finish, and a rerun into the same folder (every job
loaded from ``OUT/store``: the figures alone).

Run: ``python benchmarks/bench_paper.py [--workers N] [--skip-full]``. Each run is a fresh
process (as a user runs it); a warm-up run first fills Numba's on-disk cache so compile time
is reported apart. Timings on a shared machine are noisy: run it on an idle one for numbers
to quote.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

CMD = "from geardyn.cli.paper_cmd import paper_cmd; paper_cmd()"


def run(args, out):
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", CMD, "--out", out, "--no-progress", *args],
                   check=True, stdout=subprocess.DEVNULL)  # fmt: skip
    wall = time.perf_counter() - t
    doc = json.load(open(os.path.join(out, "checks.json")))
    return wall, doc


def show(name, wall, doc):
    t = doc["timings"]
    counts = {}
    for item in doc["items"].values():
        for c in item["checks"]:
            counts[c["verdict"]] = counts.get(c["verdict"], 0) + 1
    print(
        f"{name:6s} wall {wall:6.1f} s (in-process {t['total_s']:.1f} s, {t['workers']} "
        f"workers, {t['jobs']} jobs: {t['jobs_computed']} computed, {t['jobs_loaded']} "
        f"loaded): jobs done at {t['jobs_s']:.1f} s, main-process CPU {t['cpu_s']:.1f} s, "
        f"figures+checks {t['build_cpu_s']:.1f} s (sum of builds); checks {counts}"
    )
    last = list(t.get("job_done_s", {}).items())[:4]
    print("        last jobs done at: " + ", ".join(f"{k} {v:.1f} s" for k, v in last))
    build = sorted(t.get("build_s", {}).items(), key=lambda kv: -kv[1])[:4]
    print("        slowest items: " + ", ".join(f"{k} {v:.1f} s" for k, v in build))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--workers", "-j", type=int, default=None)
    ap.add_argument("--skip-full", action="store_true")
    a = ap.parse_args()
    extra = [] if a.workers is None else ["-j", str(a.workers)]
    print(
        f"cores available: {len(os.sched_getaffinity(0))}; load average "
        f"{os.getloadavg()[0]:.2f} (shared machine: timings are noisy)"
    )
    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        run(["--only", "table1,fig5,fig17", "--quick", *extra], os.path.join(d, "warm"))
        print(f"warm-up (compile or load the Numba cache): {time.perf_counter() - t:.1f} s")
        wall, doc = run(["--quick", *extra], os.path.join(d, "quick"))
        show("quick", wall, doc)
        wall, doc = run(["--quick", *extra], os.path.join(d, "quick"))
        show("rerun", wall, doc)
        if not a.skip_full:
            wall, doc = run(extra, os.path.join(d, "full"))
            show("full", wall, doc)


if __name__ == "__main__":
    main()
