"""Property tests (Hypothesis) of the study-file schema and of ``geardyn run`` (issue 12).

Random study documents, mostly near-valid (real kinds, tables and keys with random or
hostile values, sometimes unknown keys or tables), must either validate into a
:class:`~geardyn.study.Study` or be refused with a :class:`StudyFileError` /
``ParameterError`` whose message names a key of the file; never another exception, never a
hang. Through the command line (``geardyn run --check`` on the TOML text), every outcome is
exit 0 or exit 2 with one ``error:`` line and no traceback. The default tier runs a few
hundred documents; ``-m slow`` runs thousands.
"""

from __future__ import annotations

import math
import time

import pytest
from _hyp import tier
from click.testing import CliRunner
from hypothesis import strategies as st

from geardyn import GeardynError
from geardyn.cli import main
from geardyn.study import Study, parse_study

SCALAR = st.one_of(
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1, 2, 3, 0.5, 1.4, 1.48, 1e300, -1.0, 2**63, 10**20, 2e8, "abc", "",
                     "omega", "up", "both", "none", "rows", "fig17", "../x.nc", "/tmp/x.nc",
                     "a\nb", "x.nc", "x.png", "x.zarr", True, False]),  # fmt: skip
)
VALUE = st.recursive(
    SCALAR,
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(st.sampled_from(["start", "stop", "num", "x"]),
                                            inner, max_size=3)),  # fmt: skip
    max_leaves=8,
)
KEYS = {
    "system": ["preset", "dimensionless", "physical", "set"],
    "sweep": ["parameter", "values", "direction", "warm_start", "fixed", "y0"],
    "bifurcation": ["parameter", "values", "observable", "direction", "warm_start", "fixed"],
    "map": ["x", "y", "warm_start", "fixed", "y0"],
    "simulate": ["omega", "omega_T", "y0"],
    "solver": ["transient", "periods", "per_period", "n_keep", "method", "tangent",
               "classify", "rtol", "atol", "max_events", "chatter"],
    "run": ["workers", "scheduler"],
    "output": ["dir", "netcdf", "zarr", "figures", "measure"],
}  # fmt: skip
GOOD = {
    ("system", "preset"): st.sampled_from(["fig17", "fig6a", "fig4", "nope"]),
    ("sweep", "parameter"): st.sampled_from(["omega", "Fm", "k_hat", "bogus"]),
    ("sweep", "values"): st.one_of(
        st.lists(st.floats(0.2, 2.0), min_size=1, max_size=3),
        st.fixed_dictionaries({"start": st.floats(0.2, 1.0), "stop": st.floats(1.0, 2.0),
                               "num": st.integers(-2, 4)})),  # fmt: skip
    ("simulate", "omega"): st.floats(0.05, 3.0),
    ("solver", "transient"): st.integers(0, 20),
    ("solver", "periods"): st.integers(0, 12),
}


SOLVER = {"transient": 20, "periods": 8}
BASES = {
    "sweep": {"kind": "sweep", "system": {"preset": "fig6a"}, "solver": SOLVER,
              "sweep": {"parameter": "omega", "values": [0.38, 0.42], "direction": "up",
                        "warm_start": False}, "output": {"figures": []}},
    "simulate": {"kind": "simulate", "system": {"preset": "fig17"}, "solver": SOLVER,
                 "simulate": {"omega": 1.48}},
    "map": {"kind": "map", "system": {"preset": "fig17"}, "solver": SOLVER,
            "map": {"x": {"parameter": "omega", "values": [1.4, 1.5]},
                    "y": {"parameter": "Fm", "values": [0.1, 0.2]}}},
    "bifurcation": {"kind": "bifurcation", "system": {"preset": "fig17", "set": {"Fm": 0.12}},
                    "solver": SOLVER, "bifurcation": {"parameter": "omega", "observable": "p",
                    "values": {"start": 1.4, "stop": 1.5, "num": 3}}},
}  # fmt: skip


@st.composite
def mutated(draw):
    """A valid document of each kind with 0-2 of its entries changed, added or removed."""
    import copy

    doc = copy.deepcopy(BASES[draw(st.sampled_from(sorted(BASES)))])
    for _ in range(draw(st.sampled_from([0, 0, 1, 1, 2]))):
        tables = [k for k, v in doc.items() if isinstance(v, dict)]
        t = draw(st.sampled_from(tables))
        keys = sorted(set(doc[t]) | set(KEYS.get(t, [])) | {"bogus_key"})
        k = draw(st.sampled_from(keys))
        action = draw(st.sampled_from(["set", "set", "drop"]))
        if action == "drop":
            doc[t].pop(k, None)
        else:
            good = GOOD.get((t, k))
            doc[t][k] = draw(st.one_of(good, VALUE) if good is not None else VALUE)
    return doc


def documents():
    """Near-valid documents half the time, freely random ones otherwise."""
    return st.one_of(mutated(), random_documents())


@st.composite
def random_documents(draw):
    kind = draw(st.sampled_from(["sweep", "simulate", "map", "bifurcation", "bogus"]))
    doc = {"kind": kind}
    if draw(st.booleans()):
        doc["name"] = draw(st.one_of(st.sampled_from(["ok-name", "a b", "x\n", ""]), SCALAR))
    tables = ["system", "solver", "output", "run", kind if kind in KEYS else "sweep"]
    if draw(st.integers(0, 9)) == 0:
        tables.append("unknown_table")
    for t in tables:
        if draw(st.integers(0, 7)) == 0:
            continue  # a missing table
        keys = KEYS.get(t, ["x"])
        chosen = draw(st.lists(st.sampled_from(keys + ["bogus_key"]), max_size=4, unique=True))
        table = {}
        for k in chosen:
            good = GOOD.get((t, k))
            table[k] = draw(st.one_of(good, VALUE) if good is not None else VALUE)
        if t == "system" and "preset" not in table and draw(st.booleans()):
            table["preset"] = "fig17"
        doc[t] = table if draw(st.integers(0, 19)) else draw(SCALAR)  # sometimes not a table
    return doc


def _named(msg: str) -> bool:
    """The message names a key (`...`) or the file itself."""
    return "`" in msg or msg.startswith("study file")


def _check_document(doc):
    t0 = time.perf_counter()
    try:
        study = parse_study(doc, "fuzz.toml")
    except GeardynError as e:
        assert _named(str(e)), str(e)
        outcome = "refused"
    else:
        assert isinstance(study, Study)
        outcome = "valid"
    assert time.perf_counter() - t0 < 10.0, f"validation took {time.perf_counter() - t0:.1f} s"
    return outcome


@tier(300)
def test_study_documents_validate_or_are_refused_naming_a_key(data):
    _check_document(data.draw(documents()))


@tier(6000, slow=True)
def test_study_documents_validate_or_are_refused_naming_a_key_slow(data):
    _check_document(data.draw(documents()))


# -- the command line, on TOML text --------------------------------------------------------
def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v) if -(2**63) <= v < 2**63 else f'"{v}"'  # TOML integers are 64-bit
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) \
            else repr(v)  # fmt: skip
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def _toml(doc) -> str:
    head = [f"{k} = {_toml_value(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    body = [f"[{k}]\n" + "\n".join(f"{kk} = {_toml_value(vv)}" for kk, vv in v.items())
            for k, v in doc.items() if isinstance(v, dict)]  # fmt: skip
    return "\n".join(head) + "\n" + "\n".join(body) + "\n"


def _check_cli(doc, tmp_path_factory):
    f = tmp_path_factory.mktemp("fuzz") / "s.toml"
    f.write_text(_toml(doc))
    r = CliRunner().invoke(main, ["run", str(f), "--check"])
    assert r.exit_code in (0, 2), (r.exit_code, r.output)
    assert "Traceback" not in r.output
    if r.exit_code == 2:
        err = r.stderr.strip()
        assert err.startswith("error:") and "\n" not in err, err


@pytest.fixture(scope="module")
def tmp_factory(tmp_path_factory):
    return tmp_path_factory


@tier(150)
def test_geardyn_run_check_answers_every_study_file_in_one_line(tmp_factory, data):
    _check_cli(data.draw(documents()), tmp_factory)


@tier(4000, slow=True)
def test_geardyn_run_check_answers_every_study_file_in_one_line_slow(tmp_factory, data):
    _check_cli(data.draw(documents()), tmp_factory)
