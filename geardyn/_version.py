"""The package version, read once from the installed package's metadata.

``pyproject.toml`` (``[project] version``) is the one place the version is written; every
module that records it (dataset attributes, result markers, ``geardyn --version``, the web
API, the docs) imports :data:`__version__` from here, a leaf module that imports nothing of
geardyn, so recording the version never imports the package root (issue 23: five
``from .. import __version__`` back-imports made a 28-module import cycle).
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

__all__ = ["__version__"]

try:
    __version__: str = version("geardyn")
except PackageNotFoundError:  # a source tree on sys.path that was never installed
    __version__ = "0+unknown"
