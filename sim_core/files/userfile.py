"""Reading a file a user gave us, with the one-line errors every command shares.

Every reader of user input (scene files, CSVs, tracks, targets, and through
:func:`check_user_file` the images and videos of ``observe/``) first checks
that the path names a regular file (a symbolic link to one is fine) of at most
the input cap. A FIFO, a device, a socket or a folder is refused before it
is opened, so a reader never blocks on a pipe nobody writes, nor reads a
device without end.
"""

from __future__ import annotations

import os
import stat
from typing import BinaryIO

from sim_core.errors import InputError

MAX_INPUT_MB = 100.0
"""Largest user file read by default, MB: a scene file is parsed at about 25 times its size.
A command passes its ``--max-input-mb`` down as ``max_mb`` to every reader."""


def file_kind(mode: int) -> str:
    """What a file of this ``st_mode`` is, for an error line ("a FIFO", "a folder", ...)."""
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    if stat.S_ISREG(mode):
        return "a regular file"
    return "a special file"


def check_user_file(
    path: str | os.PathLike[str], kind: str, field: str = "", max_mb: float = MAX_INPUT_MB
) -> int:
    """Check, without opening it, that ``path`` is a regular file of at most ``max_mb`` MB
    (1e6 bytes).

    Returns its size in bytes. Raises :class:`InputError` naming the file for a
    missing path, anything but a regular file (a link is followed), a file
    that cannot be read, or one over the cap.
    """
    where = str(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputError(where, field, "file not found") from None
    except (OSError, ValueError) as err:  # ValueError: a NUL in the name
        raise InputError(where, field, f"cannot read: {getattr(err, 'strerror', None) or err}") from None
    if not stat.S_ISREG(st.st_mode):
        raise InputError(where, field, f"expected {kind}, found {file_kind(st.st_mode)}")
    limit = max_mb * 1e6
    if st.st_size > limit:
        raise InputError(
            where,
            field,
            f"a file of {st.st_size / 1e6:.1f} MB; expected {kind} of at most {limit / 1e6:g} MB "
            "(raise the cap with main.py --max-input-mb N)",
        )
    return st.st_size


def read_user_bytes(
    path: str | os.PathLike[str], kind: str, field: str = "", max_mb: float = MAX_INPUT_MB
) -> bytes:
    """The bytes of the regular file ``path`` (checked by :func:`check_user_file`).

    The file is opened without blocking and checked again once open, so a
    FIFO put in its place between the check and the open is refused too.
    """
    where = str(path)
    limit = max_mb * 1e6
    check_user_file(path, kind, field, max_mb)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise InputError(where, field, "file not found") from None
    except IsADirectoryError:
        raise InputError(where, field, f"expected {kind}, found a folder") from None
    except OSError as err:
        raise InputError(where, field, f"cannot read: {err.strerror}") from None
    with os.fdopen(fd, "rb") as fh:
        st = os.fstat(fh.fileno())
        if not stat.S_ISREG(st.st_mode):
            raise InputError(where, field, f"expected {kind}, found {file_kind(st.st_mode)}")
        try:
            raw = _read_at_most(fh, st.st_size, int(limit) + 1)
        except OSError as err:
            raise InputError(where, field, f"cannot read: {err.strerror}") from None
    if len(raw) > limit:
        raise InputError(where, field, f"the file grew past the cap of {limit / 1e6:g} MB while it was read")
    return raw


def _read_at_most(fh: BinaryIO, size: int, most: int) -> bytes:
    """The file's bytes, at most ``most`` of them: read in one call of its stated ``size``
    (plus one byte, to see a file that grew), then in pieces if it did grow, so a file that
    grows while it is read is cut at ``most`` (and refused) instead of read without end."""
    parts = [fh.read(min(size + 1, most))]
    total = len(parts[0])
    while total < most and len(parts[-1]) > 0 and total > size:
        parts.append(fh.read(min(1 << 20, most - total)))
        total += len(parts[-1])
    return b"".join(parts)


def read_user_text(path: str | os.PathLike[str], kind: str, max_mb: float = MAX_INPUT_MB) -> str:
    """The UTF-8 text of ``path`` (a leading byte-order mark removed).

    ``kind`` says what was expected, for the messages (e.g. ``"a scene file
    (JSON)"``); a file over ``max_mb`` megabytes (1e6 bytes) is refused before it
    is read. A missing file, a folder, a FIFO or device, unreadable or binary
    data each raise :class:`InputError` naming the file.
    """
    where = str(path)
    raw = read_user_bytes(path, kind, "", max_mb)
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise InputError(where, "", f"expected {kind} as UTF-8 text, found UTF-16: save it as UTF-8")
    # A NUL byte never occurs in the text formats we read; it means an image or archive.
    if b"\x00" in raw:
        raise InputError(where, "", f"expected {kind} as UTF-8 text, found binary data")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        line = raw[: err.start].count(b"\n") + 1
        raise InputError(
            where,
            f"line {line}",
            f"expected {kind} as UTF-8 text, found a byte that is not UTF-8 "
            "(another encoding, such as Latin-1?): save it as UTF-8",
        ) from None
