"""The explorer's JSON API (geardyn.web) through an HTTP test client: every endpoint, the
422 messages (the same one-line messages as the Python API), the caps, the token rule,
cancel and abandon (the workers are freed), and the per-point callback of the study engine
that streams the points (cross-checked against the results the public API returns)."""

from __future__ import annotations

import socket
import threading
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

from geardyn.study._task import Cancelled  # noqa: E402
from geardyn.web import create_app  # noqa: E402

BASE = "http://127.0.0.1:8765"
FAST = {"transient": 300, "periods": 128}


@pytest.fixture
def client():
    app = create_app(warmup=False)
    with TestClient(app, base_url=BASE) as c:
        yield c


def _wait(client, job, timeout=60.0):
    """Poll a job until it ends; return (final snapshot, every point in order of arrival)."""
    since, points, t0 = 0, [], time.monotonic()
    while True:
        r = client.get(f"/api/jobs/{job}", params={"since": since})
        assert r.status_code == 200, r.text
        snap = r.json()
        points += snap["points"]
        since += len(snap["points"])
        assert snap["done"] == since
        if snap["status"] != "running":
            return snap, points
        assert time.monotonic() - t0 < timeout, "job did not finish"
        time.sleep(0.02)


def _study_threads():
    return [t for t in threading.enumerate()
            if t.name.startswith(("geardyn-study", "geardyn-web-job")) and t.is_alive()]


def _message(fn, *a, **kw) -> str:
    with pytest.raises(geardyn.ParameterError) as e:
        fn(*a, **kw)
    return " ".join(str(e.value).split())


# -- the engine's per-point callback ---------------------------------------------------------
@pytest.mark.parametrize("warm", [True, False])
def test_sweep_on_point_reports_every_point_as_the_result_has_it(warm):
    s = geardyn.preset("fig17")
    w = np.linspace(1.36, 1.44, 5)
    seen = []
    sw = geardyn.sweep(s, omega=w, direction="both", warm_start=warm, progress=False,
                       on_point=lambda d, i, row, reason: seen.append((d, i, row, reason)),
                       **FAST)  # fmt: skip
    assert sorted((d, i) for d, i, _, _ in seen) == sorted(
        (d, i) for d in ("up", "down") for i in range(w.size))
    for d, i, row, reason in seen:
        k = sw.directions.index(d)
        assert row["kind"] == sw.data["kind"][k, i]
        np.testing.assert_array_equal(row["measures"], sw.data["measures"][k, i])
        np.testing.assert_array_equal(row["final_state"], sw.data["final_state"][k, i])
        assert reason == sw.reason[k, i]
    if warm:  # a warm branch reports its points in its direction of travel
        up = [i for d, i, _, _ in seen if d == "up"]
        down = [i for d, i, _, _ in seen if d == "down"]
        assert up == sorted(up) and down == sorted(down, reverse=True)


def test_raising_from_on_point_stops_the_sweep_and_frees_the_workers():
    s = geardyn.preset("fig17")
    calls = []

    def stop(d, i, row, reason):
        calls.append(i)
        raise Cancelled("test")

    with pytest.raises(Cancelled):  # points of about 50 ms each
        geardyn.sweep(s, omega=np.linspace(1.3, 1.6, 40), warm_start=False, workers=2,
                      progress=False, on_point=stop, transient=5000, periods=128)
    # the point that raised, the one beside it, and at most one that worker took meanwhile
    assert 1 <= len(calls) <= 3
    assert not [t for t in threading.enumerate() if t.name.startswith("geardyn-study")]


def test_regime_map_on_point_matches_the_map():
    s = geardyn.preset("fig17")
    seen = {}
    m = geardyn.regime_map(s, ("omega", [1.35, 1.4, 1.5]), ("Fm", [0.1, 0.15]), progress=False,
                           on_point=lambda iy, ix, row, r: seen.setdefault((iy, ix), row),
                           **FAST)  # fmt: skip
    assert sorted(seen) == [(iy, ix) for iy in range(2) for ix in range(3)]
    for (iy, ix), row in seen.items():
        assert row["kind"] == m.data["kind"][iy, ix]
        assert row["lyapunov"] == m.data["lyapunov"][iy, ix]


# -- presets and systems ---------------------------------------------------------------------
def test_presets_and_their_linear_frequencies(client):
    r = client.get("/api/presets")
    assert r.status_code == 200
    names = [p["name"] for p in r.json()]
    assert names == list(geardyn.presets())
    one = client.get("/api/presets/table1-k5").json()
    # Table 1 of the paper, k-hat = 5: 0.758, 1.118, 1.475
    np.testing.assert_allclose(one["frequencies"], [0.758, 1.118, 1.475], atol=6e-4)
    assert one["parameters"]["kappa11"] == 1.25
    r = client.get("/api/presets/nope")
    assert r.status_code == 422
    assert r.json()["error"] == _message(geardyn.preset, "nope")


def test_system_frequencies_follow_the_edit_and_match_an_eigen_solution(client):
    r = client.post("/api/system", json={"preset": "fig17", "set": {"kappa11": 2.0}})
    assert r.status_code == 200, r.text
    f = r.json()["frequencies"]
    # independent: the undamped linear 3-DOF model of eq. (3a), M x'' + K x = 0
    k11, k22, k13, k23 = 2.0, 1.25, 0.25, 0.25
    M = np.array([[1, 0, 0], [0, 1, 0], [-1, 1, 1]], float)
    K = np.array([[k11, 0, k13], [0, k22, -k23], [0, 0, 1]], float)
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    np.testing.assert_allclose(f, np.sqrt(lam), rtol=1e-9)


@pytest.mark.parametrize("body, call", [
    ({"preset": "fig17", "set": {"kappa11": -1}},
     lambda: geardyn.preset("fig17", kappa11=-1)),
    ({"preset": "fig17", "set": {"Fm": "abc"}}, lambda: geardyn.preset("fig17", Fm="abc")),
    ({"system": {"zeta33": -0.1}}, lambda: geardyn.GearRotorSystem(zeta33=-0.1)),
    ({"preset": "fig17", "set": {"foo": 1}}, lambda: geardyn.preset("fig17", foo=1)),
    ({"preset": "fig17", "set": {"scale": "x"}}, lambda: geardyn.preset("fig17", scale="x")),
    ({"preset": "fig17", "set": {"bearing": "zz"}},
     lambda: geardyn.preset("fig17", bearing="zz")),
])  # fmt: skip
def test_system_errors_are_422_with_the_api_message_and_field(client, body, call):
    r = client.post("/api/system", json=body)
    assert r.status_code == 422
    msg = _message(call)
    assert r.json()["error"] == msg
    assert r.json()["field"] == msg.split("`")[1]


PHYS = dict(m_g1=1.0, m_g2=1.0, I_g1=8e-4, I_g2=8e-4, d_g1=0.08, d_g2=0.08, k_h=2e8,
            k_hat=5.0, zeta_h=0.05, backlash=2e-4, T_mean=80.0, e_amp=5e-6)  # fmt: skip


def test_si_system_is_from_physical(client):
    r = client.post("/api/system", json={"physical": PHYS})
    assert r.status_code == 200, r.text
    s = geardyn.GearRotorSystem.from_physical(**PHYS)
    got, want = r.json()["parameters"], s.parameters()
    assert got.keys() == want.keys()
    for k, v in want.items():
        assert got[k] == (pytest.approx(v, rel=1e-12) if isinstance(v, float) else v), k
    np.testing.assert_allclose(r.json()["frequencies"], [0.758, 1.118, 1.475], atol=6e-4)
    bad = client.post("/api/system", json={"physical": {**PHYS, "k_h": -1.0}})
    assert bad.status_code == 422
    assert bad.json()["error"] == _message(geardyn.GearRotorSystem.from_physical,
                                           **{**PHYS, "k_h": -1.0})  # fmt: skip
    missing = client.post("/api/system", json={"physical": {"m_g1": 1.0}})
    assert missing.status_code == 422 and missing.json()["field"] == "m_g2"
    unknown = client.post("/api/system", json={"physical": {**PHYS, "mass": 1}})
    assert unknown.status_code == 422 and unknown.json()["field"] == "mass"


# -- one point -------------------------------------------------------------------------------
def test_simulate_chaotic_point_is_the_public_api_result(client):
    # 512 kept periods: the zero band (0.04) is far below the exponent (0.13), so the point
    # is chaotic on any machine (over 128 it is undetermined or chaotic, as round-off goes)
    r = client.post("/api/simulate", json={"preset": "fig17", "omega": 1.40, **FAST,
                                           "periods": 512})  # fmt: skip
    assert r.status_code == 200, r.text
    d = r.json()
    tr = geardyn.simulate(geardyn.preset("fig17"), 1.40, periods=512, transient=300,
                          save=geardyn.SaveAt(per_period=64), tangent=True)  # fmt: skip
    st = geardyn.classify(tr)
    assert d["class"]["kind"] == st.kind == "chaotic"
    assert d["class"]["lyapunov"] == pytest.approx(st.lyapunov, rel=1e-12)
    assert d["class"]["lyapunov"] > 0
    # independent estimate of the largest exponent (Benettin, renormalised every period)
    ly = geardyn.lyapunov(geardyn.preset("fig17"), 1.40, periods=400, transient=300)
    assert ly.exponent > 0
    assert len(d["poincare"]["p"]) == 512
    np.testing.assert_allclose(d["poincare"]["p"], tr.poincare[:, 2], rtol=1e-6, atol=1e-9)
    assert d["regimes"]["p"]["regime"] == st.regimes["p"].regime
    assert d["final_state"] == pytest.approx(list(tr.final_state))


def test_simulate_harmonic_point_has_one_line_at_the_forcing_frequency(client):
    d = client.post("/api/simulate", json={"preset": "fig17", "omega": 1.58, **FAST}).json()
    assert d["class"]["kind"] == "harmonic" and d["class"]["period"] == 1
    f, a = np.array(d["spectrum"]["frequency"]), np.array(d["spectrum"]["amplitude"])
    k = 1 + np.argmax(a[1:])  # (bin 0 is the mean)
    assert f[k] == pytest.approx(1.0)
    # the first-harmonic amplitude agrees with the measure p_h1 of the API
    assert a[k] == pytest.approx(d["measures"]["p_h1"], rel=1e-6)
    # Poincare points of a period-one motion coincide
    assert np.ptp(d["poincare"]["p"]) < 1e-6


def test_simulate_with_a_start_state_and_a_parameter_override(client):
    y0 = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    body = {"preset": "fig17", "omega": 1.4, "y0": y0, "at": {"Fm": 0.12}, **FAST}
    d = client.post("/api/simulate", json=body).json()
    tr = geardyn.simulate(geardyn.preset("fig17", Fm=0.12), 1.4, periods=128, transient=300,
                          y0=y0, save=geardyn.SaveAt(per_period=64), tangent=True)  # fmt: skip
    assert d["final_state"] == pytest.approx(list(tr.final_state), rel=1e-12)
    assert d["class"]["kind"] == geardyn.classify(tr).kind


@pytest.mark.parametrize("extra, field", [
    ({"periods": 99_999}, "periods"), ({"transient": 10**6}, "transient"),
    ({"per_period": 1024}, "per_period"), ({"omega": -1}, "omega"), ({"omega": "x"}, "omega"),
    ({"y0": [0, 0]}, "y0"), ({"method": "euler"}, "method"), ({"at": {"nope": 1}}, "at"),
])  # fmt: skip
def test_simulate_caps_and_errors(client, extra, field):
    r = client.post("/api/simulate", json={"preset": "fig17", "omega": 1.4, **extra})
    assert r.status_code == 422, r.text
    assert r.json()["field"] == field
    assert "\n" not in r.json()["error"]


def test_cap_message_is_the_api_check():
    from geardyn._validate import check_int

    msg = _message(check_int, "periods", 99_999, 1, 2048)
    app = create_app(warmup=False)
    with TestClient(app, base_url=BASE) as c:
        r = c.post("/api/simulate", json={"preset": "fig17", "omega": 1.4, "periods": 99_999})
    assert r.json()["error"] == msg


def test_body_cap_and_bad_json(client):
    from geardyn.web.api import CAPS

    big = b'{"preset": "fig17", "pad": "' + b"x" * CAPS["body_bytes"] + b'"}'
    r = client.post("/api/simulate", content=big, headers={"content-type": "application/json"})
    assert r.status_code == 413 and r.json()["field"] == "body"
    r = client.post("/api/simulate", content=b"{not json",
                    headers={"content-type": "application/json"})
    assert r.status_code == 422 and r.json()["field"] == "body"
    # a form or text body (what another site's page could send without a preflight)
    r = client.post("/api/sweep", content=b'{"preset": "fig17"}',
                    headers={"content-type": "text/plain"})
    assert r.status_code == 415 and r.json()["field"] == "content-type"
    assert not client.app.state.jobs.running()
    r = client.post("/api/simulate", json=[1, 2])
    assert r.status_code == 422 and r.json()["field"] == "body"


def test_point_downloads(client, tmp_path):
    body = {"preset": "fig17", "omega": 1.58, "transient": 50, "periods": 8}
    r = client.post("/api/simulate?format=csv", json=body)
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/csv")
    rows = r.text.strip().splitlines()
    assert rows[0].split(",")[:4] == ["t", "y_g1", "y_g2", "p"] and len(rows) == 1 + 8 * 64
    r = client.post("/api/simulate?format=nc", json=body)
    assert r.status_code == 200 and r.content[:4] == b"\x89HDF"
    xr = pytest.importorskip("xarray")
    path = tmp_path / "p.nc"
    path.write_bytes(r.content)
    with xr.open_dataset(path) as ds:
        assert ds.sizes["time"] == 8 * 64
    assert client.post("/api/simulate?format=exe", json=body).status_code == 422


# -- jobs ------------------------------------------------------------------------------------
def test_sweep_job_streams_points_and_matches_geardyn_sweep(client, tmp_path):
    body = {"preset": "fig17", "omega": {"start": 1.3, "stop": 1.6, "num": 7},
            "direction": "both", "warm": False, **FAST}  # fmt: skip
    r = client.post("/api/sweep", json=body)
    assert r.status_code == 202, r.text
    job = r.json()["job"]
    assert r.json()["total"] == 14
    snap, points = _wait(client, job)
    assert snap["status"] == "done" and snap["done"] == snap["total"] == 14
    assert snap["first_point_s"] is not None and snap["first_point_s"] <= snap["elapsed_s"]
    sw = geardyn.sweep(geardyn.preset("fig17"), omega=np.linspace(1.3, 1.6, 7),
                       warm_start=False, progress=False, **FAST)  # fmt: skip
    for p in points:
        k = sw.directions.index(p["direction"])
        assert p["kind"] == sw.kinds(p["direction"])[p["index"]]
        assert p["measures"]["p_a"] == pytest.approx(sw.measure("p_a", p["direction"])[p["index"]])
        assert p["value"] == sw.values[p["index"]]
        assert p["ok"] == bool(sw.ok[k, p["index"]])
    # the linear response (dashed) is the API's
    lin = snap["meta"]["linear"]
    ref = geardyn.linear_response(geardyn.preset("fig17"), lin["omega"]).of("p")
    np.testing.assert_allclose(lin["p_a"], ref)
    # a cold sweep (each point from rest) reports no jumps: a jump is a warm branch's
    assert snap["meta"]["warm"] is False
    assert all(j == [] for j in snap["meta"]["jumps"].values()), snap["meta"]["jumps"]
    # downloads of the result
    nc = client.get(f"/api/jobs/{job}/result.nc")
    assert nc.status_code == 200
    xr = pytest.importorskip("xarray")
    (tmp_path / "s.nc").write_bytes(nc.content)
    with xr.open_dataset(tmp_path / "s.nc") as ds:
        np.testing.assert_allclose(ds["p_a"].sel(direction="up").values, sw.measure("p_a", "up"))
    csv = client.get(f"/api/jobs/{job}/result.csv")
    assert csv.status_code == 200 and len(csv.text.strip().splitlines()) == 1 + 14


def test_warm_sweep_job_points_arrive_in_the_direction_of_travel(client):
    body = {"preset": "fig6a", "omega": {"start": 0.3, "stop": 0.6, "num": 6},
            "direction": "down", "warm": True, "transient": 200, "periods": 64}  # fmt: skip
    snap, points = _wait(client, client.post("/api/sweep", json=body).json()["job"])
    assert snap["status"] == "done"
    assert [p["index"] for p in points] == [5, 4, 3, 2, 1, 0]
    sw = geardyn.sweep(geardyn.preset("fig6a"), omega=np.linspace(0.3, 0.6, 6),
                       direction="down", transient=200, periods=64, progress=False)
    assert [p["measures"]["y_g2a"] for p in sorted(points, key=lambda p: p["index"])] == \
        pytest.approx(sw.measure("y_g2a", "down").tolist())
    # a warm sweep's jumps are those of Sweep.jumps
    for m in ("p_a", "y_g2a"):
        assert len(snap["meta"]["jumps"][m]) == len(sw.jumps(m))


def test_a_warm_point_is_reproduced_from_its_predecessors_final_state(client):
    # what the page does when a point of a warm branch is clicked
    body = {"preset": "fig6a", "omega": {"start": 0.4, "stop": 0.5, "num": 3},
            "direction": "up", "warm": True, "transient": 200, "periods": 64}  # fmt: skip
    _, points = _wait(client, client.post("/api/sweep", json=body).json()["job"])
    prev, p = points[0], points[1]
    names = client.get("/api/presets/fig6a").json()["state_names"]  # (a clamped model)
    full = ["y_g1", "y_g2", "p", "y_g1_dot", "y_g2_dot", "p_dot"]
    y0 = [prev["final_state"][full.index(n)] for n in names]
    r = client.post("/api/simulate", json={"preset": "fig6a", "omega": p["value"], "y0": y0,
                                           "transient": 200, "periods": 64})  # fmt: skip
    assert r.status_code == 200, r.text
    d = r.json()
    assert d["class"]["kind"] == p["kind"]
    for k in ("p_a", "y_g2a", "dte_a"):
        assert d["measures"][k] == pytest.approx(p["measures"][k], rel=1e-12), k


def test_bifurcation_job_carries_the_poincare_samples(client):
    body = {"preset": "fig17", "parameter": "Fm", "values": {"start": 0.1, "stop": 0.12,
            "num": 2}, "omega": 1.44, "observable": "p", "warm": False, "direction": "up",
            **FAST}  # fmt: skip
    snap, points = _wait(client, client.post("/api/sweep", json=body).json()["job"])
    assert snap["status"] == "done" and snap["kind"] == "bifurcation"
    bd = geardyn.bifurcation_diagram(geardyn.preset("fig17"), "Fm", [0.1, 0.12], omega=1.44,
                                     direction="up", warm_start=False, progress=False,
                                     **FAST)  # fmt: skip
    for p in points:
        np.testing.assert_allclose(p["poincare"], bd.sweep.poincare("p", "up")[p["index"]])
    body = {**body, "observable": "dte", "set": {"phi_h": 0.5}}  # dte = p + e at a sample
    _, points = _wait(client, client.post("/api/sweep", json=body).json()["job"])
    bd = geardyn.bifurcation_diagram(geardyn.preset("fig17", phi_h=0.5), "Fm", [0.1, 0.12],
                                     omega=1.44, observable="dte", direction="up",
                                     warm_start=False, progress=False, **FAST)  # fmt: skip
    for p in points:
        np.testing.assert_allclose(p["poincare"], bd.sweep.poincare("dte", "up")[p["index"]])


def test_map_job_matches_regime_map(client):
    body = {"preset": "fig17", "x": {"name": "omega", "start": 1.35, "stop": 1.5, "num": 3},
            "y": {"name": "Fm", "start": 0.1, "stop": 0.15, "num": 2}, **FAST}
    snap, points = _wait(client, client.post("/api/map", json=body).json()["job"])
    assert snap["status"] == "done" and len(points) == 6
    m = geardyn.regime_map(geardyn.preset("fig17"), ("omega", np.linspace(1.35, 1.5, 3)),
                           ("Fm", np.linspace(0.1, 0.15, 2)), progress=False, **FAST)
    for p in points:
        assert p["kind"] == m.kinds[p["iy"], p["ix"]]
    csv = client.get(f"/api/jobs/{snap['id']}/result.csv")
    assert len(csv.text.strip().splitlines()) == 7
    big = {**body, "x": {**body["x"], "num": 100}, "y": {**body["y"], "num": 100}}
    r = client.post("/api/map", json=big)
    assert r.status_code == 422 and r.json()["field"] == "x.num"


def test_branch_job_is_continue_branch(client):
    body = {"preset": "fig17", "method": "shooting", "omega": {"start": 1.6, "stop": 1.45}}
    snap, points = _wait(client, client.post("/api/branch", json=body).json()["job"])
    assert snap["status"] == "done", snap["error"]
    b = geardyn.continue_branch(geardyn.shoot(geardyn.preset("fig17"), 1.6), "omega", 1.45,
                                max_points=300)  # fmt: skip
    (p,) = points
    np.testing.assert_allclose(p["values"], b.values)
    assert p["stable"] == b.stable.tolist()
    assert [x["kind"] for x in p["bifurcations"]] == [x.kind for x in b.bifurcations]
    # the period doubling of the period-one orbit is where the sweep's class changes
    pd = [x["value"] for x in p["bifurcations"] if x["kind"] == "period-doubling"]
    assert pd and 1.48 < pd[0] < 1.50
    assert client.get(f"/api/jobs/{snap['id']}/result.nc").status_code == 422


@pytest.mark.parametrize("extra, field", [
    ({"omega": {"start": 1.3, "stop": 1.6, "num": 10_000}}, "omega.num"),
    ({"omega": {"start": 1.3, "stop": 1.6}}, "omega.num"),
    ({"omega": {"start": -1, "stop": 1.6, "num": 3}}, "omega"),
    ({"direction": "sideways"}, "direction"), ({"warm": "yes"}, "warm"),
    ({"periods": 10**5}, "periods"), ({"parameter": "nope"}, "parameter"),
])  # fmt: skip
def test_sweep_errors_are_422_before_any_work(client, extra, field):
    body = {"preset": "fig17", "omega": {"start": 1.3, "stop": 1.6, "num": 3}, **extra}
    r = client.post("/api/sweep", json=body)
    assert r.status_code == 422, r.text
    if field is not None:
        assert r.json()["field"] == field
    assert not client.app.state.jobs.running()


LONG = {"preset": "fig17", "omega": {"start": 1.3, "stop": 1.6, "num": 401},
        "direction": "both", "warm": False, "transient": 20_000, "periods": 2048}


def test_cancel_stops_the_job_and_frees_its_workers(client):
    job = client.post("/api/sweep", json=LONG).json()["job"]
    t0 = time.monotonic()
    while client.get(f"/api/jobs/{job}").json()["done"] == 0:
        assert time.monotonic() - t0 < 30
        time.sleep(0.02)
    r = client.delete(f"/api/jobs/{job}")
    assert r.status_code == 200 and r.json()["cancel_requested"]
    assert client.app.state.jobs.wait(job, timeout=20)
    snap = client.get(f"/api/jobs/{job}").json()
    assert snap["status"] == "cancelled"
    assert snap["done"] < snap["total"]
    assert not _study_threads()
    assert client.delete("/api/jobs/unknown").status_code == 404


def test_abandoned_job_is_cancelled_and_frees_its_workers():
    app = create_app(warmup=False, abandon_s=0.3)
    with TestClient(app, base_url=BASE) as c:
        job = c.post("/api/sweep", json=LONG).json()["job"]
        assert app.state.jobs.wait(job, timeout=30)  # nobody polls it
        snap = app.state.jobs.get(job).snapshot()
    assert snap["status"] == "cancelled" and "abandoned" in snap["error"]
    assert not _study_threads()


def test_concurrent_job_cap_is_429():
    app = create_app(warmup=False, max_jobs=1)
    with TestClient(app, base_url=BASE) as c:
        job = c.post("/api/sweep", json=LONG).json()["job"]
        r = c.post("/api/sweep", json=LONG)
        assert r.status_code == 429 and "cap" in r.json()["error"]
        c.delete(f"/api/jobs/{job}")
        assert app.state.jobs.wait(job, timeout=20)
        short = {**LONG, "omega": {"start": 1.3, "stop": 1.6, "num": 2}, "transient": 10,
                 "periods": 8}  # fmt: skip
        assert c.post("/api/sweep", json=short).status_code == 202  # a slot again
    assert not _study_threads()


def test_quick_requests_are_capped_too():
    app = create_app(warmup=False, workers=1, max_pending=1)
    heavy = {"preset": "fig17", "omega": 1.4, "transient": 20_000, "periods": 2048}
    codes = []
    with TestClient(app, base_url=BASE) as c:
        def post():
            codes.append(c.post("/api/simulate", json=heavy).status_code)

        threads = [threading.Thread(target=post) for _ in range(3)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(60)
        assert sorted(codes)[0] == 200 and 429 in codes, codes
        r = c.post("/api/simulate", json={"preset": "fig17", "omega": 1.4, "periods": 8})
        assert r.status_code == 200  # answered again once the others are


def test_job_errors(client):
    assert client.get("/api/jobs/nope").status_code == 404
    job = client.post("/api/sweep", json={"preset": "fig17", "omega": {"start": 1.3,
                      "stop": 1.4, "num": 2}, "transient": 10, "periods": 8}).json()["job"]
    assert client.get(f"/api/jobs/{job}?since=-1").status_code == 422
    _wait(client, job)
    assert client.get(f"/api/jobs/{job}/result.exe").status_code == 422


# -- the page and security -------------------------------------------------------------------
def test_page_and_static_files_are_served_offline(client):
    r = client.get("/")
    assert r.status_code == 200 and "geardyn explorer" in r.text
    assert 'src="static/plotly.min.js"' in r.text
    for page in (r.text, client.get("/static/app.js").text):  # nothing from the network
        assert "http://" not in page and "https://" not in page and "//cdn" not in page
    js = client.get("/static/plotly.min.js")
    assert js.status_code == 200 and len(js.content) > 1_000_000  # the plotly package's bundle
    assert client.get("/static/app.js").status_code == 200
    assert client.get("/static/style.css").status_code == 200
    api = client.get("/api").json()
    assert any("/api/sweep" in r for r in api["routes"])
    # a description that wraps in the route table arrives whole, one line per route
    (sim,) = [r for r in api["routes"] if r.startswith("POST /api/simulate")]
    assert sim.endswith("spectrum, regime (?format=nc|csv: file)")
    assert len(api["routes"]) == 13


def test_no_file_system_path_reaches_outside_the_static_folder(client):
    for path in ("/static/../app.py", "/static/..%2f..%2fpyproject.toml",
                 "/static/%2e%2e/api.py", "/static//etc/passwd"):
        r = client.get(path)
        assert r.status_code == 404, path


def test_loopback_server_refuses_foreign_host_headers():
    app = create_app(warmup=False)
    with TestClient(app, base_url="http://evil.example") as c:
        assert c.get("/api/presets").status_code == 400
    with TestClient(app, base_url="http://localhost:8765") as c:
        assert c.get("/api/presets").status_code == 200
    with TestClient(app, base_url="http://[::1]:8765") as c:
        assert c.get("/api/presets").status_code == 200
    with TestClient(app, base_url="http://127.0.0.1.evil.example") as c:
        assert c.get("/api/presets").status_code == 400


def test_token_is_required_when_given():
    app = create_app(warmup=False, token="s3cret-token", host="0.0.0.0")
    with TestClient(app, base_url="http://192.0.2.1:8765") as c:
        r = c.get("/api/presets")
        assert r.status_code == 403 and r.json()["field"] == "token"
        assert c.get("/").status_code == 403
        assert c.get("/api/presets", params={"token": "wrong"}).status_code == 403
        assert c.get("/api/presets",
                     headers={"authorization": "Bearer s3cret-token"}).status_code == 200
        r = c.get("/", params={"token": "s3cret-token"})
        assert r.status_code == 200 and "geardyn_token=s3cret-token" in r.headers["set-cookie"]
        # the page's own requests carry the cookie it was given
        assert c.get("/api/presets").status_code == 200
        c.cookies.clear()
        assert c.post("/api/system", json={"preset": "fig17"}).status_code == 403


def test_serve_makes_a_token_for_any_host_but_loopback(monkeypatch):
    import uvicorn

    from geardyn.web import serve

    apps = []
    monkeypatch.setattr(uvicorn, "run", lambda app, **kw: apps.append((app, kw)))
    lines = []
    serve(host="0.0.0.0", port=9999, echo=lines.append)
    app, kw = apps[-1]
    assert kw["host"] == "0.0.0.0" and kw["port"] == 9999
    assert app.state.token and f"?token={app.state.token}" in lines[0]
    lines.clear()
    serve(host="127.0.0.1", echo=lines.append)
    assert apps[-1][0].state.token is None and "token" not in lines[0]


def test_cli_serve_options():
    from click.testing import CliRunner

    from geardyn.cli import main

    r = CliRunner().invoke(main, ["serve", "--port", "0"])
    assert r.exit_code == 2 and r.output.startswith("error:") and "Traceback" not in r.output
    with socket.socket() as s:  # a port in use: one line, exit 2
        s.bind(("127.0.0.1", 0))
        s.listen()
        r = CliRunner().invoke(main, ["serve", "--port", str(s.getsockname()[1])])
    assert r.exit_code == 2 and r.output.startswith("error: cannot serve on 127.0.0.1:")
    assert len(r.output.strip().splitlines()) == 1
    r = CliRunner().invoke(main, ["serve", "--help"])
    assert r.exit_code == 0 and "--open" in r.output and "--host" in r.output


def test_clean_json_values():
    from geardyn.web.api import clean

    out = clean({"a": np.array([1.0, np.nan, np.inf]), "b": np.int64(3), "c": (np.float32(2),)})
    assert out == {"a": [1.0, None, None], "b": 3, "c": [2.0]}


def test_the_field_of_a_message_is_a_name_not_a_command():
    from geardyn.web.api import field_of

    assert field_of("unknown preset 'nope'; `geardyn presets` lists all 66") == "preset"
    assert field_of("`omega` must be in [0.0001, 10000] (got -1)") == "omega"
    assert field_of("see `geardyn presets`, then `periods` must be >= 1") == "periods"
    assert field_of("no field here") is None


@pytest.mark.parametrize("host, local", [("0.0.0.0", "127.0.0.1"), ("::", "[::1]")])
def test_cli_serve_on_all_interfaces_prints_a_url_a_browser_opens(monkeypatch, host, local):
    # http://0.0.0.0:PORT/ is an address to bind, not one to open: the printed URL is the
    # loopback one, and the next line says it listens everywhere (and the name to use)
    import uvicorn
    from click.testing import CliRunner

    from geardyn import web
    from geardyn.cli import main

    monkeypatch.setattr(uvicorn, "run", lambda app, **kw: None)
    monkeypatch.setattr(web, "_check_bind", lambda host, port: None)
    r = CliRunner().invoke(main, ["serve", "--host", host, "--port", "9999"])
    assert r.exit_code == 0, r.output
    lines = r.output.splitlines()
    assert lines[0].startswith(f"geardyn explorer: http://{local}:9999/?token=")
    assert "0.0.0.0" not in lines[0] and "[::]" not in lines[0]
    token = lines[0].rsplit("?token=", 1)[1]
    assert "all interfaces" in lines[1] and f":9999/?token={token}" in lines[1]
    assert socket.gethostname() in lines[1]
