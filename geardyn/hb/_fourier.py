"""Fourier machinery of the harmonic balance: the real basis, exact dead-zone integrals, AFT.

Basis over one period T = 2 pi / w of the fundamental w:
phi_0 = 1, phi_{2k-1} = cos(k w t), phi_{2k} = sin(k w t), k = 1..H; a coordinate is
q(t) = phi(t) . Q with Q of length 2H + 1 and its Fourier coefficients are
Q_j = W_j int_0^T f phi_j dt with W = (1/T, 2/T, 2/T, ...).

Dead zones are integrated *exactly*: the crossings of q(t) = +-b are located to round-off
(vectorised safeguarded Newton on a bracketing grid, with the extrema checked so that a
double crossing inside one grid cell, a near-grazing contact, is not missed) and the
integrals of (q -+ b) phi_j over the contact intervals are closed forms of products of
trigonometric functions. The Jacobian d Fhat / d Q is the Gram matrix of the contact set
(the boundary terms vanish because the force is continuous). So the dead-zone harmonic
balance has no aliasing error, unlike sampled AFT. Laws that are not piecewise linear (the
exact rolling-element bearing, custom compiled laws) use sampled AFT: f and df/dq at N time
points, projected back.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..model.elements import element_force, element_stiffness


class Basis:
    """Real trigonometric basis with H harmonics of the fundamental ``w``."""

    _phase_cache: dict = {}
    #: sampled AFT only: the time matrix and its discrete inverse (set by HBModel.basis)
    Es: np.ndarray
    Eps: np.ndarray

    def __init__(self, H: int, w: float, n_grid: int | None = None):
        self.H, self.w = int(H), float(w)
        self.m = 2 * self.H + 1
        self.T = 2.0 * math.pi / self.w
        self.n_grid = n_grid or max(256, 16 * self.m)
        key = (self.H, self.n_grid)
        if key not in Basis._phase_cache:
            Basis._phase_cache[key] = _phase_tables(self.H, self.n_grid)
        (
            self.k,
            self.typ,
            self.D1,
            self.E,
            self.Ed1,
            self._ga,
            self._gb,
            self._gc,
        ) = Basis._phase_cache[key]
        self.W = np.full(self.m, 2.0 / self.T)
        self.W[0] = 1.0 / self.T
        self.D = self.w * self.D1
        self.Ed = self.w * self.Ed1
        self.t_grid = np.arange(self.n_grid) * (self.T / self.n_grid)

    def matrix(self, t) -> np.ndarray:
        """phi(t) for each t: shape (len(t), 2H + 1)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        ang = np.outer(t, self.k[2::2] * self.w)  # k w t, k = 1..H (shared by cos and sin)
        out = np.empty((t.size, self.m))
        out[:, 0] = 1.0
        out[:, 1::2] = np.cos(ang)
        out[:, 2::2] = np.sin(ang)
        return out

    def dmatrix(self, t) -> np.ndarray:
        """phi'(t): shape (len(t), 2H + 1)."""
        return self.matrix(t) @ self.D

    # -- exact integrals -------------------------------------------------------------------
    def _trig_integrals(self, t1, t2):
        """Sums over intervals of int cos(m w t), int sin(m w t), m = 0..2H."""
        m = np.arange(2 * self.H + 1)
        if len(t1) == 0:
            return np.zeros(m.size), np.zeros(m.size)
        mw = np.maximum(m, 1)[:, None] * self.w
        a1, a2 = np.outer(m * self.w, t1), np.outer(m * self.w, t2)
        Ic = ((np.sin(a2) - np.sin(a1)) / mw).sum(axis=1)
        Is = (-(np.cos(a2) - np.cos(a1)) / mw).sum(axis=1)
        Ic[0] = float(np.sum(np.asarray(t2) - np.asarray(t1)))
        Is[0] = 0.0
        return Ic, Is

    def gram(self, t1, t2) -> np.ndarray:
        """G[j, l] = sum over intervals of int phi_j phi_l dt, shape (2H+1, 2H+1)."""
        Ic, Is = self._trig_integrals(np.asarray(t1), np.asarray(t2))
        # product formulas, entry by entry one of (k_j, k_l: harmonics, s = sign(k_j - k_l))
        #   cos cos: (Ic[|k_j - k_l|] + Ic[k_j + k_l]) / 2   sin sin: (Ic[|.|] - Ic[+]) / 2
        #   sin cos: (Is[k_j + k_l] + s Is[|.|]) / 2         cos sin: (Is[+] - s Is[|.|]) / 2
        V = np.concatenate((Ic, Is))
        return 0.5 * (V[self._ga] + self._gc * V[self._gb])

    # -- crossings -------------------------------------------------------------------------
    def crossings(self, Q, level: float) -> np.ndarray:
        """Sorted times in [0, T) where q(t) = phi(t).Q crosses ``level``.

        Brackets are the sign changes of q - level on the grid, plus the cells without one
        whose extremum (q' = 0 located inside) reaches past the level: a double crossing
        inside one cell (a near-grazing contact) is not missed. Roots by safeguarded Newton.
        """
        Q = np.ascontiguousarray(Q, dtype=np.float64)
        return np.sort(_crossings(Q, self.E @ Q, self.Ed @ Q, self.T, self.k, self.typ, self.w,
                                  float(level)))  # fmt: skip

    def switch_times(self, Q, gap: float) -> np.ndarray:
        """Sorted times in [0, T) where q(t) crosses +gap or -gap (both crossing sets)."""
        Q = np.ascontiguousarray(Q, dtype=np.float64)
        q, qd = self.E @ Q, self.Ed @ Q
        a = _crossings(Q, q, qd, self.T, self.k, self.typ, self.w, float(gap))
        b = _crossings(Q, q, qd, self.T, self.k, self.typ, self.w, -float(gap))
        return np.sort(np.concatenate((a, b)))


def _phase_tables(H, n_grid):
    m = 2 * H + 1
    k = np.zeros(m, dtype=np.int64)
    typ = np.zeros(m, dtype=np.int64)  # 0 = cos, 1 = sin
    k[1::2] = np.arange(1, H + 1)
    k[2::2] = np.arange(1, H + 1)
    typ[2::2] = 1
    # derivative operator for w = 1: d/dt (a cos + b sin) = k (b cos - a sin)
    D1 = np.zeros((m, m))
    for h in range(1, H + 1):
        D1[2 * h - 1, 2 * h] = h
        D1[2 * h, 2 * h - 1] = -h
    ph = 2.0 * np.pi * np.arange(n_grid) / n_grid
    ang = np.outer(ph, k)
    E = np.where(typ[None, :] == 0, np.cos(ang), np.sin(ang))
    kj, kl = np.meshgrid(k, k, indexing="ij")
    tj, tl = np.meshgrid(typ, typ, indexing="ij")
    mp, mm, sg = kj + kl, np.abs(kj - kl), np.sign(kj - kl).astype(float)
    # Basis.gram's gather tables into (Ic, Is): G = (V[ga] + gc V[gb]) / 2
    cos_j, cos_l = tj == 0, tl == 0
    ga = np.where(cos_j & cos_l | ~cos_j & ~cos_l, mm, m + mp)
    gb = np.where(cos_j & cos_l | ~cos_j & ~cos_l, mp, m + mm)
    gc = np.where(cos_j, np.where(cos_l, 1.0, -sg), np.where(cos_l, sg, -1.0))
    return (k, typ, D1, E, E @ D1, ga, gb, gc)


@njit(cache=True, nogil=True)
def _trig(Q, k, typ, w, t, order):
    """q^(order)(t) and q^(order+1)(t) of the trigonometric polynomial."""
    f = 0.0
    d = 0.0
    for j in range(Q.size):
        a = k[j] * w
        c, s = math.cos(a * t), math.sin(a * t)
        if typ[j] == 0:  # cos: derivatives cos, -a sin, -a^2 cos
            v0, v1, v2 = c, -a * s, -a * a * c
        else:
            v0, v1, v2 = s, a * c, -a * a * s
        if order == 0:
            f += Q[j] * v0
            d += Q[j] * v1
        else:
            f += Q[j] * v1
            d += Q[j] * v2
    return f, d


@njit(cache=True, nogil=True)
def _root(Q, k, typ, w, a, b, level, slope):
    """Safeguarded Newton-bisection for q(t) = level (``slope`` = 1.0: q'(t) = 0) in the
    bracket [a, b]. (``slope`` is a float: Numba would compile a bool literal twice.)"""
    deriv = slope != 0.0
    order = 1 if deriv else 0
    fa, _ = _trig(Q, k, typ, w, a, order)
    fa -= 0.0 if deriv else level
    x = 0.5 * (a + b)
    for _ in range(100):
        f, d = _trig(Q, k, typ, w, x, order)
        if not deriv:
            f -= level
        if f == 0.0:
            break
        if (f > 0) == (fa > 0):
            a, fa = x, f
        else:
            b = x
        xn = x - f / d if d != 0.0 else 0.5 * (a + b)
        if not (a < xn < b):
            xn = 0.5 * (a + b)
        if abs(xn - x) <= 1e-15 * (1.0 + abs(x)) or b - a <= 1e-15 * (1.0 + abs(x)):
            x = xn
            break
        x = xn
    return x


@njit(cache=True, nogil=True)
def _wrap(x, T):
    """np.mod(x, T) for x in [0, T] (a root stays inside its bracket)."""
    return x - T if x >= T else x


@njit(cache=True, nogil=True)
def _crossings(Q, q, qd, T, k, typ, w, level):
    """Compiled body of :meth:`Basis.crossings` (q = E Q and qd = E_d Q on the grid):
    the crossing times in [0, T), unsorted."""
    n = q.size
    dt = T / n
    out = np.empty(2 * n)
    nr = 0
    # q moves by at most max|q''| dt^2 / 2 between a cell's end and an extremum inside it:
    # farther than that (and than round-off) from the level, the cell cannot cross twice
    # and its extremum need not be located (the decision below would be the same)
    m2 = 0.0
    mag = abs(level)
    for m in range(Q.size):
        m2 += (k[m] * w) ** 2 * abs(Q[m])
        mag += abs(Q[m])
    reach = 0.5 * m2 * dt * dt + 1e-12 * mag
    for i in range(n):
        j = i + 1 if i + 1 < n else 0
        ta = i * dt
        tb = (i + 1) * dt if i + 1 < n else T
        ga = q[i] - level
        gb = q[j] - level
        if ga == 0.0:  # a zero on the grid
            out[nr] = ta
            nr += 1
        if ga * gb < 0:
            out[nr] = _wrap(_root(Q, k, typ, w, ta, tb, level, 0.0), T)
            nr += 1
        elif qd[i] * qd[j] < 0 and abs(ga) <= reach:  # an extremum: a double crossing?
            te = _root(Q, k, typ, w, ta, tb, 0.0, 1.0)
            ge = -level
            for m in range(Q.size):
                a = te * (k[m] * w)
                ge += Q[m] * (math.cos(a) if typ[m] == 0 else math.sin(a))
            if ge * ga < 0:
                out[nr] = _wrap(_root(Q, k, typ, w, ta, te, level, 0.0), T)
                out[nr + 1] = _wrap(_root(Q, k, typ, w, te, tb, level, 0.0), T)
                nr += 2
    return out[:nr].copy()  # NumPy sorts (a compiled sort would double the compile time)


def deadzone_hb(basis: Basis, Q, gap: float):
    """Exact Fourier coefficients and Jacobian of a dead zone of half width ``gap``.

    Returns
    -------
    F : ndarray (2H+1,)   coefficients of f(q(t))
    J : ndarray (2H+1, 2H+1)   dF/dQ
    times : ndarray   the crossing times (switches), sorted
    """
    T = basis.T
    times = basis.switch_times(Q, gap)
    edges = np.concatenate([[0.0], times, [T]])
    t1, t2 = edges[:-1], edges[1:]
    keep = t2 > t1
    t1, t2 = t1[keep], t2[keep]
    qm = basis.matrix(0.5 * (t1 + t2)) @ Q
    pos, neg = qm > gap, qm < -gap
    Gp, Gn = basis.gram(t1[pos], t2[pos]), basis.gram(t1[neg], t2[neg])
    G = Gp + Gn
    rhs = G @ Q - gap * Gp[:, 0] + gap * Gn[:, 0]
    return basis.W * rhs, basis.W[:, None] * G, times


def weighted_hb(basis: Basis, Q, gap: float, cuts, weight):
    """Exact coefficients and Jacobian of w(t) f(q(t)) for a dead zone of half width ``gap``
    (``gap`` = 0: the linear law f = q) and a piecewise-constant weight w(t) (a rectangular
    mesh stiffness): ``cuts`` are the jump times of w in [0, T), ``weight(t)`` its value.

    The period is cut at the crossings q = +-gap and at the jumps of w; on each piece the
    integrand is w times (q -+ gap) or 0, integrated in closed form as in
    :func:`deadzone_hb`. Returns (F, J, times) like it (times: the crossings only).
    """
    T = basis.T
    if gap > 0:
        times = basis.switch_times(Q, gap)
    else:
        times = np.empty(0)
    edges = np.unique(np.concatenate([[0.0], times, np.asarray(cuts, dtype=float), [T]]))
    t1, t2 = edges[:-1], edges[1:]
    keep = t2 > t1
    t1, t2 = t1[keep], t2[keep]
    mid = 0.5 * (t1 + t2)
    wk = np.asarray(weight(mid), dtype=float)
    qm = basis.matrix(mid) @ Q
    pos = qm > gap if gap > 0 else np.ones(mid.size, dtype=bool)
    neg = qm < -gap if gap > 0 else np.zeros(mid.size, dtype=bool)
    G = np.zeros((basis.m, basis.m))
    rhs = np.zeros(basis.m)
    for v in np.unique(wk):
        lv = wk == v
        Gp, Gn = basis.gram(t1[pos & lv], t2[pos & lv]), basis.gram(t1[neg & lv], t2[neg & lv])
        G += v * (Gp + Gn)
        rhs += v * ((Gp + Gn) @ Q - gap * Gp[:, 0] + gap * Gn[:, 0])
    return basis.W * rhs, basis.W[:, None] * G, times


def product_matrix(H: int, Hx: int, w: float, weight, n_time: int | None = None):
    """P (2H+1, 2Hx+1): the coefficients (H harmonics) of w(t) g(t), for a smooth periodic
    weight w (a Fourier mesh stiffness) and g given by its 2Hx+1 coefficients.

    Exact (to round-off) when w is a trigonometric polynomial of at most Hx - H harmonics of
    the fundamental: the integrand then has at most 2 Hx harmonics and the default grid of
    4 (2 Hx + 1) points integrates it exactly.
    """
    n_time = n_time or 4 * (2 * Hx + 1)
    bx, bh = Basis(Hx, w), Basis(H, w)
    t = np.arange(n_time) * (bx.T / n_time)
    Ex, Eh = bx.matrix(t), bh.matrix(t)
    wt = np.full(bh.m, 2.0 / n_time)
    wt[0] = 1.0 / n_time
    return (wt[:, None] * Eh.T * np.asarray(weight(t), dtype=float)[None, :]) @ Ex


@njit(cache=True, nogil=True)
def _sample_law(kind, gap, n, scale, Z, u):
    f = np.empty(u.size)
    k = np.empty(u.size)
    for i in range(u.size):
        f[i] = element_force(kind, gap, n, scale, Z, u[i])
        k[i] = element_stiffness(kind, gap, n, scale, Z, u[i])
    return f, k


def sampled_hb(basis: Basis, Q, element, E, Ep):
    """Sampled AFT: f and df/dq at the N points of ``E``, projected back by ``Ep``."""
    q = E @ Q
    f, k = sample_law(element, q)
    return Ep @ f, (Ep * k[None, :]) @ E


def sample_law(element, q):
    """(f(q), f'(q)) of one element at the samples ``q`` (compiled loops)."""
    if element.law is not None:  # custom law: the user's compiled functions
        return element.force(q), element.stiffness(q)
    q = np.ascontiguousarray(q, dtype=float)
    return _sample_law(
        element.kind, element.gap, element.exponent, element.scale, element.elements, q
    )


_SAMPLING: dict = {}


def sampling(basis: Basis, n_time: int):
    """Time matrix E (N, 2H+1) and its exact discrete inverse Ep (2H+1, N) (phase grid,
    independent of w, cached)."""
    key = (basis.H, int(n_time))
    if key not in _SAMPLING:
        ph = 2.0 * np.pi * np.arange(n_time) / n_time
        ang = np.outer(ph, basis.k)
        E = np.where(basis.typ[None, :] == 0, np.cos(ang), np.sin(ang))
        wt = np.full(basis.m, 2.0 / n_time)
        wt[0] = 1.0 / n_time
        _SAMPLING[key] = (E, wt[:, None] * E.T)
    E, Ep = _SAMPLING[key]
    return E, Ep, np.arange(n_time) * (basis.T / n_time)
