"""Hardening of the explorer's JSON API (issue 22): inputs that answered HTTP 500 or plain
text, each now a JSON answer (the result, or a 4xx ``{"error", "field"}`` naming the field);
the job registry keeps a finished job long enough for its clients to read it."""

from __future__ import annotations

import time
import warnings

import numpy as np
import pytest

import geardyn

pytest.importorskip("starlette")
pytest.importorskip("httpx")
with warnings.catch_warnings():  # starlette >= 1.x would rather have httpx2; httpx works
    warnings.filterwarnings("ignore", message="Using `httpx` with `starlette.testclient`")
    from starlette.testclient import TestClient  # noqa: E402

from geardyn.web import create_app  # noqa: E402

BASE = "http://127.0.0.1:8765"
TINY = {"transient": 2, "periods": 4, "per_period": 16}


@pytest.fixture
def client():
    app = create_app(warmup=False)
    with TestClient(app, base_url=BASE, raise_server_exceptions=False) as c:
        yield c


def _wait(client, job, timeout=300.0):
    """Poll a job until it ends; return (final snapshot, every point in order of arrival)."""
    since, points, t0 = 0, [], time.monotonic()
    while True:
        r = client.get(f"/api/jobs/{job}", params={"since": since})
        assert r.status_code == 200, r.text
        snap = r.json()
        points += snap["points"]
        since += len(snap["points"])
        if snap["status"] != "running":
            return snap, points
        assert time.monotonic() - t0 < timeout, "job did not finish"
        time.sleep(0.02)


def _refused(r, status, field):
    """A JSON error of the API's schema naming ``field``."""
    assert r.status_code == status, (r.status_code, r.text)
    assert r.headers["content-type"].startswith("application/json"), r.text
    body = r.json()
    assert set(body) == {"error", "field"} and body["error"], body
    assert body["field"] == field, body
    return body["error"]


# -- 1. a multi-harmonic transmission error in a sweep ---------------------------------------
def test_sweep_of_a_multi_harmonic_transmission_error(client):
    system = {"Fah": [0.1, 0.05], "phi_h": [0.0, 1.0], "Fm": 0.1, "bh": 1.0}
    w = {"start": 1.3, "stop": 1.4, "num": 2}
    r = client.post("/api/sweep", json={"system": system, "omega": w, "observable": "dte",
                                        "direction": "up", **TINY})  # fmt: skip
    assert r.status_code == 202, r.text
    snap, points = _wait(client, r.json()["job"])
    assert snap["status"] == "done", snap
    sw = geardyn.sweep(geardyn.GearRotorSystem(**system), omega=np.linspace(1.3, 1.4, 2),
                       direction="up", progress=False, n_keep=4, **TINY)  # fmt: skip
    expected = sw.poincare("dte")
    for p in points:  # (the static TE of both harmonics added, as Sweep.poincare has it)
        np.testing.assert_allclose(p["poincare"], expected[p["index"]], rtol=1e-12)
    # a mismatched phase count is the API's own 422, naming the field
    bad = {**system, "phi_h": [0.0, 1.0, 2.0]}
    r = client.post("/api/sweep", json={"system": bad, "omega": w, **TINY})
    assert r.status_code == 422 and r.json()["field"] == "phi_h", r.text


# -- 2. a preset name as geardyn.preset() reads it -------------------------------------------
@pytest.mark.parametrize("name", ["FIG17", "Fig17", "fig17%0a", "%20fig17", "TABLE1-K5"])
def test_preset_names_are_case_insensitive_as_in_preset(client, name):
    r = client.get(f"/api/presets/{name}")
    assert r.status_code == 200, r.text
    want = geardyn.preset(name.replace("%0a", "\n").replace("%20", " "))
    assert r.json()["name"] == want.name
    assert r.json()["parameters"]["kappa11"] == want.kappa11


def test_unknown_preset_is_a_json_error_naming_preset(client):
    for name in ("nope", "fig17x", "%00", "fig17%0afig6a"):
        _refused(client.get(f"/api/presets/{name}"), 422, "preset")


# -- 3. bodies nested deep -------------------------------------------------------------------
POSTS = ["/api/system", "/api/simulate", "/api/simulate?format=csv", "/api/sweep", "/api/map",
         "/api/branch"]  # fmt: skip


def _post_raw(client, path, text):
    return client.post(path, content=text.encode(), headers={"content-type": "application/json"})


@pytest.mark.parametrize("path", POSTS)
def test_deeply_nested_bodies_are_400_on_every_post(client, path):
    deep = "[" * 5000 + "]" * 5000  # 10 KB: deeper than the JSON decoder's stack
    _refused(_post_raw(client, path, deep), 400, "body")
    _refused(_post_raw(client, path, '{"preset": "fig17", "set": {"Fm": ' + deep + "}}"),
             400, "body")  # (the decoder fails before any field is known)
    mid = "[" * 600 + "]" * 600  # decoded, but deeper than the cap: the field it is under
    _refused(_post_raw(client, path, '{"preset": "fig17", "set": {"Fm": ' + mid + "}}"),
             400, "set")
    _refused(_post_raw(client, path, '{"preset": "fig17", "at": ' + mid + "}"), 400, "at")
    assert not client.app.state.jobs.running()


def test_the_depth_cap_is_exact():
    from geardyn.web.api import CAPS, BodyTooDeep, check_depth

    n = CAPS["body_depth"]
    ok = {"y0": [[[]]]}
    for _ in range(n - 4):
        ok = {"y0": ok}
    check_depth(ok)  # n levels
    with pytest.raises(BodyTooDeep, match=f"`y0` nests deeper than {n} levels"):
        check_depth({"y0": ok})
    check_depth([1, {"a": 2}, "x"])
    with pytest.raises(BodyTooDeep, match="`body` nests"):
        check_depth({"not a name": ok})


# -- 4. "set" takes the parameters of a system, not the preset's name ------------------------
def test_set_refuses_name_the_presets_own_argument(client):
    for value in ("x", 1, None, [1], {}, "fig6a"):
        body = {"preset": "fig17", "set": {"name": value, "Fm": 0.1}}
        msg = _refused(client.post("/api/system", json=body), 422, "name")
        assert msg.startswith("`name` is not a parameter")
    r = client.post("/api/sweep", json={"preset": "fig17", "set": {"name": "x"},
                                        "omega": {"start": 1.3, "stop": 1.4, "num": 2}})
    _refused(r, 422, "name")
    assert not client.app.state.jobs.running()


def test_set_still_takes_every_parameter(client):
    r = client.post("/api/system", json={"preset": "fig17", "set": {
        "kappa11": 0.3, "bearing": "roller", "clamp": "y_g1", "Fah": [0.1, 0.02]}})
    assert r.status_code == 200, r.text
    p = r.json()["parameters"]
    assert p["kappa11"] == 0.3 and p["bearing"] == "roller" and p["Fah"] == [0.1, 0.02]
    _refused(client.post("/api/system", json={"preset": "fig17", "set": {"bogus": 1}}),
             422, "bogus")


# -- 5. a path or method that is no route: JSON under /api -----------------------------------
@pytest.mark.parametrize("method, path, status, field", [
    ("GET", "/api/nope", 404, "path"),
    ("POST", "/api/nope/deeper?x=1", 404, "path"),
    ("GET", "/api/jobs", 404, "path"),
    ("GET", "/api/system", 405, "method"),
    ("POST", "/api/presets", 405, "method"),
    ("PUT", "/api/sweep", 405, "method"),
    ("DELETE", "/api", 405, "method"),
    ("POST", "/api/jobs/abc", 405, "method"),
    ("PATCH", "/api/jobs/abc/result.csv", 405, "method"),
])  # fmt: skip
def test_no_route_under_api_is_a_json_error(client, method, path, status, field):
    r = client.request(method, path)
    msg = _refused(r, status, field)
    assert method in msg if status == 405 else "GET /api lists" in msg
    if status == 405:
        assert "allow" in r.headers


def test_the_page_and_its_files_keep_their_plain_errors(client):
    for path in ("/nope", "/static/nope.js"):
        r = client.get(path)
        assert r.status_code == 404 and not r.headers["content-type"].startswith(
            "application/json")  # fmt: skip
    assert client.get("/").status_code == 200


# -- 6. finished jobs stay readable ----------------------------------------------------------
def _quick(reg, n_points=1):
    from geardyn.web.jobs import Job

    job = reg.start(Job("sweep", n_points), lambda job: [job.add({"i": i})
                                                         for i in range(n_points)])
    assert reg.wait(job.id, 10)
    return job


def test_a_just_finished_job_is_never_dropped_because_others_started():
    from geardyn.web.jobs import JobRegistry

    reg = JobRegistry(max_running=4)
    jobs = [_quick(reg) for _ in range(600)]  # far beyond any count cap
    assert all(reg.get(j.id) is j and j.status == "done" for j in jobs)


def test_finished_jobs_beyond_the_caps_go_oldest_first_after_the_grace_time():
    from geardyn.web.jobs import JobRegistry

    reg = JobRegistry(max_running=4, max_kept=10, grace_s=0.5, max_points=10**6)
    old = [_quick(reg) for _ in range(30)]
    assert all(reg.get(j.id) is j for j in old)  # (all within the grace time)
    time.sleep(0.55)
    new = [_quick(reg) for _ in range(5)]
    kept = [j for j in old if reg.get(j.id) is not None]
    assert kept == old[-5:]  # 10 kept in all: the 5 newest old ones and the new ones
    assert all(reg.get(j.id) is j for j in new)
    # the points' cap, the same way
    reg = JobRegistry(max_running=4, max_kept=1000, grace_s=0.2, max_points=100)
    big = [_quick(reg, 40) for _ in range(4)]
    time.sleep(0.25)
    reg.get("x")
    assert [reg.get(j.id) is not None for j in big] == [False, False, True, True]


def test_finished_jobs_expire_after_keep_s_and_running_ones_never():
    from geardyn.web.jobs import Job, JobRegistry

    reg = JobRegistry(max_running=4, keep_s=0.2, grace_s=0.0)
    done = _quick(reg)
    release = __import__("threading").Event()
    running = reg.start(Job("sweep", 1), lambda job: release.wait(10))
    assert reg.get(done.id) is done
    time.sleep(0.25)
    assert reg.get(done.id) is None
    assert reg.get(running.id) is running
    release.set()
    assert reg.wait(running.id, 10)


def test_polls_of_many_http_jobs_find_every_one(client):
    ids = []
    for _ in range(24):  # (more than the 16 the registry used to keep)
        r = client.post("/api/sweep", json={"preset": "fig17", "direction": "up",
                                            "omega": {"start": 1.4, "stop": 1.4, "num": 1},
                                            "transient": 0, "periods": 1})  # fmt: skip
        assert r.status_code == 202, r.text
        ids.append(r.json()["job"])
        _wait(client, ids[-1])
    for i in ids:
        assert client.get(f"/api/jobs/{i}").status_code == 200


# -- 7. a time-varying mesh stiffness through the API ----------------------------------------
RECT = geardyn.MeshStiffness.rectangular(1.6, 0.2, 0.1)
FOUR = geardyn.MeshStiffness.fourier([0.1, 0.02], [0.0, 1.0])


@pytest.mark.parametrize("value, want", [
    ("rectangular:1.6:0.2:0.1", RECT),
    ("Rectangular: 1.6 : 0.2 : 0.1", RECT),
    ({"kind": "rectangular", "contact_ratio": 1.6, "amplitude": 0.2, "phase": 0.1}, RECT),
    ("rectangular:1.6:0.2", geardyn.MeshStiffness.rectangular(1.6, 0.2)),
    ("fourier:0.1,0.02", geardyn.MeshStiffness.fourier([0.1, 0.02])),
    ({"kind": "fourier", "amplitudes": [0.1, 0.02], "phases": [0, 1]}, FOUR),
    ({"kind": "fourier", "amplitudes": 0.1}, geardyn.MeshStiffness.fourier(0.1)),
    ("none", None),
    (None, None),
])  # fmt: skip
def test_mesh_stiffness_in_every_system_input(client, value, want):
    from geardyn.web.api import mesh_stiffness_from, system_from

    assert mesh_stiffness_from(value) == want
    phys = {"m_g1": 1.0, "m_g2": 1.0, "I_g1": 8e-4, "I_g2": 8e-4, "d_g1": 0.08, "d_g2": 0.08,
            "k_h": 2e8, "k_hat": 5.0, "backlash": 2e-4}  # fmt: skip
    for body in ({"preset": "fig17", "set": {"mesh_stiffness": value}},
                 {"system": {"mesh_stiffness": value, "bh": 1.0}},
                 {"physical": {**phys, "mesh_stiffness": value}}):  # fmt: skip
        assert system_from(body).mesh_stiffness == want
        r = client.post("/api/system", json=body)
        assert r.status_code == 200, r.text
        assert r.json()["mesh_stiffness"] == (None if want is None else want.to_dict())
    assert mesh_stiffness_from(want.to_dict() if want else None) == want  # (round trip)


def test_a_point_with_a_rectangular_mesh_stiffness_is_the_public_api_result(client):
    body = {"preset": "fig17", "set": {"mesh_stiffness": "rectangular:1.6:0.2"}, "omega": 1.4,
            **TINY}  # fmt: skip
    r = client.post("/api/simulate", json=body)
    assert r.status_code == 200, r.text
    tr = geardyn.simulate(geardyn.preset("fig17", mesh_stiffness=geardyn.MeshStiffness
                                         .rectangular(1.6, 0.2)), 1.4, tangent=True,
                          save=geardyn.SaveAt(per_period=16), transient=2, periods=4)
    np.testing.assert_allclose(r.json()["final_state"], tr.final_state, rtol=1e-12)
    r = client.post("/api/sweep", json={**body, "omega": {"start": 1.3, "stop": 1.4, "num": 2},
                                        "direction": "up"})  # fmt: skip
    assert r.status_code == 202, r.text
    snap, points = _wait(client, r.json()["job"])
    assert snap["status"] == "done" and len(points) == 2
    assert snap["meta"]["linear"] is None  # (no linear response of a time-varying stiffness)


@pytest.mark.parametrize("value, words", [
    ("rectangular:2.5:0.2", "`mesh_stiffness`: `contact_ratio` must be in [1.001, 1.999]"),
    ("rectangular:1.6", "`mesh_stiffness` must be"),
    ("rectangular:1.6:x", "`mesh_stiffness` must be"),
    ("fourier:", "`mesh_stiffness` must be"),
    ("fourier:1.2", "`mesh_stiffness`: `amplitudes`"),
    ("triangle:1", "`mesh_stiffness` must be"),
    ("none:1", "`mesh_stiffness` must be"),
    (1.5, "`mesh_stiffness` must be"),
    ([0.1], "`mesh_stiffness` must be"),
    (True, "`mesh_stiffness` must be"),
    ({"kind": "square"}, "`mesh_stiffness` must be"),
    ({"kind": "rectangular", "contact_ratio": 1.6}, "needs contact_ratio and amplitude"),
    ({"kind": "rectangular", "contact_ratio": 1.6, "amplitude": 0.1, "x": 1}, "`x` is not"),
    ({"kind": "rectangular", "contact_ratio": "1.6", "amplitude": 0.1}, "`contact_ratio`"),
    ({"kind": "rectangular", "contact_ratio": 1.6, "amplitude": None}, "`amplitude`"),
    ({"kind": "fourier", "amplitudes": [0.1, "a"]}, "`amplitudes[1]`"),
    ({"kind": "fourier", "amplitudes": [0.1], "phases": [0, 1]}, "`phases`"),
    ({"kind": "fourier", "amplitudes": {"a": 1}}, "`amplitudes"),
])  # fmt: skip
def test_bad_mesh_stiffness_is_422_naming_the_field(client, value, words):
    for body in ({"preset": "fig17", "set": {"mesh_stiffness": value}},
                 {"system": {"mesh_stiffness": value}}):
        msg = _refused(client.post("/api/system", json=body), 422, "mesh_stiffness")
        assert words in msg, msg


# -- found by the fuzz tier (tests/test_fuzz_web.py) -----------------------------------------
@pytest.mark.parametrize("name", ["table1-k5", "fig11", "fig17"])
def test_sweep_of_a_preset_whose_scale_has_no_backlash(client, name):
    """Table 1's presets have a physical scale without b_c: the linear overlay has no
    micrometres then (it was a TypeError, HTTP 500, for every omega sweep of them)."""
    r = client.post("/api/sweep", json={"preset": name, "omega": {"start": 0.9, "stop": 1.0,
                                        "num": 1}, "direction": "up", **TINY})  # fmt: skip
    assert r.status_code == 202, r.text
    snap, _ = _wait(client, r.json()["job"])
    assert snap["status"] == "done"
    has_um = geardyn.preset(name).scale.b_c is not None
    assert ("dte_a_um" in snap["meta"]["linear"]) == has_um


def test_a_map_of_fewer_than_eight_periods_is_not_refused_for_n_keep(client):
    """A map kept 8 Poincare samples whatever ``periods`` was: ``"periods": 3`` (valid) was
    refused naming `n_keep`, a field the request does not have."""
    body = {"preset": "fig17", "x": {"name": "omega", "start": 1.3, "stop": 1.4, "num": 2},
            "y": {"name": "Fm", "start": 0.1, "stop": 0.2, "num": 1}, **TINY, "periods": 3}
    r = client.post("/api/map", json=body)
    assert r.status_code == 202, r.text
    snap, points = _wait(client, r.json()["job"])
    assert snap["status"] == "done" and len(points) == 2
    m = geardyn.regime_map(geardyn.preset("fig17"), ("omega", [1.3, 1.4]), ("Fm", [0.1]),
                           progress=False, n_keep=3, **{**TINY, "periods": 3})  # fmt: skip
    for p in points:
        assert p["kind"] == m.kinds[p["iy"], p["ix"]]


def test_plot_arrays_of_subnormal_size_are_returned_unrounded():
    """Rounding a time history of size 5e-324 to 7 significant digits asked numpy for 330
    decimals (an overflow warning; an error, HTTP 500, where warnings are errors)."""
    from geardyn.web.api import _plot_array

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        a = np.array([0.0, 5e-324, -1e-300])
        np.testing.assert_array_equal(_plot_array(a), a)
        np.testing.assert_array_equal(_plot_array([0.0, 1.23456789]), [0.0, 1.234568])
