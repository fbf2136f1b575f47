"""Basin measures: basin entropy, boundary basin entropy and the uncertainty exponent.

References
----------
A. Daza, A. Wagemakers, B. Georgeot, D. Guery-Odelin, M. A. F. Sanjuan, "Basin entropy: a
new tool to analyze uncertainty in dynamical systems", Sci. Rep. 6 (2016) 31416.
C. Grebogi, S. W. McDonald, E. Ott, J. A. Yorke, "Final state sensitivity: an obstruction to
predictability", Phys. Lett. A 99 (1983) 415-418.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validate import ParameterError, check_int

__all__ = ["basin_entropy", "UncertaintyExponent", "fit_uncertainty"]


def basin_entropy(labels, box: int = 5) -> tuple[float, float]:
    """Basin entropy S_b and boundary basin entropy S_bb of a label grid (Daza et al. 2016).

    The grid is cut into boxes of ``box`` x ``box`` cells (a remainder at the far edges is
    left out). In box i, with p_ij the fraction of its cells on attractor j (the escape /
    failed label counts as one more outcome), S_i = -sum_j p_ij log p_ij (natural log).
    S_b = sum_i S_i / N over all N boxes; S_bb = sum_i S_i / N_b over the N_b boxes with
    more than one outcome (0 when there are none). S_bb > log 2 is a sufficient condition
    for a fractal basin boundary.

    Parameters
    ----------
    labels : array_like of int, shape (ny, nx)
    box : int
        Box side in cells, >= 2 and at most the shorter side of the grid.

    Returns
    -------
    (S_b, S_bb) : tuple of float
    """
    lab = np.asarray(labels)
    if lab.ndim != 2:
        raise ParameterError(f"`labels` must be a 2-D grid (got shape {lab.shape}).")
    box = check_int("box", box, minimum=2, maximum=max(2, min(lab.shape)))
    if box > min(lab.shape):
        raise ParameterError(f"`box` = {box} must be <= the shorter grid side {min(lab.shape)}.")
    ny, nx = (lab.shape[0] // box) * box, (lab.shape[1] // box) * box
    blocks: np.ndarray = lab[:ny, :nx].reshape(ny // box, box, nx // box, box).swapaxes(1, 2)
    blocks = blocks.reshape(-1, box * box)
    S = np.empty(len(blocks))
    for i, b in enumerate(blocks):
        _, c = np.unique(b, return_counts=True)
        p = c / c.sum()
        S[i] = float(-(p * np.log(p)).sum())
    boundary = S > 0
    sbb = float(S[boundary].mean()) if boundary.any() else 0.0
    return float(S.mean()), sbb


@dataclass
class UncertaintyExponent:
    """Final-state sensitivity from perturbed cells (Grebogi et al. 1983).

    Attributes
    ----------
    alpha : float
        The uncertainty exponent: f(eps) ~ eps**alpha (NaN when fewer than two eps had
        uncertain starts). The basin boundary has box-counting dimension D - alpha in the
        D = 2 plane of the grid; alpha near 1 is a smooth boundary, small alpha a fractal one.
    eps : ndarray
        Perturbations, as fractions of the axis spans.
    fraction : ndarray
        f(eps): fraction of the sampled starts whose label changes under a perturbation of
        +eps or -eps along x or along y.
    samples : int
        Starts sampled per eps.
    """

    alpha: float
    eps: np.ndarray
    fraction: np.ndarray
    samples: int

    @property
    def dimension(self) -> float:
        """Box-counting dimension of the boundary in the grid plane, 2 - alpha."""
        return 2.0 - self.alpha


def fit_uncertainty(eps, fraction) -> float:
    """Least-squares slope of log f against log eps over the eps with f > 0 (NaN if < 2)."""
    eps, f = np.asarray(eps, float), np.asarray(fraction, float)
    ok = f > 0
    if ok.sum() < 2:
        return math.nan
    return float(np.polyfit(np.log(eps[ok]), np.log(f[ok]), 1)[0])
