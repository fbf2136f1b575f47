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
