"""What the checks measure on the computed curves: peaks, jumps, classes, contact regimes.

Definitions (every check states which it uses):

* **Peaks** of a frequency-response figure: the local maxima of the corresponding linear
  response of the plotted amplitude (eqs. 9-10) above 2 % of its largest value, in
  ascending order ("first peak", "second peak"). A non-linear feature is assigned to the
  peak whose *zone* holds it; zones split the axis at the geometric mean of adjacent peak
  frequencies.
* **Jump region**: frequencies where the up and the down sweep (warm-started, the paper's
  way of exposing jumps) give different amplitudes, |a_up - a_down| > ``JUMP_TOL`` x the
  largest amplitude of the curve, at two or more adjacent grid points (a single-point
  difference is not a jump). A region is where coexisting solutions are; its edges are the
  jump frequencies (the jump-up of the up sweep at its upper edge for a softening peak).
* **Non-linear peak**: a jump region in its zone, or a non-linear peak amplitude more than
  ``NONLINEAR_TOL`` away from the linear one.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..analysis import REGIMES
from ..linear import linear_response
from ..model.system import COORDINATES

__all__ = ["JUMP_TOL", "NONLINEAR_TOL", "peaks", "jump_regions", "zone_of_peak",
           "class_names", "regime_names", "amplitude", "linear_amplitude"]  # fmt: skip

JUMP_TOL = 0.05
NONLINEAR_TOL = 0.10
MEASURE_OF = {"p": "p_a", "y_g1": "y_g1a", "y_g2": "y_g2a", "dte": "dte_a"}


def amplitude(sw, observable: str, direction: str) -> np.ndarray:
    """Amplitude (:data:`MEASURE_OF`) of a :class:`geardyn.study.Sweep` branch."""
    return sw.measure(MEASURE_OF[observable], direction)


def linear_amplitude(system, omega, observable: str, excitation: str = "internal"):
    """Amplitude of the corresponding linear model (eqs. 9-10) on ``omega``.

    The response of every coordinate is solved once per (system, grid, excitation) and
    cached: the checks, figures and datasets of an entry ask for it many times.
    """
    if excitation == "auto":
        excitation = "external" if system.has_external and not system.has_internal \
            else "internal"  # fmt: skip
    w = np.asarray(omega, dtype=float).reshape(-1)
    return _linear(system, w.tobytes(), excitation).of(observable)


@lru_cache(maxsize=256)
def _linear(system, omega_bytes: bytes, excitation: str):
    return linear_response(system, np.frombuffer(omega_bytes), excitation=excitation)


def peaks(system, lo: float, hi: float, observable: str, excitation="auto") -> np.ndarray:
    """Frequencies of the peaks of the linear response in [lo, hi] (see module notes)."""
    w = np.linspace(lo, hi, 4001)
    a = linear_amplitude(system, w, observable, excitation)
    i = np.nonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:]) & (a[1:-1] > 0.02 * a.max()))[0]
    return w[i + 1]


def zone_of_peak(omega: float, pk: np.ndarray) -> int:
    """Index of the peak whose zone holds omega (0 = first peak)."""
    if len(pk) == 0:
        return 0
    edges = np.sqrt(pk[:-1] * pk[1:])
    return int(np.searchsorted(edges, omega))


def jump_regions(ds, observable: str, tol: float = JUMP_TOL) -> list:
    """(lo, hi) frequency intervals where the up and down sweeps differ (module notes)."""
    w = ds.values
    up, dn = amplitude(ds, observable, "up"), amplitude(ds, observable, "down")
    scale = np.nanmax(np.concatenate([up, dn]))
    diff = np.abs(up - dn) > tol * scale
    out, i = [], 0
    while i < len(w):
        if diff[i]:
            j = i
            while j + 1 < len(w) and diff[j + 1]:
                j += 1
            if j > i:
                out.append((float(w[i]), float(w[j])))
            i = j + 1
        else:
            i += 1
    return out


def jumps_per_peak(ds, observable, pk) -> dict:
    """{peak index: [regions]} of the jump regions (by the zone of the region's middle)."""
    out: dict = {}
    for lo, hi in jump_regions(ds, observable):
        out.setdefault(zone_of_peak(0.5 * (lo + hi), pk), []).append((lo, hi))
    return out


def class_names(sw, direction: str) -> np.ndarray:
    """Class of each point of a branch; ``"failed"`` where the simulation did not finish."""
    k = sw.kinds(direction).astype(object)
    k[~sw.ok[sw._d(direction)]] = "failed"
    return k


def regime_names(sw, coordinate: str, direction: str) -> np.ndarray:
    """Contact regime of one clearance element along a branch ("n/a": no clearance)."""
    codes = sw.data["regime"][sw._d(direction), :, COORDINATES.index(coordinate)]
    names = np.asarray(REGIMES + ("n/a",), dtype=object)
    return names[np.where(codes < 0, len(REGIMES), codes)]


def transitions(w, labels) -> list:
    """[(omega_before, omega_after, from, to)] where consecutive labels change."""
    return [(float(w[i]), float(w[i + 1]), labels[i], labels[i + 1])
            for i in range(len(w) - 1) if labels[i] != labels[i + 1]]  # fmt: skip


def fmt_regions(regions) -> str:
    return ", ".join(f"{lo:.3f}-{hi:.3f}" for lo, hi in regions) or "none"


def class_counts(names) -> dict:
    vals, counts = np.unique(np.asarray(names, dtype=str), return_counts=True)
    return dict(zip(vals.tolist(), counts.tolist()))
