"""OS locks on run and sweep folders, and the switch that lets a run replace a finished one.

A run holds its ``hydra.run.dir``, a sweep its ``hydra.sweep.dir``, by an OS lock
(``flock`` via ``filelock``) on the folder's :data:`LOCK` file, from before anything is
written until the process ends; the kernel releases it however the process dies. A
second process is refused at once, naming the holder (pid, host, start, written into the
lock file). ``NLGPC_OVERWRITE=1`` (:func:`overwrite`) lets a run replace a finished result
of another config or an interrupted run.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import socket
import time
from pathlib import Path

from filelock import FileLock, Timeout

LOCK = ".nlgpc.lock"  # in a run's or a sweep's folder: the OS lock's file (stays on disk)
OVERWRITE_ENV = "NLGPC_OVERWRITE"
NO_FLOCK = (errno.ENOSYS, errno.ENOLCK, errno.EOPNOTSUPP)  # the filesystem has no flock
HELD: dict[Path, FileLock] = {}  # this process's locks, by folder
CREATED: list[Path] = []  # lock files this process created (removed again if it is refused)


def overwrite() -> bool:
    """Whether the user allowed replacing a finished or interrupted run (``NLGPC_OVERWRITE=1``)."""
    return os.environ.get(OVERWRITE_ENV, "").strip().lower() in ("1", "true", "yes")


def _write_holder(fd: int) -> None:
    """Write who holds the lock into the lock file (called by filelock once it is held)."""
    start = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime())
    text = json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "start": start})
    os.ftruncate(fd, 0)
    os.pwrite(fd, (text + "\n").encode("utf-8"), 0)


def holder(folder: Path) -> str:
    """``pid 123 on host h since 2026-12-25 03:00:00 UTC``: the holder the lock file names."""
    try:
        rec = json.loads((Path(folder) / LOCK).read_text(encoding="utf-8"))
        return f"pid {rec['pid']} on host {rec['host']} since {rec['start']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "another process"


def hold(folder: Path) -> str | None:
    """Take the lock of ``folder`` (an existing folder) for this process.

    Returns None once held (or already held by this process), else the holder's
    description (:func:`holder`): the caller refuses the folder.
    """
    folder = Path(os.path.abspath(folder))
    if folder in HELD:
        return None
    path = folder / LOCK
    existed = path.exists()
    lock = FileLock(path, timeout=0, preserve_lock_file=True, on_acquired=_write_holder)
    try:
        lock.acquire()
    except Timeout:
        return holder(folder)
    except OSError as exc:
        if exc.errno not in NO_FLOCK:
            raise
        return None  # a filesystem without flock (some cluster mounts): the folder is unlocked
    HELD[folder] = lock
    if not existed:
        CREATED.append(path)
    return None


def held_elsewhere(folder: Path) -> str | None:
    """The holder of ``folder``'s lock if another process holds it, else None (not taken)."""
    path = Path(folder) / LOCK
    if not path.is_file() or Path(os.path.abspath(folder)) in HELD:
        return None
    lock = FileLock(path, timeout=0, preserve_lock_file=True)
    try:
        lock.acquire()
    except Timeout:
        return holder(folder)
    except OSError:  # not ours to open (read-only): nobody can be told it is held
        return None
    lock.release()
    return None


def release(*, remove_created: bool = False) -> None:
    """Release this process's locks; ``remove_created``: also delete the lock files it made.

    A refused run removes the lock files it created, so that the folders it made can go
    and a user's folder is left as it was; a run that ran leaves its lock file (unheld).
    """
    if remove_created:
        for path in CREATED:
            if path.parent in HELD:
                with contextlib.suppress(OSError):
                    path.unlink()
    for lock in HELD.values():
        with contextlib.suppress(OSError, RuntimeError):
            lock.release(force=True)
    HELD.clear()
    CREATED.clear()
