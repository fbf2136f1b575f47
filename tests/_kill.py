"""Kill a child process once it has stored a few finished tasks (resume tests)."""

from __future__ import annotations

import os
import signal
import time


def kill_after_tasks(proc, tasks_dir, n: int = 3, timeout: float = 120.0, on_poll=None):
    """SIGKILL ``proc`` (a ``subprocess.Popen`` this test started) as soon as ``tasks_dir``
    holds ``n`` task files (or it ended, or ``timeout`` passed); ``on_poll()`` runs at each
    look. Returns the number of task files left."""
    deadline = time.monotonic() + timeout
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if on_poll is not None:
                on_poll()
            if tasks_dir.exists() and len(list(tasks_dir.glob("*.npz"))) >= n:
                break
            time.sleep(0.005)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    return len(list(tasks_dir.glob("*.npz")))
