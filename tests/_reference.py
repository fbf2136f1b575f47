"""An independent reference integrator for the tests: SciPy ``solve_ivp`` on eq. (3a).

It shares nothing with geardyn's kernels but the system's matrices: the right-hand side is
written here from ``system.matrices()``, ``system.forcing()``, ``system.elements`` (gaps),
``system.te_harmonics`` and ``system.mesh_stiffness``, as

    M q'' + C q' + K (f(q) * (1, .., 1, k(t))) = F0 + sum_l Fh_l (l Omega)^2 sin(l Omega t + phi_l)
                                              + FT sin(Omega t + phi_T)

(k(t) multiplies the mesh element, the last coordinate p). The integration is cut at every
period end and at every rectangular stiffness switch (breakpoints: between them k is
constant), and restarted at every clearance boundary (terminal events, directional, on each
zone's own smooth law, so the integrator never steps across a kink).

Piecewise-linear elements only (linear and dead zone), omega_T = omega.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from geardyn.model.elements import DEADZONE, LINEAR


def _zone(u, b):
    return 1 if u > b else (-1 if u < -b else 0)


def _force(u, b, z):
    """Dead zone of half-width b on the smooth piece of zone z (linear: b = 0, z = 0)."""
    if b == 0.0:
        return u
    return 0.0 if z == 0 else u - z * b


def _exits(z, b):
    """The boundaries of zone z: (position, direction of the crossing, zone after)."""
    if z == 0:
        return ((b, +1, 1), (-b, -1, -1))
    return ((z * b, -z, 0),)


def reference(system, omega, periods, y0, rtol=1e-12, atol=1e-13, method="DOP853"):
    """States at t = T, 2T, ..., periods T (T = 2 pi / omega), shape (periods, 2n)."""
    M, C, K = system.matrices()
    F0, _, FT = system.forcing()
    Mi = np.linalg.inv(M)
    n = system.n_dof
    gaps = []
    for e in system.elements:
        if e.kind == DEADZONE:
            gaps.append(float(e.gap))
        elif e.kind == LINEAR:
            gaps.append(0.0)
        else:
            raise ValueError("the reference takes linear and dead-zone elements only")
    unit = np.zeros(n)
    unit[-1] = 1.0
    harm = [(ell, a * unit, ph) for ell, a, ph in system.te_harmonics]
    ks = system.mesh_stiffness
    w = float(omega)
    T = 2.0 * math.pi / w
    phi_T = float(system.phi_T)
    zones = [_zone(float(y0[i]), gaps[i]) for i in range(n)]

    def rhs(t, x, kconst, zones):
        q, v = x[:n], x[n:]
        f = np.array([_force(q[i], gaps[i], zones[i]) for i in range(n)])
        if ks is None:
            k = 1.0
        elif ks.kind == "fourier":
            k = float(ks(t, w))
        else:
            k = kconst
        f[-1] *= k
        F = F0 + FT * math.sin(w * t + phi_T)
        for ell, fh, ph in harm:
            F = F + fh * (ell * w) ** 2 * math.sin(ell * w * t + ph)
        a = Mi @ (F - C @ v - K @ f)
        return np.concatenate([v, a])

    def events(zones):
        evs, where = [], []
        for i in range(n):
            b = gaps[i]
            if b == 0.0:
                continue
            for bound, direction, to in _exits(zones[i], b):
                def g(t, x, i=i, bound=bound):
                    return x[i] - bound

                g.terminal = True
                g.direction = direction
                evs.append(g)
                where.append((i, to))
        return evs, where

    x = np.array(y0, dtype=float)
    out = np.empty((periods, 2 * n))
    t = 0.0
    for k in range(periods):
        t_end = (k + 1) * T
        cuts = [] if ks is None else list(ks.switch_times(t, t_end, w))
        stops = [c for c in cuts if c < t_end] + [t_end]
        for stop in stops:
            kconst = None
            if ks is not None and ks.kind == "rectangular":
                kconst = float(ks(0.5 * (t + stop), w))
            while t < stop:
                evs, where = events(zones)
                zs = list(zones)
                sol = solve_ivp(lambda tt, xx, kc=kconst, zs=zs: rhs(tt, xx, kc, zs), (t, stop),
                                x, method=method, rtol=rtol, atol=atol,
                                events=evs or None)  # fmt: skip
                if sol.status == -1:
                    raise RuntimeError(sol.message)
                hit = None
                if evs:
                    times = [(te[0], j) for j, te in enumerate(sol.t_events) if len(te)]
                    if times:
                        hit = min(times)
                if hit is None:
                    x, t = sol.y[:, -1].copy(), stop
                else:
                    te, j = hit
                    x, t = sol.y_events[j][0].copy(), float(te)
                    i, to = where[j]
                    zones[i] = to
                    # any other element on a boundary at that instant, moving out of its
                    # zone (a symmetric system crosses both bearing clearances at once),
                    # switches too: its own event would be dropped after the terminal one
                    for i2 in range(n):
                        b2 = gaps[i2]
                        if i2 == i or b2 == 0.0:
                            continue
                        for bound, direction, to2 in _exits(zones[i2], b2):
                            if abs(x[i2] - bound) <= 1e-9 and direction * x[n + i2] > 0:
                                zones[i2] = to2
                    if t >= stop:
                        t = stop
            t = stop
        out[k] = x
    return out
