"""Sweep throughput: points per second for 1 and 2 workers, exact vs RK solver.

A 200-point zero-initial-condition sweep of the Fig. 17 system (3-DOF, backlash, piecewise
linear, so both solvers apply) over Omega_h in [1.35, 1.55]: independent points, so they
parallelise. Worker start-up (spawn, imports, loading the cached kernels) and compilation are
reported apart: each configuration is warmed up first and then timed on the whole sweep.

Run:  .venv/bin/python benchmarks/bench_sweep.py [--points 200] [--transient 100]
      [--periods 32] [--workers 1 2] [--methods exact rk]

Target: >= 1.8x from 1 to 2 workers (on a machine whose two cores are otherwise idle).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import geardyn
from geardyn.study import LocalExecutor, SerialExecutor, sweep


def _run(system, omegas, method, executor, transient, periods):
    t0 = time.perf_counter()
    sw = sweep(system, omega=omegas, warm_start=False, direction="up", transient=transient,
               periods=periods, method=method, executor=executor, progress=False)  # fmt: skip
    return time.perf_counter() - t0, sw


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--transient", type=int, default=100)
    ap.add_argument("--periods", type=int, default=32)
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--methods", nargs="+", default=["exact", "rk"])
    a = ap.parse_args(argv)
    system = geardyn.preset("fig17")
    omegas = np.linspace(1.35, 1.55, a.points)
    warm = omegas[:: max(1, a.points // 8)]
    rows, results = [], {}
    for method in a.methods:
        for w in a.workers:
            t0 = time.perf_counter()
            ex = SerialExecutor() if w == 1 else LocalExecutor(w)
            _run(system, warm, method, ex, a.transient, a.periods)  # start-up + compile
            startup = time.perf_counter() - t0
            dt, sw = _run(system, omegas, method, ex, a.transient, a.periods)
            ex.close()
            results[(method, w)] = sw.to_xarray()
            rows.append((method, w, startup, dt, a.points / dt))
    base = {m: next(r[4] for r in rows if r[0] == m and r[1] == min(a.workers))
            for m in a.methods}  # fmt: skip
    print(f"{a.points}-point cold sweep of fig17, transient {a.transient}, periods "
          f"{a.periods}, per_period 64, tangent on")  # fmt: skip
    print(f"{'method':>7} {'workers':>7} {'warm-up s':>10} {'sweep s':>8} {'points/s':>9} "
          f"{'speed-up':>8}")  # fmt: skip
    for method, w, startup, dt, pps in rows:
        print(f"{method:>7} {w:>7d} {startup:>10.2f} {dt:>8.2f} {pps:>9.1f} "
              f"{pps / base[method]:>7.2f}x")  # fmt: skip
    for method in a.methods:
        ws = [results[(method, w)] for w in a.workers]
        same = all(ds.identical(ws[0]) for ds in ws)
        print(f"{method}: results identical for workers {a.workers}: {same}")
    if {"exact", "rk"} <= set(a.methods):
        e, r = results[("exact", a.workers[0])], results[("rk", a.workers[0])]
        ok = (e["status"] == 0) & (r["status"] == 0)
        agree = (e["class"] == r["class"]).where(ok).sum().item() / ok.sum().item()
        print(f"exact vs rk: same class at {100 * agree:.0f} % of the points")


if __name__ == "__main__":
    main()
