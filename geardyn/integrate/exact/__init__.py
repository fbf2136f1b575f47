"""Exact event-driven solver for piecewise-linear systems (dead-zone mesh and bearings).

In each contact regime (every element in its negative / free / positive zone) eq. (3a) is
linear time-invariant with constant plus sinusoidal forcing,

    x' = A_r x + c_r + g_h sin(Omega_h t + phi_h) + g_T sin(Omega_T t + phi_T),

so between switches the solution is closed form. With A_r = V diag(lambda) V^-1 and modal
coordinates eta = V^-1 x, every mode is a scalar linear ODE

    eta_k' = lambda_k eta_k + c_k + gh_k sin(Omega_h t + psi_h) + gT_k sin(Omega_T t + psi_T)

with particular solution P_k(t) = -c_k / lambda_k (or c_k t when lambda_k = 0)
+ b+_k exp(i(Omega t + psi)) + b-_k exp(-i(Omega t + psi)), b+- = +-g / (2i (+-i Omega - lambda)),
and eta_k(t) = exp(lambda_k (t - t_s)) (eta_k(t_s) - P_k(t_s)) + P_k(t).

Switching times are roots of the smooth function u_i(t) -+ b_i of the closed form. Each
forcing period is cut into sub-intervals no longer than 1/16 of the fastest period present
(modes and excitations); in each sub-interval a root is bracketed by a sign change of the
switching function. An interval whose ends lie on one side is tested rigorously for a
hidden double crossing or a touch: with M >= |u'''| for the rest of the segment (from the
modal amplitudes, which only decay), Taylor bounds from both ends either keep u on its side
or the interval is split at its midpoint, in order, until it is cleared or a sign change is
bracketed; a root is accepted as the earliest when u is provably monotone on its bracket,
else after the same test on the part before it. (Regimes with |Re lambda| T > 600 fall back
to locating an extremum where u' changes sign.) Roots are refined to round-off on the
closed form: from a Hermite-cubic guess, each iterate evaluates the jet (the function and
four derivatives, one exponential per mode) and steps to the root of its Taylor cubic; the
state at the root is the jet's Taylor sum. The vector field is continuous across every
boundary (the element forces are continuous), so the state and the tangent flow pass
through a switch unchanged (no saltation); the per-period Jacobian is the product of the
regime propagators V exp(lambda d) V^-1.

Cost (what makes it ~1000x faster than SciPy with events): one mode per conjugate pair; grid
points evaluated from tabulated exp(lambda t_j), exp(i Omega t_j) and per-segment
coefficients of the switching rows only (no exponential, no full state); grid points skipped
while the same Taylor bounds prove no boundary reachable; a rigorous range bound that
ends the search for a period without switches; segments carried across period ends;
tables packed in few arrays and the loop compiled without reference counting, which cost
two atomic updates for every array handed to a compiled helper.

Beyond the paper (issue 15): with the rectangular mesh stiffness k(t) (single / double
tooth contact, :class:`~geardyn.MeshStiffness`) the system is still linear time-invariant
between its switches in each contact regime, so the switches are time events: the regime
tables are formed per contact regime and stiffness level (regime r + 3^n s), the kernel
carries the mesh phase and, at each switch, restarts the segment from the state there (the
state and the tangent flow pass unchanged: the switch time does not depend on the state, so
the saltation matrix is the identity). A multi-harmonic transmission error adds one
sinusoidal particular solution per harmonic l Omega_h, summed. The Fourier stiffness is not
piecewise constant: :func:`prepare` refuses it (``method="auto"`` runs RK).

There is no truncation error: the result is the accuracy reference for the RK solver.
Limits (checked before the kernel runs, see :func:`applicable`): each regime matrix must be
diagonalisable with a well-conditioned eigenbasis (an undamped free flight, zero stiffness and
zero damping on one coordinate, is a Jordan block), and no excitation frequency may coincide
with an undamped natural frequency of a regime. ``method="auto"`` falls back to RK there.

Package layout, by numerical concern:

* :mod:`.tables` -- Python side: the regime tables (eigen-decompositions, particular
  solutions), whether the closed form applies (:func:`prepare`), the mirror-symmetry
  decision, the packed tables the kernel reads (:class:`~.tables._Tables`) and the layout of
  every packed array and work row, with the kernel's tolerances;
* :mod:`.segment` -- the closed form of one segment, :class:`~.segment.Segment` (regime,
  start time, tables, phases: one named tuple): state, rate, jet, tangent propagator,
  carry across a period end, dense samples;
* :mod:`.events` and :mod:`.roots` -- the switching events: range bound, interval values,
  grid skip, earliest crossing; root finders and the rigorous Taylor bounds;
* :mod:`.loop` -- the kernel's main loop (:func:`kernel`) and its steps (switches, period
  end, stiffness events);
* here -- the Python entry :func:`compiled_inputs`, which the stroboscopic map
  (:class:`geardyn.integrate.StroboscopicMap`, the one caller of the kernel) runs it with.

Every compiled function is cached on disk by Numba, each under its own file; a kernel's
entry holds the code of the helpers it calls from the other files, and Numba invalidates an
entry only when the file of the function itself changes, so :func:`_guard_cache` flushes the
entries of the whole package when the source of any of its modules changed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..._jitcache import guard_cache, package_dispatchers
from .._common import CoreArrays, Job
from . import _jit, events, loop, roots, segment, tables
from .loop import Control, Outputs, kernel
from .loop import _kernel as _kernel
from .tables import _core_key as _core_key
from .tables import _eigen_tables as _eigen_tables
from .tables import _kernel_tables as _kernel_tables
from .tables import _mirror_invariant, applicable, prepare, regimes

__all__ = ["prepare", "applicable", "regimes", "compiled_inputs", "kernel", "Control",
           "Outputs"]  # fmt: skip


def compiled_inputs(core: CoreArrays, job: Job, tables: tuple[Any, str]) -> tuple[Any, bool]:
    """(per-period tables, mirror symmetric) for a caller that runs the compiled kernel from
    its own compiled loop (the basin engine's early-stop driver) as
    ``kernel(tables, Control(...), Outputs(...), x0) -> (status, periods done, events
    logged)``, with the fields the stroboscopic map fills. ``Control.mirror`` is the second
    value and a start on the invariant subspace y_g1 = -y_g2 (see
    :func:`_mirror_invariant`)."""
    tab, problem = tables
    if problem:
        raise ValueError(f"the exact solver does not apply: {problem}; use method='rk'.")
    sym = bool(core.n == 3 and _mirror_invariant(core, np.zeros(6)))
    return _kernel_tables(core, job, tab), sym


#: the modules of the package: the kernel compiles their helpers into itself
MODULES = (_jit, tables, segment, events, roots, loop)


def _guard_cache() -> None:
    """Flush the on-disk cache of every compiled function of the package when the source of
    any of its modules changed since the entries were written (:func:`geardyn._jitcache.
    guard_cache`; a digest beside the kernel's entry)."""
    dispatchers = package_dispatchers(MODULES)
    dispatchers.sort(key=lambda d: d is not _kernel)  # (the kernel's cache path first)
    guard_cache(dispatchers, MODULES, "exact-package.deps")


_guard_cache()
