"""Reproduction of Kahraman & Singh (1991): one entry per table and figure (the studies that
make it, its figures and data, and the checks of what the paper states), and
:func:`reproduce`, which rebuilds them all and writes ``report.html``.

References
----------
A. Kahraman, R. Singh, "Non-linear dynamics of a geared rotor-bearing system with multiple
clearances", J. Sound Vib. 144(3) (1991) 469-506.
"""

from ._base import AGREES, DIFFERS, INCONCLUSIVE, Check, CheckResult, RunConfig
from .pipeline import Reproduction, reproduce, select
from .registry import Entry, EntryData, entries, entry

__all__ = [
    "AGREES",
    "DIFFERS",
    "INCONCLUSIVE",
    "Check",
    "CheckResult",
    "Entry",
    "EntryData",
    "Reproduction",
    "RunConfig",
    "entries",
    "entry",
    "reproduce",
    "select",
]
