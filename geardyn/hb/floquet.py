"""Floquet multipliers of a harmonic-balance orbit.

The variational equation of eq. (3a) along the HB orbit q*(t) is

    d/dt dx = A(t) dx,   A(t) = [[0, I], [-Ki diag(f'(q*(t))), -Ci]]

(no saltation: the clearance forces are continuous). For dead zones f' is piecewise
constant, so A(t) is constant between the crossings of q*(t) = +-b and the monodromy is the
exact product of matrix exponentials over those intervals (one eigen-decomposition per
contact regime, cached). The exact rolling-element law (and a custom compiled law) has a
smoothly varying f'; the period is then cut into sub-steps with the exponential midpoint
rule (second order). Stability: all |mu| < 1.

The multipliers are those of the linearisation along the *truncated* HB orbit: with few
harmonics (H = 1, the describing-function balance) they can disagree with the true
stability near the jump region; from H ~ 5 on they agree with shooting (see the tests).
A time-varying mesh stiffness (issue 15) multiplies the mesh column's f' by k(t): the
rectangular form is one more piecewise-constant factor (its jumps are more interval
edges, still exact); the Fourier form varies smoothly and takes the sub-step rule, with
``2 substeps`` intervals.
Road not taken: Hill's method (eigenvalues of the HB Jacobian with the time derivative
term) needs sorting of the spurious eigenvalues; the monodromy here is cheap and exact.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from ._fourier import sample_law

__all__ = ["hb_monodromy"]


class _Propagators:
    """exp(A d) for a regime matrix A, by a cached eigen-decomposition (expm if defective)."""

    def __init__(self):
        self.cache = {}

    def __call__(self, A, d, key):
        ent = self.cache.get(key)
        if ent is None:
            lam, V = np.linalg.eig(A)
            ent = (lam, V, np.linalg.inv(V)) if np.linalg.cond(V) < 1e8 else None
            self.cache[key] = ent
        if ent is None:
            return expm(A * d)
        lam, V, W = ent
        return ((V * np.exp(lam * d)[None, :]) @ W).real


def hb_monodromy(model, u, omega: float, substeps: int = 256) -> np.ndarray:
    """Monodromy matrix (2n, 2n) of the linearisation along the HB orbit over nu 2 pi/omega.

    See Also
    --------
    HBModel : the model it linearises.
    geardyn.solve_hb : computes it when ``stability=True``.

    Examples
    --------
    >>> import numpy as np
    >>> import geardyn as gd
    >>> from geardyn.hb import HBModel, hb_monodromy
    >>> s = gd.preset("fig17")
    >>> sol = gd.solve_hb(s, 1.58, harmonics=5)
    >>> M = hb_monodromy(HBModel(s, harmonics=5), sol.coefficients, 1.58)
    >>> M.shape, bool(np.abs(np.linalg.eigvals(M)).max() < 1)
    ((6, 6), True)
    """
    basis = model.basis(omega)
    n = model.n
    U = np.asarray(u, dtype=float).reshape(n, model.m)
    _, _, times = model.element_terms(U, basis)
    T = basis.T
    hertz = not all(el.is_piecewise_linear for el in model.elements)  # smoothly varying f'
    ks = model.ks
    smooth_k = ks is not None and not ks.piecewise_constant
    edges = np.unique(np.concatenate([[0.0, T], *[np.asarray(t) for t in times],
                                      model.stiffness_cuts(omega)]))  # fmt: skip
    if hertz or smooth_k:
        nsub = substeps * (2 if smooth_k else 1)
        edges = np.unique(np.concatenate([edges, np.linspace(0.0, T, nsub + 1)]))
    edges = edges[(edges >= 0) & (edges <= T)]
    t1, t2 = edges[:-1], edges[1:]
    keep = t2 - t1 > 0
    t1, t2 = t1[keep], t2[keep]
    qm = basis.matrix(0.5 * (t1 + t2)) @ U.T  # (intervals, n)
    kmat = np.empty_like(qm)
    for i, el in enumerate(model.elements):
        _, k = sample_law(el, qm[:, i].copy())
        kmat[:, i] = k
    if ks is not None:
        kmat[:, n - 1] *= model.stiffness_at(0.5 * (t1 + t2), omega)
    c = model.core
    Phi = np.eye(2 * n)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, n:] = -c.Ci
    if smooth_k and not hertz:  # every sub-step's exponential at once
        from ..linear.parametric import expm_batch

        Ab = np.broadcast_to(A, (len(t1),) + A.shape).copy()
        Ab[:, n:, :n] = -c.Ki[None, :, :] * kmat[:, None, :]
        E = expm_batch(Ab * (t2 - t1)[:, None, None])
        for k in range(len(t1)):
            Phi = E[k] @ Phi
        return Phi
    prop = getattr(model, "_propagators", None)  # the regimes of a model recur point to point
    if prop is None:
        prop = model._propagators = _Propagators()
    for k in range(len(t1)):
        A[n:, :n] = -c.Ki * kmat[k][None, :]
        d = t2[k] - t1[k]
        smooth = hertz or smooth_k
        Phi = (expm(A * d) if smooth else prop(A, d, kmat[k].tobytes())) @ Phi
    return Phi
