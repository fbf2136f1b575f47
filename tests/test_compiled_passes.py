"""The compiled passes of a point (issue 11) against NumPy statements of their definitions.

The per-frequency tables of the exact solver and the fused analysis passes replaced NumPy
code; each is checked here against that NumPy arithmetic, written out independently, on
real systems and trajectories (the solver itself is checked against RK and a SciPy
reference elsewhere).
"""

import numpy as np
import pytest

import geardyn
from geardyn.analysis import contact_regimes, line_content
from geardyn.analysis.regimes import drive_sides, regimes_from_events, zone_of
from geardyn.integrate import exact
from geardyn.integrate._tables import chain, exp_table, forced_amplitudes, phasor_table
from geardyn.model.core import core_arrays


@pytest.mark.parametrize("name", ["fig17", "mesh-3dof-rectangular"])
def test_forced_amplitudes_and_exponentials_match_numpy(name):
    core = core_arrays(geardyn.preset(name))
    eig, problem = exact._eigen_tables(core, exact._core_key(core))
    assert not problem
    lam, W, valid = eig["lam"], eig["W"], eig["valid"]
    g = np.zeros(2 * core.n)
    g[core.n :] = core.Fhi * 1.3**2
    bp, bm, resonant = forced_amplitudes(W, lam, valid, g, 1.3, 1e-10)
    gm = W @ g
    active = valid[:, None] & (gm != 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ref_p = np.where(active, gm / (2j * (1j * 1.3 - lam)), 0)
        ref_m = np.where(active, -gm / (2j * (-1j * 1.3 - lam)), 0)
    assert not resonant and np.any(ref_p != 0)
    np.testing.assert_allclose(bp, ref_p, rtol=1e-14, atol=1e-300)
    np.testing.assert_allclose(bm, ref_m, rtol=1e-14, atol=1e-300)
    t = np.linspace(0.0, 2 * np.pi / 1.3, 17)
    E = exp_table(lam, valid, t)
    ref = np.ones_like(E)
    ref[valid] = np.exp(lam[valid][:, None, :] * t[None, :, None])
    np.testing.assert_allclose(E, ref, rtol=1e-14)
    P = phasor_table(1.3, 0.7, t)
    np.testing.assert_allclose(P, np.stack([np.exp(1.3j * t), np.exp(0.7j * t)]), rtol=1e-14)


def test_a_resonant_frequency_is_reported():
    core = core_arrays(geardyn.preset("fig17"))
    eig, _ = exact._eigen_tables(core, exact._core_key(core))
    lam, W, valid = eig["lam"], eig["W"], eig["valid"]
    r = int(np.flatnonzero(valid)[0])
    g = np.ones(2 * core.n)
    w = float(abs(lam[r, 0].imag))
    undamped = lam.copy()
    undamped[r, 0] = 1j * w  # the same mode with its damping removed
    assert forced_amplitudes(W, undamped, valid, g, w, 1e-10)[2]
    assert not forced_amplitudes(W, lam, valid, g, w, 1e-10)[2]


def test_monodromy_is_the_product_of_the_period_jacobians():
    tr = geardyn.simulate(geardyn.preset("fig17"), 1.4, periods=12, transient=50)
    ref = np.eye(6)
    for J in tr.jacobians:
        ref = J @ ref
    np.testing.assert_allclose(tr.monodromy, ref, rtol=1e-12, atol=1e-14 * np.abs(ref).max())
    assert np.array_equal(chain(np.zeros((0, 3, 3))), np.eye(3))


@pytest.mark.parametrize("name, omega", [("fig17", 1.4), ("fig4", 1.15), ("fig12", 0.85)])
def test_fused_contact_regimes_equal_the_per_element_path(name, omega):
    tr = geardyn.simulate(geardyn.preset(name), omega, periods=64, transient=300)
    fused = contact_regimes(tr)
    s = tr.system
    pc = tr.poincare
    t0, t1 = tr.t0, tr.t0 + tr.n_periods * tr.T
    drive = drive_sides(s, pc)
    shuffled = regimes_from_events(
        tr.events[::-1],  # any order: sorted inside
        n_elements=s.n_dof, t0=t0, t1=t1,
        zone0=[zone_of(pc[0, i], s.elements[i].gap) for i in range(s.n_dof)],
        drive=drive, periods=tr.n_periods, names=s.dofs,
    )  # fmt: skip
    assert fused and len(tr.events)
    for i, r in enumerate(shuffled):
        if r.element not in fused:
            continue
        assert fused[r.element] == r
        # the definition, element by element in plain Python: time in each zone between its
        # switches (from its first switch's from_zone), entries into contact
        e = [ev for ev in tr.events if ev["element"] == i]
        z = int(e[0]["from_zone"]) if e else zone_of(pc[0, i], s.elements[i].gap)
        spans, t, impacts, back = {-1: 0.0, 0: 0.0, 1: 0.0}, t0, 0, 0
        for ev in e:
            spans[z] += float(ev["t"]) - t
            t, z = float(ev["t"]), int(ev["to_zone"])
            impacts += z != 0
            back += z == -drive[i]
        spans[z] += t1 - t
        assert r.switches == len(e)
        assert r.impacts_per_period == impacts / tr.n_periods
        assert r.back_impacts_per_period == back / tr.n_periods
        assert r.drive == pytest.approx(spans[drive[i]] / (t1 - t0), rel=1e-12, abs=1e-15)
        assert r.free == pytest.approx(spans[0] / (t1 - t0), rel=1e-12, abs=1e-15)


def test_line_content_matches_its_numpy_definition():
    rng = np.random.default_rng(1)
    n, K = 32, 64
    t = np.arange(n * K) / n
    x = np.sin(2 * np.pi * t) + 0.3 * np.sin(np.pi * t + 1.0) + 1e-2 * rng.standard_normal(t.size)
    lines, bb = line_content(x, n)
    # the definition, in NumPy: Hann power spectrum of the detrended signal, mean bin off
    M = x.size
    hann = 0.5 - 0.5 * np.cos(2 * np.pi * np.arange(M) / M)
    P = np.abs(np.fft.rfft((x - x.mean()) * hann)) ** 2
    P[0] = 0.0
    pad = np.pad(P, 16, mode="reflect")
    peak = [j for j in range(P.size) if P[j] >= (P[j - 1] if j else 0.0)
            and P[j] >= (P[j + 1] if j + 1 < P.size else 0.0) and P[j] > 1e-6 * P.max()
            and P[j] > 1e3 * np.median(pad[j : j + 33])]  # fmt: skip
    covered = np.zeros(P.size, bool)
    for j in peak:
        covered[max(0, j - 2) : j + 3] = True
    assert lines == len(peak) == 2
    assert bb == pytest.approx(P[~covered].sum() / P.sum(), rel=1e-9)


def test_scales_and_distortion_match_numpy():
    from geardyn.analysis.classify import _distortion, _scales

    tr = geardyn.simulate(geardyn.preset("fig4"), 0.9, periods=32, transient=300)
    D = tr.dense
    s = _scales(tr.poincare, D)
    ref = np.ptp(D, axis=0)
    np.testing.assert_array_equal(s, np.maximum(ref, 1e-3 * ref.max()))
    noD = _scales(tr.poincare, None)
    ref = np.maximum(np.ptp(tr.poincare, axis=0), np.abs(tr.poincare).max(axis=0))
    np.testing.assert_array_equal(noD, np.maximum(ref, 1e-3 * ref.max()))
    tr = geardyn.simulate(geardyn.preset("fig17"), 1.55, periods=32, transient=600)
    D, per = tr.dense, tr.dense.shape[0] // 32
    d = _distortion(D, per, [0, 1, 2])
    ref = []
    for c in range(3):  # D = sqrt(1 - |c_1|^2 / 2 / var), c_1 the DFT bin of the fundamental
        c1 = 2 * np.fft.rfft(D[:, c])[32] / D.shape[0]
        ref.append(np.sqrt(max(0.0, 1 - 0.5 * abs(c1) ** 2 / D[:, c].var())))
    assert d > 0.01 and d == pytest.approx(max(ref), rel=1e-9)


def test_recurrence_residual_matches_its_numpy_definition():
    from geardyn.analysis._kernels import recurrence

    rng = np.random.default_rng(0)
    for trial in range(60):
        N, per = int(rng.integers(2, 80)), int(rng.integers(1, 8))
        base = rng.standard_normal((per, 6))
        noise = 10.0 ** rng.integers(-14, -2) * rng.standard_normal((N, 6))
        x = np.array([base[k % per] for k in range(N)]) + noise
        s = np.abs(rng.standard_normal(6)) + 0.1
        nmax, enough = max(1, min(64, N // 3)), (0.0, 1e-7, 1e-3)[trial % 3]
        best = np.inf
        for n in range(1, nmax + 1):  # min over n of max_k |x_{k+n} - x_k| / s, early stop
            best = min(best, float(np.max(np.abs(x[n:] - x[:-n]) / s)))
            if best <= enough:
                break
        assert recurrence(x, s, nmax, enough, 0, 0, True)[1] == best
