"""Studies: sweeps with jumps, bifurcation diagrams, 2-D regime maps, study files, resumable
storage, and where they run (this thread, local threads, a local process pool, or Dask
distributed).

Every study is a list of independent *jobs* run by the study engine
(:mod:`geardyn.study.engine`: the job protocol, ``execute`` and the registry of study
kinds): a point of a zero-initial-condition sweep, a map cell, or a warm-started branch run
in sequence. Jobs are deterministic, so results do not depend on the executor or the number
of workers, and each finished job is saved at once (:class:`Store`,
:mod:`geardyn.study.storage`; the output safety rules are :mod:`geardyn.study.safety`), so
a killed study resumes with only the missing jobs.
"""

from ._task import Settings, settle_simulate
from .executors import (
    DaskExecutor,
    LocalExecutor,
    ProcessExecutor,
    SerialExecutor,
    ThreadExecutor,
    make_executor,
)
from .maps import RegimeMap, regime_map
from .params import DERIVED, allowed_parameters
from .run import StudyResult, run_study
from .storage import Store, StoreMismatchError
from .studyfile import Study, StudyFileError, load_study, parse_study
from .sweep import OBSERVABLES, BifurcationDiagram, Jump, Sweep, bifurcation_diagram, sweep

__all__ = [
    "DERIVED", "OBSERVABLES", "BifurcationDiagram", "DaskExecutor", "Jump", "LocalExecutor",
    "ProcessExecutor", "RegimeMap", "SerialExecutor", "Settings", "Store",
    "StoreMismatchError", "Study", "StudyFileError", "StudyResult", "Sweep", "ThreadExecutor",
    "allowed_parameters", "bifurcation_diagram", "load_study", "make_executor", "parse_study",
    "regime_map", "run_study", "settle_simulate", "sweep",
]  # fmt: skip
