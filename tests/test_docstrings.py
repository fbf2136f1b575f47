"""Every public function and class has ``See Also`` and ``Examples``, and its examples run.

Public means every function and class of ``geardyn.__all__``, plus those of the ``__all__`` of
``geardyn.hb``, ``geardyn.analysis`` and ``geardyn.paper`` that the API reference
(docs/reference/api.rst) lists in the subpackage's section. A new public name without both
sections fails here. The examples run with :mod:`doctest` (ELLIPSIS, NORMALIZE_WHITESPACE)
in empty globals, so each one imports what it uses; they are short (a few forcing periods,
tiny grids, one worker) and take a few seconds in all once Numba's cache is warm.
"""

from __future__ import annotations

import doctest
import importlib
import inspect
import re
from pathlib import Path

import pytest

import geardyn

API_RST = Path(__file__).resolve().parent.parent / "docs" / "reference" / "api.rst"
SUBPACKAGES = ("geardyn.hb", "geardyn.analysis", "geardyn.paper", "geardyn.geometry")
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE


def _listed(module: str) -> set[str]:
    """Names of the autosummary entries of api.rst under ``.. currentmodule:: module``."""
    names, current, in_summary = set(), None, False
    for line in API_RST.read_text().splitlines():
        m = re.match(r"\.\. currentmodule:: (\S+)", line)
        if m:
            current, in_summary = m.group(1), False
        elif line.startswith(".. autosummary::"):
            in_summary = True
        elif in_summary and line.startswith("   "):
            if current == module and not line.strip().startswith(":"):
                names.add(line.strip())
        elif in_summary and line.strip():
            in_summary = False
    return names


def _public() -> dict[str, object]:
    """{qualified name: object} of every public function and class (see the module doc)."""
    out = {}
    for name in geardyn.__all__:
        obj = getattr(geardyn, name)
        if inspect.isclass(obj) or inspect.isfunction(obj):
            out[f"geardyn.{name}"] = obj
    for module in SUBPACKAGES:
        mod = importlib.import_module(module)
        for name in sorted(set(getattr(mod, "__all__", ())) & _listed(module)):
            obj = getattr(mod, name)
            if (inspect.isclass(obj) or inspect.isfunction(obj)) and obj not in out.values():
                out[f"{module}.{name}"] = obj
    return out


PUBLIC = _public()


def _sections(doc: str) -> list[str]:
    """numpydoc section titles of a docstring, in order."""
    return re.findall(r"^([A-Z][A-Za-z ]+)\n-{3,}$", inspect.cleandoc(doc), re.M)


def test_the_public_set_is_read():
    assert {"geardyn.simulate", "geardyn.GearRotorSystem", "geardyn.hb.describing_function",
            "geardyn.analysis.line_content"} <= set(PUBLIC)  # fmt: skip
    assert len(PUBLIC) >= 70


def test_section_parser():
    doc = "Summary.\n\nParameters\n----------\nx : int\n\nSee Also\n--------\nf\n"
    assert _sections(doc) == ["Parameters", "See Also"]


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_public_docstring_has_see_also_and_examples(name):
    secs = _sections(PUBLIC[name].__doc__ or "")
    missing = [s for s in ("See Also", "Examples") if s not in secs]
    assert not missing, f"{name}: docstring has no {' and no '.join(missing)} section"
    # numpydoc order: See Also before Notes / References, Examples last
    assert secs[-1] == "Examples", f"{name}: Examples must be the last section (got {secs})"
    later = [s for s in ("Notes", "References") if s in secs]
    assert all(secs.index("See Also") < secs.index(s) for s in later), (
        f"{name}: See Also must come before {later} (got {secs})"
    )


@pytest.mark.parametrize("name", sorted(PUBLIC))
def test_public_examples_run(name):
    obj = PUBLIC[name]
    finder = doctest.DocTestFinder(exclude_empty=True)
    tests = finder.find(obj, name, module=inspect.getmodule(obj), globs={})
    assert tests, f"{name}: no doctest found"
    runner = doctest.DocTestRunner(optionflags=FLAGS)
    report = []
    for test in tests:
        runner.run(test, out=report.append)
    failed, attempted = runner.summarize(verbose=False)
    assert attempted > 0
    assert failed == 0, f"{name}: {failed} of {attempted} examples failed\n" + "".join(report)
