"""A tour of the public Python API, written the way a user writes a script.

Run it (``python examples/api_tour.py``, about 10 s with a warm Numba cache), or type-check
it (``python -m mypy examples/api_tour.py``): every name is reached as ``geardyn.<name>``,
the way users and IDEs see the package.
"""

import numpy as np

import geardyn as gd

system: gd.GearRotorSystem = gd.preset("fig17")
modes: gd.LinearModes = gd.linear_modes(system)
print("linear natural frequencies:", np.round(modes.frequencies, 3))

tr: gd.Trajectory = gd.simulate(system, 1.48, periods=64, transient=600, save=64, tangent=True)
steady: gd.SteadyState = gd.classify(tr)
print("Omega 1.48:", steady.label, "|", steady.evidence())
print("p_a =", round(gd.measures(tr)["p_a"], 4))

sw: gd.Sweep = gd.sweep(system, omega=np.linspace(1.40, 1.50, 6), warm_start=False,
                        direction="up", transient=300, periods=32, progress=False)
print("classes of a cold sweep:", sw.counts())

orbit: gd.PeriodicOrbit = gd.shoot(system, 1.48, period=2)
print("period-two orbit: Floquet multipliers", np.round(np.abs(orbit.multipliers), 4))
