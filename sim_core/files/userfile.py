"""Reading a file a user gave us, with the one-line errors every command shares."""

from __future__ import annotations

import os
from pathlib import Path

from sim_core.errors import InputError

MAX_INPUT_MB = 100.0
"""Largest user file read by default, MB: a scene file is parsed at about 25 times its size.
A command passes its ``--max-input-mb`` down as ``max_mb`` to every reader."""


def read_user_text(path: str | os.PathLike[str], kind: str, max_mb: float = MAX_INPUT_MB) -> str:
    """The UTF-8 text of ``path`` (a leading byte-order mark removed).

    ``kind`` says what was expected, for the messages (e.g. ``"a scene file
    (JSON)"``); a file over ``max_mb`` megabytes (1e6 bytes) is refused before
    it is read. A missing file, a folder, unreadable or binary data each raise
    :class:`InputError` naming the file.
    """
    where = str(path)
    limit = max_mb * 1e6
    try:
        size = os.stat(path).st_size
    except OSError:
        size = 0  # the read below reports the problem
    if size > limit:
        raise InputError(
            where,
            "",
            f"a file of {size / 1e6:.1f} MB; expected {kind} of at most {limit / 1e6:g} MB "
            "(raise the cap with main.py --max-input-mb N)",
        )
    try:
        raw = Path(path).read_bytes()
    except FileNotFoundError:
        raise InputError(where, "", "file not found") from None
    except IsADirectoryError:
        raise InputError(where, "", f"expected {kind}, found a folder") from None
    except OSError as err:
        raise InputError(where, "", f"cannot read: {err.strerror}") from None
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
