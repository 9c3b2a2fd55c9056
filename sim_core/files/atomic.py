"""Atomic file writes: a reader never sees a half-written file.

Everything the project writes for a user (scenes, results, CSVs, images)
goes through here: the data is written to a temporary file in the target's
own folder, flushed to disk, and then renamed over the target, which is
atomic on POSIX and Windows file systems.
"""

from __future__ import annotations

import contextlib
import os
import re
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

try:
    import fcntl
except ImportError:  # Windows
    fcntl = None  # type: ignore[assignment]


def _read_umask() -> int:
    """The process's umask, without changing it where the system can tell.

    Linux (4.7+) reports it in ``/proc/self/status``. Elsewhere the classic
    set-and-restore is done once, here, at import time (before any thread of
    ours runs), never again while the sandbox's planner thread may be writing.
    """
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


UMASK = _read_umask()
"""The umask at import time: new files get ``0o666 & ~UMASK``, folders ``0o777 & ~UMASK``."""


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    atomic_write_with(path, lambda tmp: Path(tmp).write_bytes(data))


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write UTF-8 ``text`` to ``path`` atomically (newlines as given)."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_with(path: str | os.PathLike[str], writer: Callable[[str], object]) -> None:
    """Let ``writer`` fill a temporary file, then rename it to ``path``.

    ``writer`` receives the temporary file's name (it keeps the target's
    suffix, so libraries that pick a format by extension still work). If the
    writer raises, the temporary file is removed and ``path`` is untouched.
    """
    target = Path(path)
    _remove_dead_temps(target)
    fd, tmp = tempfile.mkstemp(
        prefix=f".{target.stem}.", suffix=f".tmp{target.suffix}", dir=target.parent or "."
    )
    if fcntl is not None:
        fcntl.flock(fd, fcntl.LOCK_EX)  # "alive": a later writer of the same file leaves it alone
    try:
        # mkstemp makes the file private (0600); give it the mode a plain open() would.
        os.chmod(tmp, 0o666 & ~UMASK)
        writer(tmp)
        with open(tmp, "rb+") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException as err:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(err, OSError) and err.filename in (None, tmp):
            err.filename = str(target)  # name the file the user asked for, not our temp
        raise
    finally:
        os.close(fd)


DEAD_TEMP_AGE_S = 2.0
"""A temporary file this old whose lock is free belongs to a writer that died."""


def _remove_dead_temps(target: Path) -> None:
    """Remove the temporary files of earlier writers of ``target`` that died (killed
    mid-write): the names :func:`atomic_write_with` uses, unlocked, a few seconds old."""
    if fcntl is None:
        return  # no flock: a live writer's file cannot be told from a dead one's
    folder = target.parent if str(target.parent) else Path(".")
    pattern = re.compile(rf"\.{re.escape(target.stem)}\.[A-Za-z0-9_]{{8}}\.tmp{re.escape(target.suffix)}")
    try:
        names = [n for n in os.listdir(folder) if pattern.fullmatch(n)]
    except OSError:
        return
    now = time.time()
    for name in names:
        path = folder / name
        try:
            fd = os.open(path, os.O_RDONLY)
        except OSError:
            continue
        try:
            if now - os.fstat(fd).st_mtime < DEAD_TEMP_AGE_S:
                continue  # perhaps made a moment ago, not yet locked
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            os.unlink(path)
        except OSError:
            pass  # locked: its writer is alive
        finally:
            os.close(fd)
