"""Basins of attraction: the early stop on the Poincare section against fixed-length runs.

Printed, in one run (issue 16's measures):

1. a ``--size`` x ``--size`` (default 200 x 200) basin of the Fig. 4 system at Omega 1.15
   over (p, p_dot) in [-6, 6]^2 with :func:`geardyn.basins` (early stop), on 2 worker
   threads and on 1: wall time (goal <= 30 s on 2 cores), cells per second, periods
   integrated per cell (mean, median, 95th percentile);
2. the same grid with every cell integrated for a fixed 2000 periods (the exact solver's
   back end, no early stop, 2 threads), then matched to the attractors: wall time, the
   ratio to (1), and how many cells get another label than with the early stop (the
   early stop's accuracy);
3. the peer: SciPy ``solve_ivp`` (DOP853, rtol 1e-9, terminal events at every clearance
   boundary, restarted at each switch: the integrator of ``bench_simulate.py``) on
   ``--scipy-cells`` cells for the mean number of periods of (1): seconds per cell, the
   extrapolated time of the grid on one core and the ratio to (1); and its deviation from
   the exact solver after those periods (accuracy).

Every configuration is run once on a small grid before it is timed, so compilation and
cache loading are not in the numbers (printed apart). The machine load (1-minute load
average) is printed beside the timings.

Run:  python benchmarks/bench_basins.py [--size 200] [--scipy-cells 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import geardyn

OMEGA = 1.15
BOX = 6.0
FIXED = 2000


def _basins(system, n, workers):
    t0 = time.perf_counter()
    b = geardyn.basins(system, OMEGA, x=("p", -BOX, BOX, n), y=("p_dot", -BOX, BOX, n),
                       workers=workers, progress=False)  # fmt: skip
    return time.perf_counter() - t0, b


def _fixed_labels(b, workers=2):
    """Every cell for FIXED periods with the exact back end, then matched (no early stop)."""
    eng = b._cell_engine()

    def row(iy):
        out = np.empty(len(b.x), dtype=np.int64)
        for ix in range(len(b.x)):
            status, pts, _, _ = eng.chunk(b.start(ix, iy), FIXED)
            out[ix] = b.attractor_of(pts[-64:]) if status == 0 else -1
        return out

    t0 = time.perf_counter()
    with ThreadPoolExecutor(workers) as pool:
        labels = np.array(list(pool.map(row, range(len(b.y)))))
    return time.perf_counter() - t0, labels


def _load() -> str:
    try:
        return f"load average {os.getloadavg()[0]:.2f} on {len(os.sched_getaffinity(0))} cores"
    except (AttributeError, OSError):
        return "load unknown"


def _scipy(system, b, cells, periods):
    sys.path.insert(0, os.path.dirname(__file__))
    from bench_simulate import scipy_simulate

    dt = []
    for _ in range(cells):
        t0 = time.perf_counter()
        y, _ = scipy_simulate(system, OMEGA, periods, 1e-9, 1e-12)
        dt.append(time.perf_counter() - t0)
    ref = geardyn.simulate(system, OMEGA, periods=1, transient=periods - 1).final_state
    return float(np.mean(dt)), float(np.max(np.abs(np.asarray(y) - ref)))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=200)
    ap.add_argument("--scipy-cells", type=int, default=3)
    a = ap.parse_args(argv)
    system = geardyn.preset("fig4")
    t0 = time.perf_counter()
    _basins(system, 8, 1)
    print(f"first call (compile or cache load, 8 x 8 grid): {time.perf_counter() - t0:.1f} s")
    n = a.size
    print(f"before (1): {_load()}")
    t2, b2 = _basins(system, n, 2)
    print(f"1. {n} x {n} basins fig4 Omega {OMEGA}, early stop, 2 workers: {t2:.1f} s "
          f"({n * n / t2:.0f} cells/s), {_load()}")  # fmt: skip
    t1, b1 = _basins(system, n, 1)
    print(f"   1 worker: {t1:.1f} s ({t1 / t2:.2f}x of 2 workers); same labels: "
          f"{np.array_equal(b1.labels, b2.labels)}")  # fmt: skip
    p = b2.periods
    print(f"   periods per cell: mean {p.mean():.0f}, median {np.median(p):.0f}, 95 % "
          f"{np.quantile(p, 0.95):.0f}; {b2}")  # fmt: skip
    print(f"   basin entropy {b2.basin_entropy:.3f}, boundary basin entropy "
          f"{b2.boundary_basin_entropy:.3f}")  # fmt: skip
    tf, lab = _fixed_labels(b2)
    diff = int(np.count_nonzero(lab != b2.labels))
    print(f"2. fixed {FIXED} periods per cell, no early stop, 2 threads: {tf:.1f} s; ratio "
          f"fixed / early stop {tf / t2:.1f}x (periods {FIXED / p.mean():.1f}x); cells "
          f"labelled differently: {diff} of {n * n}, {_load()}")  # fmt: skip
    if a.scipy_cells:
        periods = int(round(p.mean()))
        s, dev = _scipy(system, b2, a.scipy_cells, periods)
        grid = s * n * n
        print(f"3. SciPy DOP853 with events, {periods} periods (the mean cell): {s:.2f} s per "
              f"cell; the grid on one core ~{grid / 60:.0f} min, {grid / t1:.0f}x geardyn on "
              f"one worker; max deviation from the exact solver {dev:.1e}")  # fmt: skip


if __name__ == "__main__":
    main()
