"""Checks of the paper's statements: small factories, each returning ``func(D) -> CheckResult``.

``D`` is the :class:`~geardyn.paper.entry.EntryData` of one table or figure (its sweeps,
steady states and systems by panel label). Every check measures with geardyn's results only
and reports the measured value; thresholds are fixed here, before any comparison, and stated
in the explanation. Nothing is tuned towards the paper.
"""

from __future__ import annotations

import math

import numpy as np

from ..linear import linear_modes
from . import measure as M
from ._base import AGREES, DIFFERS, INCONCLUSIVE, CheckResult, verdict

__all__ = ["jumps_at_peaks", "steady_class", "classes_in_range", "symmetric_motion",
           "peak_ratio", "linear_beyond", "regimes_in_range", "frequencies"]  # fmt: skip

_PEAK = ("first", "second", "third")
_LABEL = {"harmonic": "harmonic", "period-one-nonharmonic": "period-one non-harmonic",
          "subharmonic": "subharmonic", "quasi-periodic": "quasi-periodic",
          "chaotic": "chaotic", "undetermined": "undetermined"}  # fmt: skip


def frequencies(system_of, expected, tol=0.0005, note=""):
    """Linear natural frequencies (ascending) of a system vs printed values (3 decimals)."""

    def check(D):
        w = linear_modes(system_of(D)).frequencies
        got = ", ".join(f"{v:.3f}" for v in w)
        diffs = [abs(a - b) for a, b in zip(w, expected)]
        ok = max(diffs) <= tol + 1e-12
        return CheckResult(
            verdict(ok), f"omega = {got}",
            f"eigenvalues of the undamped linear model (eq. 9) vs the printed "
            f"{', '.join(f'{v:.3f}' for v in expected)}; agreement = every value within "
            f"{tol} (rounding of the third decimal). {note}",
            float(max(diffs)),
        )  # fmt: skip

    return check


def _peaks(D, label, observable):
    ds, s = D.resp(label), D.system(label)
    w = ds.values
    return M.peaks(s, float(w[0]), float(w[-1]), observable)


def jumps_at_peaks(label, observable, expect: dict):
    """Jump regions per peak vs the statement (``expect``: peak index -> jump expected)."""

    def check(D):
        ds = D.resp(label)
        pk = _peaks(D, label, observable)
        per = M.jumps_per_peak(ds, observable, pk)
        found = {i: bool(per.get(i)) for i in expect}
        ok = all(found[i] == want for i, want in expect.items())
        parts = [f"{_PEAK[i]} peak (linear {pk[i]:.3f}): "
                 + (f"jump region {M.fmt_regions(per[i])}" if per.get(i) else "no jump")
                 for i in expect if i < len(pk)]  # fmt: skip
        if len(pk) < max(expect) + 1:
            return CheckResult(
                INCONCLUSIVE,
                f"only {len(pk)} linear peaks in range",
                "the linear response has fewer peaks than the statement names",
            )
        return CheckResult(
            verdict(ok), "; ".join(parts),
            f"jump = up/down warm-started sweeps differ in {M.MEASURE_OF[observable]} by > "
            f"{M.JUMP_TOL:.0%} of the curve's maximum at >= 2 adjacent frequencies, assigned "
            "to the peak whose zone holds it (zones split at the geometric mean of the linear "
            "peak frequencies); expected: "
            + ", ".join(f"{'a' if v else 'no'} jump at the {_PEAK[i]} peak"
                        for i, v in expect.items()) + ".",
            float(sum(len(v) for v in per.values())),
        )  # fmt: skip

    return check


def nonlinear_peaks(label, observable, n=2):
    """Both peaks non-linear: a jump region or an amplitude > NONLINEAR_TOL off linear."""

    def check(D):
        ds = D.resp(label)
        pk = _peaks(D, label, observable)[:n]
        per = M.jumps_per_peak(ds, observable, pk)
        w = ds.values
        lin = D.linear(label, observable)
        amp = np.fmax(M.amplitude(ds, observable, "up"), M.amplitude(ds, observable, "down"))
        res, parts = [], []
        for i in range(len(pk)):
            zone = np.array([M.zone_of_peak(x, pk) == i for x in w])
            dev = abs(np.nanmax(amp[zone]) / np.max(lin[zone]) - 1.0)
            nl = bool(per.get(i)) or dev > M.NONLINEAR_TOL
            res.append(nl)
            jump = "jump " + M.fmt_regions(per[i]) if per.get(i) else "no jump"
            parts.append(f"{_PEAK[i]} peak: {jump}, peak {dev:.0%} off linear")
        return CheckResult(
            verdict(all(res) and len(pk) == n), "; ".join(parts),
            f"a peak is non-linear if it has a jump region or its largest amplitude (either "
            f"sweep) differs from the linear peak by more than {M.NONLINEAR_TOL:.0%}.",
            float(sum(res)),
        )  # fmt: skip

    return check


def linear_beyond(label, observable, lo=None, hi=None, tol=0.1):
    """The linear model predicts the response in (lo, hi): relative deviation <= tol."""

    def check(D):
        ds = D.resp(label)
        w = ds.values
        sel = np.ones(w.size, bool)
        if lo is not None:
            sel &= w > lo
        if hi is not None:
            sel &= w < hi
        lin = D.linear(label, observable)
        dev = 0.0
        for d in ("up", "down"):
            a = M.amplitude(ds, observable, d)
            dev = max(dev, float(np.nanmax(np.abs(a[sel] - lin[sel]) / np.max(lin[sel]))))
        rng = f"{'' if lo is None else f'{lo} < '}Omega_h{'' if hi is None else f' < {hi}'}"
        return CheckResult(
            verdict(dev <= tol), f"largest deviation from linear over {rng}: {dev:.1%}",
            f"|a - a_linear| / max(a_linear) over the range, both sweeps; 'a linear model can "
            f"be used' read as <= {tol:.0%}.", dev,
        )  # fmt: skip

    return check


def steady_class(label, kind, period=None, min_period=None):
    """The class of a single-Omega steady state from zero initial conditions."""

    def check(D):
        r = D.single(label)
        st, tr = r["steady"], r["trajectory"]
        if st is None:
            return CheckResult(INCONCLUSIVE, f"simulation failed: {tr.message}", "")
        ok = st.kind == kind
        if ok and period is not None:
            ok = st.period == period
        if ok and min_period is not None:
            ok = st.period is not None and st.period >= min_period
        want = _LABEL[kind] + (f" period {period}" if period else "") + \
            (f" period >= {min_period}" if min_period else "")  # fmt: skip
        return CheckResult(
            verdict(ok), f"{st.label} ({st.evidence()})",
            f"classify() of the steady state at Omega_h = {tr.omega:g} after "
            f"{D.cfg.single_transient + r.get('settle_periods', 0)} transient periods "
            f"({D.cfg.single_transient} + {r.get('settle_periods', 0)} of adaptive settling, "
            f"cap {D.cfg.single_settle}) from {D.ic(label)}, "
            f"{tr.n_periods} periods analysed; expected {want}. Reason: {st.reason}.",
            float(st.period if st.period else (st.lyapunov if st.lyapunov == st.lyapunov else -1)),
        )  # fmt: skip

    return check


def classes_in_range(
    label, lo, hi, allowed=None, forbidden=None, min_fraction=1.0, direction=None, what=""
):
    """Fraction of sweep points in (lo, hi) whose class is in ``allowed`` / not forbidden."""

    w_lo, w_hi = lo, hi

    def check(D):
        ds = D.resp(label)
        w = ds.values
        sel = (w > w_lo) & (w < w_hi)
        dirs = ("up", "down") if direction is None else (direction,)
        names = np.concatenate([M.class_names(ds, d)[sel] for d in dirs])
        good = np.ones(names.size, bool)
        if allowed is not None:
            good &= np.isin(names, allowed)
        if forbidden is not None:
            good &= ~np.isin(names, forbidden)
        frac = float(good.mean()) if names.size else math.nan
        # an undetermined point (a window too short to tell) neither proves nor disproves
        # the statement, unless it names that class itself: where the undetermined points
        # alone decide, the verdict is inconclusive
        und = names == "undetermined"
        named = "undetermined" in (allowed or ()) or "undetermined" in (forbidden or ())
        lo = float((good & ~und).mean()) if names.size and not named else frac
        hi = float((good | und).mean()) if names.size and not named else frac
        counts = ", ".join(f"{k} {v}" for k, v in M.class_counts(names).items())
        sp = ds.data.get("settle_periods")
        settled = "" if sp is None else (
            f" Each point: {D.cfg.transient} transient periods (warm start from the previous "
            f"point), then settled adaptively while still converging, up to "
            f"{ds.settings.settle} periods more (used here: up to {int(sp[:, sel].max())}, "
            f"{int((sp[:, sel] > 0).sum())} points), {ds.settings.periods} periods analysed."
        )  # fmt: skip
        ok = names.size > 0 and lo >= min_fraction - 1e-12
        v = verdict(ok)
        undecided = ""
        if not ok and names.size > 0 and hi >= min_fraction - 1e-12:
            v = INCONCLUSIVE
            undecided = (f" The {int(und.sum())} undetermined points decide it (with them "
                         f"{hi:.0%} would qualify, without {lo:.0%}): their windows are too "
                         "short to classify.")  # fmt: skip
        return CheckResult(
            v,
            f"{lo:.0%} of {names.size} points in {w_lo} < Omega_h < {w_hi} qualify ({counts})",
            f"classes of the {'/'.join(dirs)} sweep points; {what} required fraction "
            f">= {min_fraction:.0%}.{settled}{undecided}", lo,
        )  # fmt: skip

    return check


def regimes_in_range(label, coordinate, lo, hi, allowed, min_fraction=1.0, what=""):
    """Fraction of sweep points in (lo, hi) whose contact regime of an element is allowed."""

    def check(D):
        ds = D.resp(label)
        w = ds.values
        sel = (w > lo) & (w < hi)
        names = np.concatenate([M.regime_names(ds, coordinate, d)[sel] for d in ("up", "down")])
        frac = float(np.isin(names, allowed).mean()) if names.size else math.nan
        counts = ", ".join(f"{k} {v}" for k, v in M.class_counts(names).items())
        return CheckResult(
            verdict(names.size > 0 and frac >= min_fraction - 1e-12),
            f"{frac:.0%} of {names.size} points in {lo} < Omega_h < {hi} are "
            f"{' / '.join(allowed)} for {coordinate} ({counts})",
            f"contact regime of the {coordinate} clearance element (exact switch times) on "
            f"both sweeps; {what} required fraction >= {min_fraction:.0%}.", frac,
        )  # fmt: skip

    return check


def symmetric_motion(label):
    """y_g1a = y_g2a (y_g1 = -y_g2) for the 1:1 symmetric system from rest."""

    def check(D):
        ds = D.resp(label)
        d = max(float(np.nanmax(np.abs(ds.measure("y_g1a", k) - ds.measure("y_g2a", k))))
                for k in ds.directions)  # fmt: skip
        top = float(np.nanmax(ds.measure("y_g1a", "up")))
        return CheckResult(
            verdict(d <= 1e-6 * top), f"max |y_g1a - y_g2a| = {d:.2e} (max y_g1a {top:.3g})",
            "both sweeps, every point; the symmetric motion is an invariant subspace kept "
            "exactly from rest.", d / top,
        )  # fmt: skip

    return check


def peak_ratio(label, observable, larger_first: bool):
    """Amplitude at the first peak vs the second (largest value of either sweep per zone)."""

    def check(D):
        ds = D.resp(label)
        pk = _peaks(D, label, observable)
        w = ds.values
        amp = np.fmax(M.amplitude(ds, observable, "up"), M.amplitude(ds, observable, "down"))
        z = np.array([M.zone_of_peak(x, pk) for x in w])
        a1, a2 = float(np.nanmax(amp[z == 0])), float(np.nanmax(amp[z == 1]))
        ok = (a1 > a2) == larger_first
        return CheckResult(
            verdict(ok), f"{M.MEASURE_OF[observable]}: first peak {a1:.3g}, second {a2:.3g} "
            f"(ratio {a1 / a2:.2f})",
            "largest amplitude of either sweep in each peak's zone.", a1 / a2,
        )  # fmt: skip

    return check


__all__ += ["nonlinear_peaks", "AGREES", "DIFFERS", "INCONCLUSIVE"]
