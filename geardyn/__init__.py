"""geardyn: non-linear dynamics of geared rotor-bearing systems with clearances.

Implements and extends A. Kahraman and R. Singh, "Non-linear dynamics of a geared
rotor-bearing system with multiple clearances", J. Sound Vib. 144(3) (1991) 469-506.
"""

from ._validate import GeardynError, ParameterError
from .model import (
    BALL,
    ROLLER,
    CompiledLaw,
    GearRotorSystem,
    MissingScaleError,
    PhysicalScale,
    RollingBearing,
)

__version__ = "0.1.0"

__all__ = [
    "BALL",
    "ROLLER",
    "CompiledLaw",
    "GearRotorSystem",
    "GeardynError",
    "MissingScaleError",
    "ParameterError",
    "PhysicalScale",
    "RollingBearing",
    "__version__",
]


def _export(module_name: str, names: list[str]) -> None:
    """Re-export public names from a subpackage that exists (built up issue by issue)."""
    import importlib

    mod = importlib.import_module(f"{__name__}.{module_name}")
    for n in names:
        globals()[n] = getattr(mod, n)
        __all__.append(n)


_export("linear", ["linear_modes", "linear_response", "LinearModes", "LinearResponse"])
_export("model.presets", ["preset", "presets", "Preset"])
_export("integrate", ["simulate", "Trajectory", "Status", "SaveAt", "SimulationError"])
_export(
    "analysis",
    [
        "classify", "SteadyState", "CLASSES", "lyapunov", "lyapunov_from_jacobians",
        "LyapunovResult", "contact_regimes", "ContactRegime", "measures", "MEASURE_NAMES",
        "spectrum", "Spectrum",
    ],
)  # fmt: skip
_export("hb", ["solve_hb", "HBSolution"])
_export(
    "continuation",
    ["continue_branch", "shoot", "PeriodicOrbit", "Branch", "Bifurcation"],
)
_export(
    "study",
    [
        "sweep", "bifurcation_diagram", "regime_map", "Sweep", "BifurcationDiagram",
        "RegimeMap", "Jump", "load_study", "run_study", "Study", "StudyResult",
        "StudyFileError",
    ],
)  # fmt: skip
from . import hb  # noqa: E402, F401  (geardyn.hb.describing_function)
