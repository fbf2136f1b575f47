"""Test helper: the Jacobian of the flow map by central finite differences."""

from __future__ import annotations

import numpy as np

from geardyn import simulate


def fd_flow_jacobian(system, omega, x0, periods, eps, **kw):
    """d x(periods T) / d x0 by central differences of ``simulate`` (step ``eps``)."""
    x0 = np.asarray(x0, dtype=float)
    ns = x0.size
    J = np.empty((ns, ns))
    for j in range(ns):
        e = np.zeros(ns)
        e[j] = eps
        a = simulate(system, omega, periods=periods, y0=x0 + e, **kw, transient=0).final_state
        b = simulate(system, omega, periods=periods, y0=x0 - e, **kw, transient=0).final_state
        J[:, j] = (a - b) / (2 * eps)
    return J
