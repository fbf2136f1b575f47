"""The steady-state defaults every entry point shares (one place, so that ``simulate``, the
CLI, sweeps, maps and the explorer classify the same motion from the same window).

``STEADY_TRANSIENT`` forcing periods are integrated and discarded before a window is kept or
analysed (300: the transient of the paper's figures decays to round-off within some
200 periods at zeta = 0.05; a window that has not settled is flagged by
:func:`geardyn.measures` and :func:`geardyn.classify`, naming ``transient``).
``POINT_PERIODS`` forcing periods are kept by one-point runs (``simulate``, ``geardyn
simulate``, the explorer's point view): enough for the zero band of the Lyapunov test
(2 ln(N) / N = 0.043) to separate the weak chaos of Fig. 17 (0.13 per period) from 0.
Sweeps and maps keep ``SWEEP_PERIODS`` per point for speed (their classes are those of
``simulate(..., periods=SWEEP_PERIODS)`` of the same start).
"""

from __future__ import annotations

__all__ = ["STEADY_TRANSIENT", "POINT_PERIODS", "SWEEP_PERIODS"]

STEADY_TRANSIENT = 300
POINT_PERIODS = 256
SWEEP_PERIODS = 64
