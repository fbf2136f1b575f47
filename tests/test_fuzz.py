"""Property tests (Hypothesis) of the public Python API under random, often hostile, input.

Every call must end in one of three ways (issue 12):

* finite results with an ok status;
* a documented failure status (``Status``, the one family);
* a :class:`geardyn.GeardynError` whose message names one of the arguments given.

Anything else (another exception, a non-finite "ok" result) fails the test. The default tier
runs about 600 cases (derandomized: the same ones on every run); ``-m slow`` runs the same
properties over more than 10,000.
"""

from __future__ import annotations

import math

import numpy as np
from _hyp import tier
from hypothesis import strategies as st

import geardyn as gd
from geardyn import GeardynError, GearRotorSystem, Status
from geardyn.model.system import DIMENSIONLESS_PARAMETERS

# -- values ----------------------------------------------------------------------------------
#: values no numeric parameter accepts, Python's and numpy's alike
HOSTILE = st.sampled_from([
    None, "abc", "1", b"1", True, False, np.bool_(True), np.str_("1"), np.complex128(1),
    1 + 0j, [1.0], (1.0, 2.0), {}, np.array([1.0, 2.0]), object(), 10**400, -(10**400),
    2**63, math.nan, math.inf, -math.inf, np.float64("nan"),
])  # fmt: skip
NUMERIC_EDGE = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.sampled_from([0, 0.0, -0.0, 1e-320, 1e-300, 1e300, np.float64(0.5), np.int64(3),
                     np.float32(2.0), np.int8(-1), 2.5, 3.0]),  # fmt: skip
)


def anything(good):
    """Mostly ``good`` values, sometimes hostile or extreme ones."""
    return st.one_of(good, good, good, good, good, good, NUMERIC_EDGE, HOSTILE)


def typical(lo, hi):
    return st.floats(min_value=lo, max_value=hi, allow_nan=False)


PARAM_GOOD = {
    **{k: typical(0.05, 3.0) for k in ("kappa11", "kappa22", "kappa13", "kappa23")},
    **{k: typical(0.0, 0.1) for k in ("zeta11", "zeta22", "zeta13", "zeta23", "zeta33")},
    "Fm": typical(-1.0, 2.0), "Fah": typical(0.0, 1.0), "FaT": typical(0.0, 0.5),
    "Fb1": typical(-0.3, 0.3), "Fb2": typical(-0.3, 0.3), "bh": typical(0.0, 2.0),
    "bb1": typical(0.0, 1.0), "bb2": typical(0.0, 1.0), "phi_h": typical(-7, 7),
    "phi_T": typical(-7, 7),
}  # fmt: skip
OTHER_GOOD = {
    "bearing": st.sampled_from(["A", "B", "roller", "ball", "C", 3, None]),
    "clamp": st.sampled_from([(), ("y_g1",), ("y_g1", "y_g2"), "y_g1", ("p",), 5, [None]]),
}


@st.composite
def system_kwargs(draw, hostile=True):
    names = draw(st.lists(st.sampled_from(DIMENSIONLESS_PARAMETERS + tuple(OTHER_GOOD)),
                          max_size=6, unique=True))  # fmt: skip
    kw = {}
    for n in names:
        good = PARAM_GOOD[n] if n in PARAM_GOOD else OTHER_GOOD[n]
        kw[n] = draw(anything(good) if hostile else good)
    return kw


def expect(call, names):
    """Run ``call``; a GeardynError must name one of ``names``; returns the result or None."""
    try:
        return call()
    except GeardynError as exc:
        msg = str(exc)
        assert any(f"`{n}`" in msg or f"{n}=" in msg for n in names), msg
        return None


def finite(*arrays) -> bool:
    return all(np.all(np.isfinite(np.asarray(a, dtype=complex))) for a in arrays)


def check_trajectory(tr):
    assert isinstance(tr, gd.Trajectory)
    assert tr.status in Status and tr.message
    if tr.ok:
        assert finite(tr.poincare, tr.final_state, tr.dense)
        assert tr.n_periods == tr.settings["periods"]


FUZZ_SYSTEM_NAMES = (*DIMENSIONLESS_PARAMETERS, *OTHER_GOOD, "bb", "name")


# -- constructors ----------------------------------------------------------------------------
def _constructors(data):
    kw = data.draw(system_kwargs())
    how = data.draw(st.sampled_from(["init", "dimensionless", "replace"]))
    make = {
        "init": lambda: GearRotorSystem(**kw),
        "dimensionless": lambda: GearRotorSystem.from_dimensionless(**kw),
        "replace": lambda: gd.preset("fig17").replace(**kw),
    }[how]
    s = expect(make, FUZZ_SYSTEM_NAMES)
    if s is not None:
        assert all(math.isfinite(getattr(s, k)) for k in DIMENSIONLESS_PARAMETERS)
        assert s.n_dof in (1, 2, 3)


PHYS_GOOD = dict(m_g1=1.0, m_g2=1.0, I_g1=8e-4, I_g2=8e-4, d_g1=0.08, d_g2=0.08, k_h=2e8,
                 k_hat=1.0, backlash=2e-4)  # fmt: skip


def _physical(data):
    kw = dict(PHYS_GOOD)
    for name in data.draw(st.lists(st.sampled_from(sorted(PHYS_GOOD) + ["T_mean", "e_amp",
                                                                        "clearance1"]),
                                   max_size=3, unique=True)):  # fmt: skip
        kw[name] = data.draw(anything(st.floats(1e-6, 1e9)))
    s = expect(lambda: GearRotorSystem.from_physical(**kw), (*kw, "b_c", "k_b1",
                                                              *DIMENSIONLESS_PARAMETERS))
    if s is not None:  # (a sequence e_amp gives a multi-harmonic Fah, issue 15)
        assert all(math.isfinite(v) for k in DIMENSIONLESS_PARAMETERS
                   for v in np.ravel(getattr(s, k)))  # fmt: skip


test_constructors = tier(200)(_constructors)
test_constructors_slow = tier(4000, slow=True)(_constructors)
test_from_physical = tier(60)(_physical)
test_from_physical_slow = tier(1000, slow=True)(_physical)


# -- simulate --------------------------------------------------------------------------------
BASES = {
    "fig17": gd.preset("fig17"),
    "fig4": gd.preset("fig4"),
    "roller": gd.preset("fig17").replace(bearing="roller", bb1=0.5, bb2=0.5),
    "sdof": GearRotorSystem.from_dimensionless(clamp=("y_g1", "y_g2"), bh=1.0, Fm=0.1,
                                               Fah=0.2),  # fmt: skip
}
OMEGA_GOOD = st.one_of(typical(0.2, 3.0), typical(0.2, 3.0), st.sampled_from([1e-4, 1e4, 50.0]))


@st.composite
def simulate_kwargs(draw):
    base = draw(st.sampled_from(sorted(BASES)))
    system = BASES[base]
    ns = 2 * system.n_dof
    method = draw(st.sampled_from(["auto", "exact", "rk"]))
    long = method != "rk" or base != "roller"
    kw = {"periods": draw(st.integers(1, 8 if long else 2)), "transient": 0}
    pool = {
        "transient": st.integers(0, 20 if long else 4),
        "y0": st.one_of(st.lists(typical(-3, 3), min_size=ns, max_size=ns),
                        st.just([1e300] * ns), st.just("abc"), st.just([1.0])),
        "save": st.sampled_from([0, 4, 16, np.int64(8), 10**12, -1, 2.5]),
        "tangent": st.sampled_from([True, False, np.bool_(True)]),
        "rtol": typical(1e-12, 1e-3), "atol": typical(1e-14, 1e-6),
        "max_events": st.integers(1, 10**6), "chatter": st.integers(1, 10**4),
        "omega_T": OMEGA_GOOD, "max_steps": st.integers(1, 10**6),
    }  # fmt: skip
    for name in draw(st.lists(st.sampled_from(sorted(pool)), max_size=4, unique=True)):
        kw[name] = draw(anything(pool[name]))
    if draw(st.integers(0, 9)) == 0:
        kw["periods"] = draw(anything(st.integers(1, 3)))
    omega = draw(anything(OMEGA_GOOD))
    return system, omega, method, kw


def _simulate(data):
    system, omega, method, kw = data.draw(simulate_kwargs())
    tr = expect(lambda: gd.simulate(system, omega, method=method, throw=False, **kw),
                ("omega", "method", *kw, "per_period", "samples"))  # fmt: skip
    if tr is not None:
        check_trajectory(tr)
        if tr.ok and data.draw(st.booleans()):
            ss = expect(lambda: gd.classify(tr), ())
            assert ss.kind in (*gd.CLASSES, "undetermined")


test_simulate = tier(150)(_simulate)
test_simulate_slow = tier(3000, slow=True)(_simulate)


# -- classify --------------------------------------------------------------------------------
_TRAJ = {}


def _trajectory(key):
    if key not in _TRAJ:
        s, w, kw = {"p2": ("fig17", 1.48, {"save": 16}), "chaos": ("fig17", 1.40, {}),
                    "short": ("fig4", 0.6, {"save": 8}),
                    "failed": ("fig17", 1.4, {"method": "rk", "max_steps": 10})}[key]  # fmt: skip
        _TRAJ[key] = gd.simulate(gd.preset(s), w, periods=24, transient=20, throw=False, **kw)
    return _TRAJ[key]


def _classify(data):
    target = data.draw(st.sampled_from(["p2", "chaos", "short", "failed", "hostile"]))
    tr = data.draw(HOSTILE) if target == "hostile" else _trajectory(target)
    pool = {"tol": typical(1e-8, 1e-2), "distortion_tol": typical(1e-3, 0.5),
            "lyapunov_tol": typical(1e-3, 0.1), "max_period": st.integers(1, 64)}  # fmt: skip
    kw = {n: data.draw(anything(pool[n]))
          for n in data.draw(st.lists(st.sampled_from(sorted(pool)), max_size=3, unique=True))}
    ss = expect(lambda: gd.classify(tr, **kw), ("trajectory", *kw))
    if ss is not None:
        assert ss.kind in (*gd.CLASSES, "undetermined") and ss.reason


test_classify = tier(60)(_classify)
test_classify_slow = tier(1000, slow=True)(_classify)


# -- sweep (tiny) ----------------------------------------------------------------------------
def _sweep(data):
    lo = data.draw(typical(0.3, 2.0))
    omega = data.draw(st.one_of(st.just([lo, lo + 0.05]), HOSTILE, st.just([lo, math.nan])))
    kw = {"transient": data.draw(st.integers(0, 20)), "periods": data.draw(st.integers(1, 8)),
          "per_period": data.draw(st.sampled_from([8, 16])),
          "direction": data.draw(st.sampled_from(["up", "down", "both", "sideways"]))}
    sw = expect(lambda: gd.sweep(gd.preset("fig17"), omega, workers=1, progress=False, **kw),
                ("omega", *kw))  # fmt: skip
    if sw is not None:
        assert isinstance(sw, gd.Sweep)


test_sweep = tier(12)(_sweep)
test_sweep_slow = tier(200, slow=True)(_sweep)


# -- shoot, solve_hb, continue_branch --------------------------------------------------------
def _shoot(data):
    system = data.draw(st.sampled_from([BASES["fig17"], BASES["sdof"], None, "fig17"]))
    pool = {"period": st.integers(1, 2), "tol": typical(1e-12, 1e-6),
            "max_iter": st.integers(1, 6), "transient": st.integers(1, 20),
            "method": st.sampled_from(["auto", "rk", "euler"])}  # fmt: skip
    kw = {"transient": 20, "max_iter": 4}
    for n in data.draw(st.lists(st.sampled_from(sorted(pool)), max_size=3, unique=True)):
        kw[n] = data.draw(anything(pool[n]))
    if isinstance(kw.get("method"), str) and kw["method"] == "rk" or system is BASES["sdof"]:
        kw["max_iter"], kw["transient"] = 2, 5
    omega = data.draw(anything(typical(0.8, 1.6)))
    orbit = expect(lambda: gd.shoot(system, omega, throw=False, **kw),
                   ("system", "omega", *kw))  # fmt: skip
    if orbit is not None:
        assert orbit.status in Status
        if orbit.ok:
            assert finite(orbit.y0, orbit.multipliers)
            assert orbit.residual_norm <= kw.get("tol", 1e-10) * 10


def _solve_hb(data):
    system = data.draw(st.sampled_from([BASES["fig17"], BASES["sdof"], BASES["roller"], None,
                                        "fig17"]))  # fmt: skip
    pool = {"harmonics": st.integers(1, 9), "subharmonic": st.integers(1, 2),
            "tol": typical(1e-12, 1e-6), "max_iter": st.integers(1, 30),
            "aft": st.sampled_from(["auto", "exact", "sampled", "magic"]),
            "n_time": st.sampled_from([None, 256, 512]),
            "y0": st.sampled_from([None, "abc", [[0.0]], np.zeros(3)])}  # fmt: skip
    kw = {"harmonics": 3}
    for n in data.draw(st.lists(st.sampled_from(sorted(pool)), max_size=3, unique=True)):
        kw[n] = data.draw(anything(pool[n]))
    omega = data.draw(anything(typical(0.5, 2.0)))
    sol = expect(lambda: gd.solve_hb(system, omega, throw=False, **kw),
                 ("system", "omega", *kw))  # fmt: skip
    if sol is not None:
        assert sol.status in Status
        if sol.ok:
            assert finite(sol.coefficients) and sol.residual_norm <= kw.get("tol", 1e-10) * 10


_START = {}


def _start():
    if not _START:
        s = GearRotorSystem.from_dimensionless(Fah=0.1, Fm=0.5, bh=1.0)
        _START["hb"] = gd.solve_hb(s, 0.9, harmonics=3)
    return _START["hb"]


def _continue(data):
    start = data.draw(st.sampled_from(["hb", "hb", "hb", None, 3]))
    start = _start() if start == "hb" else start
    parameter = data.draw(st.sampled_from(["omega", "omega", "Fm", "kappa99", 3]))
    stop = data.draw(anything(typical(0.85, 0.95)))
    pool = {"step": typical(0.005, 0.05), "max_points": st.integers(2, 6),
            "tol": typical(1e-10, 1e-6), "max_iter": st.integers(1, 8),
            "max_step": typical(0.01, 0.05), "min_step": typical(1e-8, 1e-4),
            "bounds": st.sampled_from([(0.8, 1.0), (0.8, math.nan), "ab", (1,)])}  # fmt: skip
    kw = {"max_points": 4, "stability": False, "detect": False}
    for n in data.draw(st.lists(st.sampled_from(sorted(pool)), max_size=3, unique=True)):
        kw[n] = data.draw(anything(pool[n]))
    br = expect(lambda: gd.continue_branch(start, parameter, stop, **kw),
                ("start", "parameter", "stop", "min_step", "start point", *kw))  # fmt: skip
    if br is not None:
        assert br.status in Status and finite(br.values, br.states)
        assert len(br) <= kw["max_points"] if isinstance(kw["max_points"], int) else True


test_shoot = tier(50)(_shoot)
test_shoot_slow = tier(800, slow=True)(_shoot)
test_solve_hb = tier(50)(_solve_hb)
test_solve_hb_slow = tier(800, slow=True)(_solve_hb)
test_continue_branch = tier(20)(_continue)
test_continue_branch_slow = tier(300, slow=True)(_continue)
