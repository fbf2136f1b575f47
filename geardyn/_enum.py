"""Status codes that print as their names: ``print(tr.status)`` shows ``SUCCESS``, not 0."""

from __future__ import annotations

import enum

__all__ = ["StatusCode"]

_NUMERIC = set("bcdoxXneEfFgG%")


class StatusCode(enum.IntEnum):
    """An ``IntEnum`` (compares and stores as its integer) whose text is its name."""

    def __str__(self) -> str:
        return self.name

    def __format__(self, spec: str) -> str:
        if spec and spec[-1] in _NUMERIC:  # f"{status:d}": the integer code
            return format(int(self), spec)
        return format(self.name, spec)
