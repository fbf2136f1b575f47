"""Entries of sections 5-6: Figs 11-18 (classes, routes to chaos), 19-28 (parametric
studies) and Munro's rig (Table 2, Figs 29-33)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..analysis.spectrum import amplitude_spectrum
from ..linear import linear_modes
from ..model.presets import preset, preset_record
from . import checks as C
from . import measure as M
from ._base import INCONCLUSIVE, Check, CheckResult, verdict
from .entry import Entry, grid, sweeps_of
from .figures import bifurcation_figure, overlay_figure, response_figure
from .studies import single_spec, sweep_spec

_ASYM = (1e-3, 0.0, 0.0, 0.0, 0.0, 0.0)  # small asymmetric kick off y_g1 = -y_g2


def _traj_figures(D, labels, observables, prefix):
    from ..plot.trajectory import plot_trajectory

    out = {}
    if D.cfg.quick:
        observables = observables[:1]  # a smoke run: one row of panels per figure
    for lab in labels:
        r = D.single(lab)
        if r["steady"] is not None:
            tr = r["trajectory"]
            title = f"$\\Omega_h$ = {tr.omega:g}, from {D.ic(lab)}"
            out[f"{prefix}{lab}"] = plot_trajectory(tr, r["steady"], observables=observables,
                                                    title=title)  # fmt: skip
    return out


# -- Figs 11-15: the five classes ---------------------------------------------------------------
_CLASS_OF = {11: ("period-one-nonharmonic", 1), 12: ("subharmonic", 2), 13: ("subharmonic", 6),
             14: ("quasi-periodic", None), 15: ("chaotic", None)}  # fmt: skip


def _twins_specs(cfg):
    s = preset("fig12")
    rng = np.random.default_rng(1991)
    out = {"rest": single_spec(s, 0.85), "kick": single_spec(s, 0.85, _ASYM)}
    for k in range(3):
        y0 = rng.normal(scale=0.5, size=6)
        out[f"random{k}"] = single_spec(s, 0.85, y0)
    out["sweep"] = sweep_spec(preset("fig23b"), grid("fig23b", cfg))
    return out


def _twins_notes(D):
    rows = []
    for lab in D.labels():
        if lab == "sweep":
            continue
        st = D.single(lab)["steady"]
        mult = ""
        if st.period and st.lyapunov == st.lyapunov:
            # largest Floquet multiplier of the period-n orbit ~ exp(n lambda)
            mult = f"; largest multiplier of the period-{st.period} map ~ " \
                f"{np.exp(st.period * st.lyapunov):.3f}"  # fmt: skip
        rows.append(f"<li>{D.ic(lab)}: <b>{st.label}</b> ({st.evidence()}{mult})</li>")
    sw = D.resp("sweep")
    k = int(np.argmin(np.abs(sw.values - 0.85)))
    for d in ("up", "down"):
        i = sw._d(d)
        rows.append(
            f"<li>warm-started {d} sweep (Figs 23(b)/24(b) set), Omega = "
            f"{sw.values[k]:.4f}: <b>{sw.kinds(d)[k]}</b>, period "
            f"{sw.data['period'][i, k]}, lambda {sw.data['lyapunov'][i, k]:+.4f}</li>"
        )
    return ("Figures 12 and 15 print the same parameters and Omega_h = 0.85. What geardyn "
            "finds at 0.85 from different starts:<ul>" + "".join(rows) + "</ul>"
            "Zero initial conditions keep the symmetric motion y_g1 = -y_g2 exactly (an "
            "invariant subspace of the symmetric 1:1 system); a small asymmetric kick or a "
            "random start shows what attracts in the full state space. The class with its "
            "Lyapunov exponent says whether a periodic orbit seen from rest is unstable "
            "across the symmetry.")  # fmt: skip


def _class_entry(fig):
    name = f"fig{fig}"
    kind, period = _CLASS_OF[fig]
    specs = (
        _twins_specs
        if fig in (12, 15)
        else (lambda cfg: {"rest": single_spec(preset(name), preset_record(name).omegas[0])})
    )
    checks = [
        Check(f"{name}-class", preset_record(name).statement, C.steady_class("rest", kind, period))
    ]
    if fig in (12, 15):
        other = "chaotic" if fig == 12 else "subharmonic"
        checks.append(
            Check(
                f"{name}-kick",
                f"(Investigation) the same set at 0.85 from a small asymmetric "
                f"kick (y_g1 = 1e-3) off the symmetric subspace: a {kind.replace('-', ' ')} "
                f"response (the other caption claims {other}).",
                C.steady_class("kick", kind, period),
            )
        )
    return Entry(
        name,
        f"Figure {fig}: {kind.replace('-', ' ')} response",
        preset_record(name).description,
        presets=(name,),
        specs=specs,
        # Figs 12 and 15 share their runs: Fig. 12 shows the start from rest, Fig. 15 the
        # asymmetric kick (one render each, half the plotting time)
        figures=lambda D: _traj_figures(
            D, ["kick" if fig == 15 else "rest"], ("y_g1", "y_g2", "p"), f"{name}-"
        ),
        checks=tuple(checks),
        notes=_twins_notes if fig in (12, 15) else None,
    )


# -- Fig. 16: spectra ---------------------------------------------------------------------------
def _fig16_specs(cfg):
    # panel (e) is Fig. 15's motion: the same start as the Fig. 15 figure (the asymmetric
    # kick; from rest the symmetric subspace holds the period-two orbit of panel (b))
    return {
        f"fig{f}": single_spec(preset(f"fig{f}"), preset_record(f"fig{f}").omegas[0],
                               _ASYM if f == 15 else None)  # fmt: skip
        for f in range(11, 16)
    }


#: the classes the caption of Fig. 16 gives its panels (the paper's "quasi-linear" of (d)
#: is read as quasi-periodic, ERRATA.md)
_FIG16_CAPTION = ("period-one", "period-two", "period-six", "quasi-periodic", "chaos")


def _fig16_figures(D):
    fig = Figure(figsize=(14, 3.5), layout="constrained")
    for ax, f, t in zip(fig.subplots(1, 5), range(11, 16), _FIG16_CAPTION):
        r = D.single(f"fig{f}")
        tr = r["trajectory"]
        n = tr.dense.shape[0] // tr.n_periods
        fr, a = amplitude_spectrum(tr.y_g2, n)
        keep = (fr > 0) & (fr <= 4)
        ax.semilogy(fr[keep], np.maximum(a[keep], 1e-9), lw=0.7)
        found = r["steady"].label if r["steady"] is not None else "not classified"
        ax.set_title(f"({chr(86 + f)}) paper: {t}, $\\Omega_h$ = {tr.omega:g}\n"
                     f"geardyn: {found}", fontsize=8)  # fmt: skip
        ax.set(xlabel=r"frequency / $\Omega_h$", ylabel=r"$|Y_{g2}|$")
    fig.suptitle("panel (e): the motion of the Fig. 15 figure (from a small asymmetric kick)")
    return {"fig16": fig}


def _fig16_ratio(D):
    tr = D.single("fig14")["trajectory"]
    n = tr.dense.shape[0] // tr.n_periods
    fr, a = amplitude_spectrum(tr.y_g2 - tr.y_g2.mean(), n, window="hann")
    frac = np.abs(fr - np.round(fr))
    cand = (frac > 0.02) & (fr > 0.02)
    if not cand.any():
        return CheckResult(INCONCLUSIVE, "no line off the harmonics", "")
    f = fr[cand][np.argmax(a[cand])]
    f2 = min(f % 1.0, 1.0 - f % 1.0)
    ratio = 1.0 / f2
    return CheckResult(verdict(6.5 <= ratio <= 9.5), f"strongest non-harmonic line at "
                       f"{f:.4f} Omega_h: omega_1/omega_2 = {ratio:.2f}",
                       "Hann spectrum of y_g2 at Omega_h = 0.65 (Fig. 14): the second "
                       "frequency is the distance of the strongest line off the harmonics; "
                       "'about 8' read as 6.5-9.5.", ratio)  # fmt: skip


_FIG16 = Entry(
    "fig16",
    "Figure 16: spectra of the five classes",
    preset_record("fig16").description,
    presets=("fig16",),
    specs=_fig16_specs,
    figures=_fig16_figures,
    checks=(
        Check(
            "fig16-ratio",
            "The quasi-periodic solution has two frequencies at a ratio "
            "omega_1/omega_2 of about 8 (irrational).",
            _fig16_ratio,
        ),
    ),
)


# -- Figs 17, 18: routes to chaos ---------------------------------------------------------------
def _route_specs(name, direction):
    def specs(cfg):
        rec = preset_record(name)
        s = preset(name)
        out = {f"{w:g}": single_spec(s, w) for w in rec.omegas}
        out["bifurcation"] = sweep_spec(s, grid(name, cfg, n=cfg.n_bifurcation),
                                        direction=direction)  # fmt: skip
        return out

    return specs


def _route_figures(name, direction):
    def figures(D):
        rec = preset_record(name)
        out = _traj_figures(D, [f"{w:g}" for w in rec.omegas], ("p", "y_g1"), f"{name}-")
        out[f"{name}-bifurcation"] = bifurcation_figure(
            D.resp("bifurcation"), "p", f"{rec.figure}: Poincare samples of p, warm-started "
            f"{direction} sweep", marks=rec.omegas)  # fmt: skip
        return out

    return figures


def _cascade(D):
    sw = D.resp("bifurcation")
    d = sw.directions[0]
    per = sw.data["period"][0]
    kinds = sw.kinds(d)
    w = sw.values
    order = np.argsort(-w)  # the route is followed downwards in Omega_h
    seq = []
    for i in order:
        lab = f"P{per[i]}" if per[i] > 0 else str(kinds[i])
        if not seq or seq[-1][1] != lab:
            seq.append((float(w[i]), lab))
    txt = " -> ".join(f"{lab} (from {x:.4f})" for x, lab in seq)
    periods = [int(lab[1:]) for _, lab in seq if lab.startswith("P")]
    first_chaos = next((x for x, lab in seq if lab == "chaotic"), None)
    doubling = periods[:4] == [1, 2, 4, 8]
    return CheckResult(verdict(doubling and first_chaos is not None), txt,
                       "classes along the warm-started down sweep of the bifurcation diagram; "
                       "expected the periods 1, 2, 4, 8 in that order, then chaos.",
                       first_chaos if first_chaos else float("nan"))  # fmt: skip


_FIG17 = Entry(
    "fig17",
    "Figure 17: period-doubling route to chaos",
    preset_record("fig17").description,
    presets=("fig17",),
    specs=_route_specs("fig17", "down"),
    figures=_route_figures("fig17", "down"),
    checks=(
        Check(
            "fig17-1.5",
            "Period-one (harmonic) at Omega_h = 1.5 from rest.",
            C.steady_class("1.5", "harmonic", 1),
            quick=True,
        ),
        Check(
            "fig17-1.48",
            "Period-two at Omega_h = 1.48.",
            C.steady_class("1.48", "subharmonic", 2),
            quick=True,
        ),
        Check(
            "fig17-1.44",
            "Period-four at Omega_h = 1.44.",
            C.steady_class("1.44", "subharmonic", 4),
            quick=True,
        ),
        Check(
            "fig17-1.402",
            "Period-eight at Omega_h = 1.402.",
            C.steady_class("1.402", "subharmonic", 8),
            quick=True,
        ),
        Check("fig17-1.4", "Chaos at Omega_h = 1.4.", C.steady_class("1.4", "chaotic"), quick=True),
        Check(
            "fig17-cascade",
            "The single-peak spectrum becomes broadband through period "
            "doubling as Omega_h decreases.",
            _cascade,
        ),
    ),
)
_FIG18 = Entry(
    "fig18",
    "Figure 18: quasi-periodic route to chaos",
    preset_record("fig18").description,
    presets=("fig18",),
    specs=_route_specs("fig18", "up"),
    figures=_route_figures("fig18", "up"),
    checks=(
        Check(
            "fig18-1.1",
            "A period-three solution at Omega_h = 1.1.",
            C.steady_class("1.1", "subharmonic", 3),
        ),
        Check(
            "fig18-1.2", "Quasi-periodic at Omega_h = 1.2.", C.steady_class("1.2", "quasi-periodic")
        ),
        Check(
            "fig18-1.3",
            "A deformed closed orbit (still quasi-periodic) at 1.3.",
            C.steady_class("1.3", "quasi-periodic"),
        ),
        Check(
            "fig18-1.4",
            "A chaotic strange attractor at Omega_h = 1.4.",
            C.steady_class("1.4", "chaotic"),
        ),
    ),
)


# -- Figs 19-28: parametric studies -------------------------------------------------------------
_NONH = ["period-one-nonharmonic", "subharmonic", "quasi-periodic", "chaotic"]
_APER = ["subharmonic", "quasi-periodic", "chaotic"]


def _shift_up(D):
    f = [M.peaks(D.system(p), 0.1, 2.0, "p") for p in "abc"]
    sec = [x[1] if len(x) > 1 else np.nan for x in f]
    ok = sec[0] < sec[1] < sec[2] or (len(f[2]) < 2)
    return CheckResult(
        verdict(ok),
        "second linear peak at " + ", ".join(f"{x:.3f}" for x in sec) + " for k-hat = 1, 5, 10",
        "linear p_a peaks.",
        float(sec[-1]),
    )


def _param_entry(fig, obs, names, panels, checks):
    return Entry(
        f"fig{fig}",
        f"Figure {fig}: {M.MEASURE_OF[obs]} vs Omega_h",
        " ".join(preset_record(n).description for n in names.values()),
        presets=tuple(names.values()),
        specs=lambda cfg: sweeps_of(names, cfg),
        figures=lambda D: {f"fig{fig}": response_figure(D, panels, obs, f"Fig. {fig}")},
        checks=tuple(checks),
    )


def _kh(fig, p):
    return {"a": r"(a) $\hat{k}$ = 1", "b": r"(b) $\hat{k}$ = 5", "c": r"(c) $\hat{k}$ = 10"}[p]


_ENTRIES_PARAM = []
for _fig, _obs in ((19, "y_g1"), (20, "p")):
    _n = {p: f"fig{_fig}{p}" for p in "abc"}
    _ENTRIES_PARAM.append(_param_entry(_fig, _obs, _n, [(p, _kh(_fig, p)) for p in "abc"], [
        Check(f"fig{_fig}a-peaks", "k-hat = 1: y_g1a larger at the first peak, p_a much lower "
              "there.", C.peak_ratio("a", _obs, _obs == "y_g1")),
        Check(f"fig{_fig}a-jump", "k-hat = 1: a jump only at the second peak.",
              C.jumps_at_peaks("a", _obs, {0: False, 1: True})),
        Check(f"fig{_fig}b-jumps", "k-hat = 5: jumps at both peaks.",
              C.jumps_at_peaks("b", _obs, {0: True, 1: True})),
        Check(f"fig{_fig}c-jumps", "k-hat = 10: jumps at both peaks.",
              C.jumps_at_peaks("c", _obs, {0: True, 1: True})),
        Check(f"fig{_fig}bc-sub", "Larger k-hat: period-n subharmonic solutions replace some "
              "harmonic ones (k-hat = 5).", C.classes_in_range("b", 0.1, 2.0, ["subharmonic"],
              min_fraction=1e-9, what="at least one subharmonic point;")),
        Check(f"fig{_fig}-shift", "The second peak shifts upward with k-hat.", _shift_up),
        Check(f"fig{_fig}-sym", "y_g1a = y_g2a (y_g1 = -y_g2) for the 1:1 pair.",
              C.symmetric_motion("a")),
    ]))  # fmt: skip
for _fig, _obs in ((21, "y_g1"), (22, "p")):
    _n = {p: f"fig{_fig}{p}" for p in "ab"}
    _ENTRIES_PARAM.append(_param_entry(_fig, _obs, _n, [("a", r"(a) $F_{ah}$ = 0.05"),
                                                         ("b", r"(b) $F_{ah}$ = 0.1")], [
        Check(f"fig{_fig}a-harm", "F_ah/F_m = 0.5: dominated by harmonic solutions.",
              C.classes_in_range("a", 0.1, 2.0, ["harmonic"], min_fraction=0.5,
                                 what="'dominated' read as a majority;")),
        Check(f"fig{_fig}b-nonlin", "F_ah/F_m = 1: beyond Omega_h = 1.0 subharmonic, "
              "quasi-periodic or chaotic responses.",
              C.classes_in_range("b", 1.0, 2.0, _APER, min_fraction=0.5,
                                 what="'strongly non-linear' read as a majority;")),
    ]))  # fmt: skip
for _fig, _obs in ((23, "y_g1"), (24, "p")):
    _n = {p: f"fig{_fig}{p}" for p in "abc"}
    _ENTRIES_PARAM.append(_param_entry(_fig, _obs, _n, [(p, _kh(_fig, p)) for p in "abc"], [
        Check(f"fig{_fig}a-jump", "k-hat = 1: a jump only at the first peak.",
              C.jumps_at_peaks("a", _obs, {0: True, 1: False})),
        Check(f"fig{_fig}a-harm", "k-hat = 1: all solutions purely harmonic.",
              C.classes_in_range("a", 0.1, 2.0, ["harmonic"])),
        Check(f"fig{_fig}a-regimes", "k-hat = 1: only no-impact and single-sided impact "
              "regimes.", C.regimes_in_range("a", "y_g1", 0.1, 2.0,
                                              ["no impact", "single-sided impact"])),
        Check(f"fig{_fig}b-chaos", "k-hat = 5: chaotic and subharmonic responses appear.",
              C.classes_in_range("b", 0.1, 2.0, ["chaotic"], min_fraction=1e-9,
                                 what="at least one chaotic point;")),
        Check(f"fig{_fig}b-sub", "k-hat = 5: subharmonic responses appear.",
              C.classes_in_range("b", 0.1, 2.0, ["subharmonic"], min_fraction=1e-9,
                                 what="at least one subharmonic point;")),
        Check(f"fig{_fig}c-nonh", "k-hat = 10: all solutions within 0.6 < Omega_h < 1.7 are "
              "non-harmonic.", C.classes_in_range("c", 0.6, 1.7, _NONH)),
        Check(f"fig{_fig}c-jumps", "k-hat = 10: jumps at both peaks.",
              C.jumps_at_peaks("c", _obs, {0: True, 1: True})),
    ]))  # fmt: skip
for _fig, _obs in ((25, "y_g1"), (26, "p")):
    _n = {p: f"fig{_fig}{p}" for p in "abc"}
    _ENTRIES_PARAM.append(_param_entry(_fig, _obs, _n, [
        ("a", r"(a) $F_{ah}$ = 0.5, $F_{bi}$ = 0"), ("b", r"(b) $F_{ah}$ = 1.0, $F_{bi}$ = 0"),
        ("c", r"(c) $F_{ah}$ = 0.5, $F_{bi}$ = 0.25")], [
        Check(f"fig{_fig}b-scatter", "F_m/F_ah = 1: responses within 0.5 < Omega_h < 1.4 are "
              "scattered and non-harmonic.", C.classes_in_range("b", 0.5, 1.4, _NONH)),
        Check(f"fig{_fig}c-preload", "A radial preload F_bi = 0.25 replaces most subharmonic "
              "and chaotic solutions of (a) by harmonic ones.", lambda D: _preload(D)),
    ]))  # fmt: skip


def _preload(D):
    cnt = {}
    for p in "ac":
        sw = D.resp(p)
        names = np.concatenate([M.class_names(sw, d) for d in ("up", "down")])
        cnt[p] = int(np.isin(names, _APER).sum())
    ok = cnt["a"] > 0 and cnt["c"] <= 0.5 * cnt["a"]
    return CheckResult(
        verdict(ok),
        f"subharmonic/quasi-periodic/chaotic points: (a) {cnt['a']}, (c) {cnt['c']}",
        "both sweeps; 'most replaced' read as (c) has at most half the count of (a).",
        float(cnt["c"]),
    )


for _fig, _obs in ((27, "y_g1"), (28, "p")):
    _n = {p: f"fig{_fig}{p}" for p in "abc"}
    _ENTRIES_PARAM.append(_param_entry(_fig, _obs, _n, [(p, _kh(_fig, p)) for p in "abc"], [
        Check(f"fig{_fig}a-linear", "k-hat = 1: linear response, no jumps.",
              C.jumps_at_peaks("a", _obs, {0: False, 1: False})),
        Check(f"fig{_fig}a-noimpact", "k-hat = 1: no impacts in the frequency range.",
              C.regimes_in_range("a", "y_g1", 0.1, 2.0, ["no impact"])),
        Check(f"fig{_fig}b-double", "k-hat = 5: double-sided impacts in 0.65 < Omega_h < 0.8.",
              C.regimes_in_range("b", "y_g1", 0.65, 0.8, ["double-sided impact"],
                                 min_fraction=0.8, what="'consists of' read as >= 80 %;")),
        Check(f"fig{_fig}c-double2", "k-hat = 10: double-sided impacts also at the second "
              "peak.", lambda D: _double_second(D)),
    ]))  # fmt: skip


def _double_second(D):
    sw = D.resp("c")
    pk = M.peaks(D.system("c"), 0.1, 2.0, "p")
    zone = np.array([M.zone_of_peak(w, pk) == 1 for w in sw.values])
    n = sum(
        int(np.sum(M.regime_names(sw, "y_g1", d)[zone] == "double-sided impact"))
        for d in ("up", "down")
    )
    return CheckResult(
        verdict(n > 0),
        f"{n} double-sided impact points in the second peak's zone (linear peak {pk[1]:.3f})"
        if len(pk) > 1
        else "one peak only",
        "bearing y_g1 regime, both sweeps.",
        float(n),
    )


# -- Section 6: Munro ----------------------------------------------------------------------------
def _munro_specs(cfg):
    base = preset("munro-1")
    g = grid("munro-1", cfg)
    return {"DL": sweep_spec(base, g),
            # overlays of Fig. 30: amplitudes only
            "Fm/Fah=30": sweep_spec(base.replace(Fah=base.Fm / 30), g, classes=False),
            "Fm/Fah=10": sweep_spec(base.replace(Fah=base.Fm / 10), g, classes=False),
            "zeta33=0.05": sweep_spec(base.replace(zeta33=0.05), g, classes=False)}  # fmt: skip


def _table2(D):
    head = ["load", "F_m", "F_ah", "k_h (N/m)", "kappa_ii", "kappa_i3", "k_b/k_h x kappa_i3"]
    rows = []
    for n in ("munro-1", "munro-0.75", "munro-0.5", "munro-0.25"):
        s = preset(n)
        rows.append([n, s.Fm, s.Fah, f"{s.scale.k_h:.3g}", s.kappa11, s.kappa13,
                     f"{s.scale.k_b1 / s.scale.k_h * s.kappa13:.3f}"])  # fmt: skip
    return head, rows


def _table2_kappa(D):
    s = preset("munro-1")
    k = s.scale.k_b1 / s.scale.k_h * s.kappa13
    return CheckResult(
        verdict(abs(k - s.kappa11) <= 0.005),
        f"k_b/k_h x kappa_13 = {k:.3f} vs kappa_11 = {s.kappa11}",
        "eqs. (3f-g): kappa_ii = k_b m_c1 / (k_h "
        "m_g) = (k_b/k_h) kappa_i3 at the design load; Table 2's kappa_ii do "
        "not follow from its k_b, k_h and kappa_i3 (masses are not given).",
        k,
    )


def _fig30a(D):
    pk = M.peaks(D.system("DL"), 0.3, 1.8, "dte")
    j30 = M.jumps_per_peak(D.resp("Fm/Fah=30"), "dte", pk).get(1, [])
    j10 = M.jumps_per_peak(D.resp("Fm/Fah=10"), "dte", pk).get(1, [])
    return CheckResult(
        verdict(bool(j10) and not j30),
        f"second-peak jump: F_m/F_ah = 30: {M.fmt_regions(j30)}; 10: {M.fmt_regions(j10)}",
        "jump regions of DTE_a (up/down sweeps) in the second peak's zone.",
        float(len(j10)),
    )


def _fig30b(D):
    a = np.nanmax(D.resp("DL").measure("dte_a", "up"))
    b = np.nanmax(D.resp("zeta33=0.05").measure("dte_a", "up"))
    return CheckResult(
        verdict(abs(a / b - 1) > 0.1),
        f"peak DTE_a: zeta33 = 0.015: {a:.4g}, 0.05: {b:.4g}",
        "'alters the response drastically' read as peak changes by > 10 %.",
        a / b,
    )


def _munro_entry(key, names, title, checks, extra_table=None, figure_curves=None):
    def figs(D):
        if figure_curves:
            return {key: overlay_figure(D, figure_curves, ("dte",), title)}
        return {key: response_figure(D, [(lab, lab) for lab in D.labels()], "dte", title)}

    return Entry(
        key,
        title,
        " ".join(preset_record(n).description for n in names),
        presets=tuple(names),
        specs=None,
        figures=figs,
        checks=tuple(checks),
        table=extra_table,
    )


def _load_specs(name, cfg):
    return {name: sweep_spec(preset(name), grid(name, cfg))}


_FIG29 = Entry(
    "fig29",
    "Table 2 and Figure 29: Munro's rig at the design load",
    preset_record("munro-1").description,
    presets=("munro-1",),
    specs=lambda cfg: {"DL": _munro_specs(cfg)["DL"]},
    table=_table2,
    figures=lambda D: {
        "fig29": response_figure(
            D, [("DL", "design load")], "dte", "Fig. 29: theory at the design load"
        )
    },
    checks=(
        Check(
            "table2-kappa",
            "Table 2 parameters are consistent with eq. (3f-g).",
            _table2_kappa,
            quick=True,
        ),
        Check(
            "fig29-nojump",
            "The theory shows no jump at the second peak (the experiment does).",
            lambda D: C.jumps_at_peaks("DL", "dte", {1: False})(D),
        ),
    ),
)
_FIG30 = Entry(
    "fig30",
    "Figure 30: effect of F_m/F_ah and zeta_33 at the design load",
    "(a) F_m/F_ah = 30 (dashed) vs 10 (solid); (b) zeta33 = 0.05 (dashed) vs 0.015 (solid), "
    "design load (Table 2). F_ah = F_m/30 and F_m/10 as the caption says (Table 2's 0.0058 is "
    "F_m/31.6).",
    presets=("munro-1",),
    specs=lambda cfg: {k: v for k, v in _munro_specs(cfg).items()},
    figures=lambda D: {
        "fig30a": overlay_figure(
            D,
            [("Fm/Fah=30", r"$F_m/F_{ah}$ = 30", "b--"), ("Fm/Fah=10", r"$F_m/F_{ah}$ = 10", "k-")],
            ("dte",),
            "Fig. 30(a)",
        ),
        "fig30b": overlay_figure(
            D,
            [("zeta33=0.05", r"$\zeta_{33}$ = 0.05", "b--"), ("DL", r"$\zeta_{33}$ = 0.015", "k-")],
            ("dte",),
            "Fig. 30(b)",
        ),
    },
    checks=(
        Check(
            "fig30a", "Reducing F_m/F_ah from 30 to 10 gives a jump at the second peak.", _fig30a
        ),
        Check(
            "fig30b", "A change of damping (zeta33 = 0.05 vs 0.015) alters the response.", _fig30b
        ),
    ),
)


def _load_entry(fig, name, load, checks):
    return Entry(
        f"fig{fig}",
        f"Figure {fig}: Munro's rig at {load}",
        preset_record(name).description,
        presets=(name,),
        specs=lambda cfg: _load_specs(name, cfg),
        figures=lambda D: {
            f"fig{fig}": response_figure(D, [(name, load)], "dte", f"Fig. {fig}")
        },
        checks=tuple(checks),
    )


_FIG31_33 = [
    _load_entry(31, "munro-0.75", "3/4 of the design load", [
        Check("fig31-sub", "Subharmonic responses at 3/4 of the design load (Munro).",
              C.classes_in_range("munro-0.75", 0.3, 1.8, ["subharmonic"], min_fraction=1e-9,
                                 what="at least one subharmonic point;"))]),
    _load_entry(32, "munro-0.5", "1/2 of the design load", [
        Check("fig32-sub", "Subharmonic responses at 1/2 of the design load (Munro).",
              C.classes_in_range("munro-0.5", 0.3, 1.8, ["subharmonic"], min_fraction=1e-9,
                                 what="at least one subharmonic point;"))]),
    _load_entry(33, "munro-0.25", "1/4 of the design load", [
        Check("fig33-chaos", "Chaotic solutions dictate the response beyond the second "
              "resonance at 1/4 of the design load.", lambda D: _beyond_second(D))]),
]  # fmt: skip


def _beyond_second(D):
    s = D.system("munro-0.25")
    w2 = linear_modes(s).frequencies
    pk = M.peaks(s, 0.3, 1.8, "dte")
    hi = pk[1] if len(pk) > 1 else w2[-1]
    return C.classes_in_range(
        "munro-0.25",
        float(hi),
        1.8,
        ["quasi-periodic", "chaotic"],
        min_fraction=0.5,
        what=f"beyond the second linear peak {hi:.3f}; 'dictate' read as a majority;",
    )(D)


ENTRIES = (
    [_class_entry(f) for f in range(11, 16)]
    + [_FIG16, _FIG17, _FIG18]
    + _ENTRIES_PARAM
    + [_FIG29, _FIG30]
    + _FIG31_33
)
_ = (_munro_entry,)
