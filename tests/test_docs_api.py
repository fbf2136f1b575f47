"""The API reference (docs/reference/api.rst) lists every public name of ``geardyn``.

Every name of ``geardyn.__all__`` must be an autosummary entry of api.rst that resolves (under
the entry's ``currentmodule``) to the very object ``geardyn.<name>`` is; ``__version__`` is
named in the page's text. Every entry must resolve, so a renamed or removed name fails here
rather than as a Sphinx warning.
"""

from __future__ import annotations

import importlib
import re
from pathlib import Path

import pytest

import geardyn

API_RST = Path(__file__).resolve().parent.parent / "docs" / "reference" / "api.rst"


def _entries(text: str) -> list[tuple[str, str]]:
    """(currentmodule, entry) of every autosummary entry of an rst page."""
    out, module, in_summary = [], None, False
    for line in text.splitlines():
        m = re.match(r"\.\. currentmodule:: (\S+)", line)
        if m:
            module, in_summary = m.group(1), False
            continue
        if line.startswith(".. autosummary::"):
            in_summary = True
            continue
        if in_summary:
            if not line.strip() or line.strip().startswith(":"):
                continue
            if not line.startswith("   "):
                in_summary = False
                continue
            out.append((module, line.strip()))
    return out


def _resolve(module: str, entry: str):
    """The object of ``entry`` under ``module`` as autosummary finds it: first as an
    attribute of its parent module (``geardyn.basins`` is the function, not the subpackage),
    else from the longest dotted prefix that imports as a module, then attributes
    (``analysis.classify.CLASSES``: the constant of the module ``geardyn.analysis.classify``,
    though the attribute ``geardyn.analysis.classify`` is the function)."""
    parts = f"{module}.{entry}".split(".")
    try:
        return getattr(importlib.import_module(".".join(parts[:-1])), parts[-1])
    except (ImportError, AttributeError):
        pass
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for part in parts[i:]:
            obj = getattr(obj, part)
        return obj
    raise ImportError(f"nothing of {module}.{entry} imports")


def test_entry_parser_reads_modules_and_names():
    text = (".. currentmodule:: geardyn\n\n.. autosummary::\n   :toctree: generated\n\n"
            "   simulate\n   model.Element\n\nProse\n-----\n\n.. currentmodule:: geardyn.hb\n\n"
            ".. autosummary::\n\n   describing_function\n")  # fmt: skip
    assert _entries(text) == [("geardyn", "simulate"), ("geardyn", "model.Element"),
                              ("geardyn.hb", "describing_function")]  # fmt: skip


def test_every_entry_of_the_api_reference_resolves():
    for module, entry in _entries(API_RST.read_text()):
        try:
            _resolve(module, entry)
        except (ImportError, AttributeError) as e:  # pragma: no cover - the failure message
            pytest.fail(f"api.rst entry {entry!r} (currentmodule {module}) does not resolve: {e}")


def test_every_public_name_is_in_the_api_reference():
    text = API_RST.read_text()
    documented = {}
    for module, entry in _entries(text):
        documented.setdefault(entry.rsplit(".", 1)[-1], []).append(_resolve(module, entry))
    missing = []
    for name in geardyn.__all__:
        if name == "__version__":
            if "geardyn.__version__" not in text:
                missing.append(name)
            continue
        target = getattr(geardyn, name)
        if not any(obj is target for obj in documented.get(name, [])):
            missing.append(name)
    assert not missing, f"names of geardyn.__all__ missing from docs/reference/api.rst: {missing}"
