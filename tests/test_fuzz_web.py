"""Property tests (Hypothesis) of the explorer's JSON API under random, often hostile, requests
(issue 22).

Every endpoint gets bodies that are mostly near-valid (the real fields, small work sizes)
with, field by field, values of the wrong JSON type, huge and non-finite numbers (``NaN``,
``Infinity``, ``1e999`` and 5,000-digit literals, written into the JSON text as such),
unicode and long strings, and nesting from a few levels up to thousands. Every answer must
come within :data:`LIMIT_S` seconds and be one of:

* 2xx with a JSON body (or, for ``?format=`` / ``result.*`` downloads, the file);
* 4xx with the API's error object ``{"error": "<one line>", "field": <a name or null>}``.

Never an HTTP 500, never plain text under ``/api``. Work stays bounded: sizes are drawn small
or beyond the explorer's caps (refused), and a job that starts is cancelled and waited for
before the next case. The default tier runs a few hundred requests (derandomized: the same
ones on every run); ``-m slow`` runs thousands.
"""

from __future__ import annotations

import json
import random
import time
import warnings
from urllib.parse import quote

import pytest
from _hyp import tier
from hypothesis import strategies as st

pytest.importorskip("starlette")
pytest.importorskip("httpx")
with warnings.catch_warnings():  # starlette >= 1.x would rather have httpx2; httpx works
    warnings.filterwarnings("ignore", message="Using `httpx` with `starlette.testclient`")
    from starlette.testclient import TestClient  # noqa: E402

from geardyn.web import create_app  # noqa: E402

BASE = "http://127.0.0.1:8765"
#: the most one answer may take (the kernels loaded beforehand)
LIMIT_S = 20.0

# -- JSON values -----------------------------------------------------------------------------
#: literals no json.dumps writes, put into the text as they are
RAW = ("NaN", "Infinity", "-Infinity", "1e999", "-1e999", "1e-999", "1" + "0" * 5000,
       "-" + "9" * 400, "123456789012345678901234567890", "0.1e308", "-0")  # fmt: skip
STRINGS = st.one_of(
    st.text(max_size=12),
    st.text(min_size=200, max_size=3000),
    st.sampled_from(["", " ", "fig17", "FIG17 ", "fig17\n", "nope", "omega", "Fm", "k_hat",
                     "up", "down", "both", "auto", "exact", "rk", "hb", "shooting", "p", "dte",
                     "rectangular:1.6:0.2", "fourier:0.1,0.02", "none", "rectangular:9:9",
                     "nan", "inf", "1", "\u0000", "\ud7ff", "\U0001d6c0", "é" * 50, "`x` y",
                     "../etc/passwd", "%2e%2e", "A", "roller", "y_g1", "y_g1,p"]),
)  # fmt: skip
NUMBERS = st.one_of(
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, 1, 2, 3, -1, 0.0, -0.0, 0.5, 1.4, 1e-320, 1e300, -1e300, 2**63, 2**64,
                     10**30, True, False]),
)  # fmt: skip
SCALARS = st.one_of(st.none(), NUMBERS, STRINGS, st.sampled_from([f"__RAW{i}__" for i in
                                                                  range(len(RAW))]))
ANY = st.recursive(SCALARS, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(STRINGS, inner, max_size=4)), max_leaves=10)


@st.composite
def deep(draw):
    """A value nested ``n`` levels in lists or objects (n: a few to beyond the cap)."""
    v = draw(SCALARS)
    for _ in range(draw(st.sampled_from([2, 8, 15, 16, 17, 40, 300]))):
        v = [v] if draw(st.booleans()) else {draw(st.sampled_from(["a", "start", "Fm"])): v}
    return v


def pick(draw, **weights):
    """One of the names, with these weights: the choices that shape a case (Hypothesis's own
    choices favour their first or simplest option far beyond any weight given)."""
    rnd = random.Random(draw(st.integers(0, 2**32 - 1)))
    return rnd.choices(list(weights), list(weights.values()))[0]


def small_int(lo, hi):
    return st.integers(min_value=lo, max_value=hi)


OMEGA = st.floats(0.3, 3.0)
PARAMS = {
    "kappa11": st.floats(0.05, 3.0), "zeta33": st.floats(0.0, 0.1), "Fm": st.floats(-1, 2),
    "Fah": st.one_of(st.floats(0, 0.5), st.lists(st.floats(0, 0.2), min_size=1, max_size=3)),
    "phi_h": st.one_of(st.floats(-7, 7), st.lists(st.floats(-7, 7), min_size=1, max_size=3)),
    "bh": st.floats(0, 2), "bb1": st.floats(0, 1), "bearing": st.sampled_from(["A", "roller"]),
    "clamp": st.sampled_from(["", "y_g1", ["y_g1", "y_g2"], "p"]),
    "mesh_stiffness": st.one_of(
        st.sampled_from(["rectangular:1.6:0.2", "fourier:0.1,0.02", "none", None,
                         "rectangular:1.6"]),
        st.fixed_dictionaries({"kind": st.sampled_from(["rectangular", "fourier", "x"]),
                               "contact_ratio": st.floats(1, 2), "amplitude": st.floats(0, 1)}),
        st.fixed_dictionaries({"kind": st.just("fourier"),
                               "amplitudes": st.lists(st.floats(0, 0.3), max_size=3)})),
    "name": STRINGS, "bogus": SCALARS,
}  # fmt: skip
PHYSICAL = {"m_g1": 1.0, "m_g2": 1.0, "I_g1": 8e-4, "I_g2": 8e-4, "d_g1": 0.08, "d_g2": 0.08,
            "k_h": 2e8, "k_hat": 5.0, "backlash": 2e-4, "T_mean": 80.0, "e_amp": 5e-6}


@st.composite
def system(draw):
    """A valid system input (a preset with changes, parameters, or SI data), or rarely
    none or two of them."""
    how = pick(draw, preset=8, system=2, physical=2, two=1, none=1)
    out = {}
    params = st.lists(st.sampled_from([k for k in sorted(PARAMS) if k not in ("name", "bogus")]),
                      max_size=3, unique=True).flatmap(
        lambda ks: st.fixed_dictionaries({k: PARAMS[k] for k in ks}))  # fmt: skip
    if how in ("preset", "two"):
        out["preset"] = draw(st.sampled_from(["fig17", "fig6a", "FIG17", "table1-k5"]))
        if draw(st.booleans()):
            out["set"] = draw(params)
    if how in ("system", "two"):
        out["system"] = draw(params)
    if how == "physical":
        out["physical"] = dict(PHYSICAL)
    return out


def span(names=None, num=(1, 3)):
    d = {"start": OMEGA, "stop": OMEGA, "num": small_int(*num)}
    if names:
        d["name"] = st.sampled_from(names)
    return st.fixed_dictionaries(d)


SETTINGS = {"transient": small_int(0, 4), "periods": small_int(1, 4),
            "per_period": small_int(4, 32), "method": st.sampled_from(["auto", "exact", "rk"])}
FIELDS = {
    "/api/system": {},
    "/api/simulate": {**SETTINGS, "omega": OMEGA, "observable": st.sampled_from(["p", "y_g1"]),
                      "y0": st.one_of(st.none(), st.lists(st.floats(-1, 1), min_size=6,
                                                          max_size=6)),
                      "at": st.dictionaries(st.sampled_from(["Fm", "omega", "k_hat", "bh"]),
                                            st.floats(0.3, 2), max_size=2)},
    "/api/sweep": {**SETTINGS, "parameter": st.just("omega"), "omega": span(),
                   "warm": st.booleans(), "direction": st.sampled_from(["up", "down", "both"]),
                   "observable": st.sampled_from(["p", "dte", "y_g1"]), "n_keep": small_int(1, 4)},
    "/api/map": {**SETTINGS, "x": span(["omega", "Fm"], (1, 2)), "omega": OMEGA,
                 "y": span(["Fm", "bh", "k_hat"], (1, 2)), "warm": st.booleans()},
    "/api/branch": {"method": st.sampled_from(["hb", "shooting"]), "period": small_int(1, 2),
                    "omega": st.fixed_dictionaries({"start": OMEGA, "stop": OMEGA}),
                    "harmonics": small_int(1, 3), "max_points": small_int(2, 4)},
}  # fmt: skip
#: always given unless attacked: the fields a request needs, and those its work grows with
#: (small: the defaults are larger)
ALWAYS = ("omega", "x", "y", "transient", "periods", "per_period", "max_points", "harmonics")


@st.composite
def attack(draw, good=None):
    """A value to put in place of a field's: another type, a raw literal, a deep nest, a
    long or odd string, or (rarely) a value valid elsewhere."""
    how = pick(draw, scalar=4, any=2, deep=1, raw=2, good=1 if good is not None else 0)
    raw = st.sampled_from([f"__RAW{i}__" for i in range(len(RAW))])
    return draw({"scalar": SCALARS, "any": ANY, "deep": deep(), "raw": raw, "good": good}[how])


def _places(body):
    """(container, key) of every field, top level and one level down."""
    out = [(body, k) for k in body]
    for v in list(body.values()):
        if isinstance(v, dict):
            out += [(v, k) for k in v]
    return out


@st.composite
def body(draw, path):
    """A valid body of ``path`` with 0 to 3 fields attacked (replaced, removed, or added)."""
    table = FIELDS[path]
    out = draw(system())
    if path == "/api/sweep" and pick(draw, omega=3, other=1) == "other":
        out.update(parameter=draw(st.sampled_from(["Fm", "k_hat", "bh", "x"])),
                   values=draw(span()), omega=draw(OMEGA))  # fmt: skip
    for k in sorted(table):
        if k not in out and (k in ALWAYS or pick(draw, given=2, default=1) == "given"):
            out[k] = draw(table[k])
    for _ in range(int(pick(draw, **{"0": 3, "1": 4, "2": 2, "3": 1}))):
        places = _places(out)
        how = pick(draw, replace=8, delete=1, add=1)
        if how == "add" or not places:  # a stray field
            out[draw(STRINGS)] = draw(attack())
            continue
        where, key = draw(st.sampled_from(places))
        if how == "delete":
            del where[key]
        else:
            where[key] = draw(attack(PARAMS.get(key, table.get(key))))
    return out


def encode(value) -> bytes:
    text = json.dumps(value, allow_nan=True)
    for i, lit in enumerate(RAW):
        text = text.replace(f'"__RAW{i}__"', lit)
    return text.encode("utf-8", "surrogatepass")


# -- the app ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def app():
    app = create_app(warmup=False, max_pending=64)
    with TestClient(app, base_url=BASE, raise_server_exceptions=False) as c:
        # the kernels loaded (and a finished job for the downloads) before any timing
        for method in ("exact", "rk"):
            c.post("/api/simulate", json={"preset": "fig17", "omega": 1.4, "transient": 2,
                                          "periods": 4, "method": method})  # fmt: skip
        for method in ("hb", "shooting"):
            r = c.post("/api/branch", json={"preset": "fig17", "method": method, "harmonics": 3,
                                            "omega": {"start": 0.5, "stop": 0.55},
                                            "max_points": 2})  # fmt: skip
            assert c.app.state.jobs.wait(r.json()["job"], 300)
        r = c.post("/api/sweep", json={"preset": "fig17", "omega": {"start": 1.3, "stop": 1.4,
                                       "num": 2}, "transient": 2, "periods": 2})  # fmt: skip
        job = r.json()["job"]
        assert c.app.state.jobs.wait(job, 120)
        yield c, job


def check(c, method, path, content=None, ctype="application/json"):
    t0 = time.monotonic()
    headers = {"content-type": ctype} if content is not None else {}
    r = c.request(method, path, content=content, headers=headers)
    took = time.monotonic() - t0
    assert r.status_code != 500 and r.status_code < 600, (path, content[:300] if content
                                                          else None, r.text[:500])
    assert took < LIMIT_S, (path, took)
    is_file = r.status_code == 200 and ("format=" in path or "/result." in path)
    if not is_file:
        assert r.headers["content-type"].startswith("application/json"), (path, r.text[:300])
        answer = r.json()
        if r.status_code >= 400:
            assert set(answer) == {"error", "field"}, answer
            assert isinstance(answer["error"], str) and answer["error"], answer
            assert "\n" not in answer["error"], answer
            assert answer["field"] is None or isinstance(answer["field"], str), answer
    if r.status_code == 202:  # a job started: cancel it, wait for its thread (bounded work)
        job = r.json()["job"]
        c.delete(f"/api/jobs/{job}")
        assert c.app.state.jobs.wait(job, LIMIT_S), f"job {job} did not end"
    return r


POSTS = ("/api/system", "/api/simulate", "/api/sweep", "/api/map", "/api/branch")


def _post(app, data):
    c, _ = app
    path = data.draw(st.sampled_from(POSTS))
    b = data.draw({"body": body(path), "any": ANY, "deep": deep()}[
        pick(data.draw, body=16, any=1, deep=1)])
    if path == "/api/simulate" and pick(data.draw, json=4, file=1) == "file":
        path += "?format=" + quote(data.draw(st.sampled_from(["csv", "nc", "xls", ""])))
    text = encode(b)
    how = pick(data.draw, json=37, deep=1, cut=1, text=1)
    if how == "deep":  # nested thousands deep, inside a field or as the body
        n = data.draw(st.sampled_from([900, 3000, 5000]))
        text = b'{"preset": "fig17", "set": {"Fm": ' + b"[" * n + b"]" * n + b"}}"
    elif how == "cut":  # cut short: not JSON
        text = text[: data.draw(st.integers(0, max(0, len(text) - 1)))]
    ctype = "text/plain" if how == "text" else "application/json"
    check(c, "POST", path, text, ctype)


def _get(app, data):
    c, done = app
    what = pick(data.draw, preset=1, job=1, delete=1, file=1, other=1)
    word = quote(data.draw(STRINGS), safe="") or "x"
    if what == "preset":
        check(c, "GET", f"/api/presets/{word}")
    elif what == "job":
        job = data.draw(st.sampled_from([done, word]))
        since = quote(data.draw(st.one_of(st.sampled_from(["0", "1", "5", "-1", "99999999999"]),
                                          STRINGS)), safe="")  # fmt: skip
        check(c, "GET", f"/api/jobs/{job}?since={since}")
    elif what == "delete":
        check(c, "DELETE", f"/api/jobs/{data.draw(st.sampled_from([word, 'nope']))}")
    elif what == "file":
        fmt = data.draw(st.sampled_from(["csv", "nc", "xlsx", word]))
        check(c, "GET", f"/api/jobs/{data.draw(st.sampled_from([done, word]))}/result.{fmt}")
    else:
        method = data.draw(st.sampled_from(["GET", "POST", "PUT", "DELETE", "PATCH"]))
        check(c, method, f"/api/{word}")


def _request(app, data):
    (_post if pick(data.draw, post=4, get=1) == "post" else _get)(app, data)


test_requests = tier(500)(_request)
test_requests_slow = tier(3200, slow=True)(_request)


def test_raw_literals_are_answered(app):
    """Each literal of :data:`RAW` as each numeric field of a quick request."""
    c, _ = app
    base = {"preset": "fig17", "omega": 1.4, "transient": 2, "periods": 2}
    for lit in RAW:
        for field in base:
            text = json.dumps({**base, field: "__RAW__"}).replace('"__RAW__"', lit)
            check(c, "POST", "/api/simulate", text.encode())
        check(c, "POST", "/api/system", ('{"preset": "fig17", "set": {"Fm": ' + lit
                                         + "}}").encode())  # fmt: skip
