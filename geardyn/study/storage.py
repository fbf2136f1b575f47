"""Resumable storage of a study: the task store and the study fingerprints.

Layout of a store directory::

    .geardyn-study.json    marker: role "store", the study fingerprint, geardyn's version
    .geardyn-lock          lock file (fcntl.flock) with the holder while a run writes
    manifest.json          what the study is (kind, parameters, task keys), for people
    tasks/<key>.npz        one finished task: its fingerprint, per-point arrays, reasons

A task file is written to a temporary name in the same directory and renamed into place
(``os.replace``, atomic on POSIX and Windows), so a study killed at any moment (SIGKILL
included) leaves only whole task files, at worst plus a stray temporary file that the next
run removes. A rerun loads every task whose file exists *and* whose stored fingerprint equals
the task's current fingerprint (:meth:`Task.fingerprint`: every parameter, frequency and
setting, floats by exact repr), and computes only the others; a file whose fingerprint
differs belongs to another study and is refused rather than silently reused.

Files are plain ``.npz`` (no pickle): numbers as float64/int64 arrays, text as unicode
arrays, so a result reads back bit for bit.

The rules that keep it and every other output safe (markers, locks, paths, atomic
writes) are in :mod:`geardyn.study.safety`.
"""

from __future__ import annotations

import hashlib
import json
import os
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .._validate import GeardynError
from ._task import TaskResult, system_identity
from .safety import (  # the rules every output follows; private ones shared in the package
    _KEY,
    _TMP,
    MARKER,
    DirectoryBusyError,
    DirLock,
    ForeignDirectoryError,
    OutputLocationError,
    StoreMismatchError,
    _atomic,
    _check_own_files,
    _create,
    _entries,
    _mkdir,
    _regular,
    _short,
    _temp_name,
    check_inside,
    check_location,
    read_marker,
    remove_temps,
    write_marker,
    writing,
)

__all__ = ["Store", "StoreMismatchError", "study_fingerprint", "tasks_fingerprint"]


# -- fingerprints -----------------------------------------------------------------------------
def _canon(obj):
    """A JSON-ready canonical form: floats by exact repr, arrays and tuples as lists."""
    if isinstance(obj, dict):
        return {str(k): _canon(v) for k, v in sorted(obj.items(), key=lambda kv: str(kv[0]))}
    if isinstance(obj, np.ndarray):
        return [_canon(v) for v in obj.tolist()]
    if isinstance(obj, (list, tuple)):
        return [_canon(v) for v in obj]
    if isinstance(obj, (bool, str)) or obj is None:
        return obj
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return repr(float(obj))
    if hasattr(obj, "parameters") and hasattr(obj, "scale"):  # a GearRotorSystem
        return system_identity(obj)
    if hasattr(obj, "to_dict"):
        return _canon(obj.to_dict())
    return repr(obj)


def _sha(doc) -> str:
    return hashlib.sha256(json.dumps(_canon(doc), sort_keys=True).encode()).hexdigest()


def study_fingerprint(kind: str, system, plan: dict, settings) -> str:
    """SHA-256 of everything a study's results depend on.

    Parameters
    ----------
    kind : str
        ``"simulate"``, ``"sweep"``, ``"bifurcation"``, ``"map"`` (or any label of the
        caller's own, e.g. a paper job).
    system : GearRotorSystem
        Through :func:`geardyn.study._task.system_identity`: every parameter, the physical
        scale and the code digests of custom laws.
    plan : dict
        The varied and fixed values (arrays, tuples, floats by exact repr).
    settings : Settings or dict
        Solver and analysis settings.

    Returns
    -------
    str
        64 hex digits; equal for equal studies in any process, on any machine.
    """
    return _sha({"kind": kind, "system": system_identity(system), "plan": plan,
                 "settings": settings})  # fmt: skip


def tasks_fingerprint(kind: str, tasks, fingerprints=None) -> str:
    """SHA-256 of a study given as its tasks: kind and every ``(key, Task.fingerprint())``.

    ``fingerprints`` (one per task) saves recomputing them. This is the fingerprint that
    ``sweep(store=...)`` and ``regime_map(store=...)`` write into their store's marker.
    """
    fps = fingerprints if fingerprints is not None else [t.fingerprint() for t in tasks]
    return _sha({"kind": kind, "tasks": [[t.key, f] for t, f in zip(tasks, fps)]})


# -- the store --------------------------------------------------------------------------------
def _legacy_store(path: Path) -> bool:
    """A store made before markers existed: only manifest.json and tasks/*.npz."""
    for e in _entries(path):
        if e.name == "manifest.json" and e.is_file():
            continue
        if e.name == "tasks" and e.is_dir() and not e.is_symlink():
            if all(t.suffix == ".npz" or t.name.startswith(_TMP) for t in e.iterdir()):
                continue
        return False
    return True


class Store:
    """A resumable task store for one study (see the module docs).

    Parameters
    ----------
    path : str or Path
        Created if missing (with its parents).
    fingerprint : str, optional
        The study this store is for (:func:`tasks_fingerprint` or :func:`study_fingerprint`).
        A store marked for another study is refused (:class:`StoreMismatchError`) unless
        ``overwrite``. None: a store shared by several studies (``geardyn paper``), or just
        opened to read; every task file is still checked against its task's fingerprint.
    overwrite : bool
        With a marker of another study (or an old store without a marker): delete its task
        files and manifest (geardyn's own files only) and start afresh.
    field : str
        How the caller names the location, for messages.
    root : str or Path, optional
        The results directory the store lies in (``<out>/store``): a store that leads out
        of it through a symbolic link is refused. Its ``tasks`` folder must always stay
        inside the store.

    Raises
    ------
    OutputLocationError
        The location cannot be created or written, or leads out of ``root`` or the store
        through a link (checked before any byte is written).
    ForeignDirectoryError
        A non-empty directory that is not a geardyn store (never written into).
    StoreMismatchError
        A store of another study, without ``overwrite``.
    """

    def __init__(self, path, fingerprint: str | None = None, *, overwrite: bool = False,
                 field: str = "store", root=None):  # fmt: skip
        self.path = Path(path)
        self.tasks_dir = self.path / "tasks"
        self.fingerprint = fingerprint
        self.field = field
        marker = self.check(self.path, fingerprint, overwrite=overwrite, field=field,
                            root=root)  # fmt: skip
        _mkdir(self.tasks_dir, field)
        self._lock = DirLock(self.path)
        if marker is None or (fingerprint is not None and marker.get("fingerprint") not in
                              (fingerprint, None)):  # fmt: skip
            if marker is not None or overwrite:
                self._clear()
            try:
                write_marker(self.path, "store", fingerprint)
            except OSError as e:
                raise OutputLocationError(f"`{field}` = {str(self.path)!r} cannot be "
                                          f"written: {e.strerror or e}.") from None  # fmt: skip
        self._probe()
        try:  # only while holding the lock: another run's temporary files are alive
            with self._lock:
                for d in (self.path, self.tasks_dir):
                    remove_temps(d)
        except DirectoryBusyError:
            pass

    @staticmethod
    def check(path, fingerprint: str | None = None, *, overwrite: bool = False,
              field: str = "store", root=None) -> dict | None:  # fmt: skip
        """Refuse what :class:`Store` would refuse, writing nothing; returns the marker."""
        path = Path(path)
        if root is not None:
            check_inside(root, path, field)
        check_inside(path, path / "tasks", field)
        check_location(path, field)
        if not path.exists():
            return None
        _check_own_files(path, field, "manifest.json")
        marker = read_marker(path)
        if marker is None:
            if _entries(path) and not _legacy_store(path):
                raise ForeignDirectoryError(
                    f"`{field}` = {str(path)!r} is not empty and is not a geardyn store (no "
                    f"{MARKER}); geardyn does not write into it: choose another directory."
                )
            return None
        if marker.get("role") != "store":
            raise ForeignDirectoryError(f"`{field}` = {str(path)!r} is a geardyn "
                                        f"{marker.get('role')!r} folder, not a store.")  # fmt: skip
        old = marker.get("fingerprint")
        if fingerprint is not None and old is not None and old != fingerprint and not overwrite:
            raise StoreMismatchError(
                f"the results directory {str(path)!r} holds a different study (fingerprint "
                f"{_short(old)}, this one {_short(fingerprint)}: other parameters or "
                "settings); use a new directory, or delete it (or pass --overwrite) to start "
                "again."
            )
        return marker

    def _clear(self) -> None:
        """Delete geardyn's own files of a store of another study (task files, manifest):
        regular files only, never a link or a folder of that name."""
        for f in [*self.tasks_dir.glob("*.npz"), self.path / "manifest.json"]:
            if _regular(f):
                f.unlink(missing_ok=True)

    def _probe(self) -> None:
        try:  # a temporary name of geardyn's (_temp_name), so a kill here leaves nothing new
            tmp = _temp_name(self.tasks_dir / "probe")
            os.close(_create(tmp))
            os.unlink(tmp)
        except OSError as e:
            raise OutputLocationError(f"`{self.field}` = {str(self.tasks_dir)!r} is not "
                                      f"writable: {e.strerror or e}.") from None  # fmt: skip

    def __repr__(self):
        return f"Store({str(self.path)!r}, finished={len(self.keys())})"

    @contextmanager
    def locked(self, command: str | None = None):
        """Hold the store's lock (re-entrant); see :class:`DirLock`."""
        if command and not self._lock.held:
            self._lock.command = command
        with self._lock:
            yield self

    # -- manifest ---------------------------------------------------------------------------
    def write_manifest(self, info: dict) -> None:
        """Write ``manifest.json`` (atomically); the description of the study."""
        with writing(self.path / "manifest.json"):
            _atomic(self.path / "manifest.json",
                    json.dumps(info, indent=1, sort_keys=True, default=str).encode())  # fmt: skip

    def manifest(self) -> dict:
        f = self.path / "manifest.json"
        return json.loads(f.read_text()) if f.exists() else {}

    # -- tasks ------------------------------------------------------------------------------
    def _file(self, key: str) -> Path:
        if not _KEY.fullmatch(key):
            raise GeardynError(f"task key {key!r} is not a safe file name")  # programming error
        return self.tasks_dir / f"{key}.npz"

    def keys(self) -> set[str]:
        """Keys of the finished tasks."""
        return {f.stem for f in self.tasks_dir.glob("*.npz")}

    def save(self, result: TaskResult) -> None:
        """Write one finished task (atomic)."""
        import io

        buf = io.BytesIO()
        arrays = {f"a_{k}": v for k, v in result.arrays.items()}
        np.savez(buf, fingerprint=np.array(result.fingerprint), key=np.array(result.key),
                 reason=np.array(result.reason, dtype=str), **arrays)  # fmt: skip
        with writing(self._file(result.key)):
            _atomic(self._file(result.key), buf.getvalue())

    def load(self, key: str, fingerprint: str) -> TaskResult | None:
        """The stored result of task ``key``, or None when it is not finished.

        Raises
        ------
        StoreMismatchError
            The file holds a task with another fingerprint (a different study).
        """
        f = self._file(key)
        if not f.exists():
            return None
        with np.load(f, allow_pickle=False) as z:
            stored = str(z["fingerprint"])
            if stored != fingerprint:
                raise StoreMismatchError(
                    f"the results directory {str(self.path)!r} holds task {key!r} of a "
                    "different study (other parameters or settings); use a new directory "
                    "or delete it to start again."
                )
            arrays = {k[2:]: z[k] for k in z.files if k.startswith("a_")}
            reason = [str(r) for r in z["reason"]] if z["reason"].size else []
        return TaskResult(key, stored, arrays, reason)
