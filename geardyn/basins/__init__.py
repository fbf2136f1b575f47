"""Basins of attraction and coexisting attractors (issue 16).

:func:`basins` labels a grid of start states over two state coordinates by the attractor
each reaches; :func:`attractors` counts the coexisting attractors over a frequency range from
random starts. Both find the attractors on the fly and stop each start as soon as it is on
one already found (:mod:`geardyn.basins._engine`), on the study engine's threads.
"""

from .basins import Attractor, Basins, basins
from .measures import UncertaintyExponent, basin_entropy
from .scan import AttractorScan, attractors

__all__ = ["Attractor", "AttractorScan", "Basins", "UncertaintyExponent", "attractors",
           "basin_entropy", "basins"]  # fmt: skip
