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
