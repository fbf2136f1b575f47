"""An independent reference integrator for any LumpedSystem (issue 24): SciPy ``solve_ivp``.

It shares nothing with geardyn's code but the system's fields (matrices, loads, the rows,
directions, stiffnesses, gaps and laws of the elements, their MeshStiffness, ratio and
transmission error, the excitations' vectors, ratios, phases and powers): the equation

    M q'' + C q' + K q + sum_e k_e(t) d_e f_e(b_e . q - e_e(t))
        = F0 + sum_j F_j (r_j Omega)^p_j sin(r_j Omega t + phi_j)

is written here again. The integration (DOP853 by default) is cut at every common-period end
and at every switch of a rectangular mesh stiffness (breakpoints: between them each k_e is
constant), and restarted at every clearance boundary (terminal, directional events on the
smooth law of each zone, so the integrator never steps across a kink).

Laws: linear, dead zone and one-sided only (the piecewise-linear ones); a Fourier stiffness
is evaluated where it is (smooth in time).

Also here: :func:`random_system`, the random systems of the issue's check (n 2..12, m 1..8,
symmetric and non-symmetric directions, dead-zone / one-sided / linear elements, 0-2
rectangular meshes with different phases, 1-3 excitation ratios).
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import NamedTuple

import numpy as np
from scipy.integrate import solve_ivp

import geardyn as gd

LAWS = ("linear", "deadzone", "one-sided")


class Reference(NamedTuple):
    states: np.ndarray  # (periods, 2n): the state at t = T, 2T, ..., periods T
    events: list  # (t, element, from_zone, to_zone) of every switch, in time order
    counts: np.ndarray  # (m,) switches per element
    T: float  # the common period used


def _law(c) -> str:
    law = c.law if isinstance(c.law, str) else "?"
    if law not in LAWS:
        raise ValueError(f"the reference takes linear, dead-zone and one-sided laws (got {law})")
    return "linear" if law == "deadzone" and c.gap == 0.0 else law


class _Model:
    """The equation of motion of ``system`` at ``omega``, written from its fields."""

    def __init__(self, system, omega):
        M, self.C, self.K = system.matrices()
        self.Mi = np.linalg.inv(M)
        self.F0 = np.asarray(system.loads, dtype=float)
        self.n = system.n_dof
        self.w = float(omega)
        self.els = []
        for c in system.elements:
            self.els.append(dict(
                b=np.array(c.row), d=np.array(c.direction), k=float(c.stiffness),
                gap=float(c.gap), law=_law(c), ms=c.mesh_stiffness,
                wr=float(c.ratio) * self.w, te=list(c.te)))  # fmt: skip
        self.exc = [(np.array(h.vector), float(h.ratio) * self.w, float(h.phase), int(h.power))
                    for h in system.excitations]  # fmt: skip

    # -- pieces ----------------------------------------------------------------------------
    def te(self, e, t):
        el = self.els[e]
        return sum(a * math.sin(ell * el["wr"] * t + ph) for ell, (a, ph) in
                   enumerate(el["te"], start=1))  # fmt: skip

    def te_rate(self, e, t):
        el = self.els[e]
        return sum(a * ell * el["wr"] * math.cos(ell * el["wr"] * t + ph) for ell, (a, ph) in
                   enumerate(el["te"], start=1))  # fmt: skip

    def u(self, e, t, q):
        return float(self.els[e]["b"] @ q) - self.te(e, t)

    def k(self, e, t, kconst):
        el = self.els[e]
        ms = el["ms"]
        if ms is None:
            return el["k"]
        if ms.kind == "rectangular":
            return el["k"] * kconst[e]
        return el["k"] * float(ms(t, el["wr"]))

    def zone(self, e, u):
        el = self.els[e]
        g = el["gap"]
        if el["law"] == "linear":
            return 0
        if el["law"] == "one-sided":
            return 1 if u > g else 0
        return 1 if u > g else (-1 if u < -g else 0)

    def force(self, e, u, z):
        """The smooth law of zone z (extended beyond it: the events stop at its edges)."""
        el = self.els[e]
        if el["law"] == "linear":
            return u
        return 0.0 if z == 0 else u - z * el["gap"]

    def exits(self, e, z):
        """(boundary, direction of the crossing, zone after) of zone z of element e."""
        el = self.els[e]
        g = el["gap"]
        if el["law"] == "linear":
            return ()
        if el["law"] == "one-sided":
            return ((g, +1, 1),) if z == 0 else ((g, -1, 0),)
        if z == 0:
            return ((g, +1, 1), (-g, -1, -1))
        return ((z * g, -z, 0),)

    def rhs(self, t, x, zones, kconst):
        n = self.n
        q, v = x[:n], x[n:]
        F = self.F0 - self.C @ v - self.K @ q
        for vec, wj, ph, p in self.exc:
            F = F + vec * (wj**p * math.sin(wj * t + ph))
        for e, el in enumerate(self.els):
            F = F - el["d"] * (self.k(e, t, kconst) * self.force(e, self.u(e, t, q), zones[e]))
        return np.concatenate([v, self.Mi @ F])


def reference_rhs(system, omega):
    """dy/dt = f(t, y) with every element in the zone of its state (no events): for
    comparing with ``LumpedSystem.rhs``."""
    mod = _Model(system, omega)

    def f(t, y):
        q = np.asarray(y)[: mod.n]
        zones = [mod.zone(e, mod.u(e, t, q)) for e in range(len(mod.els))]
        kconst = [float(el["ms"](t, el["wr"])) if el["ms"] is not None else 1.0
                  for el in mod.els]  # fmt: skip
        return mod.rhs(t, np.asarray(y, dtype=float), zones, kconst)

    return f


def _breaks(mod, t0, t1):
    cuts = set()
    for el in mod.els:
        ms = el["ms"]
        if ms is not None and ms.kind == "rectangular":
            cuts.update(float(c) for c in ms.switch_times(t0, t1, el["wr"]) if c < t1)
    return sorted(cuts) + [t1]


def lumped_reference(system, omega, periods, y0, *, rtol=1e-12, atol=1e-13, method="DOP853",
                     max_events=100_000) -> Reference:  # fmt: skip
    """The state at the end of each of ``periods`` common periods from ``y0`` at t = 0."""
    mod = _Model(system, omega)
    n, m = mod.n, len(mod.els)
    T = system.period(omega)
    x = np.array(y0, dtype=float)
    zones = [mod.zone(e, mod.u(e, 0.0, x[:n])) for e in range(m)]
    out, events, t = np.empty((periods, 2 * n)), [], 0.0
    for p in range(periods):
        for stop in _breaks(mod, t, (p + 1) * T):
            kconst = [float(el["ms"](0.5 * (t + stop), el["wr"])) if el["ms"] is not None
                      else 1.0 for el in mod.els]  # fmt: skip
            while t < stop:
                x, t = _segment(mod, x, t, stop, zones, kconst, events, rtol, atol, method)
                if len(events) > max_events:
                    raise RuntimeError(f"more than {max_events} switches (chatter?)")
            t = stop
        out[p] = x
    counts = np.bincount([e for _, e, _, _ in events], minlength=m)
    return Reference(out, events, counts, T)


def _segment(mod, x, t, stop, zones, kconst, events, rtol, atol, method):
    """Integrate from t towards stop; stop early at the first boundary crossed."""
    n = mod.n
    evs, where = [], []
    for e in range(len(mod.els)):
        for bound, direction, to in mod.exits(e, zones[e]):
            def g(tt, xx, e=e, bound=bound):
                return mod.u(e, tt, xx[:n]) - bound

            g.terminal, g.direction = True, direction
            evs.append(g)
            where.append((e, to))
    zs, kc = list(zones), list(kconst)
    sol = solve_ivp(lambda tt, xx: mod.rhs(tt, xx, zs, kc), (t, stop), x, method=method,
                    rtol=rtol, atol=atol, events=evs or None)  # fmt: skip
    if sol.status == -1:
        raise RuntimeError(sol.message)
    hits = [(te[0], j) for j, te in enumerate(sol.t_events or []) if len(te)]
    if not hits:
        return sol.y[:, -1].copy(), stop
    te, j = min(hits)
    x = sol.y_events[j][0].copy()
    e, to = where[j]
    events.append((float(te), e, zones[e], to))
    zones[e] = to
    # another element on a boundary at that instant, moving out of its zone, switches too
    # (its own event is dropped after the terminal one)
    for e2 in range(len(mod.els)):
        if e2 == e:
            continue
        rate = float(mod.els[e2]["b"] @ x[n:]) - mod.te_rate(e2, te)
        for bound, direction, to2 in mod.exits(e2, zones[e2]):
            if abs(mod.u(e2, te, x[:n]) - bound) <= 1e-9 and direction * rate > 0:
                events.append((float(te), e2, zones[e2], to2))
                zones[e2] = to2
                break
    return x, min(float(te), stop)


# -- random systems ----------------------------------------------------------------------------
#: the frequency ratios the random systems draw from
RATIOS = (Fraction(1), Fraction(2), Fraction(1, 2), Fraction(3, 2), Fraction(2, 3))


def random_system(seed: int, *, n=None, m=None, symmetric=None, meshes=None, n_ratios=None):
    """A random stable LumpedSystem that switches under its excitation (seeded).

    n in 2..12, m in 1..8, directions symmetric or not (``symmetric`` True / False / None:
    per element at random), laws dead zone / one-sided / linear (at least one switching),
    ``meshes`` (0-2) rectangular mesh stiffnesses with different phases, and ``n_ratios``
    (1-3) excitation frequency ratios.
    """
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 13)) if n is None else n
    m = int(rng.integers(1, 9)) if m is None else m
    A = rng.normal(size=(n, n))
    M = A @ A.T / n + np.eye(n)
    L = rng.normal(size=(n, n))
    K = 0.3 * L @ L.T / n + 0.3 * np.eye(n)  # stable with every gap open
    C = 0.04 * M + 0.03 * K
    laws = list(rng.choice(LAWS, size=m, p=[0.2, 0.5, 0.3]))
    if all(x == "linear" for x in laws):
        laws[0] = "deadzone"
    meshes = int(rng.integers(0, 3)) if meshes is None else meshes
    meshes = min(meshes, m)
    mesh_of = set(rng.choice(m, size=meshes, replace=False).tolist()) if meshes else set()
    elements = []
    for e in range(m):
        row = rng.normal(size=n)
        row /= np.linalg.norm(row)
        sym = bool(rng.random() < 0.5) if symmetric is None else symmetric
        direction = None if sym else row + 0.25 * rng.normal(size=n) / math.sqrt(n)
        gap = 0.0 if laws[e] == "linear" else float(rng.uniform(0.02, 0.15))
        kw = {}
        if e in mesh_of:
            kw = dict(mesh_stiffness=gd.MeshStiffness.rectangular(
                float(rng.uniform(1.2, 1.8)), float(rng.uniform(0.1, 0.4)),
                phase=float(rng.uniform(0.0, 1.0))), ratio=RATIOS[int(rng.integers(0, 3))])
        elements.append(gd.Clearance(row, float(rng.uniform(0.5, 2.0)), gap,
                                     direction=direction, law=str(laws[e]), **kw))
    n_ratios = int(rng.integers(1, 4)) if n_ratios is None else n_ratios
    ratios = rng.choice(len(RATIOS), size=n_ratios, replace=False)
    exc = [gd.Harmonic(rng.normal(size=n) * rng.uniform(0.3, 0.8), ratio=RATIOS[int(j)],
                       phase=float(rng.uniform(0, 2 * math.pi))) for j in ratios]
    return gd.LumpedSystem(M, C, K, elements=elements, loads=0.05 * rng.normal(size=n),
                           excitations=exc, name=f"random{seed}")  # fmt: skip


def transformed(system, P):
    """The same motion in coordinates z, q = P z, with non-symmetric element directions:
    the equations premultiplied by Q = P^T M^-1 (mass P^T P; rows b P, directions Q d)."""
    M, C, K = system.matrices()
    Q = P.T @ np.linalg.inv(M)
    els = [gd.Clearance(np.asarray(c.row) @ P, c.stiffness, c.gap, direction=Q @ c.direction,
                        law=c.law, mesh_stiffness=c.mesh_stiffness, ratio=c.ratio, te=c.te,
                        name=c.name) for c in system.elements]  # fmt: skip
    exc = [gd.Harmonic(Q @ h.vector, ratio=h.ratio, phase=h.phase, power=h.power, name=h.name)
           for h in system.excitations]  # fmt: skip
    return gd.LumpedSystem(P.T @ P, Q @ C @ P, Q @ K @ P, elements=els, loads=Q @ system.loads,
                           excitations=exc)  # fmt: skip
