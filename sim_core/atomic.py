"""Atomic file writes: a reader never sees a half-written file.

Everything the project writes for a user (scenes, results, CSVs, images)
goes through here: the data is written to a temporary file in the target's
own folder, flushed to disk, and then renamed over the target, which is
atomic on POSIX and Windows file systems.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable
from pathlib import Path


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
    fd, tmp = tempfile.mkstemp(
        prefix=f".{target.stem}.", suffix=f".tmp{target.suffix}", dir=target.parent or "."
    )
    os.close(fd)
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
