"""Atomic file writes: a reader never sees a half-written file.

Everything the project writes for a user (scenes, results, CSVs, images)
goes through here: the data is written to a temporary file in the target's
own folder, flushed to disk, and then renamed over the target, which is
atomic on POSIX and Windows file systems.

A target that exists must be a regular file: a rename would replace a
symbolic link (not the file it names), a FIFO or a device node (``/dev/null``
would become a regular file), so those are refused, as is a folder.
"""

from __future__ import annotations

import contextlib
import os
import re
import stat
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from sim_core.errors import InputError

from .userfile import file_kind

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


class NotARegularFileError(InputError, OSError):
    """A single-file output whose path holds a link, FIFO, device, socket or folder.

    An :class:`InputError` (exit 2, one line) that is also an ``OSError``, so
    callers that report a failed write (the sandbox's saves) report this one too.
    """

    def __init__(self, where: str, field: str, expected: str) -> None:
        super().__init__(where, field, expected)
        self.filename = where
        self.strerror = expected

    def __str__(self) -> str:
        return str(self.args[0])


def check_out_file(path: str | os.PathLike[str], option: str = "--out") -> None:
    """Raise :class:`NotARegularFileError` unless ``path`` names a regular file or nothing.

    Not followed: a symbolic link at ``path`` is refused even when it names a
    regular file, since writing would replace the link, not that file.
    """
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return
    except (OSError, ValueError):
        return  # the write itself reports an unreachable path (or a NUL in the name)
    if not stat.S_ISREG(mode):
        raise NotARegularFileError(
            str(path), option, f"expected a regular file or a new name, found {file_kind(mode)}"
        )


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
    Anything but a regular file at ``path`` raises :class:`NotARegularFileError`
    before anything is written.
    """
    target = Path(path)
    check_out_file(target, "")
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
