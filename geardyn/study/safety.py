"""Output safety: the rules that keep geardyn's outputs safe, shared by every writer.

Paths, markers, locks, results directories and atomic file writes; the resumable task store
(:mod:`geardyn.study.storage`) and every output writer build on them.

Safety rules (shared by ``geardyn run``, :func:`~geardyn.study.run.run_study`,
``sweep(store=...)``, ``regime_map(store=...)`` and ``geardyn paper``)
----------------------------------------------------------------------------------------
* **Markers.** Every directory geardyn writes (a results directory, a store, a Zarr folder)
  carries :data:`MARKER`, a small JSON file with its role and the *study fingerprint*
  (:func:`~geardyn.study.storage.study_fingerprint`,
  :func:`~geardyn.study.storage.tasks_fingerprint`). geardyn never deletes or replaces a
  file or folder it did not create: a non-empty directory without the marker is *foreign*
  and refused (:class:`ForeignDirectoryError`); a marker of another study is refused
  (:class:`StoreMismatchError`) unless the caller passes ``overwrite=True``.
* **What overwrite replaces.** Only geardyn's own files: the task files and manifest of the
  store (``tasks/*.npz``, ``manifest.json``), the output files this study names, and Zarr
  folders that carry geardyn's marker. Unknown files and folders are never deleted, with or
  without ``overwrite``; a folder without the marker in the place of a Zarr output is refused.
* **Paths.** Every output name (:func:`safe_output_path`) is resolved inside its results
  directory: no absolute path, no ``..``, no symlink leading out, no empty name, no control
  character, none of geardyn's reserved names (the marker, the lock, ``store``).
* **Check, then write.** :func:`claim_results_dir` checks the location (missing parent,
  a regular file in the way, read-only), the marker and every output before it writes its
  first byte; a store checks the same before its first byte.
* **Lock.** :class:`DirLock` holds ``fcntl.flock`` on :data:`LOCK` while a run writes, with
  the holder's pid, host, command and start time written in the file; a second run gets
  :class:`DirectoryBusyError` naming the holder. The kernel releases the lock of a killed
  process, so a stale lock file never blocks.
* **Links.** geardyn's own files (the lock, markers, the manifest, temporary files) are
  opened without following a link (``O_NOFOLLOW``, ``O_CREAT | O_EXCL``); a link, or a
  hard-linked lock, in their place is refused and left as it is. Every folder and file under
  a results directory that geardyn uses (the store, its tasks, the outputs) is checked not to
  lead out of it (:func:`check_inside`).
* **Temporary files.** A killed run may leave ``.tmp-<12 hex digits>[.suffix]`` files; the
  next run of the same study removes them (:func:`remove_temps`): regular files of exactly
  that name only, in a directory this study owns, under its lock.
"""

from __future__ import annotations

import datetime as _dt
import errno
import json
import os
import re
import secrets
import shutil
import socket
import stat
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .._validate import GeardynError, ParameterError
from .._version import __version__

try:  # POSIX; elsewhere the lock is advisory only (see DirLock)
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None  # type: ignore[assignment]

__all__ = [
    "ENV_ERRNOS", "LOCK", "MARKER", "NAME_MAX", "STORE_DIR", "DirLock", "DirectoryBusyError",
    "ForeignDirectoryError", "OutputLocationError", "OutputWriteError", "ResultsDir",
    "StoreMismatchError", "check_inside", "check_location", "check_name_length",
    "check_results_dir", "claim_results_dir", "read_marker", "remove_temps", "replace_file",
    "safe_dir_name", "safe_output_path", "write_error", "write_marker", "writing",
]  # fmt: skip

#: marker file of every directory geardyn creates (JSON: role, fingerprint, version, files)
MARKER = ".geardyn-study.json"
#: lock file of a directory being written (JSON: pid, host, command, started)
LOCK = ".geardyn-lock"
#: the store's folder inside a results directory
STORE_DIR = "store"
_TMP = ".tmp-"
#: the longest file or folder name (one path component) in bytes, NAME_MAX of POSIX
#: file systems
NAME_MAX = 255
#: open flags that refuse a symbolic link as the last component (0 where the OS has none)
_NOFOLLOW = getattr(os, "O_NOFOLLOW", 0)
_RESERVED = (MARKER, LOCK)
_KEY = re.compile(r"[A-Za-z0-9_.-]+")
_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


class StoreMismatchError(GeardynError):
    """A store or results directory holds results of a different study."""


class ForeignDirectoryError(GeardynError):
    """A directory (or file) in the way was not created by geardyn for this study."""


class DirectoryBusyError(GeardynError):
    """Another run holds the lock of the results directory."""


class OutputLocationError(ParameterError):
    """An output path escapes its results directory, or its location cannot be written."""


class OutputWriteError(GeardynError):
    """Results could not be written for a reason of the environment (a full disk, a quota,
    a read-only file system, no permission); what was finished before is kept."""


#: errors of the environment, not of geardyn, while writing: one line, exit status 2
ENV_ERRNOS = frozenset(getattr(errno, n) for n in ("ENOSPC", "EDQUOT", "EROFS", "EACCES",
                                                    "EPERM", "EFBIG", "EIO", "ENAMETOOLONG")
                       if hasattr(errno, n))  # fmt: skip


def write_error(e: OSError, target=None) -> OutputWriteError | None:
    """The one-line :class:`OutputWriteError` for ``e`` raised while writing ``target``,
    or None when ``e`` is not an error of the environment (:data:`ENV_ERRNOS`)."""
    if not isinstance(e, OSError) or e.errno not in ENV_ERRNOS:
        return None
    where = target if target is not None else e.filename
    what = f"cannot write {str(where)!r}" if where is not None else "cannot write the results"
    return OutputWriteError(
        f"{what}: {e.strerror or e} ({errno.errorcode.get(e.errno or 0, e.errno)}); what was "
        "finished before is kept: free some space (or fix the location) and run the same "
        "command again to resume."
    )


@contextmanager
def writing(target):
    """Turn an :data:`ENV_ERRNOS` error while writing ``target`` into an
    :class:`OutputWriteError` (a user-facing message, not an internal error)."""
    try:
        yield
    except OSError as e:
        err = write_error(e, target)
        if err is None:
            raise
        raise err from e
    except Exception as e:  # a writer's own error (the NetCDF library: "HDF error", no errno)
        err = _full_disk_error(target)
        if err is None:
            raise
        raise err from e


#: free bytes below which a writer's failure is put down to a full disk
FULL_DISK_BYTES = 4 * 2**20


def _full_disk_error(target) -> OutputWriteError | None:
    """An :class:`OutputWriteError` when the file system of ``target`` is (nearly) full,
    else None: writers such as the NetCDF C library report a full disk without an errno."""
    import shutil

    try:
        free = shutil.disk_usage(Path(target).parent).free
    except (OSError, TypeError, ValueError):
        return None
    if free >= FULL_DISK_BYTES:
        return None
    return OutputWriteError(
        f"cannot write {str(target)!r}: the disk is full ({free:,} bytes free); what was "
        "finished before is kept: free some space and run the same command again to resume."
    )


# -- paths ------------------------------------------------------------------------------------
def _check_text(name, field: str, what: str) -> str:
    if isinstance(name, os.PathLike):
        name = os.fspath(name)
    if not isinstance(name, str) or not name.strip():
        raise OutputLocationError(f"`{field}` must be a non-empty {what} (got {name!r}).")
    if _CONTROL.search(name):
        raise OutputLocationError(
            f"`{field}` must not contain control characters such as a newline or tab "
            f"(got {name!r})."
        )
    check_name_length(name, field)
    return name


def brief(text: str, n: int = 40) -> str:
    """``text`` cut to about ``n`` characters for a message (``'aaaa...aaaa'``)."""
    return text if len(text) <= n else f"{text[: n - 12]}...{text[-9:]}"


def check_name_length(name: str, field: str, limit: int = NAME_MAX) -> None:
    """Refuse a path with a component longer than ``limit`` bytes (UTF-8): the file system
    would refuse it too (ENAMETOOLONG), but only once the work is done.

    Raises
    ------
    OutputLocationError
        Naming the field, the (shortened) value and the limit.
    """
    for part in Path(name).parts:
        size = len(os.fsencode(part))
        if size > limit:
            where = "" if part == name else f" has a component {brief(part)!r} that"
            raise OutputLocationError(
                f"`{field}` = {brief(name)!r}{where} is {size:,} bytes long; a file or folder "
                f"name may be at most {limit} bytes."
            )


def safe_dir_name(name, field: str) -> Path:
    """A relative directory path without ``..`` (``output.dir`` of a study file).

    Raises
    ------
    OutputLocationError
        Empty, absolute, with a ``..`` component or a control character.
    """
    name = _check_text(name, field, "directory name")
    p = Path(name)
    if p.is_absolute() or p.drive or ".." in p.parts:
        raise OutputLocationError(
            f"`{field}` must be a relative directory without '..' (got {name!r}); give an "
            "absolute location on the command line (--out) instead."
        )
    return p


def safe_output_path(root, name, field: str, *, check_links: bool = True) -> Path:
    """``root / name``, refused unless it stays inside ``root``.

    Parameters
    ----------
    root : str or Path
        The results directory (need not exist yet).
    name : str
        A file or folder name relative to ``root``; sub-folders (``figs/a.png``) are allowed.
    field : str
        What the user wrote it as (``"output.netcdf"``, ``"--plot"``), for the message.
    check_links : bool
        Also resolve symbolic links (``root`` and what exists of the path) and refuse a path
        that leads out of ``root``.

    Returns
    -------
    Path
        ``Path(root) / name`` (not resolved).

    Raises
    ------
    OutputLocationError
        Empty, absolute, ``..``, a control character, a reserved name (the marker, the lock
        file, ``store``, ``.tmp-*``), the directory itself, or a symlink leading out.
    """
    name = _check_text(name, field, "file name inside the results directory")
    p = Path(name)
    parts = [q for q in p.parts if q != "."]
    if p.is_absolute() or p.drive or ".." in parts or not parts:
        raise OutputLocationError(
            f"`{field}` must be a file name inside the results directory (got {name!r}): "
            "no '..', no absolute path."
        )
    if parts[0] == STORE_DIR or any(q in _RESERVED or q.startswith(_TMP) for q in parts):
        raise OutputLocationError(
            f"`{field}` = {name!r} is reserved by geardyn (the store, its marker "
            f"{MARKER}, its lock {LOCK}, temporary {_TMP}* files); choose another name."
        )
    target = Path(root).joinpath(*parts)
    if check_links:
        real_root = Path(root).resolve()
        real = target.resolve()
        if real != real_root and real_root not in real.parents:
            raise OutputLocationError(
                f"`{field}` = {name!r} leads out of the results directory {str(root)!r} "
                f"(through a symbolic link, to {str(real)!r})."
            )
    return target


def check_inside(root, path, field: str) -> Path:
    """``path`` (a folder or file under ``root``), refused when it, or what exists of it,
    leads out of ``root`` through a symbolic link (a dangling link included).

    Every path geardyn writes under a results directory (the store, its tasks, the paper's
    folders) is checked with this before it is used; ``root`` itself is the caller's
    trusted location and may be a link.

    Raises
    ------
    OutputLocationError
        Naming the path, the directory and where the link leads.
    """
    real_root, real = Path(root).resolve(), Path(path).resolve()
    if real != real_root and real_root not in real.parents:
        raise OutputLocationError(
            f"`{field}`: {str(path)!r} leads out of the results directory {str(root)!r} "
            f"(through a symbolic link, to {str(real)!r}); geardyn writes nothing there: "
            "remove the link, or choose another directory."
        )
    return Path(path)


def check_location(path, field: str = "--out") -> None:
    """Refuse a directory that cannot be created or written, before anything is written.

    ``path`` may exist (it must then be a directory) or not (its nearest existing ancestor
    must be a writable directory).

    Raises
    ------
    OutputLocationError
    """
    path = Path(path)
    _check_text(str(path), field, "directory")
    probe = path
    while not probe.exists() and not probe.is_symlink():
        if probe.parent == probe:
            break
        probe = probe.parent
    if probe.is_symlink() and not probe.exists():
        raise OutputLocationError(f"`{field}`: {str(probe)!r} is a broken symbolic link.")
    if not probe.is_dir():
        where = "is" if probe == path else f"is inside {str(probe)!r}, which is"
        raise OutputLocationError(
            f"`{field}` = {str(path)!r} {where} not a directory; choose another location."
        )
    if not os.access(probe, os.W_OK | os.X_OK):
        raise OutputLocationError(
            f"`{field}` = {str(path)!r}: {str(probe)!r} is not writable (read-only or no "
            "permission); choose another location."
        )


def _mkdir(path: Path, field: str) -> None:
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OutputLocationError(f"`{field}` = {str(path)!r} cannot be created: "
                                  f"{e.strerror or e}.") from None  # fmt: skip


def _refuse_link(path: Path, field: str, *, single: bool = False) -> None:
    """Refuse one of geardyn's own files (the lock, a marker, a manifest) that is a symbolic
    link or not a regular file; with ``single``, also one with other hard links (the lock is
    written in place, so a hard link would carry the write to another name). Absent: fine.

    Raises
    ------
    OutputLocationError
        Naming the path; the link and whatever it leads to are left as they are.
    """
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return
    except OSError as e:
        raise OutputLocationError(f"`{field}`: {str(path)!r} cannot be examined: "
                                  f"{e.strerror or e}.") from None  # fmt: skip
    if stat.S_ISLNK(st.st_mode):
        raise OutputLocationError(
            f"`{field}`: {str(path)!r} is a symbolic link (to {os.readlink(path)!r}); geardyn "
            "never opens its own files through a link and leaves the link and its target as "
            "they are: remove the link, or choose another directory."
        )
    if not stat.S_ISREG(st.st_mode):
        raise OutputLocationError(f"`{field}`: {str(path)!r} is not a regular file; geardyn "
                                  "leaves it as it is: remove it, or choose another "
                                  "directory.")  # fmt: skip
    if single and st.st_nlink > 1:
        raise OutputLocationError(
            f"`{field}`: {str(path)!r} has {st.st_nlink - 1} other hard link(s); geardyn "
            "writes this file in place and leaves it as it is: remove it, or choose another "
            "directory."
        )


def _check_own_files(path: Path, field: str, *names: str) -> None:
    """:func:`_refuse_link` for the lock and the marker of ``path`` (and ``names``)."""
    _refuse_link(path / LOCK, field, single=True)
    for name in (MARKER, *names):
        _refuse_link(path / name, field)


# -- markers ----------------------------------------------------------------------------------
def read_marker(path) -> dict | None:
    """The marker of directory ``path`` (a dict), or None when it has none (or no JSON, or a
    symbolic link in its place: never read through)."""
    try:
        # O_NONBLOCK: a FIFO in its place cannot hang the open
        fd = os.open(Path(path) / MARKER, os.O_RDONLY | _NOFOLLOW | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            doc = json.loads(fh.read(1 << 20).decode())
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    return doc if isinstance(doc, dict) and "role" in doc else None


def write_marker(path, role: str, fingerprint: str | None, **info) -> dict:
    """Write (atomically) the marker of directory ``path``; returns what was written."""
    doc = {"role": role, "fingerprint": fingerprint, "geardyn_version": __version__,
           "updated": _now(), **info}  # fmt: skip
    with writing(Path(path) / MARKER):
        _atomic(Path(path) / MARKER,
                json.dumps(doc, indent=1, sort_keys=True, default=str).encode())  # fmt: skip
    return doc


def _now() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")


def _entries(path: Path) -> list[Path]:
    """What a directory holds, less geardyn's lock and temporary files."""
    try:
        return [e for e in path.iterdir() if e.name != LOCK and not e.name.startswith(_TMP)]
    except FileNotFoundError:
        return []


def _regular(path: Path) -> bool:
    """A regular file (not a link to one)."""
    try:
        return stat.S_ISREG(os.lstat(path).st_mode)
    except OSError:
        return False


def _short(fp) -> str:
    return "none" if fp is None else str(fp)[:12]


# -- lock -------------------------------------------------------------------------------------
class DirLock:
    """An exclusive, non-blocking lock of a directory (``fcntl.flock`` on :data:`LOCK`).

    Re-entrant within one object (a nested ``with`` is a no-op). The lock file holds the
    holder's pid, host, command and start time while locked; the kernel drops the lock when
    the holder exits, however it ends, so a stale file never blocks a later run. Without
    ``fcntl`` (Windows) the lock is not enforced.

    Parameters
    ----------
    path : str or Path
        An existing directory.
    command : str, optional
        What holds it, shown to a second run (default: this process's command line).

    Raises
    ------
    DirectoryBusyError
        On ``acquire``/``with``: another process holds the lock; the message names it.
    """

    def __init__(self, path, command: str | None = None):
        self.path = Path(path)
        self.command = command or " ".join([Path(sys.argv[0]).name, *sys.argv[1:]])
        self._fd: int | None = None
        self._depth = 0

    def acquire(self) -> DirLock:
        if self._depth:
            self._depth += 1
            return self
        fd = self._open()
        if fcntl is not None:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = os.read(fd, 4096).decode(errors="replace")
                os.close(fd)
                raise DirectoryBusyError(
                    f"{str(self.path)!r} is in use by another run ({_holder(holder)}); wait "
                    "for it to finish or choose another directory."
                ) from None
        info = {"pid": os.getpid(), "host": socket.gethostname(), "command": self.command,
                "started": _now()}  # fmt: skip
        os.ftruncate(fd, 0)
        os.pwrite(fd, json.dumps(info).encode(), 0)
        self._fd, self._depth = fd, 1
        return self

    def _open(self) -> int:
        """The lock file, opened without following a link (O_NOFOLLOW; O_NONBLOCK so that a
        FIFO in its place cannot hang the open) and checked to be a regular file with no
        other hard link before anything is written into it."""
        f = self.path / LOCK
        _refuse_link(f, "lock", single=True)
        try:
            fd = os.open(f, os.O_RDWR | os.O_CREAT | _NOFOLLOW | getattr(os, "O_NONBLOCK", 0),
                         0o644)  # fmt: skip
        except OSError as e:  # ELOOP: a link put there since the check
            raise OutputLocationError(f"`lock`: {str(f)!r} cannot be opened as geardyn's lock "
                                      f"file: {e.strerror or e}; it is left as it "
                                      "is.") from None  # fmt: skip
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or st.st_nlink != 1:
            os.close(fd)
            _refuse_link(f, "lock", single=True)  # the message
            raise OutputLocationError(f"`lock`: {str(f)!r} is not geardyn's lock file; it is "
                                      "left as it is.")  # fmt: skip
        return fd

    def release(self) -> None:
        if not self._depth:
            return
        self._depth -= 1
        if self._depth:
            return
        fd, self._fd = self._fd, None
        assert fd is not None  # (held: _depth > 0)
        try:
            os.ftruncate(fd, 0)  # no stale holder shown once released
        finally:
            os.close(fd)  # closing the descriptor drops the flock

    @property
    def held(self) -> bool:
        return self._depth > 0

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()


def _holder(text: str) -> str:
    try:
        h = json.loads(text)
        return (f"pid {h['pid']} on {h['host']}, since {h['started']}: "
                f"{h['command']}")  # fmt: skip
    except (ValueError, KeyError, TypeError):
        return "holder unknown"


# -- results directory ------------------------------------------------------------------------
class ResultsDir:
    """A claimed, locked results directory (made by :func:`claim_results_dir`).

    Use as a context manager: the lock is held inside the ``with`` block. Write outputs
    with :meth:`write_file` / :meth:`write_tree` (atomic, recorded in the marker).

    Attributes
    ----------
    path : Path
    fingerprint : str
    previous : dict or None
        The marker found before the claim (None: a new or empty directory).
    """

    def __init__(self, path: Path, fingerprint: str, previous, lock: DirLock, info: dict):
        self.path, self.fingerprint, self.previous = path, fingerprint, previous
        self.lock, self._info = lock, info
        same = previous is not None and previous.get("fingerprint") == fingerprint
        #: the directory was this study's before the claim (its marker says so)
        self.owned = same
        self.files = set(previous.get("files", [])) if same else set()

    def __repr__(self):
        return f"ResultsDir({str(self.path)!r}, fingerprint={_short(self.fingerprint)})"

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.lock.release()

    def remove_temps(self, *folders) -> list[str]:
        """Remove the temporary files a killed run of this study left in the directory and
        in ``folders`` under it (:func:`remove_temps`): only in a directory that was this
        study's before the claim, and only under its lock. Returns the names removed."""
        if not (self.owned and self.lock.held):
            return []
        removed = []
        for d in dict.fromkeys([self.path, *map(Path, folders)]):
            d = check_inside(self.path, d, "output")
            if d.is_dir() and not d.is_symlink():
                removed += remove_temps(d)
        return removed

    def _record(self, target: Path) -> None:
        self.files.add(target.relative_to(self.path).as_posix())
        write_marker(self.path, "results", self.fingerprint, files=sorted(self.files),
                     **self._info)  # fmt: skip

    def write_file(self, target, write) -> Path:
        """Call ``write(tmp_path)`` (a name in the same folder with ``target``'s suffix),
        then rename it onto ``target`` atomically and record it in the marker."""
        target = check_inside(self.path, target, "output")
        _mkdir(target.parent, "output")
        replace_file(target, write)
        self._record(target)
        return target

    def write_tree(self, target, write) -> Path:
        """Like :meth:`write_file` for a folder (Zarr): ``write(tmp_dir)`` into a fresh
        folder, marked; the old folder (checked to carry geardyn's marker) is removed only
        once the new one is complete."""
        target = check_inside(self.path, target, "output")
        _mkdir(target.parent, "output")
        with writing(target):
            self._write_tree(target, write)
        self._record(target)
        return target

    def _write_tree(self, target: Path, write) -> None:
        tmp = Path(tempfile.mkdtemp(prefix=_TMP, dir=target.parent))
        try:
            shutil.rmtree(tmp)  # writers like to create their folder themselves (umask)
            write(tmp)
            write_marker(tmp, "zarr", self.fingerprint)
            if target.exists():
                m = read_marker(target)
                if m is None or m.get("role") != "zarr":  # checked at the claim; re-checked
                    raise ForeignDirectoryError(f"{str(target)!r} was not made by geardyn; "
                                                "it is left as it is.")  # fmt: skip
                old = target.with_name(f"{_TMP}old-{target.name}")
                os.replace(target, old)
                os.replace(tmp, target)
                shutil.rmtree(old)
            else:
                os.replace(tmp, target)
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise


def _check_output(root: Path, rel: str, field: str, folder: bool, fingerprint: str,
                  previous, overwrite: bool) -> None:  # fmt: skip
    target = safe_output_path(root, rel, field)
    if not target.exists() and not target.is_symlink():
        return
    ours = previous is not None and previous.get("fingerprint") == fingerprint and \
        Path(rel).as_posix() in previous.get("files", [])  # fmt: skip
    if folder:
        m = read_marker(target) if target.is_dir() and not target.is_symlink() else None
        if m is None or m.get("role") != "zarr":
            raise ForeignDirectoryError(
                f"`{field}` = {rel!r}: {str(target)!r} exists and was not made by geardyn; "
                "geardyn never deletes it (not even with --overwrite): remove it yourself or "
                "choose another name."
            )
        if m.get("fingerprint") != fingerprint and not overwrite:
            raise StoreMismatchError(
                f"`{field}` = {rel!r}: {str(target)!r} holds another study's results; pass "
                "--overwrite (overwrite=True) to replace it, or choose another name."
            )
        return
    if target.is_dir() and not target.is_symlink():
        raise ForeignDirectoryError(
            f"`{field}` = {rel!r}: {str(target)!r} is a directory; choose another name."
        )
    if not ours and not overwrite:
        raise ForeignDirectoryError(
            f"`{field}` = {rel!r}: {str(target)!r} exists and was not written by this study; "
            "pass --overwrite (overwrite=True) to replace it, or choose another name."
        )


def _check_claim(path: Path, fingerprint: str, overwrite: bool, field: str):
    """The marker found in ``path`` (None if new/empty); refuses foreign/other studies."""
    check_location(path, field)
    if not path.exists():
        return None
    _check_own_files(path, field)
    marker = read_marker(path)
    if marker is None:
        if _entries(path) and not overwrite:
            raise ForeignDirectoryError(
                f"`{field}` = {str(path)!r} is not empty and was not made by geardyn (no "
                f"{MARKER}); choose an empty or new directory, or pass --overwrite "
                "(overwrite=True) to write geardyn's outputs into it (other files are kept)."
            )
        return None
    if marker.get("role") != "results":
        raise ForeignDirectoryError(
            f"`{field}` = {str(path)!r} is a geardyn {marker.get('role')!r} folder, not a "
            "results directory; choose another directory."
        )
    if marker.get("fingerprint") != fingerprint and not overwrite:
        what = f"study {marker.get('study')!r} ({marker.get('kind')})" if marker.get(
            "study") else "another study"  # fmt: skip
        raise StoreMismatchError(
            f"`{field}` = {str(path)!r} holds the results of {what}, fingerprint "
            f"{_short(marker.get('fingerprint'))}, not of this one ({_short(fingerprint)}); "
            "choose another directory, or pass --overwrite (overwrite=True) to replace "
            "geardyn's outputs there."
        )
    return marker


def check_results_dir(path, fingerprint: str, *, overwrite: bool = False, outputs=(),
                      field: str = "--out") -> dict | None:  # fmt: skip
    """Refuse what :func:`claim_results_dir` would refuse, writing nothing.

    Returns
    -------
    dict or None
        The marker found (None: a new or empty directory, or a foreign one with
        ``overwrite``).
    """
    path = Path(path)
    marker = _check_claim(path, fingerprint, overwrite, field)
    for rel, f, folder in outputs:
        _check_output(path, rel, f, folder, fingerprint, marker, overwrite)
    return marker


def claim_results_dir(path, fingerprint: str, *, overwrite: bool = False, outputs=(),
                      command: str | None = None, field: str = "--out",
                      **info) -> ResultsDir:  # fmt: skip
    """Check, create, lock and mark a results directory, in that order.

    Everything that can be refused is checked before the first byte is written: the
    location (a regular file in the way, a read-only parent), the marker (a foreign
    non-empty directory, another study) and every output path. Then the directory is
    created, locked (:class:`DirLock`), re-checked under the lock and marked.

    Parameters
    ----------
    path : str or Path
        The results directory; a trusted location (``--out``), created if missing.
    fingerprint : str
        The study's fingerprint (:func:`study_fingerprint`).
    overwrite : bool
        Take over a foreign directory or one of another study: geardyn's outputs named in
        ``outputs`` are replaced, other files are kept (see the module docs).
    outputs : iterable of (name, field, is_folder)
        Output names relative to ``path``, with the field that named them, checked with
        :func:`safe_output_path` and against what exists.
    command : str, optional
        Shown to a second run that finds the directory locked.
    **info
        Extra JSON-ready entries for the marker (``study``, ``kind``, ...).

    Returns
    -------
    ResultsDir
        Locked; use it as a context manager to release the lock.

    Raises
    ------
    OutputLocationError, ForeignDirectoryError, StoreMismatchError, DirectoryBusyError
    """
    path = Path(path)
    outputs = list(outputs)
    check_results_dir(path, fingerprint, overwrite=overwrite, outputs=outputs, field=field)
    _mkdir(path, field)
    lock = DirLock(path, command).acquire()
    try:
        # again under the lock: another run may have claimed it since the first check
        marker = check_results_dir(path, fingerprint, overwrite=overwrite, outputs=outputs,
                                   field=field)  # fmt: skip
        rd = ResultsDir(path, fingerprint, marker, lock, info)
        rd.remove_temps(*{path.joinpath(rel).parent for rel, _, _ in outputs})
        try:
            write_marker(path, "results", fingerprint, files=sorted(rd.files), **info)
        except OSError as e:
            raise OutputLocationError(f"`{field}` = {str(path)!r} cannot be written: "
                                      f"{e.strerror or e}.") from None  # fmt: skip
        return rd
    except BaseException:
        lock.release()
        raise


def _umask() -> int:
    old = os.umask(0o022)  # read it the only way POSIX offers, then put it back
    os.umask(old)
    return old


#: permissions of the files geardyn writes (mkstemp makes them 0600; honour the umask)
_FILE_MODE = 0o666 & ~_umask()


def replace_file(target, write) -> Path:
    """``write(tmp)`` to a temporary name beside ``target`` (same suffix, geardyn's file
    mode), then rename it onto ``target`` atomically: a failed or interrupted write leaves
    no half file and the old ``target``, if any, as it was."""
    target = Path(target)
    tmp = _temp_name(target, target.suffix)
    with writing(target):
        try:
            os.close(_create(tmp))
            write(tmp)
            os.replace(tmp, target)
        except BaseException:
            _unlink_quietly(tmp)
            raise
    return target


def _unlink_quietly(tmp: Path) -> None:
    """Remove a temporary file after a failed write; a second error (a read-only disk)
    must not hide the first (the next run removes the file)."""
    try:
        tmp.unlink(missing_ok=True)
    except OSError:
        pass


def _temp_name(target: Path, suffix: str = "") -> Path:
    """A fresh temporary name beside ``target``. The name exists before the file does, so
    the ``try`` that removes a half-written file covers its creation too: a Ctrl-C, which
    may land at any bytecode, can never leave a stray file. ``suffix`` for writers that
    choose the format by extension; task files get none, so ``*.npz`` never lists one."""
    return target.parent / f"{_TMP}{secrets.token_hex(6)}{suffix}"


#: exactly the names of :func:`_temp_name` ("." + "tmp-" + 12 hex digits + an optional suffix)
_TMP_FILE = re.compile(r"\.tmp-[0-9a-f]{12}(\.[A-Za-z0-9]{1,16})?")


def remove_temps(folder) -> list[str]:
    """Remove the temporary files a killed run left in ``folder``; returns their names.

    Only what is provably geardyn's own: names of exactly the form of :func:`_temp_name`
    (``.tmp-`` and 12 hex digits, an optional suffix such as ``.nc``), regular files (never
    a link, a folder or anything else). The caller holds the lock of the results directory
    or store that owns ``folder`` (and has checked that ``folder`` does not lead out of it).
    """
    removed: list[str] = []
    try:
        with os.scandir(folder) as it:
            found = [e for e in it if _TMP_FILE.fullmatch(e.name)]
    except OSError:
        return removed
    for e in found:
        try:
            if e.is_file(follow_symlinks=False):
                os.unlink(e.path)
                removed.append(e.name)
        except OSError:  # gone meanwhile, or not ours to remove: left as it is
            pass
    return removed


def _create(tmp: Path) -> int:
    return os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | _NOFOLLOW |
                   getattr(os, "O_BINARY", 0), _FILE_MODE)  # fmt: skip


def _atomic(target: Path, data: bytes) -> None:
    tmp = _temp_name(target)
    try:
        with os.fdopen(_create(tmp), "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        _unlink_quietly(tmp)
        raise
