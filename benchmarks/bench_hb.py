"""Harmonic-balance continuation: geardyn against pyHarm, side by side (issue 28).

The paper's SDOF gear pair, p'' + 0.1 p' + f(p) = 0.1 + 0.05 W^2 sin W t with a dead zone
of half width 1, followed in W from 0.6 to 1.6 with arclength steps of 0.01:

* geardyn: ``continue_branch(solve_hb(s, 0.6, harmonics=H), "omega", 1.6, max_step=0.01)``
  on ``s = preset("mesh-sdof-rectangular").replace(mesh_stiffness=None)``, with Floquet
  stability and fold location on (the defaults); exact AFT.
* pyHarm (PyPI ``pyharm-os``, ``pip install geardyn[bench]``): a 1-DOF ``onlydofs``
  substructure, ``GOElement`` dto 2 as the mass, ``LinearDamper`` 0.1,
  ``PenaltyBilateralGap`` k 1 g 1, ``GOForcing`` dto 0 amp 0.1 on harmonic 0 and dto 2
  amp -0.05 phi pi/2 on harmonic 1; ``frf`` from 0.6 to 1.6, tangent predictor, arc-length
  corrector, ``scipyroot``, ds 0.01, 1024 time samples, started from the mean 1.1.

Both are timed warm (a first run compiles / loads the Numba caches), interleaved, best of
``--repeat``, the whole run (initial solve included). BLAS is pinned to one thread (set
before NumPy is imported; override by exporting OPENBLAS_NUM_THREADS): on a shared
two-core machine a threaded BLAS makes pyHarm's 1024-sample AFT products many times
slower and measures the scheduler. The load (``os.getloadavg``) is printed with each table.

The amplitude difference: each pyHarm point is re-solved by geardyn's harmonic balance at
its W from its coefficients (the nearest geardyn solution on the same branch, also on the
folded part) and the half peak-to-peak amplitudes of both Fourier series are compared,
both by the exact extremes (roots of q').

Then geardyn alone: its cost per point against H and against the number of coordinates
(the 2-DOF Fig. 4 branch 0.34 -> 0.44 and the 3-DOF Fig. 17 branch 1.6 -> 1.3).

Run from the repository root::

    python benchmarks/bench_hb.py                    # H = 10, 15, 20, best of 3
    python benchmarks/bench_hb.py --harmonics 15 --repeat 1
    python benchmarks/bench_hb.py --no-pyharm        # geardyn only
"""

from __future__ import annotations

import os

for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import argparse  # noqa: E402
import logging  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402

import geardyn  # noqa: E402
from geardyn.hb._fourier import Basis  # noqa: E402

SDOF = dict(start=0.6, stop=1.6, step=0.01)


def sdof():
    return geardyn.preset("mesh-sdof-rectangular").replace(mesh_stiffness=None)


def run_geardyn(system, H, start, stop, step=0.01):
    """(seconds, branch) of one HB continuation, the initial solve included."""
    t0 = time.perf_counter()
    br = geardyn.continue_branch(geardyn.solve_hb(system, start, harmonics=H), "omega", stop,
                                 max_step=step)  # fmt: skip
    return time.perf_counter() - t0, br


def pyharm_input(H, start=0.6, stop=1.6, ds=0.01):
    return {
        "export": {"status": False},
        "analysis": {"frf": {"study": "frf", "puls_inf": start, "puls_sup": stop,
                             "puls_start": start, "ds0": ds, "ds_min": 1e-8, "ds_max": ds,
                             "sign_ds": 1, "verbose": False, "predictor": "tangent",
                             "corrector": "arc_length", "solver": "scipyroot",
                             "stopper": "bounds"}},
        "system": {"type": "Base", "nh": H, "nti": 1024},
        "substructures": {"sub": {"type": "onlydofs", "nnodes": 1, "ndofs": 1}},
        "connectors": {
            "mass": {"type": "GOElement", "connect": {"sub": [0]}, "dirs": [0], "dto": 2,
                     "xo": 1, "k": 1.0},
            "damper": {"type": "LinearDamper", "connect": {"sub": [0]}, "dirs": [0], "k": 0.1},
            "mesh": {"type": "PenaltyBilateralGap", "connect": {"sub": [0]}, "dirs": [0],
                     "k": 1.0, "g": 1.0},
            "mean": {"type": "GOForcing", "connect": {"sub": [0]}, "dirs": [0], "dto": 0,
                     "ho": 0, "amp": 0.1, "phi": 0.0},
            "te": {"type": "GOForcing", "connect": {"sub": [0]}, "dirs": [0], "dto": 2,
                   "ho": 1, "amp": -0.05, "phi": math.pi / 2},
        },
    }  # fmt: skip


def run_pyharm(H):
    """(seconds, points (omega, coefficients), fold omegas) of pyHarm's branch."""
    import pyHarm

    x0 = np.zeros(2 * H + 1)
    x0[0] = 1.1
    M = pyHarm.Maestro(pyharm_input(H))
    t0 = time.perf_counter()
    M.operate(x0)
    dt = time.perf_counter() - t0
    sols = [s for s in M.nls["frf"].SolList if s.flag_accepted]
    X = np.array([s.x for s in sols])
    folds = [float(s.x[-1]) for s in sols if getattr(s, "flag_bifurcation", False)]
    return dt, X, folds


def half_pp(Q, H, w):
    """Half peak-to-peak of q(t) = phi(t).Q by its exact extremes (roots of q')."""
    b = Basis(H, w)
    te = np.concatenate([b.crossings(b.D @ Q, 0.0), b.t_grid])
    x = b.matrix(te) @ Q
    return 0.5 * (x.max() - x.min())


def amplitude_difference(system, H, X, folds, margin=0.01):
    """Largest |A_geardyn - A_pyHarm| over pyHarm's points (geardyn re-solved at each W):
    over all points, and over those farther than ``margin`` in W from geardyn's folds (at a
    fold a fixed-W re-solve turns pyHarm's residual error into a sqrt-large shift)."""
    worst, away = 0.0, 0.0
    for row in X:
        w, Q = float(row[-1]), row[:-1]
        g = geardyn.solve_hb(system, w, harmonics=H, x0=Q[None, :], stability=False)
        d = abs(half_pp(g.coefficients[0], H, w) - half_pp(Q, H, w))
        worst = max(worst, d)
        if all(abs(w - f) > margin for f in folds):
            away = max(away, d)
    return worst, away


def load():
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def compare(harmonics, repeat, with_pyharm):
    s = sdof()
    print(f"\n## SDOF gear pair, W 0.6 -> 1.6, ds 0.01, best of {repeat} (warm, interleaved)")
    print(f"({load()}; {os.cpu_count()} CPUs; OPENBLAS_NUM_THREADS="
          f"{os.environ.get('OPENBLAS_NUM_THREADS')})\n")  # fmt: skip
    print("| H | geardyn ms/pt | points | folds | pyHarm ms/pt | points | folds | ratio "
          "| max amplitude diff (away from folds) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for H in harmonics:
        run_geardyn(s, H, **SDOF)  # warm: Numba caches, first-call set-up
        if with_pyharm:
            run_pyharm(H)
        tg, tp = math.inf, math.inf
        for _ in range(repeat):
            dt, br = run_geardyn(s, H, **SDOF)
            tg = min(tg, dt)
            if with_pyharm:
                dt, X, pf = run_pyharm(H)
                tp = min(tp, dt)
        ng = len(br.values)
        folds = [b.value for b in br.bifurcations if b.kind == "fold"]
        gf = ", ".join(f"{f:.7f}" for f in folds)
        row = f"| {H} | {1e3 * tg / ng:.2f} | {ng} | {gf} |"
        if with_pyharm:
            npts = len(X)
            diff, away = amplitude_difference(s, H, X, folds)
            pfs = ", ".join(f"{f:.5f}" for f in pf)
            row += (f" {1e3 * tp / npts:.2f} | {npts} | {pfs} | "
                    f"{(tg / ng) / (tp / npts):.2f} | {diff:.1e} ({away:.1e}) |")  # fmt: skip
        else:
            row += " - | - | - | - | - |"
        print(row, flush=True)
    print(f"\n({load()})")


def scaling(repeat):
    cases = [
        ("SDOF gear pair (1 coordinate)", sdof(), 0.6, 1.6),
        ("Fig. 4 (2 coordinates)", geardyn.preset("fig4"), 0.34, 0.44),
        ("Fig. 17 (3 coordinates)", geardyn.preset("fig17"), 1.6, 1.3),
    ]
    Hs = (5, 10, 15, 20, 30)
    print(f"\n## geardyn: ms per point against H and coordinates (ds 0.01, best of {repeat})")
    print(f"({load()})\n")
    print("| system | " + " | ".join(f"H = {H}" for H in Hs) + " |")
    print("|---|" + "---|" * len(Hs))
    for name, s, a, b in cases:
        cells = []
        for H in Hs:
            run_geardyn(s, H, a, b)
            best = math.inf
            for _ in range(repeat):
                dt, br = run_geardyn(s, H, a, b)
                best = min(best, dt / len(br.values))
            cells.append(f"{1e3 * best:.2f} ({len(br.values)})")
        print(f"| {name} | " + " | ".join(cells) + " |", flush=True)
    print("\n(cells: ms per point (points))")
    print(f"({load()})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--harmonics", type=int, nargs="+", default=[10, 15, 20])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-pyharm", action="store_true", help="geardyn only")
    ap.add_argument("--no-scaling", action="store_true", help="skip the cost-vs-H/DOF table")
    args = ap.parse_args()
    with_pyharm = not args.no_pyharm
    if with_pyharm:
        try:
            import pyHarm  # noqa: F401
        except ImportError:
            print("pyHarm is not installed (pip install 'geardyn[bench]'): geardyn only.")
            with_pyharm = False
        logging.disable(logging.WARNING)  # pyHarm's banner and fold messages
        warnings.filterwarnings("ignore", module="numba")  # pyHarm's NumbaPerformanceWarning
        warnings.filterwarnings("ignore", message=".*contiguous arrays.*")
    compare(args.harmonics, args.repeat, with_pyharm)
    if not args.no_scaling:
        scaling(args.repeat)


if __name__ == "__main__":
    main()
