"""One entry per table and figure of Kahraman & Singh (1991), in the paper's order.

The entries are defined in :mod:`geardyn.paper.sections34`, :mod:`geardyn.paper.sections56`
and, beyond the paper, :mod:`geardyn.paper.sections_basins` (issue 16) and
:mod:`geardyn.paper.beyond_mesh` (issue 15, last), with the types of
:mod:`geardyn.paper.entry`; this module collects them (the sections never import it).
"""

from __future__ import annotations

from .._validate import ParameterError
from . import beyond_mesh as em  # beyond the paper (issue 15)
from . import sections34 as e3
from . import sections56 as e5
from . import sections_basins as eb  # beyond the paper (issue 16)
from .entry import Entry, EntryData

__all__ = ["Entry", "EntryData", "ENTRIES", "entries", "entry"]

#: every entry in the paper's order, the two beyond the paper last
ENTRIES: tuple[Entry, ...] = (
    tuple(e3.ENTRIES) + tuple(e5.ENTRIES) + tuple(eb.ENTRIES) + tuple(em.ENTRIES)
)


def entries() -> list[Entry]:
    """All entries in the paper's order."""
    return list(ENTRIES)


def entry(key: str) -> Entry:
    """The entry of ``key`` (``"table1"``, ``"fig17"``, ...).

    Raises
    ------
    ParameterError
        No entry has that key.
    """
    for e in ENTRIES:
        if e.key == key:
            return e
    raise ParameterError(
        f"unknown paper item {key!r}; choose from {', '.join(e.key for e in ENTRIES)}."
    )
