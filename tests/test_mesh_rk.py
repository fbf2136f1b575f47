"""Issue 15, RK: both stiffness forms and a multi-harmonic TE against the SciPy reference;
tangent dynamics against a finite-difference monodromy; the constant stiffness of today."""

import numpy as np
import pytest
from _reference import reference

import geardyn as gd
from geardyn import MeshStiffness

CASES = {
    "backlash": dict(Fm=0.1, bh=1.0),
    "bearing": dict(Fm=0.5, bb1=0.5, bb2=0.3, Fb1=0.05, Fb2=0.02),
    "combined": dict(Fm=0.1, bh=1.0, bb1=0.5, bb2=0.3, Fb1=0.02),
}
#: the elements whose clearances the case must cross (0 y_g1, 1 y_g2, 2 p)
CROSSED = {"backlash": (2,), "bearing": (0, 1), "combined": (0, 1, 2)}
STIFFNESS = {
    "rectangular": MeshStiffness.rectangular(1.6, 0.3, phase=0.1),
    "fourier": MeshStiffness.fourier([0.2, 0.05], [0.3, 1.0]),
}
TE = {"scalar": (0.1, 0.0), "three-harmonic": ((0.1, 0.03, 0.01), (0.0, 0.4, 1.1))}
OMEGA = 0.8


def _system(case, form, te):
    fah, phi = TE[te]
    return gd.GearRotorSystem.from_dimensionless(
        **CASES[case], Fah=fah, phi_h=phi, mesh_stiffness=STIFFNESS[form]
    )


@pytest.mark.parametrize("te", list(TE))
@pytest.mark.parametrize("form", list(STIFFNESS))
@pytest.mark.parametrize("case", list(CASES))
def test_rk_matches_solve_ivp_reference(case, form, te):
    s = _system(case, form, te)
    y0 = np.zeros(6)
    tr = gd.simulate(s, OMEGA, periods=20, y0=y0, method="rk", rtol=1e-12, atol=1e-14, transient=0)
    assert tr.method == "rk"
    ref = reference(s, OMEGA, 20, y0)
    err = max(np.abs(tr.poincare[1:] - ref[:-1]).max(), np.abs(tr.final_state - ref[-1]).max())
    assert err <= 1e-8
    crossed = np.bincount(tr.events["element"], minlength=3)
    assert all(crossed[i] > 0 for i in CROSSED[case])
    # the stiffness variation matters here: the constant stiffness is far from it
    const = gd.simulate(s.replace(mesh_stiffness=None), OMEGA, periods=20, y0=y0,
                        method="rk", rtol=1e-12, atol=1e-14, transient=0)  # fmt: skip
    assert np.abs(const.final_state - ref[-1]).max() > 1e-3


@pytest.mark.parametrize("method", ["rk", "auto"])
def test_zero_amplitude_is_todays_model_bit_for_bit(method):
    s = gd.GearRotorSystem.from_dimensionless(**CASES["combined"], Fah=0.1)
    runs = [
        gd.simulate(s.replace(mesh_stiffness=k), OMEGA, periods=5, transient=3, save=16,
                    method=method)  # fmt: skip
        for k in (None, MeshStiffness.rectangular(1.5, 0.0), MeshStiffness.fourier([0.0, 0.0]))
    ]
    for r in runs[1:]:
        assert r.method == runs[0].method
        assert np.array_equal(r.dense, runs[0].dense)
        assert np.array_equal(r.final_state, runs[0].final_state)
        assert np.array_equal(r.events, runs[0].events)


def test_auto_picks_rk_for_a_varying_stiffness():
    s = gd.GearRotorSystem.from_dimensionless(**CASES["backlash"], Fah=0.1)
    assert gd.simulate(s, OMEGA, periods=1, transient=0).method == "exact"
    for k in STIFFNESS.values():
        # (the exact kernel takes the rectangular form: EXACTK)
        expected = "exact" if k.piecewise_constant else "rk"
        tr = gd.simulate(s.replace(mesh_stiffness=k), OMEGA, periods=1, transient=0)
        assert tr.method == expected


def _flow(s, x0, periods=1):
    return gd.simulate(s, OMEGA, periods=periods, y0=x0, method="rk", rtol=1e-12,
                       atol=1e-14, transient=0).final_state  # fmt: skip


@pytest.mark.parametrize("form", list(STIFFNESS))
def test_tangent_monodromy_matches_finite_differences(form):
    s = _system("combined", form, "three-harmonic")
    x0 = gd.simulate(s, OMEGA, periods=1, transient=2, method="rk").final_state
    tr = gd.simulate(s, OMEGA, periods=2, y0=x0, method="rk", tangent=True, rtol=1e-12,
                     atol=1e-14, transient=0)  # fmt: skip
    assert tr.stats["events"] > 0
    eps = 1e-6
    fd = np.empty((6, 6))
    for j in range(6):
        d = np.zeros(6)
        d[j] = eps
        fd[:, j] = (_flow(s, x0 + d, 2) - _flow(s, x0 - d, 2)) / (2 * eps)
    assert np.abs(tr.monodromy - fd).max() <= 1e-5 * max(1.0, np.abs(fd).max())


def test_mesh_force_carries_the_stiffness():
    """The mesh row of eq. (3a): p'' + 2 zeta_33 p' + k(t) f_h(p) = F(t) - (kappa13 y1 ...);
    for the torsional pair (SDOF) the mesh force balances inertia and excitation."""
    s = gd.GearRotorSystem.from_dimensionless(Fm=0.1, Fah=(0.05, 0.01), bh=1.0,
                                              clamp=("y_g1", "y_g2"),
                                              mesh_stiffness=STIFFNESS["rectangular"])  # fmt: skip
    tr = gd.simulate(s, OMEGA, periods=2, transient=5, save=200, rtol=1e-12, atol=1e-14)
    t = tr.t
    q, v = tr.coordinate("p"), tr.coordinate("p_dot")
    k = s.mesh_stiffness(t, OMEGA)
    ok = np.abs(np.diff(k, prepend=k[0])) == 0  # away from the stiffness jumps
    f = tr.mesh_force
    assert np.allclose(f, k * np.where(np.abs(q) > 1, q - np.sign(q), 0.0) + 0.1 * v)
    # p'' from the dense velocity (central differences) closes the equation of motion
    a = np.gradient(v, t)
    F = 0.1 + sum(amp * (ell * OMEGA) ** 2 * np.sin(ell * OMEGA * t + ph)
                  for ell, amp, ph in s.te_harmonics)  # fmt: skip
    inner = slice(2, -2)
    assert np.abs((a + f - F)[inner][ok[inner]]).max() < 1e-3
