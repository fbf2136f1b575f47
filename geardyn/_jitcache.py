"""Numba's on-disk cache across files: flush a compiled function's entries when the source of
a module it compiles into itself has changed.

Numba invalidates a cached function only when the file of the function itself changes; a
kernel that inlines helpers of other files (the exact kernel the helpers of its package, the
basin loop the exact kernel and the stroboscopic map) would otherwise load a stale machine
code after an edit of one of those files. A digest of the sources is kept beside the entries.
"""

from __future__ import annotations

import hashlib
import os

__all__ = ["guard_cache", "package_dispatchers"]


def package_dispatchers(modules) -> list:
    """The Numba dispatchers defined in ``modules`` (not those they import)."""
    from numba.core.registry import CPUDispatcher

    return [obj for m in modules for obj in vars(m).values()
            if isinstance(obj, CPUDispatcher) and obj.py_func.__module__ == m.__name__]  # fmt: skip


def guard_cache(dispatchers, modules, stamp: str) -> None:
    """Flush the cache of every dispatcher of ``dispatchers`` when the sources of ``modules``
    differ from those recorded in ``<cache dir>/<stamp>`` (then record them)."""
    # (Numba's cache object is private, outside its stubs: read it with getattr)
    first = dispatchers[0] if dispatchers else None
    path = getattr(getattr(first, "_cache", None), "_cache_path", None)
    if path is None:  # (no cache, or another Numba layout): nothing to guard
        return
    digest = hashlib.sha256()
    for m in modules:
        with open(m.__file__, "rb") as f:
            digest.update(f.read())
    stamp_path = os.path.join(path, stamp)
    try:
        with open(stamp_path) as f:
            if f.read() == digest.hexdigest():
                return
    except OSError:
        pass
    try:
        for d in dispatchers:
            cache = getattr(d, "_cache", None)
            if cache is not None:
                cache.flush()
        os.makedirs(path, exist_ok=True)
        with open(stamp_path, "w") as f:
            f.write(digest.hexdigest())
    except (OSError, AttributeError):
        pass
