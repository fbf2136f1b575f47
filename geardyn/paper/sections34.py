"""Entries of sections 3-4 of the paper: Table 1, the 2-DOF frequencies, Figs 3-10."""

from __future__ import annotations

import numpy as np

from ..linear import linear_modes
from ..model.presets import preset, preset_record
from ..plot._style import axis_label, legend_clear
from . import checks as C
from . import measure as M
from ._base import AGREES, DIFFERS, INCONCLUSIVE, Check, CheckResult, verdict
from .entry import Entry, grid, sweeps_of
from .figures import deferred_figure, overlay_figure, response_figure
from .studies import df_spec, omega_grid, sweep_spec

# -- Table 1 -----------------------------------------------------------------------------------
_T1 = {1: ((0.396, 0.500, 1.262), (0.402, 0.512, 1.275)),
       5: ((0.758, 1.118, 1.475), (0.795, 1.157, 1.560)),
       10: ((0.880, 1.581, 1.796), (0.930, 1.692, 1.868))}  # fmt: skip


def _table1(D):
    head = ["k-hat", "mode", "geardyn 3-DOF", "paper 3-DOF", "paper FEM", "geardyn vs FEM"]
    rows = []
    for kh, (p3, fem) in _T1.items():
        w = linear_modes(preset(f"table1-k{kh}")).frequencies
        for r, name in enumerate(("omega_I", "omega_II (transverse)", "omega_III")):
            rows.append([kh, name, f"{w[r]:.3f}", f"{p3[r]:.3f}", f"{fem[r]:.3f}",
                         f"{(w[r] / fem[r] - 1):+.1%}"])  # fmt: skip
    return head, rows


def _transverse(D):
    worst = 0.0
    for kh in _T1:
        m = linear_modes(preset(f"table1-k{kh}"))
        v = m.shapes[:, 1]  # (y_g1, y_g2, p), max component +1
        worst = max(worst, abs(v[0] - v[1]), abs(v[2]))
    return CheckResult(verdict(worst < 1e-9), f"mode II: max(|y_g1 - y_g2|, |p|) = {worst:.1e}",
                       "second mode shape of k-hat = 1, 5, 10 (purely transverse: y_g1 = y_g2, "
                       "p = 0).", worst)  # fmt: skip


def _not_excited(D):
    worst = 0.0
    for kh in _T1:
        s = preset(f"table1-k{kh}").replace(Fah=1.0)
        w = linear_modes(s).frequencies
        from ..linear import linear_response

        r = linear_response(s, np.linspace(0.05, 2.5, 500))
        X = r.complex
        # mode II moves y_g1 = y_g2: its modal coordinate is proportional to Y_g1 + Y_g2
        worst = max(worst, float(np.max(np.abs(X[:, 0] + X[:, 1]) /
                                        np.max(np.abs(X[:, 2])))))  # fmt: skip
        del w
    return CheckResult(
        verdict(worst < 1e-9), f"max |Y_g1 + Y_g2| / max |P| = {worst:.1e} (unit F_ah)",
        "forced response to e(t) of the linear model (0.05 < Omega < 2.5) has no component "
        "along mode II (y_g1 = y_g2), i.e. the response keeps y_g1 = -y_g2: only two peaks.",
        worst,
    )  # fmt: skip


def _fem_close(D):
    worst = max(abs(linear_modes(preset(f"table1-k{kh}")).frequencies[r] / fem[r] - 1)
                for kh, (_, fem) in _T1.items() for r in range(3))  # fmt: skip
    return CheckResult(verdict(worst <= 0.07), f"largest 3-DOF vs FEM difference {worst:.1%}",
                       "'virtually the same' read as within 7 % (the paper's own 3-DOF/FEM "
                       "pairs differ by up to 6.5 %).", worst)  # fmt: skip


_TABLE1 = Entry(
    "table1",
    "Table 1: natural frequencies of the 3-DOF linear model",
    "Natural frequencies of the corresponding 3-DOF linear model, k-hat = k_b/k_h = 1, 5, 10 "
    "(m_g = 1 kg, I_g = 0.0008 kg m^2, d_g = 0.08 m, k_h = 2e8 N/m); rows of the extracted "
    "table are transposed (ERRATA.md).",
    presets=("table1-k1", "table1-k5", "table1-k10"),
    table=_table1,
    checks=tuple(
        Check(
            f"table1-k{kh}",
            f"3-DOF natural frequencies for k-hat = {kh}: {', '.join(f'{v:.3f}' for v in p3)}",
            C.frequencies(lambda D, kh=kh: preset(f"table1-k{kh}"), p3),
            quick=True,
        )
        for kh, (p3, _) in _T1.items()
    )
    + (
        Check(
            "table1-fem",
            "The 3-DOF and FEM models give virtually the same frequencies.",
            _fem_close,
            quick=True,
        ),
        Check("table1-transverse", "psi_II is purely transverse.", _transverse, quick=True),
        Check(
            "table1-not-excited",
            "psi_II is not excited by e(t) (gear ratio 1): only two peaks.",
            _not_excited,
            quick=True,
        ),
    ),  # fmt: skip
)

_SEC44 = Entry(
    "sec4.4",
    "Section 4.4: natural frequencies of the 2-DOF model (11)",
    "2-DOF model, y_g1 = 0: uncoupled set kappa22 = kappa23 = 0.25; coupled set kappa22 = "
    "0.64, kappa23 = 0.10.",
    presets=("fig6a", "fig8a"),
    table=lambda D: (
        ["set", "geardyn", "paper"],
        [
            [
                "uncoupled",
                ", ".join(f"{v:.3f}" for v in linear_modes(preset("fig6a")).frequencies),
                "0.437, 1.144",
            ],
            [
                "coupled",
                ", ".join(f"{v:.3f}" for v in linear_modes(preset("fig8a")).frequencies),
                "0.720, 1.101",
            ],
        ],
    ),  # fmt: skip
    checks=(
        Check(
            "sec44-uncoupled",
            "omega_1 = 0.437, omega_2 = 1.144 for kappa22 = kappa23 = 0.25.",
            C.frequencies(lambda D: preset("fig6a"), (0.437, 1.144)),
            quick=True,
        ),
        Check(
            "sec44-coupled",
            "omega_1 = 0.720, omega_2 = 1.101 for kappa22 = 0.64, kappa23 = 0.10.",
            C.frequencies(
                lambda D: preset("fig8a"),
                (0.720, 1.101),
                note="ERRATA.md: eq. (11) gives 0.727; the printed 0.720 does not follow from "
                "the equations.",
            ),
            quick=True,
        ),
    ),  # fmt: skip
)


# -- Fig. 3 ------------------------------------------------------------------------------------
def _fig3_figures(D):
    from ..plot.bearing import plot_bearing_curves

    return {"fig3": plot_bearing_curves()}


def _fig3_linear(D):
    from ..plot.bearing import bearing_curves

    c = bearing_curves(y_max=6.0, n_points=3001)
    y, f = c["y"], c["exact"]
    s = np.gradient(f, y)
    sel = (y >= 3.0) & (y <= 6.0)
    var = float(np.ptp(s[sel]) / np.mean(s[sel]))
    ys, fs = y[sel], f[sel]
    chord = fs[0] + (fs[-1] - fs[0]) * (ys - ys[0]) / (ys[-1] - ys[0])
    dev = float(np.max(np.abs(fs - chord)) / (fs[-1] - fs[0]))
    return CheckResult(verdict(dev <= 0.05), f"largest deviation from the chord over 3 b <= y "
                       f"<= 6 b: {dev:.1%} of the force change (the tangent slope itself "
                       f"varies by {var:.1%})", "exact roller law (6), n = 10/9, Z = 15, "
                       "normalised to unit slope at 3 b; 'almost linear' read as within 5 % "
                       "of a straight line over the range.", dev)  # fmt: skip


def _fig3_b(D):
    from ..plot.bearing import bearing_curves

    c = bearing_curves()
    b = c["tangent_clearance"]
    return CheckResult(
        verdict(abs(b - 1.63) <= 0.05), f"unit-slope tangent at 3 b meets the axis at {b:.2f} b",
        "approximation B (clearance 1.63 b) has 'the same slope as the exact curve for y > 3b'; "
        "the straight line of unit slope touching the exact law at 3 b crosses zero at the "
        "measured clearance, so B is offset from that tangent (B is a secant, fitted "
        "elsewhere or by eye).", b,
    )  # fmt: skip


_FIG3 = Entry(
    "fig3",
    "Figure 3: exact and approximate bearing deflection functions",
    "Roller bearing, n = 10/9, k_r = 1e8 N/m^(10/9), Z = 15, b_b = 0.01 mm: exact law (6) and "
    "approximations A (clearance b_b) and B (1.63 b_b), eq. (7).",
    figures=_fig3_figures,
    datasets=lambda D: {
        "fig3": __import__("xarray").Dataset(
            {
                k: ("y", v)
                for k, v in __import__("geardyn.plot.bearing", fromlist=["x"])
                .bearing_curves()
                .items()
                if k in ("exact", "A", "B", "tangent")
            },
            coords={"y": __import__("geardyn.plot.bearing", fromlist=["x"]).bearing_curves()["y"]},
        )
    },
    checks=(
        Check(
            "fig3-linear",
            "Almost linear relationship for large displacements, y > 3 b.",
            _fig3_linear,
            quick=True,
        ),
        Check(
            "fig3-B",
            "Approximation B (clearance 1.63 b) has the exact curve's slope beyond "
            "3 b (read: is its tangent there).",
            _fig3_b,
            quick=True,
        ),
    ),
)


# -- Fig. 4: HBM vs simulation -----------------------------------------------------------------
def _n_hbm(cfg) -> int:
    return cfg.n_omega if cfg.quick else max(cfg.n_omega, 200)


def _fig4_specs(cfg):
    return {
        "sim": sweep_spec(preset("fig4"), grid("fig4", cfg)),
        "hbm": df_spec(preset("fig4"), grid("fig4", cfg, n=_n_hbm(cfg))),
    }


def _fig4_figures(D):
    sw, df = D.resp("sim"), D.raw("hbm")
    pts = df.points()
    fig = deferred_figure((10, 4))  # laid out when drawn: the legends are measured then
    for ax, obs, key in zip(fig.subplots(1, 2), ("y_g2", "p"), ("ya", "pa")):
        for d, c in (("up", "k"), ("down", "C3")):
            ax.plot(
                sw.values, M.amplitude(sw, obs, d), "-", color=c, lw=1, label=f"simulation, {d}"
            )
        ax.plot(pts["omega"], pts[key], "^", ms=2.5, mfc="none", color="C0",
                label="HBM (all solutions)")  # fmt: skip
        ax.set(xlabel=r"$\Omega_h$", ylabel=axis_label({"p": "p_a"}.get(obs, f"{obs}a")))
        ax.set_ylim(bottom=0)
        ax.grid(True, alpha=0.25)
    legend_clear(fig.axes[0], fontsize=7)  # the same curves in both panels: one legend
    fig.suptitle("Fig. 4: describing-function HBM (triangles) vs digital simulation (lines)")
    return {"fig4": fig}


def _fig4_check(obs):
    def check(D):
        sw, df = D.resp("sim"), D.raw("hbm")
        key = {"y_g2": "ya", "p": "pa"}[obs]
        wd = np.asarray(df.omega)
        errs = []
        for d in ("up", "down"):
            a = M.amplitude(sw, obs, d)
            for w, v in zip(sw.values, a):
                sols = df[int(np.argmin(np.abs(wd - w)))]
                if sols and np.isfinite(v):
                    errs.append(min(abs(getattr(s, key) - v) for s in sols))
        scale = np.nanmax(np.concatenate([M.amplitude(sw, obs, d) for d in ("up", "down")]))
        e = np.asarray(errs) / scale
        p90, top = float(np.quantile(e, 0.9)), float(e.max())
        return CheckResult(
            verdict(p90 <= 0.05),
            f"distance from each simulated point to the nearest HBM solution: 90 % within "
            f"{p90:.1%}, worst {top:.1%} of the peak {scale:.3g}",
            "every point of both sweeps against every describing-function solution at the "
            "nearest frequency; 'very close agreement' read as 90 % of points within 5 % of "
            "the peak amplitude (the worst points are in the jump region, where the HBM's "
            "single harmonic misses the clipped waveform).", p90,
        )  # fmt: skip

    return check


_FIG4 = Entry(
    "fig4",
    "Figure 4: harmonic balance vs digital simulation (2-DOF)",
    preset_record("fig4").description,
    presets=("fig4",),
    specs=_fig4_specs,
    figures=_fig4_figures,
    datasets=lambda D: {"sim": D.default_datasets()["sim"], "hbm": D.raw("hbm").to_xarray()},
    checks=(
        Check(
            "fig4-y", "HBM and simulation are in very close agreement (y_g2a).", _fig4_check("y_g2")
        ),
        Check("fig4-p", "HBM and simulation are in very close agreement (p_a).", _fig4_check("p")),
    ),
)


# -- Fig. 5: exact vs approximations A and B ----------------------------------------------------
def _fig5_specs(cfg):
    return {"exact": sweep_spec(preset("fig5"), grid("fig5", cfg, n=cfg.n_omega_rk), rk=True,
                                  classes=False),
            "A": sweep_spec(preset("fig5-A"), grid("fig5-A", cfg)),
            "B": sweep_spec(preset("fig5-B"), grid("fig5-B", cfg))}  # fmt: skip


def _first_jump(sw, obs, pk):
    per = M.jumps_per_peak(sw, obs, pk)
    return per.get(0, [None])[0]


def _fig5_close(D):
    ex = D.resp("exact")
    pk = M.peaks(D.system("A"), ex.values[0], ex.values[-1], "p")
    out, worst = [], 0.0
    for lab in ("A", "B"):
        ap = D.resp(lab)
        for obs in ("y_g2", "p"):
            scale = np.nanmax(M.amplitude(ex, obs, "up"))
            for d in ("up", "down"):
                a = np.interp(ex.values, ap.values, M.amplitude(ap, obs, d))
                e = np.abs(a - M.amplitude(ex, obs, d)) / scale
                # outside the jump regions of either law (there branches may jump one grid
                # step apart); the jump itself is checked separately
                mask = np.ones(e.size, bool)
                for lo, hi in M.jump_regions(ex, obs) + M.jump_regions(ap, obs):
                    mask &= ~((ex.values >= lo - 0.03) & (ex.values <= hi + 0.03))
                worst = max(worst, float(np.nanmax(e[mask])) if mask.any() else 0.0)
        j = _first_jump(ap, "p", pk)
        out.append(f"{lab}: first-peak jump {M.fmt_regions([j]) if j else 'none'}")
    je = _first_jump(ex, "p", pk)
    out.append(f"exact: {M.fmt_regions([je]) if je else 'none'}")
    return CheckResult(
        verdict(worst <= 0.1), f"largest |approx - exact| outside the jump regions: "
        f"{worst:.1%} of the peak; " + "; ".join(out),
        "both approximations vs the exact roller law (RK solver, coarser grid) on both sweeps "
        "and both amplitudes; 'very close agreement' read as within 10 % of the peak outside "
        "the jump regions.", worst,
    )  # fmt: skip


def _fig5_jump(D):
    ex = D.resp("exact")
    pk = M.peaks(D.system("A"), ex.values[0], ex.values[-1], "p")
    je = _first_jump(ex, "p", pk)
    if je is None:
        return CheckResult(DIFFERS, "the exact law shows no jump at the first peak", "")
    res, parts = [], []
    for lab in ("A", "B"):
        j = _first_jump(D.resp(lab), "p", pk)
        if j is None:
            res.append(False)
            parts.append(f"{lab}: no jump")
            continue
        dw = abs(j[1] - je[1])
        res.append(dw <= 0.03)
        parts.append(f"{lab}: up-sweep jump at {j[1]:.3f} (exact {je[1]:.3f}, diff {dw:.3f})")
    return CheckResult(verdict(all(res)), "; ".join(parts),
                       "upper edge of the first-peak jump region (where the up sweep jumps "
                       "down) of each law; 'accurately' read as within 0.03 in Omega_h.",
                       float(je[1]))  # fmt: skip


_FIG5 = Entry(
    "fig5",
    "Figure 5: exact vs approximate bearing models (2-DOF)",
    preset_record("fig5").description,
    presets=("fig5", "fig5-A", "fig5-B"),
    specs=_fig5_specs,
    figures=lambda D: {
        "fig5": overlay_figure(
            D,
            [("exact", "exact", "k-"), ("A", "A", "b:"), ("B", "B", "rs")],
            ("y_g2", "p"),
            "Fig. 5: exact (-), approximation A (..), B (squares)",
        )
    },
    checks=(
        Check(
            "fig5-close",
            "Both approximations agree very closely with the exact bearing "
            "model over the entire frequency range.",
            _fig5_close,
        ),
        Check(
            "fig5-jump",
            "The frequency of the jump at the first peak is predicted "
            "accurately by both approximations.",
            _fig5_jump,
        ),
    ),
)


# -- Figs 6-9: modal interactions ---------------------------------------------------------------
_CAP = {"a": "(a) no backlash, non-linear bearing", "b": "(b) backlash, linear bearing",
        "c": "(c) backlash, non-linear bearing"}  # fmt: skip


def _modal_entry(fig, obs, coupled):
    names = {p: f"fig{fig}{p}" for p in "abc"}
    if coupled:
        checks = tuple(Check(f"fig{fig}{p}-jumps", f"Coupled modes, case ({p}): jumps at each "
                             "peak.", C.jumps_at_peaks(p, obs, {0: True, 1: True}))
                       for p in "abc")  # fmt: skip
    else:
        checks = (
            Check(
                f"fig{fig}a-jumps",
                "Case (a): a jump at the first peak only.",
                C.jumps_at_peaks("a", obs, {0: True, 1: False}),
            ),
            Check(
                f"fig{fig}a-linear",
                "Case (a): a linear model predicts the response for Omega_h > 0.6.",
                C.linear_beyond("a", obs, lo=0.6),
            ),
            Check(
                f"fig{fig}b-jumps",
                "Case (b): a jump at the second peak, the first peak continuous.",
                C.jumps_at_peaks("b", obs, {0: False, 1: True}),
            ),
            Check(
                f"fig{fig}b-linear",
                "Case (b): a linear model is suitable for Omega_h < 0.8.",
                C.linear_beyond("b", obs, hi=0.8),
            ),
            Check(
                f"fig{fig}c-both",
                "Case (c): both peaks become non-linear.",
                C.nonlinear_peaks("c", obs),
            ),
        )
    what = "coupled" if coupled else "uncoupled"
    return Entry(
        f"fig{fig}",
        f"Figure {fig}: {M.MEASURE_OF[obs]} vs Omega_h, {what} modes (2-DOF)",
        " ".join(preset_record(n).description for n in names.values()),
        presets=tuple(names.values()),
        specs=lambda cfg: sweeps_of(names, cfg),
        figures=lambda D: {
            f"fig{fig}": response_figure(
                D, [(p, _CAP[p]) for p in "abc"], obs, f"Fig. {fig}: {what} modes"
            )
        },
        checks=checks,
    )


# -- Fig. 10: internal vs external excitation ---------------------------------------------------
def _fig10_specs(cfg):
    return {
        "internal": sweep_spec(preset("fig10-internal"), grid("fig10", cfg)),
        "external": sweep_spec(preset("fig10-external"), grid("fig10", cfg), classes=False),
    }


def _fig10_equal(D):
    i, e = D.resp("internal"), D.resp("external")
    k = int(np.argmin(np.abs(i.values - 1.0)))
    parts, worst = [], 0.0
    for obs in ("y_g2", "p"):
        a, b = M.amplitude(i, obs, "up")[k], M.amplitude(e, obs, "up")[k]
        worst = max(worst, abs(a / b - 1))
        parts.append(f"{M.MEASURE_OF[obs]}: internal {a:.4g}, external {b:.4g}")
    return CheckResult(verdict(worst <= 0.02), f"at Omega = {i.values[k]:.4f}: " +
                       "; ".join(parts), "up sweeps at the grid point nearest 1.0; 'same' read "
                       "as within 2 %.", worst)  # fmt: skip


def _fig10_order(D):
    i, e = D.resp("internal"), D.resp("external")
    w = i.values
    fr = []
    for obs in ("y_g2", "p"):
        a, b = M.amplitude(i, obs, "up"), M.amplitude(e, obs, "up")
        hi, lo = w > 1.05, w < 0.95
        fr += [float(np.mean(a[hi] > b[hi])), float(np.mean(a[lo] < b[lo]))]
    f = min(fr)
    return CheckResult(verdict(f >= 0.9), "fractions of points where the ordering holds: "
                       + ", ".join(f"{x:.0%}" for x in fr),
                       "up sweeps, y_g2a and p_a, Omega > 1.05 (internal larger) and < 0.95 "
                       "(external larger); required >= 90 % of the points.", f)  # fmt: skip


def _fig10_regimes(which, expect, at):
    def check(D):
        sw = D.resp(which)
        names = M.regime_names(sw, "y_g2", "up")
        tr = M.transitions(sw.values, names)
        desc = "; ".join(f"{a} -> {b} between {w0:.3f} and {w1:.3f}" for w0, w1, a, b in tr)
        seq = [(a, b) for _, _, a, b in tr]
        ok = seq[: len(expect)] == expect and all(
            abs(0.5 * (t[0] + t[1]) - x) <= tol for t, (x, tol) in zip(tr, at)
        )
        return CheckResult(verdict(ok), desc or "no regime change",
                           f"bearing (y_g2) contact regime along the up sweep; expected "
                           f"{' then '.join(f'{a} -> {b}' for a, b in expect)} at "
                           f"{', '.join(f'{x} +- {t}' for x, t in at)} (tolerance: the "
                           "precision the text quotes).",
                           0.5 * (tr[0][0] + tr[0][1]) if tr else float("nan"))  # fmt: skip

    return check


_FIG10 = Entry(
    "fig10",
    "Figure 10: internal vs external excitation (2-DOF)",
    preset_record("fig10").description,
    presets=("fig10-internal", "fig10-external"),
    specs=_fig10_specs,
    figures=lambda D: {
        "fig10": overlay_figure(
            D,
            [("internal", "internal", "k-"), ("external", "external", "b:")],
            ("y_g2", "p"),
            "Fig. 10: internal (-) vs external (..) excitation",
        )
    },
    checks=(
        Check(
            "fig10-equal", "Both excitations yield the same values at Omega = 1.0.", _fig10_equal
        ),
        Check(
            "fig10-order",
            "For Omega > 1 the internal excitation gives larger amplitudes, "
            "the converse for Omega < 1.",
            _fig10_order,
        ),
        Check(
            "fig10-internal",
            "Internal excitation: only one jump, from the no-impact to the "
            "single-sided impact regime, at Omega = 0.35.",
            _fig10_regimes("internal", [("no impact", "single-sided impact")], [(0.35, 0.025)]),
        ),
        Check(
            "fig10-external",
            "External excitation: a jump-up from no-impact to double-sided "
            "impact at Omega = 0.3 and a jump-down to single-sided impact at 0.4.",
            _fig10_regimes(
                "external",
                [
                    ("no impact", "double-sided impact"),
                    ("double-sided impact", "single-sided impact"),
                ],
                [(0.3, 0.05), (0.4, 0.05)],
            ),
        ),
    ),  # fmt: skip
)

ENTRIES = [
    _TABLE1,
    _SEC44,
    _FIG3,
    _FIG4,
    _FIG5,
    _modal_entry(6, "y_g2", False),
    _modal_entry(7, "p", False),
    _modal_entry(8, "y_g2", True),
    _modal_entry(9, "p", True),
    _FIG10,
]
_ = (AGREES, INCONCLUSIVE, omega_grid)
