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
The default tier runs 700 cases (derandomized: the same ones on every run), in about
10 s once Numba's cache is warm; ``-m slow`` runs the same properties over 11,500. The
plain tests at the end are the reproducers of what the tier found.
"""

from __future__ import annotations

import math
import re
import time
import warnings

import numpy as np
import pytest
from _hyp import tier
from click.testing import CliRunner
from hypothesis import strategies as st
from test_fuzz import HOSTILE, NUMERIC_EDGE, anything, check_trajectory, finite, typical

import geardyn as gd
from geardyn import GeardynError, GeardynWarning, MeshStiffness, ParameterError
from geardyn.cli import main

#: every case (one call of the API, or one command) ends within this many seconds
CASE_S = 10.0


def named(msg: str, names) -> bool:
    """Whether ``msg`` names one of ``names``: as a backquoted field (``amplitudes[0]``,
    ```box p high``` count for ``amplitudes`` and ``box``), as ``name=``, or, for a name
    with a space in it, as that phrase."""
    heads = {re.split(r"[\[ =.]", t, maxsplit=1)[0] for t in re.findall(r"`([^`]+)`", msg)}
    return any(n in heads or f"{n}=" in msg or (" " in n and n in msg) for n in names)


def expect(call, names):
    """Run ``call`` within ``CASE_S`` s; a GeardynError must name one of ``names`` (or a
    TypeError be Python's unexpected keyword argument); returns the result or None.
    Geardyn's own warnings (an unsettled window) are documented
    outcomes; any other warning is an error (the suite's ``filterwarnings``)."""
    t0 = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", GeardynWarning)
            return call()
    except GeardynError as exc:
        assert named(str(exc), names), str(exc)
        return None
    except TypeError as exc:  # Python's own refusal of a misspelt keyword (no **kwargs)
        if "got an unexpected keyword argument" not in str(exc):
            raise
        return None
    finally:
        assert time.perf_counter() - t0 < CASE_S, f"a case ran {time.perf_counter() - t0:.1f} s"



def one_of_or(good, *extra):
    """``good`` mostly; sometimes a value of ``extra`` (sampled) or a hostile one."""
    return st.one_of(good, good, good, st.sampled_from(extra), HOSTILE) if extra else \
        anything(good)  # fmt: skip


#: sizes, counts and periods that are wrong, never large and valid (a valid 10**7 would hang)
BAD_SIZE = st.sampled_from([-1, 0, 2.5, 10**12, 2**63, 10**400, "3", None, math.nan, math.inf,
                            np.int64(-3), True, [2], np.float64(1.5)])  # fmt: skip


def sized(lo, hi):
    return st.one_of(st.integers(lo, hi), st.integers(lo, hi), st.integers(lo, hi), BAD_SIZE)


#: lists of numbers, and the other shapes a sequence argument meets
def sequences(good, max_size=4):
    return st.one_of(
        st.lists(good, min_size=1, max_size=max_size),
        st.lists(good, min_size=1, max_size=max_size),
        st.lists(good, min_size=1, max_size=max_size),
        st.lists(good, min_size=1, max_size=max_size),
        st.lists(good, min_size=1, max_size=max_size).map(tuple),
        st.lists(good, min_size=1, max_size=max_size).map(np.array),
        st.lists(anything(good), max_size=max_size),
        st.lists(st.lists(good, max_size=2), max_size=3),  # nested
        st.integers(0, 70).map(lambda n: [0.01] * n),  # lengths about the 64-harmonic cap
        good, HOSTILE,
    )


# -- mesh stiffness forms -----------------------------------------------------------------
CR = st.one_of(typical(1.0, 2.0), typical(1.0, 2.0),
               st.sampled_from([1.001, 1.999, 1.0, 2.0, 1.0005, 1.9995]))
AMP = st.one_of(typical(0.0, 0.9), typical(0.0, 0.9),
                st.sampled_from([0.0, 1.0, 1.99, 2.0, 10.0, 10.5, 1e-300]))
PHASE = st.one_of(typical(-5.0, 5.0), st.sampled_from([0.0, 1e6, -1e6, 1e16, -1e300, 0.999999]))
FOURIER_AMP = st.one_of(typical(0.0, 0.4), st.sampled_from([0.0, 0.5, 1.0, 1e-300]))


def mostly(good):
    """``good`` nine times in ten, else an extreme or hostile value."""
    return st.one_of(*[good] * 18, NUMERIC_EDGE, HOSTILE)


@st.composite
def stiffness_call(draw):
    """(a call building a MeshStiffness, the names its message may give)."""
    how = draw(st.sampled_from(["rectangular", "fourier", "kind", "with_", "with_scalar"]))
    if how == "rectangular":
        args = [draw(mostly(CR)), draw(mostly(AMP))]
        if draw(st.booleans()):
            args.append(draw(mostly(PHASE)))
        return (lambda: MeshStiffness.rectangular(*args)), ("contact_ratio", "amplitude", "phase")
    if how == "fourier":
        amps = draw(sequences(FOURIER_AMP))
        phases = draw(st.one_of(st.none(), sequences(PHASE)))
        return (lambda: MeshStiffness.fourier(amps, phases)), ("amplitudes", "phases")
    if how == "kind":
        kind = draw(st.sampled_from(["fourier", "rectangular", "Fourier", "", 3, None]))
        kw = {k: draw(v) for k, v in (("amplitudes", sequences(FOURIER_AMP)),
                                      ("contact_ratio", mostly(CR)),
                                      ("amplitude", mostly(AMP))) if draw(st.booleans())}
        return (lambda: MeshStiffness(kind, **kw)), ("kind", "amplitudes", "phases", *kw,
                                                     "contact_ratio", "amplitude", "phase")
    base = draw(st.sampled_from([MeshStiffness.rectangular(1.5, 0.3, 0.25),
                                 MeshStiffness.fourier([0.2, 0.05], [0.0, 1.0])]))
    if how == "with_":
        key = draw(st.sampled_from(["amplitude", "contact_ratio", "phase", "amplitudes",
                                    "phases", "kind", "bogus"]))
        value = draw(st.one_of(mostly(AMP), sequences(FOURIER_AMP)))
        return (lambda: base.with_(**{key: value})), (key, "amplitudes", "phases")
    name = draw(st.sampled_from(["amplitude", "phase", "contact_ratio", "amplitudes", 3, ""]))
    value = draw(mostly(AMP))
    return (lambda: base.with_scalar(name, value)), (str(name), "amplitudes", "phases", "has no `")


def check_stiffness(ks):
    assert isinstance(ks, MeshStiffness) and ks.kind in ("fourier", "rectangular")
    assert ks.minimum() > 0.0
    k = ks(np.linspace(0.0, 20.0, 257), 1.3)
    assert np.all(np.isfinite(k)) and np.all(k > 0.0)
    mean = float(ks(np.linspace(0, 2 * np.pi, 4096, endpoint=False), 1.0).mean())
    assert abs(mean - 1) < 1e-9 + 2 * ks.amplitude / 4096  # (rectangular: a grid's error)
    sw = ks.switch_times(0.0, 10.0, 1.3)
    assert sw.size <= 8 and np.all(np.diff(sw) >= 0)
    assert getattr(MeshStiffness, ks.kind)(**{k: v for k, v in ks.to_dict().items()
                                              if k != "kind"}) == ks  # fmt: skip
    assert hash(ks) == hash(ks.with_()) and ks.describe()


def _stiffness(data):
    call, names = data.draw(stiffness_call())
    ks = expect(call, names)
    if ks is not None:
        check_stiffness(ks)


test_stiffness_forms = tier(200)(_stiffness)
test_stiffness_forms_slow = tier(4000, slow=True)(_stiffness)

# -- systems carrying them through simulate ------------------------------------------------
SDOF = gd.GearRotorSystem.from_dimensionless(clamp=("y_g1", "y_g2"), bh=1.0, Fm=0.1, Fah=0.2)
BASES = {"fig17": gd.preset("fig17"), "fig4": gd.preset("fig4"), "sdof": SDOF}
GOOD_FORMS = st.one_of(
    st.builds(MeshStiffness.rectangular, typical(1.05, 1.95), typical(0.0, 0.8),
              typical(-5.0, 5.0)),
    st.builds(MeshStiffness.fourier, st.lists(typical(0.0, 0.3), min_size=1, max_size=3)),
    st.none(),
)
OMEGA = st.one_of(typical(0.3, 3.0), typical(0.3, 3.0), st.sampled_from([1e-4, 1e4, 40.0]))


def _run_checked(system, omega, method, periods, data, names=()):
    """simulate (transient 0), then measures and classify of an ok run."""
    tr = expect(lambda: gd.simulate(system, omega, method=method, periods=periods, transient=0,
                                    throw=False), ("omega", "method", "periods", *names))
    if tr is None:
        return
    check_trajectory(tr)
    if tr.ok:
        m = expect(lambda: gd.measures(tr, check_settled=data.draw(st.booleans())), ())
        assert all(isinstance(v, float) for v in m.values())
        ss = expect(lambda: gd.classify(tr), ())
        assert ss.kind in (*gd.CLASSES, "undetermined") and ss.reason


def _mesh_simulate(data):
    base = BASES[data.draw(st.sampled_from(sorted(BASES)))]
    form = data.draw(st.one_of(GOOD_FORMS, GOOD_FORMS, GOOD_FORMS, HOSTILE,
                               st.sampled_from(["rectangular", {"kind": "fourier"}, 3])))
    s = expect(lambda: base.replace(mesh_stiffness=form), ("mesh_stiffness",))
    if s is None:
        return
    method = data.draw(st.sampled_from(["auto", "exact", "rk"]))
    omega = data.draw(anything(OMEGA))
    if method == "rk" and isinstance(omega, float) and omega < 0.01:
        omega = 0.01  # (RK at 1e-4: 10^4 natural oscillations a period; not a fuzz target)
    _run_checked(s, omega, method, data.draw(sized(1, 4)), data)


test_mesh_simulate = tier(100)(_mesh_simulate)
test_mesh_simulate_slow = tier(1500, slow=True)(_mesh_simulate)


# -- multi-harmonic transmission error ---------------------------------------------------
def _multi_harmonic(data):
    base = BASES[data.draw(st.sampled_from(sorted(BASES)))]
    if data.draw(st.integers(0, 3)) == 0:
        base = base.replace(mesh_stiffness=MeshStiffness.rectangular(1.6, 0.4))
    n = data.draw(st.integers(1, 4))
    fah = data.draw(st.one_of(st.lists(typical(0.0, 0.3), min_size=n, max_size=n),
                              sequences(typical(0.0, 0.3), max_size=6)))  # fmt: skip
    kw = {"Fah": fah}
    if data.draw(st.booleans()):
        kw["phi_h"] = data.draw(st.one_of(st.lists(typical(-7, 7), min_size=n, max_size=n),
                                          anything(typical(-7, 7)),
                                          sequences(typical(-7, 7), max_size=6)))  # fmt: skip
    s = expect(lambda: base.replace(**kw), ("Fah", "phi_h"))
    if s is None:
        return
    assert 1 <= len(s.te_harmonics) <= 64
    _run_checked(s, data.draw(anything(typical(0.3, 3.0))),
                 data.draw(st.sampled_from(["auto", "exact", "rk"])), data.draw(sized(1, 4)),
                 data)  # fmt: skip


test_multi_harmonic = tier(100)(_multi_harmonic)
test_multi_harmonic_slow = tier(1500, slow=True)(_multi_harmonic)


# -- basins and attractor scans (tiny) -----------------------------------------------------
def attack(data, kw: dict, pools: dict, most: int = 2) -> dict:
    """``kw`` (a valid call) with up to ``most`` of its fields (or new ones) from ``pools``."""
    kw = dict(kw)
    for n in data.draw(st.lists(st.sampled_from(sorted(pools)), max_size=most, unique=True)):
        kw[n] = data.draw(pools[n])
    return kw


BASIN_SYSTEMS = {
    "fig4": gd.preset("fig4"), "sdof": SDOF,
    "mesh": gd.preset("fig4").replace(mesh_stiffness=MeshStiffness.rectangular(1.5, 0.3)),
    "fourier": SDOF.replace(mesh_stiffness=MeshStiffness.fourier([0.2])),
    "te": gd.preset("fig4").replace(Fah=[0.1, 0.05]),
}  # fmt: skip
COORDS = st.sampled_from(["p", "p_dot", "y_g1", "y_g2", "y_g2_dot", "q", "", 3, None])
BOUND = st.one_of(typical(-3.0, 3.0), st.sampled_from([-1e308, 1e308, 1e300, 0.0, 1e-320]))


@st.composite
def bad_axis(draw, coord):
    spec = [draw(st.one_of(st.just(coord), COORDS)), draw(anything(BOUND)),
            draw(anything(BOUND)), draw(st.one_of(st.integers(2, 3), BAD_SIZE))]  # fmt: skip
    if spec[1] == spec[1] and spec[2] == spec[2] and draw(st.booleans()):  # often lo < hi
        try:
            spec[1], spec[2] = sorted(spec[1:3])
        except TypeError:
            pass
    shape = draw(st.sampled_from(["tuple", "list", "short", "array", "dict", "str"]))
    return {"tuple": tuple(spec), "list": spec, "short": tuple(spec[:3]), "str": coord,
            "array": np.array(spec, dtype=object), "dict": dict(enumerate(spec))}[shape]


def good_axis(coord):
    lo = typical(-2.0, -0.1)
    return st.tuples(st.just(coord), lo, lo.map(lambda v: -v), st.integers(2, 3))


SETTINGS_POOLS = {
    "transient": BAD_SIZE, "max_periods": BAD_SIZE, "tol": anything(typical(1e-6, 0.1)),
    "max_period": sized(1, 8), "method": st.sampled_from(["exact", "rk", "magic", None, 3]),
    "workers": st.sampled_from([0, "2", 1.5, None, -1]),
    "progress": st.sampled_from([1, None, "no"]),
    "store": st.sampled_from([3, b"x", ["a"], 1.5, "", {}]),
    "omega": anything(typical(0.5, 2.0)), "typo": st.just(1),
}  # fmt: skip


def basin_call(data, **extra):
    system = data.draw(st.sampled_from(sorted(BASIN_SYSTEMS)))
    transient = data.draw(st.integers(1, 3))
    kw = {"system": BASIN_SYSTEMS[system], "transient": transient,
          "max_periods": data.draw(st.integers(transient, 12)), "workers": 1,
          "progress": False, "omega": data.draw(typical(0.5, 2.0)),
          **{k: data.draw(v[0]) for k, v in extra.items()}}  # fmt: skip
    pools = {**SETTINGS_POOLS, "system": st.one_of(HOSTILE, st.just("fig4")),
             **{k: v[1] for k, v in extra.items()}}  # fmt: skip
    kw = attack(data, kw, pools)
    if kw.get("method") == "rk":
        kw["max_periods"] = min(kw["max_periods"], 4) if isinstance(kw["max_periods"], int) \
            else kw["max_periods"]  # fmt: skip
    return kw


def _basins(data):
    kw = basin_call(data, x=(good_axis("p"), bad_axis("p")),
                    y=(good_axis("p_dot"), bad_axis("p_dot")),
                    fixed=(st.none(), st.one_of(st.dictionaries(COORDS, anything(
                        typical(-1.0, 1.0)), max_size=2), HOSTILE)))  # fmt: skip
    system, omega = kw.pop("system"), kw.pop("omega")
    b = expect(lambda: gd.basins(system, omega, **kw),
               ("system", "omega", *kw, "results directory", "unexpected keyword"))  # fmt: skip
    if b is not None:
        assert isinstance(b, gd.Basins) and b.labels.shape == (len(b.y), len(b.x))
        assert b.labels.min() >= -1 and b.labels.max() < len(b.attractors)
        assert abs(sum(a.fraction for a in b.attractors) + np.mean(b.labels == -1) - 1) < 1e-9


def _attractors(data):
    box = st.dictionaries(st.sampled_from(["p", "p_dot"]), st.tuples(
        typical(-2.0, -0.1), typical(0.1, 2.0)), max_size=2)  # fmt: skip
    bad_box = st.one_of(st.dictionaries(COORDS, st.one_of(st.tuples(BOUND, BOUND), st.tuples(
        anything(BOUND), anything(BOUND)), HOSTILE), max_size=2), HOSTILE)  # fmt: skip
    kw = basin_call(data, box=(box, bad_box), samples=(st.integers(1, 3), BAD_SIZE),
                    seed=(st.integers(0, 2**40), sized(0, 2**40)))  # fmt: skip
    kw["omega"] = data.draw(st.one_of(st.lists(typical(0.5, 2.0), min_size=1, max_size=2),
                                      st.just(kw["omega"]),
                                      sequences(typical(0.5, 2.0), max_size=2)
                                      .filter(lambda v: not isinstance(v, list) or
                                              len(v) <= 3)))  # fmt: skip
    system = kw.pop("system")
    sc = expect(lambda: gd.attractors(system, **kw),
                ("system", *kw, "results directory", "unexpected keyword"))  # fmt: skip
    if sc is not None:
        assert len(sc.count) == len(sc.omega) and np.all((sc.failed >= 0) & (sc.failed <= 1))


test_basins = tier(40)(_basins)
test_basins_slow = tier(400, slow=True)(_basins)
test_attractors = tier(40)(_attractors)
test_attractors_slow = tier(600, slow=True)(_attractors)


# -- parametric stability ------------------------------------------------------------------
PARAMETRIC_SYSTEMS = {
    "rect": gd.preset("fig17").replace(mesh_stiffness=MeshStiffness.rectangular(1.5, 0.3)),
    "rect1": SDOF.replace(mesh_stiffness=MeshStiffness.rectangular(1.3, 0.2, 0.5)),
    "fourier": SDOF.replace(mesh_stiffness=MeshStiffness.fourier([0.2])),
    "fourier3": gd.preset("fig4").replace(mesh_stiffness=MeshStiffness.fourier([0.1, 0.05])),
}
GRID_EDGE = st.sampled_from([1e-4, 1e4, 0.0, -1.0, math.nan, math.inf, 1e-300, 10**400])


def _parametric(data):
    key = data.draw(st.sampled_from(sorted(PARAMETRIC_SYSTEMS)))
    rect = key.startswith("rect")
    parameter = data.draw(st.sampled_from(["amplitude", "contact_ratio"] if rect else
                                          ["amplitude"]))  # fmt: skip
    good_v = typical(1.05, 1.95) if parameter == "contact_ratio" else typical(0.0, 0.6)
    kw = {"system": PARAMETRIC_SYSTEMS[key], "parameter": parameter,
          "omega": data.draw(st.lists(typical(0.3, 3.0), min_size=1, max_size=3)),
          "values": data.draw(st.lists(good_v, min_size=1, max_size=3)),
          "steps": data.draw(st.integers(8, 64))}  # fmt: skip
    pools = {
        "system": st.one_of(HOSTILE, st.just(gd.preset("fig17")), st.just("rect")),
        "parameter": st.sampled_from(["contact_ratio", "phase", "Amplitude", 3, None]),
        "omega": st.one_of(st.lists(st.one_of(typical(0.3, 3.0), GRID_EDGE), max_size=3),
                           sequences(typical(0.3, 3.0), max_size=3),
                           st.just(np.linspace(0.5, 3, 100_001))),
        "values": st.one_of(st.lists(st.one_of(good_v, GRID_EDGE, typical(-1, 3)), max_size=3),
                            sequences(good_v, max_size=3)),
        "steps": st.one_of(st.sampled_from([7, 100_001, 10**6]), BAD_SIZE),
        "typo": st.just(3),
    }  # fmt: skip
    kw = attack(data, kw, pools)
    system, omega, values = kw.pop("system"), kw.pop("omega"), kw.pop("values")
    r = expect(lambda: gd.parametric_stability(system, omega, values, **kw),
               ("system", "omega", "values", "parameter", "steps", "amplitude",
                "amplitudes", "contact_ratio", "phase", "unexpected keyword"))  # fmt: skip
    if r is not None:
        assert r.multipliers.shape == (r.omega.size, r.values.size, 2 * r.system.n_dof)
        assert finite(r.multipliers) and np.all(r.spectral_radius > 0)


test_parametric_stability = tier(80)(_parametric)
test_parametric_stability_slow = tier(1500, slow=True)(_parametric)


# -- the --set grammar of the command line -------------------------------------------------
SET_NAMES = st.sampled_from([
    "Fm", "Fah", "FaT", "bh", "bb1", "bb2", "kappa11", "kappa13", "zeta33", "phi_h", "phi_T",
    "Fb1", "bearing", "clamp", "k_hat", "bb", "Fah_ratio", "Fah2", "Fah3",
    "stiffness_amplitude", "contact_ratio", "stiffness_phase", "mesh_stiffness",
    "mesh_stiffness", "fm", "kapa11", "k-hat", "name", "description", "", " ", "omega",
    "Fah4", "ñ", "Fm ", "mesh", "mesh_stiffness.kind",
])  # fmt: skip
SET_VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["0.1", "0.5", "1.5", "0", "-1", "2", "1e999", "-0", "nan", "inf", "1e-320",
                     "0x10", "1_0", "٣", "", " ", "=", "roller", "ball", "B", "y_g1",
                     "y_g1,y_g2", ",", "p", "none", "None", "rectangular:1.5:0.3",
                     "rectangular:1.5:0.3:0.25", "rectangular:1.5", "rectangular:1.5:9",
                     "rectangular:1.0:0.3", "rectangular:a:b", "rectangular::", "fourier:0.1",
                     "fourier:0.1,0.05", "fourier:0.6,0.6", "fourier:", "fourier:-1",
                     "fourier:0.1,,", "FOURIER:0.1", "none:1", "sine:0.1",
                     "rectangular:1.5:0.3:1e300",
                     "fourier:" + ",".join(["0.001"] * 70), "\x00", "é", "1" * 400]),
)  # fmt: skip


@st.composite
def assignments(draw):
    out = []
    for _ in range(draw(st.integers(0, 4))):
        how = draw(st.integers(0, 9))
        if how == 0:
            out.append(draw(st.text(max_size=12)))
        elif how == 1:
            out.append(draw(SET_NAMES))  # no "="
        else:
            out.append(f"{draw(SET_NAMES)}={draw(SET_VALUES)}")
    return out


RUNNER = CliRunner()


def invoke(args):
    t0 = time.perf_counter()
    res = RUNNER.invoke(main, args)
    assert time.perf_counter() - t0 < CASE_S, (args, time.perf_counter() - t0)
    out = res.output or ""
    assert res.exit_code in (0, 2), (args, res.exit_code, out, res.exception)
    assert "Traceback" not in out and "internal error" not in out, (args, out)
    if res.exit_code == 2:
        assert out.strip().startswith(("error:", "Usage:")), (args, out)
    return res


def _cli_set(data):
    sets = data.draw(assignments())
    args = [data.draw(st.sampled_from(["fig17", "fig17", "fig4", "fig6a", "nope", ""]))]
    for a in sets:
        args += ["--set", a]
    if data.draw(st.booleans()):
        args.append("--json")
    if data.draw(st.integers(0, 2)):
        w = data.draw(st.one_of(typical(0.3, 3.0).map(repr), st.sampled_from(
            ["nan", "0", "1e999", "x", "-1"])))  # fmt: skip
        args = ["simulate", *args, "-w", w, "--periods", data.draw(st.sampled_from(
            ["1", "2", "2", "0", "x"])), "--transient", "0"]  # fmt: skip
        if data.draw(st.integers(0, 3)) == 0:
            args += ["--method", data.draw(st.sampled_from(["rk", "exact", "magic"]))]
    else:
        args = ["modes", *args]
    res = invoke(args)
    if res.exit_code == 0 and "--json" in args:
        import json

        json.loads(res.output)


test_cli_set = tier(100)(_cli_set)
test_cli_set_slow = tier(1500, slow=True)(_cli_set)


# -- sweep and regime_map argument attacks (tiny) ----------------------------------------------
STUDY_SYSTEMS = [BASES["fig17"], SDOF, BASIN_SYSTEMS["mesh"], BASIN_SYSTEMS["te"]]
GRID = st.lists(typical(0.5, 2.0), min_size=1, max_size=2)
BAD_GRID = st.one_of(HOSTILE, st.just({"start": 1.0, "stop": 1.2, "num": 2}),
                     st.just({"start": 1.0, "stop": 1.2, "num": 10**9}),
                     st.just({"start": 1.0, "stop": 1.2}), st.just([1.0, math.nan]),
                     st.just([]), st.just([[1.0, 1.1]]))  # fmt: skip
STUDY_POOLS = {
    "system": st.one_of(HOSTILE, st.just("fig17")),
    "y0": st.sampled_from([[0.1] * 6, [0.1] * 2, "abc", [math.nan] * 6, [[0.0] * 6], [1e300] * 6]),
    "store": st.sampled_from([3, b"x", ["a"], 1.5, {}]),
    "settings": st.sampled_from([{}, "fast", 3, {"transient": 2}]),
    "method": st.sampled_from(["exact", "rk", "magic", None]),
    "warm_start": st.sampled_from([1, None, "yes", np.bool_(True)]),
    "n_keep": st.sampled_from([None, 0, 2, -1, 10**9, 2.5]),
    "tangent": st.sampled_from([False, 0, "x"]), "classify": st.sampled_from([False, "x"]),
    "transeint": st.integers(0, 3), "kappa99": st.just(1.0),
    "Fm": st.one_of(typical(0.05, 0.3), HOSTILE), "omega_T": anything(typical(0.5, 2.0)),
    "transient": BAD_SIZE, "periods": BAD_SIZE, "per_period": BAD_SIZE,
    "progress": st.sampled_from([1, "no", None]), "workers": st.sampled_from([0, "2", -1]),
    "on_point": st.sampled_from([3, "print", (lambda *a: None)]),
    "scheduler": st.sampled_from(["threads", "magic", 3]), "executor": st.sampled_from([3]),
}  # fmt: skip


def _study(data):
    kw = {"system": data.draw(st.sampled_from(STUDY_SYSTEMS)),
          "transient": data.draw(st.integers(0, 4)), "periods": data.draw(st.integers(1, 4)),
          "per_period": data.draw(st.sampled_from([8, 16])), "workers": 1, "progress": False}
    allowed = ("system", "omega", "x", "y", "values", "parameter", "results directory",
               "cannot vary parameter", "Fm", "k_hat", "Fah", "kappa11", "kappa22",
               "unexpected keyword")  # fmt: skip
    if data.draw(st.booleans()):
        kw["direction"] = data.draw(st.sampled_from(["up", "down", "both"]))
        kw["omega"] = data.draw(GRID)
        pools = {**STUDY_POOLS, "omega": BAD_GRID, "settle": sized(0, 3),
                 "direction": st.sampled_from(["sideways", 3, None]),
                 "k_hat": st.one_of(st.just([2.0, 3.0]), HOSTILE)}  # fmt: skip
        kw = attack(data, kw, pools)
        system = kw.pop("system")
        out = expect(lambda: gd.sweep(system, **kw), (*allowed, *kw))
        assert out is None or isinstance(out, gd.Sweep)
    else:
        kw["x"] = ("omega", data.draw(GRID))
        kw["y"] = data.draw(st.sampled_from([("Fm", [0.1, 0.2]), ("k_hat", [4.0]),
                                             ("Fah", [0.05])]))  # fmt: skip
        axes = st.one_of(st.tuples(st.sampled_from(["omega", "Fm", "bogus", 3, "k_hat"]),
                                   st.one_of(GRID, BAD_GRID)), HOSTILE, st.just(("Fm",)))
        kw = attack(data, kw, {**STUDY_POOLS, "x": axes, "y": axes})
        system, x, y = kw.pop("system"), kw.pop("x"), kw.pop("y")
        out = expect(lambda: gd.regime_map(system, x, y, **kw), (*allowed, *kw))
        assert out is None or isinstance(out, gd.RegimeMap)


test_study_arguments = tier(40)(_study)
test_study_arguments_slow = tier(500, slow=True)(_study)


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


@pytest.mark.parametrize("system", ["fig17", None, 3])
def test_study_system_must_be_a_system(system):
    # sweep("fig17", [1.0]) raised AttributeError: 'str' object has no attribute 'parameters'
    kw = {"transient": 0, "periods": 8, "workers": 1, "progress": False}
    with pytest.raises(ParameterError, match=r"`system` must be a GearRotorSystem"):
        gd.sweep(system, [1.0], **kw)
    with pytest.raises(ParameterError, match=r"`system` must be a GearRotorSystem"):
        gd.regime_map(system, ("omega", [1.0]), ("Fm", [0.1]), **kw)


@pytest.mark.parametrize("on_point", [3, "print"])
def test_study_on_point_must_be_callable(on_point):
    # regime_map(..., on_point=3) raised TypeError: 'int' object is not callable, mid-study
    kw = {"transient": 0, "periods": 8, "workers": 1, "progress": False, "on_point": on_point}
    with pytest.raises(ParameterError, match=r"`on_point` must be a callable or None"):
        gd.regime_map(gd.preset("fig17"), ("omega", [1.0]), ("Fm", [0.1]), **kw)
    with pytest.raises(ParameterError, match=r"`on_point` must be a callable or None"):
        gd.sweep(gd.preset("fig17"), [1.0], **kw)
