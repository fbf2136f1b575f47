"""Issue 23 item 5a, readable engines: the exact solver is a package split by numerical
concern whose closed form of a segment is one named tuple, the RK kernel takes named
tables, both keep their import paths, and their kernels load from Numba's cache in a second
process."""

from __future__ import annotations

import inspect
import os
import subprocess
import sys

import numpy as np
import pytest

import geardyn as gd
from geardyn.integrate import exact, rk
from geardyn.integrate._common import Job
from geardyn.integrate.exact import segment, tables
from geardyn.integrate.simulate import forcing_period
from geardyn.model.core import core_arrays

OMEGA = 1.4


def test_the_old_import_paths_still_work():
    """Names other modules (simulate, basins, warm-up, tests) import from the two back ends."""
    for name in ("prepare", "applicable", "regimes", "compiled_inputs", "kernel",
                 "Control", "Outputs", "_kernel", "_kernel_tables", "_eigen_tables",
                 "_core_key"):  # fmt: skip
        assert hasattr(exact, name), name
    assert exact.kernel is exact._kernel
    # the stroboscopic map is the one caller of the kernel: the old driver is gone
    assert not hasattr(exact, "run")
    assert callable(rk.run) and hasattr(rk, "_kernel")


def test_exact_is_split_by_numerical_concern():
    import geardyn.integrate.exact as pkg

    assert hasattr(pkg, "__path__")  # a package
    for mod in ("tables", "segment", "events", "roots", "loop"):
        assert f"geardyn.integrate.exact.{mod}" in sys.modules, mod


def test_a_segment_is_one_named_tuple():
    assert segment.Segment._fields == ("r", "m", "tau_s", "Mt", "VW", "Z", "om_h", "psi_h",
                                       "om_T", "psi_T", "xh")  # fmt: skip
    # every evaluation of the closed form takes the segment, not its 11 parts
    for f in (segment._state, segment._jet, segment._start_segment, segment._to_state):
        assert list(inspect.signature(f.py_func).parameters)[0] == "seg", f


def _segment(system, tau_s, psi_h, psi_T):
    core = core_arrays(system)
    tab, problem = exact.prepare(core, OMEGA, OMEGA)
    assert problem == ""
    T = forcing_period(system, OMEGA, OMEGA)
    job = Job(omega_h=OMEGA, omega_T=OMEGA, T=T, x0=np.zeros(2 * core.n), n_transient=0,
              n_periods=1, n_dense=0, max_events=1000, max_log=10, chatter=100,
              tangent=False, rtol=1e-9, atol=1e-12, h0=0.0, max_steps=1000)  # fmt: skip
    kt = tables._kernel_tables(core, job, tab)
    ns = 2 * core.n
    r = int(np.argmax(kt.nm))  # (a regime that exists)
    Z = np.zeros((tables._NZ, ns), np.complex128)
    xh = np.zeros((2, 0))
    seg = segment.Segment(r, int(kt.nm[r]), tau_s, kt.Mt, kt.VW, Z, kt.om_h, psi_h, kt.om_T,
                          psi_T, xh)  # fmt: skip
    return seg, kt, ns


def test_the_segment_closed_form_starts_at_its_state_and_solves_the_ode():
    """x(tau_s) is the state the segment was formed from; d x / d tau from the jet is the
    regime's right-hand side A_r x + c_r + g sin(...) at a later time (eq. (3a))."""
    seg, kt, ns = _segment(gd.preset("fig17"), 0.3, 0.2, 0.5)
    x0 = np.random.default_rng(1).normal(size=ns)
    Eh, ET = segment._phasors(seg, seg.tau_s)
    segment._start_segment(seg, x0, Eh, ET)
    x = np.zeros(ns)
    segment._state(seg, seg.tau_s, x)
    assert np.abs(x - x0).max() <= 1e-12 * (1.0 + np.abs(x0).max())
    tau = seg.tau_s + 0.7
    segment._state(seg, tau, x)
    segment._jet(seg, tau)
    rate = np.array([segment._jet_row(seg, i, 1) for i in range(ns)])
    xd = np.zeros(ns)
    sh = np.sin(seg.om_h * tau + seg.psi_h)
    sT = np.sin(seg.om_T * tau + seg.psi_T)
    segment._rate(seg, x, kt.Ac, kt.G, sh, sT, xd, tau)
    assert np.abs(rate - xd).max() <= 1e-10 * (1.0 + np.abs(xd).max())
    pos = np.array([segment._jet_row(seg, i, 0) for i in range(ns)])
    assert np.abs(pos - x).max() <= 1e-12 * (1.0 + np.abs(x).max())


def test_the_rk_kernel_takes_named_tables():
    assert list(inspect.signature(rk._kernel.py_func).parameters) == [
        "Mo", "hz", "cf", "frc", "ctl", "tb", "out", "x0"]  # fmt: skip
    assert "max_steps" in rk._Control._fields and "jac" in rk._Out._fields
    assert rk._TABLEAU.A.shape == (16, 16)


@pytest.mark.parametrize("method", ["exact", "rk"])
def test_a_second_process_loads_the_kernel_from_the_cache(method):
    """The package split keeps Numba's disk cache working: after a run here (a compile or a
    load), a fresh interpreter loads the kernel (cache hits, no miss)."""
    gd.simulate(gd.preset("fig17"), OMEGA, periods=4, method=method)
    code = (
        "import geardyn as gd\n"
        "from geardyn.integrate import exact, rk\n"
        f"gd.simulate(gd.preset('fig17'), {OMEGA}, periods=4, method='{method}')\n"
        f"st = {'exact' if method == 'exact' else 'rk'}._kernel.stats\n"
        "print(sum(st.cache_hits.values()), sum(st.cache_misses.values()))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=dict(os.environ), timeout=600, check=True)  # fmt: skip
    hits, misses = map(int, out.stdout.split()[-2:])
    assert hits >= 1 and misses == 0, out.stdout + out.stderr
