"""Benchmark of :func:`geardyn.simulate` against SciPy ``solve_ivp(method="DOP853")``.

Three cases of Kahraman & Singh (1991), and one beyond the paper (issue 15: the fig17 system
with a rectangular time-varying mesh stiffness, single / double tooth contact), each
integrated from the zero state on the same model over the same forcing periods by

* geardyn ``method="exact"`` (event-driven closed-form solver),
* geardyn ``method="rk"`` (compiled DOP853 with event location) at rtol 1e-9,
* SciPy ``solve_ivp(method="DOP853")`` at rtol 1e-9 (and 1e-11 for accuracy) with a
  plain-Python scalar right-hand side and terminal events at every clearance boundary of
  the current contact zone, restarted at each switch with the zone updated (what a careful
  user writes: steps never straddle a kink), one ``solve_ivp`` call per forcing period at
  least, so the Poincare samples are exact; with the rectangular stiffness, each call also
  ends at the stiffness switches (breakpoints: k is constant between them).

Printed per solver and case: microseconds per forcing period (SciPy over fewer periods,
normalised), speed-up over SciPy, the deviation from the exact solution after a fixed
number of periods (short for the chaotic case, where the deviation grows with the horizon),
and the first-call time of each compiled kernel separately (compile or cache load).

Run::

    python benchmarks/bench_simulate.py            # numba cache as it is
    python benchmarks/bench_simulate.py --cold     # fresh numba cache: real compile times
    python benchmarks/bench_simulate.py --quick    # fewer periods
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time


def _args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cold", action="store_true", help="use an empty numba cache")
    ap.add_argument("--quick", action="store_true", help="fewer periods")
    return ap.parse_args()


ARGS = _args() if __name__ == "__main__" else argparse.Namespace(cold=False, quick=True)
if ARGS.cold:  # must happen before numba is imported
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="geardyn-bench-numba-")

import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

from geardyn import MeshStiffness  # noqa: E402
from geardyn.integrate import simulate  # noqa: E402
from geardyn.integrate.simulate import forcing_period  # noqa: E402
from geardyn.model.core import core_arrays  # noqa: E402
from geardyn.model.elements import DEADZONE, HERTZ  # noqa: E402
from geardyn.model.presets import preset  # noqa: E402

#: issue 15 case: contact ratio 1.6, peak-to-peak 0.3 of the mean mesh stiffness
RECTANGULAR = MeshStiffness.rectangular(1.6, 0.3, phase=0.1)
CASES = [
    # name, system, omega, periods for the accuracy comparison
    ("fig17 backlash, period-2", "fig17", 1.48, 40),
    ("fig4 bearing clearance", "fig4", 0.6, 40),
    ("fig17 chaotic", "fig17", 1.40, 10),
    ("fig17 + rectangular k(t)", ("fig17", RECTANGULAR), 1.48, 40),
]


def _system(spec):
    """A preset, or (preset, mesh stiffness)."""
    if isinstance(spec, tuple):
        return preset(spec[0]).replace(mesh_stiffness=spec[1])
    return preset(spec)


# -- the SciPy reference, as a careful user writes it --------------------------------------
def scipy_simulate(system, omega, periods, rtol, atol):
    """Final state after ``periods`` forcing periods from zero, and the event count."""
    c = core_arrays(system)
    n = c.n
    Ci, Ki = c.Ci.tolist(), c.Ki.tolist()
    F0, Fh, FT = c.F0i.tolist(), (c.Fhi * omega**2).tolist(), c.FTi.tolist()
    kind, gap = c.kind.tolist(), c.gap.tolist()
    expo, scl, nel = c.expo.tolist(), c.scale.tolist(), c.nelem.tolist()
    wh = wT = omega
    ph, pT = c.phi_h, c.phi_T
    ks = system.mesh_stiffness  # None or rectangular: k multiplies the mesh force f_p
    kmul = [1.0]
    switching = [i for i in range(n) if kind[i] == DEADZONE or (kind[i] == HERTZ and gap[i] > 0)]
    zone = [0] * n  # zero state: every clearance element free

    def force(i, u):
        if i in switching and zone[i] == 0:
            return 0.0
        if kind[i] == DEADZONE:
            return u - zone[i] * gap[i]
        if kind[i] == HERTZ:
            s = 0.0
            for r in range(nel[i]):
                cr = math.cos(2 * math.pi * r / nel[i])
                d = abs(u) * cr - gap[i]
                if cr > 0 and d > 0:
                    s += d ** expo[i] * cr
            return math.copysign(scl[i] * s, u)
        return u

    def rhs(t, y):
        y = y.tolist()
        sh, sT = math.sin(wh * t + ph), math.sin(wT * t + pT)
        f = [force(i, y[i]) for i in range(n)]
        if ks is not None:
            f[-1] *= kmul[0]
        out = y[n:] + [0.0] * n
        for i in range(n):
            acc = F0[i] + Fh[i] * sh + FT[i] * sT
            for j in range(n):
                acc -= Ci[i][j] * y[n + j] + Ki[i][j] * f[j]
            out[n + i] = acc
        return out

    def events():
        evs, meta = [], []
        for i in switching:
            for c0, direction, to in _boundaries(zone[i], gap[i]):

                def ev(t, y, i=i, c0=c0):
                    return y[i] - c0

                ev.terminal, ev.direction = True, direction
                evs.append(ev)
                meta.append((i, to))
        return evs, meta

    T = forcing_period(system, omega, omega)
    t, y, n_ev = 0.0, np.zeros(2 * n), 0
    for k in range(periods):
        t_end = (k + 1) * T
        cuts = [] if ks is None else [c for c in ks.switch_times(t, t_end, wh) if c < t_end]
        for stop in cuts + [t_end]:
            if ks is not None:
                kmul[0] = float(ks(0.5 * (t + stop), wh))
            while True:
                evs, meta = events()
                sol = solve_ivp(rhs, (t, stop), y, method="DOP853", rtol=rtol, atol=atol,
                                events=evs)  # fmt: skip
                if sol.status == 1:
                    hit = min((te[0], m) for te, m in zip(sol.t_events, range(len(evs)))
                              if len(te))  # fmt: skip
                    m = hit[1]
                    t, y = sol.t_events[m][0], sol.y_events[m][0]
                    zone[meta[m][0]] = meta[m][1]
                    n_ev += 1
                else:
                    t, y = stop, sol.y[:, -1]
                    break
    return y, n_ev


def _boundaries(z, b):
    """(offset, direction, to_zone) of the boundaries that end zone z."""
    if z == 0:
        return [(b, 1.0, 1), (-b, -1.0, -1)]
    if z == 1:
        return [(b, -1.0, 0)]
    return [(-b, 1.0, 0)]


# -- timing helpers ------------------------------------------------------------------------
def best_of(fn, repeat=3):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def first_call_s(method, system, omega):
    t0 = time.perf_counter()
    simulate(system, omega, periods=1, method=method, transient=0)
    return time.perf_counter() - t0


def main():
    n_fast = 300 if ARGS.quick else 3000
    n_scipy = 10 if ARGS.quick else 30
    rows = []
    sysA = preset("fig17")
    jit = {m: first_call_s(m, sysA, 1.48) for m in ("exact", "rk")}
    for name, pname, omega, n_acc in CASES:
        system = _system(pname)
        if ARGS.quick:
            n_acc = min(n_acc, 10)
        ref = simulate(system, omega, periods=1, transient=n_acc - 1, method="exact")
        x_ref = ref.final_state

        # SciPy: timing over n_scipy periods, accuracy over n_acc periods
        def slow(system=system, omega=omega):
            return scipy_simulate(system, omega, n_scipy, 1e-9, 1e-12)

        t_sp, _ = best_of(slow, repeat=2)
        us_sp = 1e6 * t_sp / n_scipy
        dev_sp = np.abs(scipy_simulate(system, omega, n_acc, 1e-9, 1e-12)[0] - x_ref).max()
        dev_sp11 = np.abs(scipy_simulate(system, omega, n_acc, 1e-11, 1e-14)[0] - x_ref).max()
        solvers = [("exact", None), ("rk", 1e-9)]
        if isinstance(pname, tuple):  # (issue 15: RK at equal or better accuracy than SciPy)
            solvers.append(("rk", 1e-10))
        for method, rtol in solvers:
            kw = dict(method=method) if rtol is None else dict(method=method, rtol=rtol)

            def fast(system=system, omega=omega, kw=kw):
                return simulate(system, omega, periods=1, transient=n_fast - 1, **kw)

            t_run, tr = best_of(fast)
            us = 1e6 * t_run / n_fast
            acc = simulate(system, omega, periods=1, transient=n_acc - 1, **kw).final_state
            dev = np.abs(acc - x_ref).max()
            rows.append(
                (
                    name,
                    f"geardyn {method}" + (f" rtol={rtol:g}" if rtol else ""),
                    n_fast,
                    us,
                    us_sp / us,
                    dev,
                    n_acc,
                    tr.stats["events"],
                    jit[method],
                )
            )
        rows.append((name, "SciPy DOP853 rtol=1e-9", n_scipy, us_sp, 1.0, dev_sp, n_acc, None,
                     None))  # fmt: skip
        rows.append((name, "SciPy DOP853 rtol=1e-11", None, None, None, dev_sp11, n_acc, None,
                     None))  # fmt: skip
    _print(rows)


def _print(rows):
    print(f"\nPython {sys.version.split()[0]}, numpy {np.__version__}; "
          f"numba cache: {'fresh (cold compile)' if ARGS.cold else 'as found'}\n")  # fmt: skip
    print(
        "| case | solver | periods timed | us / period | speed-up vs SciPy | "
        "max abs dev. from exact | after periods | first call incl. JIT (s) |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|")
    for name, solver, n, us, ratio, dev, n_acc, _nev, jit in rows:
        f = lambda v, fmt: "" if v is None else format(v, fmt)  # noqa: E731
        print(
            f"| {name} | {solver} | {f(n, 'd')} | {f(us, '.1f')} | {f(ratio, '.0f')} | "
            f"{dev:.1e} | {n_acc} | {f(jit, '.2f')} |"
        )


if __name__ == "__main__":
    main()
