"""Test helper: a Hypothesis tier (derandomized, so CI runs the same cases every time)."""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

_QUIET = [HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much]


def tier(n: int, slow: bool = False):
    """Run the decorated ``test(..., data)`` on ``n`` derandomized examples (``st.data()``);
    ``slow=True`` marks it for the ``-m slow`` tier."""

    def deco(body):
        cfg = settings(max_examples=n, deadline=None, derandomize=True,
                       suppress_health_check=_QUIET, database=None)  # fmt: skip
        test = cfg(given(st.data())(body))
        return pytest.mark.slow(test) if slow else test

    return deco
