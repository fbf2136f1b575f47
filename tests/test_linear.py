"""Linear analysis of section 3 (eqs. 8-10): Table 1, section 4.4, FRF cross-checks."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import geardyn
from geardyn import GearRotorSystem, linear_modes, linear_response
from geardyn.linear.modes import state_matrix

DAMPING = ("zeta11", "zeta22", "zeta13", "zeta23", "zeta33")

# ERRATA.md: the extracted Table 1 is transposed; each k-hat has (omega_I, omega_II, omega_III)
TABLE1 = {
    1: (0.396, 0.500, 1.262),
    5: (0.758, 1.118, 1.475),
    10: (0.880, 1.581, 1.796),
}


@pytest.mark.parametrize("k_hat", sorted(TABLE1))
def test_table1_three_dof_frequencies(k_hat):
    m = linear_modes(geardyn.preset(f"table1-k{k_hat}"))
    np.testing.assert_array_equal(np.round(m.frequencies, 3), TABLE1[k_hat])


@pytest.mark.parametrize("k_hat", sorted(TABLE1))
def test_table1_from_physical_data(k_hat):
    """The same numbers from the SI data of section 3 via eqs. (1e), (3c-g)."""
    s = GearRotorSystem.from_physical(
        m_g1=1.0, m_g2=1.0, I_g1=0.0008, I_g2=0.0008, d_g1=0.08, d_g2=0.08, k_h=2e8,
        k_hat=k_hat, zeta_h=0.05, zeta_b1=0.01, zeta_b2=0.01, b_c=1e-4,
    )  # fmt: skip
    np.testing.assert_array_equal(np.round(linear_modes(s).frequencies, 3), TABLE1[k_hat])


@pytest.mark.parametrize("k_hat", sorted(TABLE1))
def test_purely_transverse_mode(k_hat):
    """omega_II = sqrt(kappa_ii) with y_g1 = y_g2 and p = 0 (ERRATA.md, section 3)."""
    s = geardyn.preset(f"table1-k{k_hat}")
    m = linear_modes(s)
    w = m.frequencies
    r = int(np.argmin(np.abs(w - np.sqrt(s.kappa11))))
    assert w[r] == pytest.approx(np.sqrt(0.25 * k_hat), rel=1e-12)
    y1, y2, p = m.shapes[:, r]
    assert y1 == pytest.approx(y2, rel=1e-12)
    assert abs(p) < 1e-12 * abs(y1)
    # the other two modes are coupled: p takes part, and y_g1 = -y_g2 (one-to-one ratio)
    for q in set(range(3)) - {r}:
        y1, y2, p = m.shapes[:, q]
        assert abs(p) > 0.1
        assert y1 == pytest.approx(-y2, rel=1e-12)


def test_two_dof_uncoupled_frequencies():
    """Section 4.4: kappa22 = kappa23 = 0.25 gives 0.437 and 1.144."""
    s = GearRotorSystem(clamp=("y_g1",), kappa22=0.25, kappa23=0.25)
    np.testing.assert_array_equal(np.round(linear_modes(s).frequencies, 3), (0.437, 1.144))


def test_two_dof_coupled_frequencies():
    """Section 4.4: kappa22 = 0.64, kappa23 = 0.10. The paper prints 0.720 and 1.101; eq. (11)
    gives 0.727 (ERRATA.md): the eigenproblem of (11) is tested, not the misprint."""
    s = GearRotorSystem(clamp=("y_g1",), kappa22=0.64, kappa23=0.10)
    w = linear_modes(s).frequencies
    np.testing.assert_array_equal(np.round(w, 3), (0.727, 1.101))
    # closed form of the 2x2 problem: omega^4 - (1 + k22 + k23) omega^2 + k22 = 0
    b = 1 + 0.64 + 0.10
    np.testing.assert_allclose(w**2, [(b - np.sqrt(b * b - 4 * 0.64)) / 2,
                                      (b + np.sqrt(b * b - 4 * 0.64)) / 2], rtol=1e-12)  # fmt: skip


def test_left_right_eigenvectors_biorthogonal():
    s = geardyn.preset("table1-k5")
    m = linear_modes(s)
    M, C, K = s.matrices()
    np.testing.assert_allclose(m.left.T @ M @ m.shapes, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(m.left.T @ K @ m.shapes, np.diag(m.frequencies**2), atol=1e-12)


def _forced(name="table1-k5", **kw):
    base = dict(Fm=1.0, Fah=0.5, FaT=0.3, Fb1=0.1, Fb2=0.2, phi_h=0.3, phi_T=0.3)
    return geardyn.preset(name).replace(**{**base, **kw})


@pytest.mark.parametrize("excitation", ["internal", "external", "both"])
@pytest.mark.parametrize("clamp", [(), ("y_g1",), ("y_g1", "y_g2")])
def test_modal_equals_direct(excitation, clamp):
    kw = dict(Fb1=0.0) if "y_g1" in clamp else {}
    if "y_g2" in clamp:
        kw["Fb2"] = 0.0
    s = _forced(clamp=clamp, **kw)
    w = np.linspace(0.05, 2.5, 301)
    d = linear_response(s, w, excitation=excitation, method="direct")
    m = linear_response(s, w, excitation=excitation, method="modal")
    scale = np.max(np.abs(d.complex))
    assert scale > 0
    assert np.max(np.abs(d.complex - m.complex)) <= 1e-10 * scale


def test_direct_solves_the_equation():
    """(K - Omega^2 M + j Omega C) X = F at every Omega, and the mean is K^-1 F0 (eq. 9)."""
    s = _forced()
    M, C, K = s.matrices()
    F0, Fh, _ = s.forcing()
    w = np.array([0.3, 0.758, 1.2])
    r = linear_response(s, w)
    for k, om in enumerate(w):
        lhs = (K - om**2 * M + 1j * om * C) @ r.complex[k]
        np.testing.assert_allclose(lhs, Fh * om**2, atol=1e-13)
    np.testing.assert_allclose(K @ r.mean, F0, atol=1e-14)


def test_paper_modal_expansion_converges_with_damping():
    """Eq. (10) neglects the off-diagonal modal damping: its error relative to the peak
    is O(zeta); about 4% with the paper's damping, 10x smaller with 10x less damping."""
    errors = []
    for factor in (1.0, 0.1, 0.01):
        s0 = geardyn.preset("table1-k5").replace(Fah=1.0)
        s = s0.replace(**{k: getattr(s0, k) * factor for k in DAMPING})
        wr = linear_modes(s).frequencies
        near = (wr[:, None] * (1 + 0.01 * factor * np.linspace(-3, 3, 61))).ravel()
        w = np.sort(np.concatenate([np.linspace(0.1, 2.0, 200), near]))
        d = linear_response(s, w).complex
        p = linear_response(s, w, method="paper").complex
        errors.append(np.max(np.abs(d - p)) / np.max(np.abs(d)))
    assert errors[0] < 0.05
    for big, small in zip(errors, errors[1:]):
        assert 8.0 < big / small < 12.0


def _steady_state_by_integration(s, w, excitation="both"):
    """Integrate the linear ODE with SciPy from rest until the transient has decayed by
    e^-25 and fit mean + a sin + b cos over the last four periods."""
    n = s.n_dof
    A = state_matrix(s)
    M, _, _ = s.matrices()
    Mi = np.linalg.inv(M)
    F0, Fh, FT = s.forcing()
    use_h = excitation in ("internal", "both")
    use_T = excitation in ("external", "both")

    def rhs(t, x):
        f = F0.copy()
        if use_h:
            f = f + Fh * w**2 * np.sin(w * t + s.phi_h)
        if use_T:
            f = f + FT * np.sin(w * t + s.phi_T)
        return A @ x + np.concatenate([np.zeros(n), Mi @ f])

    rate = linear_modes(s).least_damped_rate
    T = 2 * np.pi / w
    t_end = np.ceil(25.0 / rate / T) * T
    t = t_end - np.linspace(0.0, 4 * T, 200, endpoint=False)[::-1]
    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(2 * n), method="DOP853", rtol=1e-10,
                    atol=1e-12, t_eval=t)  # fmt: skip
    assert sol.success
    th = w * t + s.phi_h
    basis = np.column_stack([np.ones_like(t), np.sin(th), np.cos(th)])
    coef, *_ = np.linalg.lstsq(basis, sol.y[:n].T, rcond=None)
    return coef[0], coef[1] + 1j * coef[2]


@pytest.mark.parametrize("w", [0.5, 0.75, 1.3])
def test_frf_matches_time_integration(w):
    """The linear FRF (eqs. 9-10) is the steady state of a long integration of eq. (8a).
    Damping five times the paper's, so that the transient decays in ~80 periods."""
    s0 = _forced()
    s = s0.replace(**{k: getattr(s0, k) * 5 for k in DAMPING})
    mean, X = _steady_state_by_integration(s, w)
    r = linear_response(s, w, excitation="both")
    scale = np.max(np.abs(r.complex[0]))
    assert np.max(np.abs(X - r.complex[0])) < 1e-8 * scale
    np.testing.assert_allclose(mean, r.mean, atol=1e-9)


def test_frf_matches_time_integration_two_dof_internal():
    s0 = geardyn.preset("fig8a").replace(bb2=0.0)
    s = s0.replace(**{k: getattr(s0, k) * 5 for k in DAMPING})
    mean, X = _steady_state_by_integration(s, 1.0, excitation="internal")
    r = linear_response(s, 1.0)
    assert np.max(np.abs(X - r.complex[0])) < 1e-8 * np.max(np.abs(r.complex[0]))
    # dynamic transmission error amplitude |p + e| (e in phase with the forcing)
    assert r.of("dte")[0] == pytest.approx(abs(X[1] + s.Fah), rel=1e-8)


def test_internal_excitation_grows_with_omega_squared():
    """Far below resonance the internal response is quasi-static, X = K^-1 Fh Omega^2, up to
    the damping term j Omega C (relative size ~ 0.1 Omega)."""
    s = _forced(FaT=0.0)
    _, _, K = s.matrices()
    _, Fh, _ = s.forcing()
    for w in (1e-4, 1e-6):
        r = linear_response(s, w)
        np.testing.assert_allclose(r.complex[0], np.linalg.solve(K, Fh * w**2), rtol=2 * w)


def test_linear_response_rejections():
    s = _forced()
    with pytest.raises(geardyn.ParameterError, match="`method` must be one of"):
        linear_response(s, 1.0, method="fast")
    with pytest.raises(geardyn.ParameterError, match="`excitation` must be one of"):
        linear_response(s, 1.0, excitation="torque")
    with pytest.raises(geardyn.GeardynError, match="`omega` must be finite and > 0"):
        linear_response(s, [0.5, -1.0])
    with pytest.raises(geardyn.GeardynError, match="`omega` must be finite and > 0"):
        linear_response(s, np.nan)
