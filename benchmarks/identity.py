"""Identity snapshot: what geardyn computes on every preset, recorded before a refactoring and
compared after it ("a refactoring changes no number", issue 23).

    python benchmarks/identity.py record base.pkl            # on the old code
    python benchmarks/identity.py record new.pkl             # on the new code
    python benchmarks/identity.py compare base.pkl new.pkl   # largest difference per item

Recorded, for every preset at three frequencies (low end, middle, high end of its range) and
both methods (exact, rk): Poincare samples, dense samples, events, the period-map Jacobians,
the class and its reason, the measures; plus basin labels on a small grid (both methods), a
two-direction sweep dataset (both methods), shooting, a Lyapunov exponent, a regime map, a
continued branch, harmonic balance and the parametric stability of one preset each.
``--quick`` keeps a third of the presets (for a fast check while working).
"""

from __future__ import annotations

import argparse
import math
import os
import pickle
import sys
import time
import warnings

import numpy as np


def _traj(gd, system, omega, method, tangent=True):
    tr = gd.simulate(system, omega, periods=24, transient=40, method=method,
                     save=gd.SaveAt(per_period=8), tangent=tangent, throw=False)
    rec = {"status": int(tr.status), "poincare": np.array(tr.poincare)}
    if tr.dense is not None:
        rec["dense"] = np.array(tr.dense)
    if tr.jacobians is not None:
        rec["jacobians"] = np.array(tr.jacobians)
    ev = getattr(tr, "events", None)
    if ev is not None:
        rec["events"] = np.array(ev.tolist() if hasattr(ev, "tolist") else ev, dtype=float)
    if tr.ok:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            st = gd.classify(tr)
            rec["class"] = str(st.kind if hasattr(st, "kind") else st)
            rec["reason"] = str(getattr(st, "reason", ""))
            rec["period"] = np.array(float(getattr(st, "period", math.nan) or math.nan))
            try:
                m = gd.measures(tr)
                rec["measures"] = {k: np.array(float(v)) for k, v in dict(m).items()
                                   if isinstance(v, (int, float, np.floating))}
            except Exception as exc:  # noqa: BLE001 - recorded as the outcome
                rec["measures"] = f"error {type(exc).__name__}: {exc}"
    return rec


def record(path, quick=False):
    if os.path.lexists(path):  # (checked before the work; the write below is exclusive too)
        sys.exit(f"identity.py: {path} exists; record into a new path")
    import geardyn as gd

    t0 = time.perf_counter()
    snap = {}
    ps = gd.presets()
    names = sorted(ps)
    if quick:
        names = names[::3]
    for name in names:
        p = ps[name]
        lo, hi = p.omega_range
        omegas = (lo, 0.5 * (lo + hi), hi)
        for om in omegas:
            for method in ("exact", "rk"):
                key = f"sim/{name}/{om:.6g}/{method}"
                try:
                    snap[key] = _traj(gd, p.system, om, method)
                except Exception as exc:  # noqa: BLE001
                    snap[key] = f"error {type(exc).__name__}: {exc}"
        print(f"{name:28s} {time.perf_counter() - t0:7.1f} s", file=sys.stderr, flush=True)

    s17 = gd.preset("fig17")
    for method in ("exact", "rk"):
        b = gd.basins(s17, 1.40, x=("p", -3, 3, 6), y=("p_dot", -3, 3, 5), transient=100,
                      max_periods=600, method=method, workers=1, progress=False)
        snap[f"basins/fig17/{method}"] = {"labels": np.array(b.labels),
                                          "xarray": _ds(b.to_xarray(), "basins")}
        sw = gd.sweep(gd.preset("fig6a"), omega=np.linspace(0.3, 0.6, 7), direction="both",
                      transient=60, periods=16, method=method, workers=1, progress=False)
        snap[f"sweep/fig6a/{method}"] = _ds(sw.to_xarray())
        sw = gd.sweep(gd.preset("fig17"), omega=np.linspace(1.3, 1.5, 5), direction="up",
                      transient=60, periods=16, settle=3, method=method, workers=1,
                      progress=False)
        snap[f"sweep-settle/fig17/{method}"] = _ds(sw.to_xarray())
    orb = gd.shoot(s17, 1.30, period=1)
    snap["shoot/fig17/1.30"] = {"y0": np.array(orb.y0 if hasattr(orb, "y0") else orb.state),
                                "multipliers": np.array(orb.multipliers)}
    ly = gd.lyapunov(s17, 1.45, periods=100, transient=100)
    snap["lyapunov/fig17/1.45"] = np.array(ly.exponents if hasattr(ly, "exponents")
                                           else ly.exponent)  # fmt: skip
    rm = gd.regime_map(gd.preset("fig17"), ("omega", np.linspace(1.3, 1.5, 3)), ("Fm", [0.05, 0.1]),
                       transient=60, periods=16, workers=1, progress=False)
    snap["regime_map/fig17"] = _ds(rm.to_xarray())
    hb = gd.solve_hb(gd.preset("fig6a"), 0.45)
    snap["hb/fig6a/0.45"] = {"coeffs": np.array(hb.coefficients),
                             "multipliers": np.array(hb.multipliers)}
    br = gd.continue_branch(orb, "omega", 1.36, max_points=30)
    snap["branch/fig17"] = _ds(br.to_xarray())
    ps_ = gd.parametric_stability(gd.preset("mesh-3dof-rectangular"),
                                  np.linspace(0.5, 2.0, 5), [0.1, 0.3])
    snap["parametric/mesh3"] = _ds(ps_.to_xarray() if hasattr(ps_, "to_xarray")
                                   else ps_.to_dataset(), "parametric")
    print(f"total {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    try:  # (never over an existing file: a snapshot is only ever written new)
        with open(path, "xb") as fh:
            pickle.dump(snap, fh)
    except FileExistsError:
        sys.exit(f"identity.py: {path} exists; record into a new path")


#: names issue 23 renamed, per snapshot kind (new name -> the name in a snapshot of the old
#: code), so snapshots of either side of the rename compare leaf by leaf
_RENAMED = {"basins": {"multiplier_abs": "multiplier_modulus"},
            "parametric": {"multiplier": "k", "multiplier_angle": "multiplier_arg"}}
#: variables issue 23 added to a dataset that had none (derived from recorded ones: the
#: status of a basin cell is whether its label is -1; of a parametric point, whether its
#: multipliers are finite)
_ADDED = {"basins": ("status",), "parametric": ("status",)}


def _ds(ds, kind=""):
    out = {}
    for k in list(ds.data_vars) + list(ds.coords):
        if k in _ADDED.get(kind, ()):
            continue
        v = ds[k].values
        name = _RENAMED.get(kind, {}).get(k, k)
        out[name] = v if v.dtype.kind != "O" else np.array([str(x) for x in v.ravel()])
    return out


def _diff(a, b):
    """Largest difference of two leaves (0 when equal; inf for a shape/kind change)."""
    if isinstance(a, str) or isinstance(b, str):
        return 0.0 if a == b else math.inf
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return math.inf
    if a.dtype.kind in "fc" or b.dtype.kind in "fc":
        a, b = a.astype(complex if "c" in a.dtype.kind + b.dtype.kind else float), b.astype(
            complex if "c" in a.dtype.kind + b.dtype.kind else float)
        both_nan = np.isnan(a) & np.isnan(b)
        d = np.where(both_nan, 0.0, np.abs(a - b))
        if d.size == 0:
            return 0.0
        return float(np.nan_to_num(d, nan=math.inf).max())
    return 0.0 if np.array_equal(a, b) else math.inf


def _flat(obj, prefix=""):
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            out.update(_flat(v, f"{prefix}{k}/"))
        return out
    return {prefix.rstrip("/"): obj}


def compare(base, new):
    with open(base, "rb") as fh:
        a = _flat(pickle.load(fh))
    with open(new, "rb") as fh:
        b = _flat(pickle.load(fh))
    worst = 0.0
    n_diff = 0
    for k in sorted(set(a) | set(b)):
        if k not in a or k not in b:
            print(f"MISSING {'new' if k not in b else 'base'}: {k}")
            n_diff += 1
            worst = math.inf
            continue
        d = _diff(a[k], b[k])
        if d != 0.0:
            n_diff += 1
            print(f"{d:10.3e}  {k}")
        worst = max(worst, d)
    print(f"{len(a)} leaves compared; {n_diff} differ; largest difference {worst:.3e}")
    return 0 if worst == 0.0 else 1


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    r.add_argument("path")
    r.add_argument("--quick", action="store_true")
    c = sub.add_parser("compare")
    c.add_argument("base")
    c.add_argument("new")
    args = ap.parse_args(argv)
    if args.cmd == "record":
        record(args.path, args.quick)
        return 0
    return compare(args.base, args.new)


if __name__ == "__main__":
    sys.exit(main())
