"""What a new user meets in the first hour (issue "A fresh machine and the first hour"): one
class per motion whatever the window, steady-state defaults shared by every entry point, a
window that has not settled said so, SI frequencies both ways."""

from __future__ import annotations

import inspect
import json
import math
import re
import warnings
from types import SimpleNamespace

import numpy as np
import pytest
from click.testing import CliRunner

import geardyn as gd
from geardyn._defaults import POINT_PERIODS, STEADY_TRANSIENT, SWEEP_PERIODS
from geardyn.analysis.classify import classify_samples, deciding_window
from geardyn.cli import main

FIG17 = gd.preset("fig17")


# -- one class per motion ----------------------------------------------------------------------
@pytest.mark.parametrize("transient", [300, 1000])
@pytest.mark.parametrize("periods", [128, 256, 512, 1024])
def test_fig17_at_1_40_is_never_quasi_periodic(transient, periods):
    """Fig. 17 at 1.40 (chaos, lambda ~ 0.13 per period): chaotic, or undetermined with the
    window that would decide; never quasi-periodic, and never a label against its evidence."""
    tr = gd.simulate(FIG17, 1.40, periods=periods, transient=transient, save=64, tangent=True)
    st = gd.classify(tr)
    assert st.kind in ("chaotic", "undetermined"), (st.kind, st.reason)
    assert st.lyapunov > 0 and st.broadband > 0.02  # the evidence: positive, broadband
    if st.kind == "undetermined":
        m = re.search(r"`periods=(\d+)`\) would decide", st.reason)
        assert m, st.reason
        n = int(m.group(1))
        assert n > periods
        # the window it names does decide (chaotic) on the same start
        longer = gd.simulate(FIG17, 1.40, periods=n, transient=transient)
        assert gd.classify(longer).kind == "chaotic"
    if periods >= 512:  # the zero band (< 0.06) is far below lambda
        assert st.kind == "chaotic", st.reason


def test_positive_exponent_inside_the_band_with_broadband_spectrum_is_undetermined():
    """The reported contradiction, on arrays: lambda 0.125 +- 0.044 over 128 periods (zero
    band 0.132) with a broadband spectrum was labelled quasi-periodic."""
    rng = np.random.default_rng(1)
    x = rng.standard_normal((128, 6))  # broadband: no line
    dense = rng.standard_normal((128 * 16, 6))
    ly = SimpleNamespace(exponent=0.125, stderr=0.0441)
    st = classify_samples(x, dense=dense, per_period=16, lyapunov_exponent=ly, columns=range(3))
    assert st.kind == "undetermined" and "would decide" in st.reason
    # significant: chaotic; a zero exponent with that broadband spectrum is not quasi-periodic
    ly2 = SimpleNamespace(exponent=0.3, stderr=0.01)
    assert classify_samples(x, dense=dense, per_period=16, lyapunov_exponent=ly2,
                            columns=range(3)).kind == "chaotic"  # fmt: skip
    ly0 = SimpleNamespace(exponent=0.0, stderr=0.001)
    st0 = classify_samples(x, dense=dense, per_period=16, lyapunov_exponent=ly0, columns=range(3))
    assert st0.kind == "undetermined" and "not a discrete one" in st0.reason


def test_quasi_periodic_needs_a_discrete_spectrum():
    t = np.arange(4096) / 32.0
    w2 = 2 * np.pi * (math.sqrt(5) - 1) / 2
    sig = np.column_stack([np.sin(2 * np.pi * t) + 0.5 * np.sin(w2 * t)] * 3)
    pc = sig[::32]
    ly0 = SimpleNamespace(exponent=0.001, stderr=0.001)
    st = classify_samples(pc, dense=sig, per_period=32, lyapunov_exponent=ly0, columns=range(3))
    assert st.kind == "quasi-periodic" and st.broadband < 0.002


def test_deciding_window():
    # 0.125 +- 0.0441 over 128: the 3-stderr band falls below 0.125 after 143 periods (x1.5)
    assert deciding_window(0.125, 0.0441, 128) == 256
    assert deciding_window(0.005, 0.001, 128) is None  # at or below lyapunov_tol: no window
    n = deciding_window(0.05, 0.0, 64)
    assert 2 * math.log(n) / n < 0.05 and n % 64 == 0


def test_same_point_same_class_through_api_cli_and_explorer():
    """The API, the CLI and the explorer's point view at their shared defaults give one
    label for the Fig. 17 point at 1.40."""
    api = gd.classify(gd.simulate(FIG17, 1.40))
    r = CliRunner().invoke(main, ["simulate", "fig17", "--omega", "1.40", "--json"])
    assert r.exit_code == 0, r.output
    cli = json.loads(r.output[r.output.index("{"):])["class"]
    with warnings.catch_warnings():  # (starlette >= 1.x would rather have httpx2)
        warnings.filterwarnings("ignore", message="Using `httpx` with `starlette.testclient`")
        from starlette.testclient import TestClient

    from geardyn.web import create_app

    with TestClient(create_app(warmup=False), base_url="http://127.0.0.1:8765") as c:
        web = c.post("/api/simulate", json={"preset": "fig17", "omega": 1.40}).json()["class"]
    assert api.kind == cli["kind"] == web["kind"] == "chaotic"
    assert api.lyapunov == pytest.approx(cli["lyapunov"], rel=1e-12)
    assert api.lyapunov == pytest.approx(web["lyapunov"], rel=1e-12)


# -- defaults a user can trust ------------------------------------------------------------------
def test_one_steady_state_default_everywhere():
    sig = inspect.signature(gd.simulate).parameters
    assert sig["periods"].default == POINT_PERIODS and sig["transient"].default == STEADY_TRANSIENT
    for f in (gd.sweep, gd.regime_map):
        p = inspect.signature(f).parameters
        assert p["transient"].default == STEADY_TRANSIENT and p["periods"].default == SWEEP_PERIODS
    opts = {o.name: o.default for o in main.commands["simulate"].params}
    assert opts["transient"] == STEADY_TRANSIENT and opts["periods"] == POINT_PERIODS
    from geardyn.web.api import _settings

    assert _settings({})["transient"] == STEADY_TRANSIENT
    assert _settings({})["periods"] == POINT_PERIODS
    tr = gd.simulate(FIG17, 1.30)  # no TypeError: periods has a default
    assert tr.n_periods == POINT_PERIODS and tr.t0 == pytest.approx(STEADY_TRANSIENT * tr.T)


def test_unsettled_window_is_said_not_silent():
    """Fig. 17 at 1.30 from rest: the first periods carry the start-up transient; measures
    warn naming `transient`, classify says so; after the default transient both are quiet."""
    raw = gd.simulate(FIG17, 1.30, periods=200, transient=0)
    with pytest.warns(gd.UnsettledWarning, match="increase `transient`"):
        m = gd.measures(raw)
    assert m.settled is False and "transient" in m.note
    st = gd.classify(raw)
    assert st.settled is False and "`transient`" in st.reason
    quiet = gd.classify(raw, check_settled=False)  # (what a sweep point asks for)
    assert quiet.settled is None and "not settled" not in quiet.reason and quiet.kind == st.kind
    steady = gd.simulate(FIG17, 1.30, periods=200)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        m2 = gd.measures(steady)
    assert m2.settled is True and gd.classify(steady).settled is True
    # the transient-polluted amplitude is the larger one (what the user must not take)
    assert m["p_a"] > 1.2 * m2["p_a"]


def test_cli_simulate_warns_on_an_unsettled_window():
    r = CliRunner().invoke(main, ["simulate", "fig17", "--omega", "1.30", "--transient", "0"])
    assert r.exit_code == 0, r.output
    assert "has not settled" in r.output and "--transient" in r.output


# -- SI both ways ------------------------------------------------------------------------------
def test_rpm_and_hz_to_omega_and_back():
    sc = gd.PhysicalScale(omega_n=2000.0, teeth=25)
    w = np.array([0.3, 1.0, 1.4])
    assert np.allclose(sc.omega_from_hz(sc.frequency_hz(w)), w, rtol=1e-15)
    assert np.allclose(sc.omega_from_rpm(sc.rpm(w)), w, rtol=1e-15)
    # 1200 rpm x 25 teeth = 500 Hz mesh frequency = 2 pi 500 / 2000
    assert sc.omega_from_rpm(1200.0) == pytest.approx(2 * math.pi * 500 / 2000, rel=1e-15)
    s = FIG17.replace(scale=sc)
    assert s.omega_from_rpm(1200.0) == sc.omega_from_rpm(1200.0)
    assert s.rpm(s.omega_from_hz(500.0)) == pytest.approx(1200.0, rel=1e-15)
    with pytest.raises(gd.MissingScaleError, match="physical scale"):
        FIG17.replace(scale=None).omega_from_rpm(1000.0)
    with pytest.raises(gd.MissingScaleError, match="`teeth`"):
        gd.PhysicalScale(omega_n=2000.0).omega_from_rpm(1000.0)
    with pytest.raises(gd.ParameterError, match="`rpm` must be finite and >= 0"):
        sc.omega_from_rpm(-5.0)
    with pytest.raises(gd.ParameterError, match="`f` must be a number"):
        sc.omega_from_hz("fast")


def test_processes_from_standard_input_is_one_line(tmp_path):
    """`python - < script.py` with executor="processes": spawned workers cannot re-import a
    main script read from standard input; one line naming `executor`, not BrokenProcessPool."""
    import os
    import subprocess
    import sys

    script = ("import geardyn as gd\n"
              "try:\n"
              "    gd.sweep(gd.preset('fig6a'), omega=[0.4, 0.5], executor='processes', "
              "workers=2, progress=False, periods=8, transient=10)\n"
              "except gd.ParameterError as e:\n"
              "    print('refused:', e)\n")  # fmt: skip
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    r = subprocess.run([sys.executable, "-"], input=script, capture_output=True, text=True,
                       timeout=120, env=env, cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "refused: `executor`='processes' cannot run from a script that is not a file" in r.stdout
    assert "BrokenProcessPool" not in r.stderr


def test_one_compiled_exact_kernel_for_every_caller():
    """The exact kernel is one Numba specialization whoever calls it: a system fresh or
    unpickled (its core arrays writable after the round trip), the default and the lean
    call, a mesh stiffness, the basin driver. Two types (a read-only and a writable array)
    meant a second compile of the whole kernel (25 s in the paper's cold run)."""
    import pickle

    from geardyn.integrate import exact

    s = gd.preset("fig17")
    gd.simulate(s, 1.4, periods=2, transient=0)
    again = pickle.loads(pickle.dumps(s))
    gd.simulate(again, 1.4, periods=2, transient=0, save=None, tangent=False)
    gd.simulate(gd.preset("mesh-3dof-rectangular"), 1.0, periods=2, transient=0)
    gd.basins(gd.preset("fig4"), 0.6, x=("y_g2", -1, 1, 2), y=("p", -1, 1, 2), workers=1,
              progress=False, transient=2, max_periods=8)  # fmt: skip
    assert len(exact._kernel.signatures) == 1, exact._kernel.signatures
