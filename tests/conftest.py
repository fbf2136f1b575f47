"""Fixtures shared by the test modules: the explorer's browser tests (:mod:`_browser`)."""

from _browser import server, sync_playwright  # noqa: F401  (fixtures, found by name)
