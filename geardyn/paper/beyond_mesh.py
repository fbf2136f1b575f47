"""Beyond the paper (issue 15): a time-varying mesh stiffness on the Fig. 17 system.

Not a figure of Kahraman & Singh (1991): their closing section names the time-varying mesh
stiffness as the next step (taken in their sequel, J. Sound Vib. 146(1), 1991). This entry
shows, with what geardyn measures, how the single / double tooth contact alternation
(``mesh-3dof-rectangular``) and a one-harmonic Fourier stiffness (``mesh-3dof-fourier``)
change the period-doubling route of Fig. 17 and the frequency response of its system, and
where the clearance-free system is parametrically unstable. Its checks are physics that
geardyn can verify on its own (the damped Mathieu onset; shooting vs harmonic balance on a
periodic orbit), not statements of the paper.

Small by design: at ``--quick`` size its jobs are a few seconds of RK runs.
"""

from __future__ import annotations

import functools

import numpy as np

from ..model.presets import preset, preset_record
from . import measure as M
from ._base import INCONCLUSIVE, Check, CheckResult, verdict
from .entry import Entry, grid
from .figures import bifurcation_figure, overlay_figure
from .studies import single_spec, sweep_spec

__all__ = ["ENTRIES"]

KEY = "mesh-stiffness"
FORMS = {"constant": "fig17", "rectangular": "mesh-3dof-rectangular",
         "fourier": "mesh-3dof-fourier"}  # fmt: skip
#: frequency range of the frequency-response comparison (both modes of the mean system
#: that the mesh excites: the linear peaks at 0.758 and 1.475)
RESPONSE_RANGE = (0.5, 2.0)
BEYOND = "Beyond the paper (issue 15)"


def _forms(cfg) -> dict:
    """The stiffness forms whose steady states are computed (``--quick``: not the Fourier
    one, to keep the smoke run's added cost to a few seconds)."""
    return {k: v for k, v in FORMS.items() if not (cfg.quick and k == "fourier")}


def _specs(cfg):
    out = {}
    omegas = preset_record("fig17").omegas
    for form, name in _forms(cfg).items():
        for w in omegas:  # the constant ones are Fig. 17's own jobs (shared)
            out[f"{form}-{w:g}"] = single_spec(preset(name), w)
    # --quick: half the points of Fig. 17's diagram and of a response curve (RK runs)
    half = 2 if cfg.quick else 1
    g = grid("fig17", cfg, n=cfg.n_bifurcation // half)
    out["route-rectangular"] = sweep_spec(preset(FORMS["rectangular"]), g, direction="down",
                                          rk=True)  # fmt: skip
    fr = grid("fig17", cfg, n=cfg.n_omega // half, rng=RESPONSE_RANGE)
    out["response-constant"] = sweep_spec(preset("fig17"), fr, classes=False)
    out["response-rectangular"] = sweep_spec(preset(FORMS["rectangular"]), fr, classes=False,
                                             rk=True)  # fmt: skip
    return out


@functools.lru_cache(maxsize=2)
def _parametric(quick: bool):
    """The parametric-stability chart of the figure, the data and the notes (computed once
    per build process: it is deterministic, a few seconds at full resolution)."""
    from ..linear import parametric_stability

    s = preset(FORMS["rectangular"])
    n = 120 if quick else 400
    return parametric_stability(s, np.linspace(0.3, 3.2, n), np.linspace(0.0, 0.6, 31))


def _figures(D):
    rec = preset_record("fig17")
    out = {
        "mesh-route-rectangular": bifurcation_figure(
            D.resp("route-rectangular"), "p",
            f"{BEYOND}: Fig. 17 system, rectangular k(t) (cr 1.6, peak-to-peak 0.2),\n"
            "Poincare samples of p, warm-started down sweep",
            marks=rec.omegas, marks_label="the orbits classified in the notes"),
        "mesh-response": overlay_figure(
            D, [("response-constant", "constant k", "k-"),
                ("response-rectangular", "rectangular k(t)", "r-")], ("p", "y_g1"),
            f"{BEYOND}: Fig. 17 system, constant vs rectangular mesh stiffness\n"
            "(warm-started up and down sweeps)"),
    }  # fmt: skip
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 4.4), layout="constrained")
    _parametric(D.cfg.quick).plot(ax=fig.add_subplot())
    out["mesh-parametric"] = fig
    return out


def _datasets(D):
    sets = {lab: D.resp(lab).to_xarray() for lab in ("route-rectangular",
                                                     "response-constant",
                                                     "response-rectangular")}  # fmt: skip
    sets["parametric"] = _parametric(D.cfg.quick).to_xarray()
    return sets


def _route_text(D):
    rows = []
    for form in _forms(D.cfg):
        cells = []
        for w in preset_record("fig17").omegas:
            st = D.single(f"{form}-{w:g}")["steady"]
            cells.append(f"{w:g}: {st.label if st is not None else 'failed'}")
        rows.append(f"<li><b>{form}</b> stiffness: {'; '.join(cells)}</li>")
    return rows


def _response_text(D):
    rows = []
    for lab in ("response-constant", "response-rectangular"):
        ds = D.resp(lab)
        w = ds.values
        parts = []
        for d in ("up", "down"):
            a = M.amplitude(ds, "p", d)
            k = int(np.nanargmax(a))
            parts.append(f"{d}: max p_a {a[k]:.3f} at Omega_h = {w[k]:.3f}")
        jumps = M.fmt_regions(M.jump_regions(ds, "p"))
        rows.append(f"<li>{lab.split('-')[1]} stiffness: {'; '.join(parts)}; jump regions of "
                    f"p_a: {jumps}</li>")  # fmt: skip
    return rows


def _notes(D):
    ps = _parametric(D.cfg.quick)
    u = ps.unstable
    first = next((v for j, v in enumerate(ps.values) if u[:, j].any()), None)
    return (
        f"<b>{BEYOND}: not a result of the paper.</b> The Fig. 17 system (3-DOF, backlash "
        "only) with the mesh stiffness of <code>mesh-3dof-rectangular</code> (single / double "
        "tooth contact, contact ratio 1.6, peak-to-peak 0.2) and <code>mesh-3dof-fourier</code> "
        "(1 + 0.1 cos Omega_h t), all else as Fig. 17. Measured by geardyn (RK with the "
        "stiffness switches as breakpoints; classes by classify() after the same settling "
        "as Fig. 17):<ul><li>Steady states from rest at the Omega_h of Fig. 17:</li>"
        + "".join(_route_text(D))
        + "<li>Frequency response (warm-started sweeps, Omega_h in "
        f"{RESPONSE_RANGE[0]}-{RESPONSE_RANGE[1]}):</li>"
        + "".join(_response_text(D))
        + "<li>Parametric stability of the clearance-free system (Floquet multipliers of the "
        "linear time-periodic system over one mesh period, rectangular form, exact "
        "exponentials): "
        + (f"unstable regions appear from peak-to-peak amplitude {first:.2f} on, "
           f"{100 * u.mean():.1f} % of the chart unstable"
           if first is not None else "no instability on the chart")
        + f" (natural frequencies {', '.join(f'{x:.3f}' for x in ps.natural_frequencies)}; "
        "principal regions near 2 omega_r / j, combination near (omega_r + omega_s) / j)."
        "</li></ul>"
    )


# -- checks: physics geardyn verifies on its own ------------------------------------------
def _mathieu(D):
    """Onset of the principal region of the clearance-free gear pair at Omega_h = 2."""
    from scipy.optimize import brentq

    from ..linear.parametric import monodromy
    from ..model.stiffness import MeshStiffness

    s = preset("mesh-sdof-fourier")
    zeta = s.zeta33

    def excess(a):
        phi = monodromy(s, MeshStiffness.fourier([a]), [2.0])[0]
        return float(np.abs(np.linalg.eigvals(phi)).max() - 1.0)

    a = brentq(excess, 1e-4, 0.9, xtol=1e-12)
    ratio = a / (4.0 * zeta)
    return CheckResult(
        verdict(abs(ratio - 1.0) <= 0.01),
        f"onset amplitude a = {a:.6f}, 4 zeta_33 = {4 * zeta:g} (ratio {ratio:.5f})",
        "Floquet multipliers of q'' + 2 zeta_33 q' + (1 + a cos 2t) q = 0 (the clearance-free "
        "torsional gear pair of ``mesh-sdof-fourier`` at Omega_h = 2) over one mesh period "
        "(Magnus-4), the smallest a with a multiplier outside the unit circle by root "
        "finding; agreement = within 1 % of the first-order result 4 zeta_33.",
        ratio,
    )  # fmt: skip


def _orbit(D):
    """Shooting and harmonic balance on the steady state at 1.5, rectangular stiffness."""
    import geardyn as gd

    r = D.single("rectangular-1.5")
    st, tr = r["steady"], r["trajectory"]
    if st is None:
        return CheckResult(INCONCLUSIVE, f"simulation failed: {tr.message}", "")
    s, w = tr.system, tr.omega
    orb = gd.shoot(s, w, y0=tr.final_state, throw=False)
    hb = gd.solve_hb(s, w, harmonics=40, throw=False)
    if not (orb.ok and hb.ok):
        return CheckResult(INCONCLUSIVE, f"shooting {orb.status.name}, HB {hb.status.name}", "")
    d_sim = float(np.abs(tr.final_state - orb.y0).max())
    d_hb = float(np.abs(hb.y0 - orb.y0).max())
    mu_s, mu_h = np.abs(orb.multipliers).max(), np.abs(hb.multipliers).max()
    ok = st.period == 1 and d_sim <= 1e-6 and d_hb <= 1e-4 and orb.stable == hb.stable
    return CheckResult(
        verdict(ok),
        f"{st.label}; |x_sim - x_shoot| = {d_sim:.2e}, |x_HB - x_shoot| = {d_hb:.2e}; max "
        f"|mu| shooting {mu_s:.6f}, HB {mu_h:.6f}",
        "the steady state from rest at Omega_h = 1.5 (``mesh-3dof-rectangular``), Newton "
        "shooting from its last state (RK flow and tangent dynamics, Floquet multipliers) "
        "and harmonic balance (AFT, H = 40, the stiffness jumps integrated in closed form, "
        "multipliers of the HB orbit); agreement = a period-one orbit, the three states "
        "within 1e-6 (simulation) and 1e-4 (HB truncation) of shooting, same stability.",
        d_hb,
    )  # fmt: skip


_ENTRY = Entry(
    KEY,
    f"{BEYOND}: time-varying mesh stiffness on the Fig. 17 system",
    "Not in the paper. The Fig. 17 system with the rectangular (single / double tooth "
    "contact) and the Fourier mesh stiffness: route to chaos, frequency response and "
    "parametric instability regions, as geardyn measures them.",
    presets=tuple(FORMS.values()) + ("mesh-sdof-fourier",),
    specs=_specs,
    figures=_figures,
    datasets=_datasets,
    notes=_notes,
    checks=(
        Check(
            "mesh-mathieu",
            "(Beyond the paper; the damped Mathieu equation) the clearance-free torsional gear "
            "pair with k(t) = 1 + a cos(Omega_h t) becomes parametrically unstable at "
            "Omega_h = 2 from a = 4 zeta_33 on (first order).",
            _mathieu,
            quick=True,
        ),
        Check(
            "mesh-orbit",
            "(Beyond the paper; consistency) at Omega_h = 1.5 with the rectangular stiffness "
            "simulation, shooting and harmonic balance find the same period-one orbit and "
            "stability.",
            _orbit,
        ),
    ),
)

ENTRIES = [_ENTRY]
