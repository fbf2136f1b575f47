"""Issue 15, parametric stability of the clearance-free linear time-periodic system:
the damped Mathieu equation, Liouville's formula, multipliers vs the RK tangent dynamics."""

import math

import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq

import geardyn as gd
from geardyn import MeshStiffness, ParameterError
from geardyn.linear.parametric import expm_batch, monodromy

SDOF = dict(clamp=("y_g1", "y_g2"))


@pytest.mark.parametrize("zeta", [0.005, 0.01, 0.02])
def test_mathieu_onset_is_four_zeta(zeta):
    """q'' + 2 zeta q' + (1 + a cos Omega t) q = 0: at Omega = 2 the principal region opens
    at a = 4 zeta (first order; the next term is O(zeta^3))."""
    s = gd.GearRotorSystem.from_dimensionless(**SDOF, zeta33=zeta)

    def excess(a):
        phi = monodromy(s, MeshStiffness.fourier([a]), [2.0])[0]
        return np.abs(np.linalg.eigvals(phi)).max() - 1.0

    a = brentq(excess, 1e-4, 0.5, xtol=1e-12)
    assert a == pytest.approx(4 * zeta, rel=5 * zeta**2)


def test_mathieu_principal_region_edges():
    """At amplitude a the principal region is 2 -+ sqrt(a^2/4 - 4 zeta^2) to first order;
    the second-order shift is O(a^2) (measured: 1.5e-3 at a = 0.2)."""
    zeta, a = 0.01, 0.2
    ks = MeshStiffness.fourier([a])
    s = gd.GearRotorSystem.from_dimensionless(**SDOF, zeta33=zeta, mesh_stiffness=ks)
    w = np.linspace(1.8, 2.2, 801)
    r = gd.parametric_stability(s, w, [a])
    u = w[r.unstable[:, 0]]
    half = math.sqrt(a**2 / 4 - 4 * zeta**2)
    assert u.size and np.all(np.diff(u) < 1.01 * (w[1] - w[0]))  # one interval
    assert u.min() == pytest.approx(2 - half, abs=a**2 / 16)
    assert u.max() == pytest.approx(2 + half, abs=a**2 / 16)
    # below the onset amplitude nothing is unstable anywhere near Omega = 2
    assert not gd.parametric_stability(s, w, [0.9 * 4 * zeta]).unstable.any()


@pytest.mark.parametrize(
    "ks", [MeshStiffness.rectangular(1.4, 0.5, 0.2), MeshStiffness.fourier([0.3, 0.1], [0, 1])]
)
def test_liouville_determinant(ks):
    """det Phi = exp(trace(A) T): A(t) varies only in its stiffness block."""
    s = gd.preset("fig17").replace(mesh_stiffness=ks)
    w = np.array([0.4, 1.3, 2.9])
    phi = monodromy(s, ks, w)
    M, C, _ = s.matrices()
    tr = -np.trace(np.linalg.solve(M, C))
    assert np.allclose(np.linalg.det(phi), np.exp(tr * 2 * np.pi / w), rtol=1e-10)


@pytest.mark.parametrize(
    "ks", [MeshStiffness.rectangular(1.6, 0.4, 0.0), MeshStiffness.fourier([0.3, 0.1], [0, 1])]
)
def test_multipliers_match_rk_tangent_dynamics(ks):
    """The monodromy of the clearance-free system against the RK variational equations
    (independent: adaptive DOP853 with the stiffness switches as breakpoints)."""
    s = gd.preset("fig17").replace(bh=0.0, mesh_stiffness=ks)
    for w in (0.7, 1.52, 2.3):
        tr = gd.simulate(s, w, periods=1, tangent=True, method="rk", rtol=1e-12, atol=1e-14,
                         transient=0)
        phi = monodromy(s, ks, [w])[0]
        assert np.abs(phi - tr.monodromy).max() <= 1e-8 * max(1.0, np.abs(phi).max())


def test_3dof_principal_and_combination_regions():
    """The 3-DOF system's regions sit on the parametric resonances 2 omega_r / j and
    (omega_r + omega_s) / j; the first principal one (2 omega_1) is among them."""
    s = gd.preset("fig17").replace(bh=0.0, mesh_stiffness=MeshStiffness.rectangular(1.5, 0.3))
    w = np.linspace(0.3, 3.2, 1451)
    r = gd.parametric_stability(s, w, [0.6])
    u = w[r.unstable[:, 0]]
    wr = r.natural_frequencies
    lines = np.array([(wr[i] + wr[k]) / j for i in range(3) for k in range(i, 3)
                      for j in (1, 2, 3)])  # fmt: skip
    assert u.size
    cut = np.where(np.diff(u) > 1.5 * (w[1] - w[0]))[0]
    regions = list(zip(u[np.r_[0, cut + 1]], u[np.r_[cut, u.size - 1]]))
    assert len(regions) >= 3
    for lo, hi in regions:  # each region holds a resonance frequency
        assert np.any((lines >= lo - 0.01) & (lines <= hi + 0.01)), (lo, hi)
    assert any(lo <= 2 * wr[0] <= hi for lo, hi in regions)


def test_dataset_chart_and_validation(tmp_path):
    ks = MeshStiffness.rectangular(1.5, 0.1)
    s = gd.GearRotorSystem.from_dimensionless(**SDOF, zeta33=0.02, mesh_stiffness=ks)
    r = gd.parametric_stability(s, np.linspace(1.5, 2.5, 21), [0.0, 0.2, 0.4])
    ds = r.to_xarray()
    for name in ds.variables:
        assert ds[name].attrs["long_name"] and "units" in ds[name].attrs
    assert not r.unstable[:, 0].any()  # zero amplitude: the damped LTI system
    ds.to_netcdf(tmp_path / "p.nc")
    import matplotlib

    matplotlib.use("Agg")
    fig = r.plot()  # a Figure made without pyplot, as every plot of geardyn
    assert type(fig).__name__ == "Figure" and fig.axes[0].get_xlabel() == r"$\Omega_h$"
    assert r.plot(ax=fig.axes[0]) is fig
    cr = gd.parametric_stability(s, [2.0], [1.2, 1.5, 1.8], parameter="contact_ratio")
    assert cr.multipliers.shape == (1, 3, 2)
    with pytest.raises(ParameterError, match="needs a `mesh_stiffness`"):
        gd.parametric_stability(s.replace(mesh_stiffness=None), [1.0], [0.1])
    with pytest.raises(ParameterError, match=r"`contact_ratio` must be in \[1.001, 1.999\]"):
        gd.parametric_stability(s, [1.0], [2.5], parameter="contact_ratio")
    with pytest.raises(ParameterError, match=r"`omega` must be in \[0.0001, 10000\]"):
        gd.parametric_stability(s, [-1.0], [0.1])
    with pytest.raises(ParameterError, match=r"'contact_ratio' needs a rectangular"):
        gd.parametric_stability(s.replace(mesh_stiffness=MeshStiffness.fourier([0.1])), [1.0],
                                [1.5], parameter="contact_ratio")  # fmt: skip


def test_batched_exponential():
    X = np.random.default_rng(1).normal(size=(20, 6, 6)) * 4
    assert np.abs(expm_batch(X) - expm(X)).max() <= 1e-12 * np.abs(expm(X)).max()
