"""Resumable storage of a study: one small file per finished task plus a manifest.

Layout of a store directory::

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
"""

from __future__ import annotations

import json
import os
import re
import tempfile
from pathlib import Path

import numpy as np

from .._validate import GeardynError
from ._task import TaskResult

__all__ = ["Store", "StoreMismatchError"]

_KEY = re.compile(r"^[A-Za-z0-9_.-]+$")


class StoreMismatchError(GeardynError):
    """A store holds results of a different study under the same task key."""


class Store:
    """A results directory for one study.

    Parameters
    ----------
    path : str or Path
        Created if missing.
    """

    def __init__(self, path):
        self.path = Path(path)
        self.tasks_dir = self.path / "tasks"
        self.tasks_dir.mkdir(parents=True, exist_ok=True)
        for d in (self.path, self.tasks_dir):
            for stray in d.glob(".tmp-*"):  # left by a killed run
                stray.unlink(missing_ok=True)

    def __repr__(self):
        return f"Store({str(self.path)!r}, finished={len(self.keys())})"

    # -- manifest ---------------------------------------------------------------------------
    def write_manifest(self, info: dict) -> None:
        """Write ``manifest.json`` (atomically); the description of the study."""
        self._atomic(self.path / "manifest.json",
                     json.dumps(info, indent=1, sort_keys=True, default=str).encode())  # fmt: skip

    def manifest(self) -> dict:
        f = self.path / "manifest.json"
        return json.loads(f.read_text()) if f.exists() else {}

    # -- tasks ------------------------------------------------------------------------------
    def _file(self, key: str) -> Path:
        if not _KEY.match(key):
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
        self._atomic(self._file(result.key), buf.getvalue())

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

    def _atomic(self, target: Path, data: bytes) -> None:
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=target.parent)
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, target)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
