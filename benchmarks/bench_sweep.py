"""Study-engine throughput: sweeps and maps on 1 and 2 worker threads, beside SciPy.

Printed, in one run (issue 11's measures):

1. the 200-point cold sweep of ``fig17`` over Omega 1.3-1.6 (transient 3000, periods 64):
   wall time with 1 and 2 workers and the ratio (target >= 1.8x on two idle cores);
2. the same frequencies at the default settings of :func:`geardyn.sweep` (transient 300,
   periods 64, 64 samples per period, tangent on), one worker: points per second (target
   >= 400), with the split between integration and analysis per point (target: analysis no
   dearer than integration);
3. the 40-point sweep (transient 800): 1 vs 2 workers and the default ``workers=None``
   (target: no slowdown, ratio >= 1.0);
4. a 100 x 100 ``regime_map`` of ``fig17`` over Omega 1.3-1.6 and F_ah 0.02-0.1 on 2 workers
   (``--map-size`` to change; 0 skips it);
5. the peer: the per-point cost of the same pipeline with SciPy ``solve_ivp`` (DOP853, rtol
   1e-9, terminal events at every clearance boundary, restarted at each switch: the
   integrator of ``bench_simulate.py``) on a few points of (2), and the speed-up;
6. optionally (``--paper``) ``geardyn paper --quick`` and the full ``geardyn paper`` in a
   fresh process each, wall time (targets 8 s and 30 s with a warm Numba cache).

Every configuration is run once before it is timed, so compilation / cache loading is not
in the numbers (it is printed apart). The worker comparisons are the best of 3 interleaved
runs each (the slowest pair is printed too: a shared machine is noisy). Results are
checked to be identical for 1 and 2 workers.

Run:  python benchmarks/bench_sweep.py [--map-size 100] [--paper] [--scipy-points 3]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

import geardyn
from geardyn.study import regime_map, sweep
from geardyn.study._task import Settings, _empty, _record, settle_simulate


def _sweep(system, omegas, workers, **kw):
    t0 = time.perf_counter()
    sw = sweep(system, omega=omegas, warm_start=False, direction="up", workers=workers,
               progress=False, **kw)  # fmt: skip
    return time.perf_counter() - t0, sw


def _ratio_row(label, system, omegas, repeat=3, **kw):
    """1 vs 2 workers vs ``workers=None``, each the best of ``repeat`` interleaved runs (on a
    shared machine a single run measures the neighbours too; the spread is printed)."""
    _sweep(system, omegas[:4], 2, **kw)  # warm-up of the configuration
    times = {1: [], 2: [], None: []}
    for _ in range(repeat):
        for w in times:
            dt, sw = _sweep(system, omegas, w, **kw)
            times[w].append(dt)
            if w == 1:
                s1 = sw
            elif w == 2:
                s2 = sw
            else:
                sn = sw
    t1, t2, tn = (min(times[w]) for w in (1, 2, None))
    same = s1.to_xarray().identical(s2.to_xarray()) and s1.to_xarray().identical(sn.to_xarray())
    spread = max(times[1]) / max(times[2])
    print(f"{label}: 1 worker {t1:.2f} s, 2 workers {t2:.2f} s ({t1 / t2:.2f}x; slowest runs "
          f"{spread:.2f}x), default workers=None {tn:.2f} s ({t1 / tn:.2f}x, ran on "
          f"{sn.stats['workers']}); best of {repeat}; identical: {same}")  # fmt: skip


def _split(system, omegas):
    """Integration and analysis seconds per point at the default settings, one thread."""
    s = Settings()
    t_int = t_an = 0.0
    for w in omegas:
        a = time.perf_counter()
        tr, _ = settle_simulate(system, w, s)
        b = time.perf_counter()
        _record(_empty(1, s), 0, tr, s)
        t_int += b - a
        t_an += time.perf_counter() - b
    return t_int / len(omegas), t_an / len(omegas)


def _scipy_point_s(system, omega, transient, periods, per_period):
    """One point with SciPy: the integration of bench_simulate.py, then the same analysis."""
    sys.path.insert(0, os.path.dirname(__file__))
    from bench_simulate import scipy_simulate

    t0 = time.perf_counter()
    scipy_simulate(system, omega, transient + periods, 1e-9, 1e-12)
    return time.perf_counter() - t0


def _paper(args):
    for label, extra in (("--quick", ["--quick"]), ("full", [])):
        out = tempfile.mkdtemp(prefix="geardyn-bench-paper-")
        cmd = [sys.executable, "-c", "from geardyn.cli import main; main()", "paper",
               "--no-progress", "--out",
               os.path.join(out, "p")] + extra  # fmt: skip
        t0 = time.perf_counter()
        r = subprocess.run(cmd, capture_output=True, text=True)
        dt = time.perf_counter() - t0
        print(f"geardyn paper {label}: {dt:.1f} s wall (exit {r.returncode})")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--map-size", type=int, default=100)
    ap.add_argument("--scipy-points", type=int, default=3)
    ap.add_argument("--paper", action="store_true", help="also time geardyn paper")
    a = ap.parse_args(argv)
    system = geardyn.preset("fig17")
    t0 = time.perf_counter()
    _sweep(system, np.array([1.4, 1.5]), 1)
    print(f"first call (compile or cache load): {time.perf_counter() - t0:.1f} s")
    print(f"cores available: {len(os.sched_getaffinity(0))}")

    om200 = np.linspace(1.3, 1.6, 200)
    _ratio_row("1. 200-point cold sweep fig17 1.3-1.6, transient 3000, periods 64", system,
               om200, transient=3000, periods=64)  # fmt: skip

    dt, sw = _sweep(system, om200, 1)
    ti, ta = _split(system, om200[::4])
    print(f"2. default settings (transient 300, periods 64), 1 worker: {200 / dt:.0f} points/s "
          f"({1e3 * dt / 200:.2f} ms/point: integration {1e3 * ti:.2f} ms, analysis "
          f"{1e3 * ta:.2f} ms, analysis/integration {ta / ti:.2f})")  # fmt: skip

    _ratio_row("3. 40-point cold sweep, transient 800", system, np.linspace(1.3, 1.6, 40),
               transient=800, periods=64)  # fmt: skip

    n = a.map_size
    if n:
        t0 = time.perf_counter()
        m = regime_map(system, ("omega", np.linspace(1.3, 1.6, n)),
                       ("Fah", np.linspace(0.02, 0.1, n)), workers=2, progress=False)  # fmt: skip
        dt = time.perf_counter() - t0
        print(f"4. {n} x {n} regime_map fig17 (omega 1.3-1.6 x Fah 0.02-0.1), 2 workers: "
              f"{dt:.1f} s ({n * n / dt:.0f} cells/s); classes {m.counts()}")  # fmt: skip

    if a.scipy_points:
        pts = om200[:: max(1, 200 // a.scipy_points)][: a.scipy_points]
        peer = np.mean([_scipy_point_s(system, w, 300, 64, 64) for w in pts])
        mine = dt_default = 1.0 / (200 / _sweep(system, om200, 1)[0])
        print(f"5. SciPy DOP853 with events, integration only, default settings: "
              f"{1e3 * peer:.0f} ms/point; geardyn whole pipeline {1e3 * mine:.2f} ms/point "
              f"({peer / dt_default:.0f}x)")  # fmt: skip
    if a.paper:
        _paper(a)


if __name__ == "__main__":
    main()
