"""Issue 21 (SI both ways): a regime map over a frequency axis of a system with a physical
scale has the rpm / Hz twin axis, as the sweeps' plots have; none where the other axis changes
the natural frequency from cell to cell, none without a scale."""

from __future__ import annotations

import math

import matplotlib
import numpy as np
import pytest

import geardyn as gd
from geardyn.plot.response import plot_regime_map

matplotlib.use("Agg")


def _map(system, x, y):
    return gd.regime_map(system, x, y, periods=8, transient=4, tangent=False, workers=1,
                         progress=False)  # fmt: skip


@pytest.fixture(scope="module")
def fig17():
    return gd.preset("fig17")


def _twin(fig):
    (sec,) = fig.axes[0].child_axes
    return sec


@pytest.mark.parametrize("vertical", [False, True])
def test_frequency_axis_gets_its_hz_twin(fig17, vertical):
    axes = [("omega", [1.3, 1.4]), ("Fah", [0.05, 0.1])]
    rm = _map(fig17, *(axes[::-1] if vertical else axes))
    fig = plot_regime_map(rm)
    sec = _twin(fig)
    label = sec.get_ylabel() if vertical else sec.get_xlabel()
    assert label == "mesh frequency (Hz)"
    # the twin's conversion is the scale's: Omega_h 1.35 is omega_n * 1.35 / 2 pi Hz
    lo, hi = (sec.get_ylim() if vertical else sec.get_xlim())
    main = fig.axes[0].get_ylim() if vertical else fig.axes[0].get_xlim()
    k = fig17.scale.omega_n / (2 * math.pi)
    assert np.allclose([lo, hi], np.array(main) * k, rtol=1e-12)


#: the SI data of the paper's section 3 / 5.3 system, with a load, a TE and 25 teeth
PHYS = dict(m_g1=1.0, m_g2=1.0, I_g1=8e-4, I_g2=8e-4, d_g1=0.08, d_g2=0.08, k_h=2e8,
            k_hat=5.0, zeta_h=0.05, zeta_b1=0.01, zeta_b2=0.01, backlash=2e-4, T_mean=80.0,
            e_amp=5e-6, teeth=25)  # fmt: skip


@pytest.fixture(scope="module")
def si_system():
    return gd.GearRotorSystem.from_physical(**PHYS)


def test_rpm_with_a_tooth_count_and_an_si_axis_that_keeps_the_scale(si_system):
    rm = _map(si_system, ("omega", [1.3, 1.4]), ("T_mean", [60.0, 80.0]))
    fig = plot_regime_map(rm)
    sec = _twin(fig)
    assert sec.get_xlabel() == "speed of gear 1 (rpm)"
    k = si_system.scale.omega_n / (2 * math.pi) * 60 / 25
    assert np.allclose(sec.get_xlim(), np.array(fig.axes[0].get_xlim()) * k, rtol=1e-12)


def test_rpm_map_gets_an_omega_twin(si_system):
    rm = _map(si_system, ("rpm", [6000.0, 7000.0]), ("Fah", [0.05, 0.1]))
    assert _twin(plot_regime_map(rm)).get_xlabel() == r"$\Omega_h$"


def test_no_twin_without_scale_or_when_the_other_axis_moves_omega_n(fig17):
    import dataclasses

    bare = dataclasses.replace(fig17, scale=None)
    rm = _map(bare, ("omega", [1.3, 1.4]), ("Fah", [0.05, 0.1]))
    assert plot_regime_map(rm).axes[0].child_axes == []
    rm = _map(gd.GearRotorSystem.from_physical(**PHYS), ("omega", [1.3, 1.4]),
              ("k_h", [1.9e8, 2.0e8]))
    assert plot_regime_map(rm).axes[0].child_axes == []
    rm = _map(fig17, ("omega", [1.3, 1.4]), ("Fah", [0.05, 0.1]))
    assert plot_regime_map(rm, si_axis=False).axes[0].child_axes == []
