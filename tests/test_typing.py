"""The public API as a type checker and an IDE see it: ``import geardyn as gd; gd.simulate``
must resolve (the package re-exports its names explicitly; ``py.typed`` is shipped)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_user_script_type_checks(tmp_path):
    pytest.importorskip("mypy")
    r = subprocess.run(
        [sys.executable, "-m", "mypy", "--follow-imports=silent", "--ignore-missing-imports",
         "--cache-dir", str(tmp_path / "cache"), str(ROOT / "examples" / "api_tour.py")],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr


def test_every_public_name_is_an_explicit_attribute():
    import geardyn

    missing = [n for n in geardyn.__all__ if not hasattr(geardyn, n)]
    assert not missing
    src = (ROOT / "geardyn" / "__init__.py").read_text()
    assert "globals()" not in src and "importlib" not in src
    for n in geardyn.__all__:
        if n != "__version__":
            assert f"import {n} as {n}" in src, n
