"""An exclusive lock on an output folder, so that two runs never write into one folder at once.

``with folder_lock(out):`` takes ``out/.lock`` with ``fcntl.flock`` (``msvcrt.locking`` on
Windows) and writes the owner's pid into it. A second process asking for the same folder gets a
one-line :class:`FolderLockedError` naming the folder and the owner's pid. The kernel releases
the lock when its owner dies, even by ``kill -9``, so a stale ``.lock`` file left behind never
blocks a later run; the file itself is kept (removing it would race with a new owner).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

__all__ = ["FolderLockedError", "folder_lock", "LOCK_NAME"]

LOCK_NAME = ".lock"


class FolderLockedError(ValueError):
    """Another live process holds the folder's lock (a ``ValueError``: the CLI prints it on one line)."""


def _try_lock(fd: int) -> bool:
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        import msvcrt

        try:
            msvcrt.locking(fd, msvcrt.LK_NBLCK, 1)
        except OSError:
            return False
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except (BlockingIOError, PermissionError):
        return False
    return True


@contextlib.contextmanager
def folder_lock(folder: str | os.PathLike[str]) -> Iterator[Path]:
    """Hold ``folder/.lock`` exclusively for the ``with`` block (the folder is created if needed).

    Raises:
        FolderLockedError: another process holds it; the message names the folder and its pid.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / LOCK_NAME
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)  # not inherited by exec'd children (O_CLOEXEC)
    try:
        if not _try_lock(fd):
            owner = os.read(fd, 32).decode("ascii", "replace").strip() or "unknown"
            raise FolderLockedError(f"{folder} is in use by another run (pid {owner}, lock file {path}); "
                                    "wait for it to finish or use another folder")
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()}\n".encode("ascii"))
        yield folder
        os.ftruncate(fd, 0)
    finally:
        os.close(fd)  # closing the descriptor releases the lock
