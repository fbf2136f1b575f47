"""``geardyn paper`` writes PNG figures by default; SVG and PDF on request (``--formats``)."""

from __future__ import annotations

import inspect

import pytest
from click.testing import CliRunner

from geardyn import ParameterError
from geardyn.cli import main
from geardyn.paper import reproduce
from geardyn.paper.pipeline import check_formats


def test_png_by_default_svg_opt_in():
    assert inspect.signature(reproduce).parameters["formats"].default == ("png",)
    opt = {o.name: o.default for o in main.commands["paper"].params}
    assert opt["formats"] == "png"
    assert check_formats("png,svg") == ("png", "svg")
    assert check_formats(["SVG", ".pdf", "svg"]) == ("svg", "pdf")


@pytest.mark.parametrize("bad", ["gif", "", "png,,svg", 5])
def test_a_bad_format_is_one_line(bad):
    with pytest.raises(ParameterError, match=r"`formats` must be one or more of png, svg, pdf"):
        check_formats(bad)


def test_cli_refuses_a_bad_format_before_any_work(tmp_path):
    out = tmp_path / "p"
    r = CliRunner().invoke(main, ["paper", "--formats", "png,gif", "--out", str(out)])
    assert r.exit_code == 2 and "`formats` must be one or more of" in r.output
    assert not out.exists()


def test_undetermined_points_make_a_class_check_inconclusive_not_differs():
    """A statement that most points are subharmonic, quasi-periodic or chaotic, where many
    points are undetermined (windows too short to tell): neither agrees nor differs."""
    import numpy as np

    from geardyn.paper import INCONCLUSIVE, checks

    class DS:
        values = np.array([1.1, 1.2, 1.3, 1.4])
        data = {}

    class D:
        @staticmethod
        def resp(label):
            return DS()

    def run(classes):
        orig = checks.M.class_names
        checks.M.class_names = lambda ds, d: np.array(classes)
        try:
            return checks.classes_in_range("x", 1.0, 2.0, allowed=["chaotic", "subharmonic"],
                                           min_fraction=0.5, direction="up")(D)  # fmt: skip
        finally:
            checks.M.class_names = orig

    assert run(["chaotic", "undetermined", "undetermined", "harmonic"]).verdict == INCONCLUSIVE
    assert run(["chaotic", "subharmonic", "undetermined", "harmonic"]).verdict == "agrees"
    assert run(["harmonic", "harmonic", "undetermined", "harmonic"]).verdict == "differs"


@pytest.mark.slow
def test_cold_cache_paper_from_a_script_without_a_main_guard(tmp_path):
    """On a cold Numba cache the paper's kernels compile in helper interpreters; a user's
    plain script (no ``if __name__ == "__main__"``) must not be run again by them (a spawned
    pool re-imported it: the children started the paper too and hit its lock)."""
    import os
    import subprocess
    import sys

    script = tmp_path / "noguard.py"
    script.write_text('import geardyn.paper as P\n'
                      'rep = P.reproduce("out", only="table1", progress=False)\n'
                      'print("verdicts", rep.counts())\n')  # fmt: skip
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba"),
           "PYTHONPATH": os.pathsep.join(sys.path)}  # fmt: skip
    r = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                       cwd=tmp_path, env=env, timeout=900)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Traceback" not in r.stderr and "verdicts {'agrees': 6}" in r.stdout
