"""Issue 15, the model: MeshStiffness, the multi-harmonic TE, the system and its arrays."""

import math

import numpy as np
import pytest

import geardyn as gd
from geardyn import MeshStiffness, ParameterError
from geardyn.model.core import KT_FOURIER, KT_NONE, KT_RECTANGULAR, core_arrays
from geardyn.study._task import system_identity


def test_rectangular_definition():
    k = MeshStiffness.rectangular(1.6, 0.4, phase=0.1)
    assert k.kind == "rectangular" and k.piecewise_constant and not k.is_constant
    two, one = k.levels
    assert two == pytest.approx(1 + 0.4 * 0.4) and one == pytest.approx(1 - 0.4 * 0.6)
    assert two - one == pytest.approx(0.4)  # peak-to-peak amplitude
    w = 1.3
    t = np.linspace(0, 2 * math.pi / w, 200001)[:-1]
    kt = k(t, w)
    assert kt.mean() == pytest.approx(1.0, abs=1e-5)  # mean 1
    # two pairs for a fraction cr - 1 of the mesh cycle
    assert np.mean(kt == two) == pytest.approx(0.6, abs=1e-4)
    # tau = frac(w t / 2 pi + phase): two pairs just after tau = 0, i.e. t = (1 - 0.1) c
    c = 2 * math.pi / w
    assert k(0.9 * c + 1e-9, w) == two and k(0.9 * c - 1e-9, w) == one


def test_switch_times_are_the_jumps():
    k = MeshStiffness.rectangular(1.35, 0.5, phase=0.25)
    w = 0.7
    ts = k.switch_times(0.3, 40.0, w)
    assert np.all(np.diff(ts) > 0) and ts[0] > 0.3 and ts[-1] <= 40.0
    for t in ts:
        assert k(t - 1e-9, w) != k(t + 1e-9, w)
    # between consecutive switches k is constant, and there is none missed
    grid = np.linspace(0.3, 40.0, 400001)[1:]
    jumps = grid[1:][np.diff(k(grid, w)) != 0]
    assert len(jumps) == len(ts)
    assert np.allclose(jumps, ts, atol=1e-3)
    assert MeshStiffness.fourier([0.1]).switch_times(0, 10, 1.0).size == 0


def test_fourier_definition():
    k = MeshStiffness.fourier([0.2, 0.05], [0.3, -1.0])
    t = np.array([0.0, 0.7, 2.1])
    w = 1.7
    want = 1 + 0.2 * np.cos(w * t + 0.3) + 0.05 * np.cos(2 * w * t - 1.0)
    assert np.allclose(k(t, w), want, rtol=0, atol=1e-15)
    assert k.amplitudes == (0.2, 0.05) and k.phases == (0.3, -1.0)
    assert not k.piecewise_constant
    assert MeshStiffness.fourier([0.0, 0.0]).is_constant
    assert hash(k) == hash(MeshStiffness.fourier((0.2, 0.05), (0.3, -1.0)))


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: MeshStiffness.rectangular(2.0, 0.1),
         r"`contact_ratio` must be in \[1.001, 1.999\]"),
        (lambda: MeshStiffness.rectangular(1.5, -0.1), r"`amplitude` must be >= 0"),
        (lambda: MeshStiffness.rectangular(1.5, 2.0), r"`amplitude` must be < 1 / "),
        (lambda: MeshStiffness.fourier([0.6, 0.5], [0, math.pi]), r"k\(t\) reach .* <= 0"),
        (lambda: MeshStiffness.fourier([0.1], [0.0, 1.0]), r"`phases` must hold one phase"),
        (lambda: MeshStiffness.fourier([]), r"`amplitudes` must hold 1 to 64"),
        (lambda: MeshStiffness.fourier([math.nan]), r"`amplitudes\[0\]` must be finite"),
        (lambda: gd.GearRotorSystem(mesh_stiffness=0.3), r"`mesh_stiffness` must be None"),
        (lambda: gd.GearRotorSystem(Fah=(0.1, -0.1)), r"`Fah\[1\]` must be >= 0"),
        (lambda: gd.GearRotorSystem(Fah=(0.1, 0.2), phi_h=(0, 1, 2)), r"`phi_h` must be a "),
        (lambda: gd.GearRotorSystem(Fah=0.1, phi_h=(0, 1)), r"`phi_h` must be a scalar"),
    ],
)
def test_validation_messages(call, match):
    with pytest.raises(ParameterError, match=match):
        call()


def test_none_and_scalar_keep_todays_arrays():
    s = gd.preset("fig17")
    a = core_arrays(s)
    b = core_arrays(s.replace(mesh_stiffness=None))
    for x, y in zip(a[:14], b[:14]):
        if isinstance(x, np.ndarray):
            assert np.array_equal(x, y)
    assert a.kt_kind == KT_NONE and list(a.te_l) == [1]
    assert np.array_equal(a.Fhl[0], a.Fhi) and a.phi_hl[0] == a.phi_h
    z = core_arrays(s.replace(mesh_stiffness=MeshStiffness.rectangular(1.5, 0.0)))
    assert z.kt_kind == KT_NONE  # zero amplitude: the constant stiffness of today
    r = core_arrays(s.replace(mesh_stiffness=MeshStiffness.rectangular(1.5, 0.2, 0.1)))
    assert r.kt_kind == KT_RECTANGULAR and (r.kt_cr, r.kt_a, r.kt_phase0) == (1.5, 0.2, 0.1)
    assert np.array_equal(r.kt_col, r.Ki[:, -1])
    f = core_arrays(s.replace(mesh_stiffness=MeshStiffness.fourier([0.1, 0.02])))
    assert f.kt_kind == KT_FOURIER and list(f.kt_amp) == [0.1, 0.02]


def test_multi_harmonic_te():
    s = gd.GearRotorSystem(Fah=[0.1, 0.02, 0.01], phi_h=[0.0, 0.5, 1.0], bh=1.0)
    assert s.Fah == (0.1, 0.02, 0.01) and s.multi_harmonic and s.has_internal
    c = core_arrays(s)
    assert list(c.te_l) == [1, 2, 3] and c.Fhl.shape == (3, 3)
    assert np.allclose(c.Fhl[:, -1], [0.1, 0.02, 0.01])  # M^-1 e_p = e_p
    t = np.array([0.3, 1.1])
    want = (0.1 * np.sin(0.8 * t) + 0.02 * np.sin(1.6 * t + 0.5)
            + 0.01 * np.sin(2.4 * t + 1.0))  # fmt: skip
    assert np.allclose(s.static_te(t, 0.8), want)
    # one harmonic is the scalar model, bit for bit
    assert gd.GearRotorSystem(Fah=[0.1]) == gd.GearRotorSystem(Fah=0.1)
    assert isinstance(gd.GearRotorSystem(Fah=[0.1]).Fah, float)
    # a scalar phase is the phase of every harmonic
    s2 = gd.GearRotorSystem(Fah=(0.1, 0.2), phi_h=0.4)
    assert [ph for _, _, ph in s2.te_harmonics] == [0.4, 0.4]


def test_identity_includes_stiffness_and_harmonics():
    s = gd.preset("fig17")
    ids = {
        repr(sorted(system_identity(x).items()))
        for x in (
            s,
            s.replace(mesh_stiffness=MeshStiffness.rectangular(1.5, 0.2)),
            s.replace(mesh_stiffness=MeshStiffness.rectangular(1.5, 0.3)),
            s.replace(mesh_stiffness=MeshStiffness.fourier([0.2])),
            s.replace(Fah=(s.Fah, 0.01)),
        )
    }
    assert len(ids) == 5


def test_from_physical_passes_stiffness_and_te_harmonics():
    k = MeshStiffness.rectangular(1.4, 0.3)
    kw = dict(m_g1=1.0, m_g2=1.0, I_g1=8e-4, I_g2=8e-4, d_g1=0.08, d_g2=0.08, k_h=2e8,
              k_hat=5.0, backlash=2e-4, zeta_h=0.05)  # fmt: skip
    s = gd.GearRotorSystem.from_physical(**kw, e_amp=[1e-5, 2e-6], mesh_stiffness=k)
    assert s.mesh_stiffness == k and s.Fah == pytest.approx((0.1, 0.02))
    assert gd.GearRotorSystem.from_physical(**kw, e_amp=1e-5).Fah == pytest.approx(0.1)


def test_exact_refuses():
    s = gd.preset("fig17")
    for changed in (
        s.replace(mesh_stiffness=MeshStiffness.fourier([0.1])),
        # (a multi-harmonic Fah is taken by the exact kernel: EXACTK)
    ):
        with pytest.raises(ParameterError, match=r"`method`='exact' "):
            gd.simulate(changed, 1.0, periods=1, method="exact", transient=0)
    with pytest.raises(ParameterError, match=r"Fourier mesh stiffness varies smoothly"):
        gd.simulate(s.replace(mesh_stiffness=MeshStiffness.fourier([0.1])), 1.0, periods=1,
                    method="exact", transient=0)  # fmt: skip


def test_the_scalar_a_study_varies_reads_and_sets_both_forms():
    r = gd.MeshStiffness.rectangular(1.6, 0.2, phase=0.1)
    f = gd.MeshStiffness.fourier([0.1, 0.05], [0.3, 0.0])
    assert (r.scalar("amplitude"), r.scalar("phase"), r.scalar("contact_ratio")) == (0.2, 0.1, 1.6)
    assert (f.scalar("amplitude"), f.scalar("phase")) == (0.1, 0.3)
    assert r.with_scalar("contact_ratio", 1.4) == gd.MeshStiffness.rectangular(1.4, 0.2, 0.1)
    assert f.with_scalar("amplitude", 0.2).amplitudes == (0.2, 0.05)
    with pytest.raises(ParameterError, match="a fourier MeshStiffness has no `contact_ratio`"):
        f.with_scalar("contact_ratio", 1.5)
