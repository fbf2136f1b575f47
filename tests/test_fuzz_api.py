"""Property tests (Hypothesis) of the Python API and command-line surfaces of issues 15-16
under random, often hostile, input (issue 22): the mesh stiffness forms, the multi-harmonic
transmission error, basins and attractor scans, the parametric stability of the
clearance-free system, the ``--set`` grammar of the command line, and the argument attacks
on ``sweep`` / ``regime_map``.

Every call must end in one of three ways, within ``CASE_S`` seconds:

* a result (finite where it says ok);
* a documented failure status;
* a :class:`geardyn.GeardynError` whose message names one of the arguments given.

Through the command line every outcome is exit 0 or exit 2, never 1, never a traceback.
The default tier runs about 550 cases (derandomized: the same ones on every run);
``-m slow`` runs the same properties over more than 10,000. The plain tests at the end are
the reproducers of what the tier found.
"""

from __future__ import annotations

import math
import re
import time
import warnings

import numpy as np
import pytest

import geardyn as gd
from geardyn import GeardynError, GeardynWarning, MeshStiffness, ParameterError

#: every case (one call of the API, or one command) ends within this many seconds
CASE_S = 10.0


def named(msg: str, names) -> bool:
    """Whether ``msg`` names one of ``names``: as a backquoted field (``amplitudes[0]``,
    ```box p high``` count for ``amplitudes`` and ``box``), as ``name=``, or, for a name
    with a space in it, as that phrase."""
    heads = {re.split(r"[\[ =]", t, maxsplit=1)[0] for t in re.findall(r"`([^`]+)`", msg)}
    return any(n in heads or f"{n}=" in msg or (" " in n and n in msg) for n in names)


def expect(call, names):
    """Run ``call`` within ``CASE_S`` s; a GeardynError must name one of ``names``; returns
    the result or None. Geardyn's own warnings (an unsettled window) are documented
    outcomes; any other warning is an error (the suite's ``filterwarnings``)."""
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GeardynWarning)
            return call()
    except GeardynError as exc:
        assert named(str(exc), names), str(exc)
        return None
    finally:
        assert time.perf_counter() - t0 < CASE_S, f"a case ran {time.perf_counter() - t0:.1f} s"


# -- reproducers of what the tier found --------------------------------------------------
def test_parametric_stability_counts_the_magnus_steps_a_low_omega_adds():
    # the Fourier monodromy raises its steps to 2 pi ||A|| / (0.2 omega) per mesh period:
    # 2.3 million at omega = 1e-4, which ran 333 s under the work cap of the nominal steps
    s = gd.preset("fig17").replace(mesh_stiffness=MeshStiffness.fourier([0.2]))
    t0 = time.perf_counter()
    with pytest.raises(ParameterError, match=r"`omega` down to 0.0001 needs .* sequential"):
        gd.parametric_stability(s, [1e-4], [0.1])
    with pytest.raises(ParameterError, match=r"monodromy steps exceed"):
        gd.parametric_stability(s, [1e-3, 1.0], [0.1, 0.2])
    assert time.perf_counter() - t0 < 2
    assert gd.parametric_stability(s, [0.3, 2.0], [0.1]).multipliers.shape == (2, 1, 6)


@pytest.mark.parametrize("value", ["x", 10**400, None, [0.1], 1j])
def test_with_scalar_checks_its_value(value):
    # float(value) raised ValueError / OverflowError / TypeError of its own
    for ks in (MeshStiffness.rectangular(1.5, 0.2), MeshStiffness.fourier([0.1, 0.05])):
        with pytest.raises(ParameterError, match=r"`amplitude` must be (a real number|finite)"):
            ks.with_scalar("amplitude", value)
    assert MeshStiffness.fourier([0.1]).with_scalar("amplitude", np.float32(0.25)).amplitudes \
        == (0.25,)  # fmt: skip


def test_parametric_stability_grid_of_a_huge_integer():
    # np.asarray([10**400], dtype=float) raised OverflowError, which _grid did not catch
    s = gd.preset("fig17").replace(mesh_stiffness=MeshStiffness.rectangular(1.5, 0.2))
    with pytest.raises(ParameterError, match=r"`values` must be an array of numbers"):
        gd.parametric_stability(s, [1.0], [10**400])
    with pytest.raises(ParameterError, match=r"`omega` must be an array of numbers"):
        gd.parametric_stability(s, [1.0, -(10**400)], [0.1])


def test_basin_axis_and_attractor_box_of_an_overflowing_span():
    # (-1e308, 1e308): hi - lo overflows, a RuntimeWarning of linspace / the uniform starts
    f4 = gd.preset("fig4")
    kw = {"transient": 1, "max_periods": 4, "progress": False, "workers": 1}
    with pytest.raises(ParameterError, match=r"`x` high - low must be finite"):
        gd.basins(f4, 1.15, x=("p", -1e308, 1e308, 2), y=("p_dot", -1, 1, 2), **kw)
    with pytest.raises(ParameterError, match=r"`box` p high - low must be finite"):
        gd.attractors(f4, omega=[1.1], samples=2, box={"p": (-1e308, 1e308)}, **kw)


def test_mesh_stiffness_refuses_a_field_of_the_other_form():
    # MeshStiffness("fourier", amplitudes=..., contact_ratio=1.0) kept the stray contact ratio:
    # a form equal to fourier([0.1]) that compared and hashed unequal to it
    with pytest.raises(ParameterError, match=r"`contact_ratio` is not a field of the fourier"):
        MeshStiffness("fourier", amplitudes=(0.1,), contact_ratio=1.0)
    with pytest.raises(ParameterError, match=r"`amplitudes` is not a field of the rectangular"):
        MeshStiffness("rectangular", contact_ratio=1.5, amplitude=0.2, amplitudes=[0.3])
    with pytest.raises(ParameterError, match=r"`phase` is not a field"):
        MeshStiffness("fourier", amplitudes=(0.1,), phase=np.array([1.0, 2.0]))
    assert MeshStiffness("fourier", amplitudes=(0.1,)) == MeshStiffness.fourier([0.1])
    r = MeshStiffness.rectangular(1.5, 0.2, 0.1)
    assert MeshStiffness("rectangular", contact_ratio=1.5, amplitude=0.2, phase=0.1) == r
    assert r.with_(amplitude=0.3).amplitude == 0.3 and r.with_scalar("phase", 0.5).phase == 0.5


@pytest.mark.parametrize("form", ["rectangular", "fourier"])
def test_mesh_stiffness_phase_is_bounded(form):
    # a phase of 1e300 was accepted: Omega_h t + phase lost the time, and k(t) became one
    # constant level of mean 1.73 (the stiffness's mean must be 1)
    make = {"rectangular": lambda ph: MeshStiffness.rectangular(1.5, 0.4, ph),
            "fourier": lambda ph: MeshStiffness.fourier([0.2], [ph])}[form]
    name = "phase" if form == "rectangular" else r"phases\[0\]"
    with pytest.raises(ParameterError, match=rf"`{name}` must be in \[-1e\+06, 1e\+06\]"):
        make(1e300)
    ks = make(-1e6)
    k = ks(np.linspace(0, 2 * np.pi, 4096, endpoint=False), 1.0)
    assert abs(k.mean() - 1) < 1e-3


@pytest.mark.parametrize("settings", [{}, {"transient": 2}, "fast", 3])
def test_study_settings_must_be_a_settings_object(settings):
    # sweep(..., settings={}) raised AttributeError: 'dict' object has no attribute 'to_dict'
    kw = {"settings": settings, "workers": 1, "progress": False}
    with pytest.raises(ParameterError, match=r"`settings` must be a geardyn.study.Settings"):
        gd.sweep(gd.preset("fig17"), [1.0], **kw)
    with pytest.raises(ParameterError, match=r"`settings` must be a geardyn.study.Settings"):
        gd.regime_map(gd.preset("fig17"), ("omega", [1.0]), ("Fm", [0.1]), **kw)
