"""The study engine's public job protocol, its registry of study kinds, and the layering rule
that nothing outside ``geardyn.study`` imports a private study module (issue 23, item 4)."""

from __future__ import annotations

import ast
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest

from geardyn import GeardynError, ParameterError
from geardyn.study import engine
from geardyn.study.engine import Job, StudyKind, TaskResult, check_job, execute
from geardyn.study.studyfile import KINDS

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "geardyn"


class Cube:
    """A job of the protocol that is none of geardyn's: x**3 of a few numbers."""

    def __init__(self, key, xs, calls=None):
        self.key, self.xs, self.calls = key, tuple(xs), calls

    @property
    def points(self):
        return self.xs

    def fingerprint(self):
        return "cube " + ",".join(repr(float(x)) for x in self.xs)

    def run(self, callback=None, cancel=None, on_row=None):
        if self.calls is not None:
            self.calls.append(self.key)
        y = np.array([float(x) ** 3 for x in self.xs])
        for i in range(len(self.xs)):
            if cancel is not None and cancel.is_set():
                raise engine.Cancelled(self.key)
            if callback is not None:
                callback()
            if on_row is not None:
                on_row(self.key, i, {"y": y[i]}, "")
        return TaskResult(self.key, self.fingerprint(), {"y": y}, [""] * len(self.xs))

    def estimate(self):
        return 0.0, 1e-6


def test_a_custom_job_runs_through_execute_and_resumes_from_the_store(tmp_path):
    calls = []
    jobs = [Cube("a", [1, 2], calls), Cube("b", [3], calls)]
    assert all(isinstance(j, Job) for j in jobs)
    res, stats = execute(jobs, store=tmp_path / "st", workers=None, progress=False)
    assert res["a"].arrays["y"].tolist() == [1.0, 8.0] and res["b"].arrays["y"].tolist() == [27.0]
    # estimate() says 2 us of Python: the engine runs it in this thread
    assert stats["tasks_computed"] == 2 and stats["workers"] == 1
    assert stats["points_computed"] == 3
    res2, stats2 = execute(jobs, store=tmp_path / "st", progress=False)
    assert calls == ["a", "b"] and stats2["tasks_loaded"] == 2
    assert res2["a"].arrays["y"].tolist() == [1.0, 8.0]


def test_a_custom_job_reports_its_points_on_threads():
    rows, lock = [], threading.Lock()

    def on_point(key, i, row, reason):
        with lock:
            rows.append((key, i, float(row["y"])))

    jobs = [Cube(f"k{i}", [i, i + 0.5]) for i in range(6)]
    _, stats = execute(jobs, workers=2, executor="threads", progress=False, on_point=on_point)
    assert stats["workers"] == 2
    assert sorted(rows) == sorted((f"k{i}", j, (i + 0.5 * j) ** 3)
                                  for i in range(6) for j in range(2))  # fmt: skip


def test_an_object_that_is_not_a_job_is_refused_by_name():
    class Half:
        key, points = "h", (1,)

        def fingerprint(self):
            return "h"

    with pytest.raises(ParameterError, match=r"`tasks` must hold jobs .* lacks run, estimate"):
        execute([Half()], progress=False)
    with pytest.raises(ParameterError, match=r"`jobs` .*got int 3, which lacks key"):
        check_job(3)


def test_every_job_of_geardyn_follows_the_protocol():
    import geardyn as gd
    from geardyn.basins.basins import basin_plan
    from geardyn.study import Settings
    from geardyn.study.jobs import DescribingFunctionJob, SteadyStateJob
    from geardyn.study.sweep import sweep_tasks

    s = Settings(transient=10, periods=4, per_period=8, tangent=False)
    system = gd.preset("fig4")
    _, _, _, tasks = sweep_tasks(system, "omega", [1.1, 1.2], {}, s, "up", True)
    plan = basin_plan(system, 1.15, x=("p", -1, 1, 2), y=("p_dot", -1, 1, 2))
    jobs = [*tasks, SteadyStateJob("s", system, 1.2, s), DescribingFunctionJob("d", system, (1.2,)),
            *plan.jobs]  # fmt: skip
    for j in jobs:
        assert isinstance(check_job(j), Job), type(j).__name__
        free, held = j.estimate()
        assert free >= 0 and held >= 0 and free + held > 0


# -- the registry of study kinds ------------------------------------------------------------------
def test_every_study_file_kind_but_simulate_is_registered_explicitly():
    assert set(KINDS) - {"simulate"} <= set(engine.study_kinds())  # (examples may add more)
    assert "simulate" not in engine.study_kinds()
    assert engine._KINDS["basins"] == StudyKind("basins", "geardyn.basins._study:run_basins")
    assert engine._KINDS["attractors"].module == "geardyn.basins._study"
    assert engine.study_runner("map").__module__ == "geardyn.study.run"


def test_register_study_kind_refuses_bad_entries_and_replaces_only_when_asked():
    def runner(study, common):
        return None, {}, None

    try:
        engine.register_study_kind("test-kind", runner)
        assert engine.study_runner("test-kind") is runner
        engine.register_study_kind("test-kind", runner)  # the same again: no error
        with pytest.raises(ParameterError, match="'test-kind' is registered already"):
            engine.register_study_kind("test-kind", "geardyn.study.run:run_map")
        engine.register_study_kind("test-kind", "geardyn.study.run:run_map", replace=True)
        assert engine.study_runner("test-kind").__name__ == "run_map"
    finally:
        engine._KINDS.pop("test-kind", None)
    with pytest.raises(ParameterError, match=r"must be a callable or a 'package.module:function'"):
        engine.register_study_kind("x", "no colon here")
    with pytest.raises(ParameterError, match="non-empty string"):
        engine.register_study_kind("", runner)
    with pytest.raises(ParameterError, match=r"`kind` must be one of 'sweep', .*\(got 'nope'\)"):
        engine.study_runner("nope")
    with pytest.raises(GeardynError, match=r"'geardyn.study.run:no_such' of study kind 'x' "
                       r"cannot be loaded: AttributeError"):  # fmt: skip
        StudyKind("x", "geardyn.study.run:no_such").resolve()
    with pytest.raises(GeardynError, match=r"cannot be loaded: ModuleNotFoundError"):
        StudyKind("x", "geardyn.no_such_module:f").resolve()
    with pytest.raises(GeardynError, match=r"'geardyn.study.run:STORE_DIR' .* is not callable"):
        StudyKind("x", "geardyn.study.run:STORE_DIR").resolve()


BASINS = """
kind = "basins"
name = "fresh"
[system]
preset = "fig4"
[basins]
omega = 1.15
x = {coordinate = "p", start = -1.0, stop = 1.0, num = 2}
y = {coordinate = "p_dot", start = -1.0, stop = 1.0, num = 2}
transient = 40
max_periods = 200
"""

FRESH = """
import sys
from geardyn.study import load_study, run_study
assert "geardyn.basins._study" not in sys.modules, "imported before the study ran"
res = run_study(load_study(sys.argv[1]), out=sys.argv[2], progress=False, workers=1)
assert "geardyn.basins._study" in sys.modules
print(type(res.result).__name__, res.stats["tasks_computed"], sorted(res.files))
"""


def test_a_basins_study_file_runs_in_a_fresh_interpreter(tmp_path):
    """The runner is found through the registry (its module imported when the study runs),
    not registered as a side effect of importing geardyn.basins."""
    f = tmp_path / "fresh.toml"
    f.write_text(BASINS)
    r = subprocess.run([sys.executable, "-c", FRESH, str(f), str(tmp_path / "out")],
                       capture_output=True, text=True, timeout=600)  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.split() == ["Basins", "2", "['netcdf']"]
    assert (tmp_path / "out" / "fresh.nc").is_file()


# -- layering, read from the sources --------------------------------------------------------------
def _imports(path: Path):
    """(line, absolute module) of every import in a module of the package."""
    mod = ".".join(path.relative_to(ROOT).with_suffix("").parts)
    pkg = mod.rsplit(".", 1)[0] if path.name != "__init__.py" else mod.removesuffix(".__init__")
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield node.lineno, a.name
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = pkg.split(".")
                parts = parts[: len(parts) - node.level + 1]
                base = ".".join(parts + ([base] if base else []))
            yield node.lineno, base
            for a in node.names:  # from ..study import _task
                yield node.lineno, f"{base}.{a.name}"


def _private_study(name: str) -> bool:
    parts = name.split(".")
    return len(parts) > 2 and parts[:2] == ["geardyn", "study"] and parts[2].startswith("_")


def test_no_module_outside_the_study_package_imports_a_private_study_module():
    assert _private_study("geardyn.study._task") and not _private_study("geardyn.study.engine")
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if (PACKAGE / "study") in path.parents:
            continue
        found += [f"{path.relative_to(ROOT)}:{line}: {name}"
                  for line, name in _imports(path) if _private_study(name)]  # fmt: skip
    assert not found, "\n".join(found)


def test_the_paper_sections_do_not_import_the_registry_that_collects_them():
    for name in ("sections34", "sections56", "sections_basins", "beyond_mesh"):
        path = PACKAGE / "paper" / f"{name}.py"
        mods = {m for _, m in _imports(path)}
        assert "geardyn.paper.registry" not in mods, name
        assert "geardyn.paper.entry" in mods, name
    reg = {m for _, m in _imports(PACKAGE / "paper" / "registry.py")}
    assert {"geardyn.paper.sections34", "geardyn.paper.beyond_mesh"} <= reg


def test_only_the_engine_registers_study_kinds():
    """Registration is explicit, in one place: no module registers a kind when imported."""
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        if path == PACKAGE / "study" / "engine.py":
            continue
        text = path.read_text()
        if "register_study_kind(" in text or "RUNNERS" in text:
            found.append(str(path.relative_to(ROOT)))
    assert not found
