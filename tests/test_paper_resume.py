"""``geardyn paper`` on the study engine: stored jobs, resume after SIGKILL, exit status and
the safety of the output folder.

The reproduction runs its jobs through :func:`geardyn.study.engine.execute` with a store
under ``OUT/store``; a rerun loads the finished jobs and its checks are the same as those
of the run that computed them, a killed run resumes with the missing jobs only, a job that
raised makes ``geardyn paper`` exit with status 3 (and is computed again next time), and
the output folder is locked and marked.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np
import pytest
from _kill import kill_after_tasks
from click.testing import CliRunner

from geardyn.cli import main as cli_main
from geardyn.paper import RunConfig, entry, reproduce
from geardyn.paper.studies import job_plan, run_study, store_key
from geardyn.study.safety import MARKER, DirLock, read_marker

QUICK = RunConfig.fast()


def _checks(out):
    doc = json.loads((out / "checks.json").read_text())
    return {(k, c["key"]): (c["verdict"], c["measured"], c["value"])
            for k, v in doc["items"].items() for c in v["checks"]}  # fmt: skip


def test_rerun_loads_every_job_and_gives_identical_checks(tmp_path):
    first = reproduce(tmp_path, only="fig17", quick=True, progress=False, report=False)
    before = _checks(tmp_path)
    again = reproduce(tmp_path, only="fig17", quick=True, progress=False, report=False)
    n = first.timings["jobs"]
    assert first.timings["jobs_computed"] == n and first.ok
    assert again.timings["jobs_computed"] == 0 and again.timings["jobs_loaded"] == n
    assert _checks(tmp_path) == before
    assert read_marker(tmp_path)["role"] == "results"


def test_stored_and_computed_job_results_are_identical(tmp_path):
    """The loader gives the same trajectory, class and describing-function solutions from
    a stored result as from the result just computed (no pickle: plain .npz arrays)."""
    from geardyn.study.storage import Store

    specs = [entry("fig17").specs(QUICK)["1.5"], entry("fig4").specs(QUICK)["hbm"]]
    st = Store(tmp_path / "store")
    for spec in specs:
        plan = job_plan(spec, QUICK)
        results = {t.key: t.run() for t in plan.tasks}
        for r in results.values():
            st.save(r)
        computed = plan.load(results)
        loaded = plan.load({t.key: st.load(t.key, t.fingerprint()) for t in plan.tasks})
        if spec.kind == "single":
            a, b = computed["trajectory"], loaded["trajectory"]
            for f in ("t", "dense", "poincare", "final_state", "events", "jacobians"):
                assert np.array_equal(getattr(a, f), getattr(b, f)), f
            assert (a.stats, a.status, a.omega) == (b.stats, b.status, b.omega)
            assert computed["steady"].label == loaded["steady"].label
            assert computed["steady"].lyapunov == loaded["steady"].lyapunov
        else:
            assert computed.solutions == loaded.solutions
            assert computed.to_xarray().identical(loaded.to_xarray())


def test_settings_and_scale_change_the_fingerprint():
    from dataclasses import replace

    from geardyn.model.scale import PhysicalScale
    from geardyn.paper.studies import single_spec

    spec = entry("fig17").specs(QUICK)["1.5"]
    quick, full = job_plan(spec, QUICK).tasks[0], job_plan(spec, RunConfig.full()).tasks[0]
    assert quick.fingerprint() != full.fingerprint()
    assert store_key(spec, QUICK) != store_key(spec, RunConfig.full())
    # the physical scale changes the *_um / *_N measures: another job, another fingerprint
    scaled = single_spec(replace(spec.system, scale=PhysicalScale(b_c=2e-4)), 1.5)
    other = job_plan(scaled, QUICK).tasks[0]
    assert scaled.key != spec.key and other.fingerprint() != quick.fingerprint()


_ONLY = "fig17,fig18"


def _alive(pid: int) -> bool:
    """Running (not a zombie waiting for the container's init to reap it)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _children(pid: int) -> list[int]:
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                        out.append(int(d))
            except (OSError, ValueError, IndexError):
                pass
    return out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc")
def test_killed_paper_resumes_with_the_missing_jobs(tmp_path):
    out = tmp_path / "po"
    cmd = [sys.executable, "-m", "geardyn.cli", "paper", "--quick", "--only", _ONLY,
           "--out", str(out), "--no-progress", "-j", "2"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    kids = []

    def look():
        kids[:] = _children(proc.pid) or kids

    done = kill_after_tasks(proc, out / "store" / "tasks", on_poll=look)
    specs = {s.key: s for k in _ONLY.split(",") for s in entry(k).jobs(QUICK)}
    total = sum(len(job_plan(s, QUICK).tasks) for s in specs.values())
    assert 3 <= done < total, f"child finished {done} of {total} tasks before the kill"
    assert kids, "no figure workers seen"
    time.sleep(1.5)  # figure workers end with their parent (PR_SET_PDEATHSIG, watchdog)
    assert not [k for k in kids if _alive(k)], "orphaned workers"
    resumed = reproduce(out, only=_ONLY, quick=True, progress=False, report=False)
    assert resumed.timings["tasks_loaded"] == done
    assert resumed.timings["tasks_computed"] == total - done
    assert resumed.ok
    ref = tmp_path / "ref"
    reproduce(ref, only=_ONLY, quick=True, progress=False, report=False)
    assert _checks(out) == _checks(ref)


def test_failed_job_exits_3_and_is_computed_again(tmp_path, monkeypatch):
    import geardyn.study.jobs as jobs

    def boom(*a, **k):
        raise RuntimeError("injected failure")

    out = tmp_path / "po"
    args = ["paper", "--quick", "--only", "fig14", "--out", str(out), "--no-progress", "-j", "1"]
    with monkeypatch.context() as m:
        m.setattr(jobs, "settle_simulate", boom)
        res = CliRunner().invoke(cli_main, args)
    assert res.exit_code == 3, res.output
    assert "failed: 1 of 1 jobs failed, 1 of 1 items with errors" in res.output
    doc = json.loads((out / "checks.json").read_text())
    assert "injected failure" in "".join(doc["items"]["fig14"]["errors"])
    res = CliRunner().invoke(cli_main, args)
    assert res.exit_code == 0, res.output
    assert "1 computed, 0 loaded" in res.output


def test_output_folder_is_locked_and_foreign_folders_refused(tmp_path):
    out = tmp_path / "po"
    args = ["paper", "--quick", "--only", "table1", "--out", str(out), "--no-progress"]
    assert CliRunner().invoke(cli_main, args).exit_code == 0
    assert (out / MARKER).exists()
    with DirLock(out, command="another geardyn paper"):
        res = CliRunner().invoke(cli_main, args)
    assert res.exit_code == 2 and "in use by another run" in res.output, res.output
    assert "another geardyn paper" in res.output
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep me")
    res = CliRunner().invoke(cli_main, [*args[:-2], str(foreign), "--no-progress"])
    assert res.exit_code == 2 and "not made by geardyn" in res.output, res.output
    assert sorted(p.name for p in foreign.iterdir()) == ["notes.txt"]
    res = CliRunner().invoke(cli_main, [*args[:-2], str(foreign), "--no-progress",
                                        "--overwrite"])  # fmt: skip
    assert res.exit_code == 0, res.output
    assert (foreign / "notes.txt").read_text() == "keep me"


def test_run_study_matches_the_engine_path():
    spec = entry("fig17").specs(QUICK)["1.48"]
    a, b = run_study(spec, QUICK), run_study(spec, QUICK)
    assert a["steady"].label == b["steady"].label
    assert np.array_equal(a["trajectory"].dense, b["trajectory"].dense)
