"""Floquet multipliers of a harmonic-balance orbit.

The variational equation of eq. (3a) along the HB orbit q*(t) is

    d/dt dx = A(t) dx,   A(t) = [[0, I], [-Ki diag(f'(q*(t))), -Ci]]

(no saltation: the clearance forces are continuous). For dead zones f' is piecewise
constant, so A(t) is constant between the crossings of q*(t) = +-b and the monodromy is the
exact product of matrix exponentials over those intervals. The exact rolling-element law has
a smoothly varying f'; each interval is then cut into sub-steps with the exponential midpoint
rule (second order). Stability: all |mu| < 1.

Road not taken: Hill's method (eigenvalues of the HB Jacobian with the time derivative
term) needs sorting of the spurious eigenvalues; the monodromy here is cheap and exact.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from ..model.elements import HERTZ
from ._fourier import _sample_law

__all__ = ["hb_monodromy"]


def hb_monodromy(model, u, omega: float, substeps: int = 256) -> np.ndarray:
    """Monodromy matrix (2n, 2n) of the linearisation along the HB orbit over nu 2 pi/omega."""
    basis = model.basis(omega)
    n = model.n
    U = np.asarray(u, dtype=float).reshape(n, model.m)
    _, _, times = model.element_terms(U, basis)
    T = basis.T
    edges = np.unique(np.concatenate([[0.0, T], *[np.asarray(t) for t in times]]))
    if any(el.kind == HERTZ for el in model.elements):
        edges = np.unique(np.concatenate([edges, np.linspace(0.0, T, substeps + 1)]))
    edges = edges[(edges >= 0) & (edges <= T)]
    t1, t2 = edges[:-1], edges[1:]
    keep = t2 - t1 > 0
    t1, t2 = t1[keep], t2[keep]
    qm = basis.matrix(0.5 * (t1 + t2)) @ U.T  # (intervals, n)
    kmat = np.empty_like(qm)
    for i, el in enumerate(model.elements):
        _, k = _sample_law(el.kind, el.gap, el.exponent, el.scale, el.elements, qm[:, i].copy())
        kmat[:, i] = k
    c = model.core
    Phi = np.eye(2 * n)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, n:] = -c.Ci
    for k in range(len(t1)):
        A[n:, :n] = -c.Ki * kmat[k][None, :]
        Phi = expm(A * (t2[k] - t1[k])) @ Phi
    return Phi
