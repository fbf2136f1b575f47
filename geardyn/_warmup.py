"""Compile the kernels of a cold Numba cache in parallel processes, once.

A fresh machine compiles every compiled back end on its first call: the exact solver (some
40 s on a free core), the Runge-Kutta solver (35 s), the basin chunk loop (12 s, which needs
the exact kernel compiled first) and the analysis passes. In one process that is a sum; the
back ends are independent, so :func:`warm_up` compiles them in up to ``processes`` fresh
interpreters at once, each writing its kernels into the one Numba cache, and the caller then
loads them (a second or two). The groups of one process run in order (``exact`` before
``basin``).

:func:`cold_groups` tells which groups have no valid cache entry yet (Numba's index file of
the group's main kernel, stamped with its source): a warm cache costs nothing.
"""

from __future__ import annotations

import os
import sys
import time

__all__ = ["GROUPS", "cold_groups", "warm_up"]

#: kernel groups, in the order a single process compiles them
GROUPS = ("exact", "basin", "rk", "analysis")
#: the split over two processes: the two largest on separate cores, ``basin`` after
#: ``exact`` (its chunk loop calls the exact kernel)
_PLAN_2 = (("exact", "basin"), ("rk", "analysis"))


def _dispatchers(group: str) -> list:
    """The cached top-level dispatchers of a group (their index files tell a cold cache)."""
    if group == "exact":
        from .integrate import _tables, exact

        return [exact._kernel, _tables.chain]
    if group == "rk":
        from .integrate import rk

        return [rk._kernel]
    if group == "basin":
        from .basins import _kernels as basin_kernels

        return [basin_kernels.settle_chunks]
    if group == "analysis":
        from .analysis import _kernels as analysis_kernels

        return [analysis_kernels.measure_stats, analysis_kernels.recurrence]
    raise ValueError(f"unknown kernel group {group!r}; one of {', '.join(GROUPS)}")


def _is_cached(dispatcher) -> bool:
    """Whether Numba's cache holds a current entry for ``dispatcher`` (its index exists and
    was written for the present source); True when that cannot be told (no cache)."""
    try:
        cache_file = dispatcher._cache._cache_file
        return bool(cache_file._load_index())
    except Exception:  # (a Numba without these internals: assume warm, compile as usual)
        return True


def cold_groups(groups=GROUPS) -> list[str]:
    """The groups among ``groups`` whose kernels are not in Numba's cache yet."""
    return [g for g in groups if not all(_is_cached(d) for d in _dispatchers(g))]


def _trigger(group: str) -> None:
    """A tiny call that compiles (or loads) every kernel of ``group``."""
    import geardyn as gd

    s = gd.preset("fig17")
    if group == "exact":
        gd.simulate(s, 1.4, periods=2, transient=0, method="exact")
        gd.simulate(s, 1.4, periods=2, transient=0, method="exact", save=None, tangent=False)
    elif group == "rk":  # (each law tuple and the Fourier stiffness are a specialization)
        gd.simulate(s, 1.4, periods=2, transient=0, method="rk")
        gd.simulate(s, 1.4, periods=2, transient=0, method="rk", save=None, tangent=False)
        for name in ("fig5", "mesh-3dof-fourier"):  # the rolling-element law; k(t) Fourier
            gd.simulate(gd.preset(name), 1.0, periods=2, transient=0, method="rk")
    elif group == "basin":
        gd.basins(gd.preset("fig4"), 0.6, x=("y_g2", -1, 1, 2), y=("p", -1, 1, 2), workers=1,
                  progress=False, transient=2, max_periods=8)  # fmt: skip
    elif group == "analysis":  # (on rk, compiled in the same process: not exact again)
        tr = gd.simulate(s, 1.4, periods=16, transient=0, method="rk")
        gd.classify(tr)
        gd.measures(tr, check_settled=False)
        gd.sweep(s, omega=[1.4, 1.5], periods=8, transient=2, method="rk", workers=1,
                 progress=False)  # fmt: skip


def _compile(groups: tuple[str, ...]) -> dict[str, float]:
    """Compile ``groups`` in order (in this process); seconds each."""
    out = {}
    for g in groups:
        t0 = time.perf_counter()
        _trigger(g)
        out[g] = time.perf_counter() - t0
    return out


def _compile_in_subprocesses(plan) -> list[dict]:
    """Each part of ``plan`` compiled by its own ``python -c`` interpreter, all at once.

    Plain interpreters, not a multiprocessing pool: a spawned pool re-imports the caller's
    main script, which fails for a script without a ``__main__`` guard (its children would
    start the paper again) or read from standard input. A part whose interpreter fails
    is left to the caller, which compiles what it needs on first use as before.
    """
    import json
    import subprocess

    code = ("import json, sys; from geardyn._warmup import _compile; "
            "print(json.dumps(_compile(tuple(sys.argv[1:]))))")  # fmt: skip
    procs = [subprocess.Popen([sys.executable, "-c", code, *part], stdout=subprocess.PIPE,
                              text=True) for part in plan]  # fmt: skip
    out = []
    for p in procs:
        stdout, _ = p.communicate()
        if p.returncode == 0 and stdout.strip():
            out.append(json.loads(stdout.strip().splitlines()[-1]))
    return out


def warm_up(groups=GROUPS, *, processes: int | None = None, verbose: bool = True) -> dict:
    """Compile the cold groups among ``groups`` in parallel interpreters.

    Parameters
    ----------
    groups : sequence of str
        Of ``GROUPS`` (default all).
    processes : int, optional
        Worker processes (default: 2 where the process may use 2 or more cores, else 1;
        1 compiles in this process).
    verbose : bool
        Say on stderr what is compiled and how long it took.

    Returns
    -------
    dict
        Seconds per compiled group, and ``"wall_s"``; empty when every group was cached.

    Examples
    --------
    >>> from geardyn._warmup import warm_up
    >>> warm_up(verbose=False) == {} or "wall_s" in warm_up(verbose=False)
    True

    See Also
    --------
    cold_groups : which groups would be compiled.
    """
    cold = cold_groups(tuple(groups))
    if not cold:
        return {}
    if processes is None:
        try:
            n = len(os.sched_getaffinity(0))
        except AttributeError:  # (not Linux)
            n = os.cpu_count() or 1
        processes = 2 if n >= 2 else 1
    t0 = time.perf_counter()
    plan = [tuple(g for g in part if g in cold) for part in _PLAN_2]
    plan = [p for p in plan if p]
    if processes < 2 or len(plan) < 2:
        plan = [tuple(g for g in GROUPS if g in cold)]
    if verbose:
        print(f"geardyn: compiling the {', '.join(cold)} kernels into Numba's cache (first "
              f"run only), {len(plan)} at a time ...", file=sys.stderr, flush=True)  # fmt: skip
    times: dict = {}
    if len(plan) == 1:
        times.update(_compile(plan[0]))
    else:
        for part in _compile_in_subprocesses(plan):
            times.update(part)
    times["wall_s"] = time.perf_counter() - t0
    if verbose:
        parts = ", ".join(f"{g} {s:.0f} s" for g, s in times.items() if g != "wall_s")
        print(f"geardyn: kernels compiled in {times['wall_s']:.0f} s ({parts})",
              file=sys.stderr, flush=True)  # fmt: skip
    return times
