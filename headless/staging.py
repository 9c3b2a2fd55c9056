"""Build an output folder beside its target, then move the files in.

A batch command writes everything into a fresh temporary folder next to
the requested output folder ``DIR``; only when all of it is written are the
files moved into ``DIR``. If anything fails (bad input found late, a full
disk, Ctrl-C), the temporary folder is removed and ``DIR`` is exactly as it
was. Files in ``DIR`` that the command does not write are left alone,
except older outputs of the same kind named in ``stale`` (for example a
``push-03.csv`` of an earlier replay with more pushes), which would
otherwise be mistaken for part of the new result.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from sim_core.errors import InputError


def nearest_existing(path: Path) -> Path:
    """``path`` or its closest ancestor that exists."""
    p = path.absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return p


def check_out_given(value: str, option: str = "--out", what: str = "a folder path") -> None:
    """Raise :class:`InputError` when ``value`` is empty: ``Path('')`` is the current
    folder, so an empty option would silently write there."""
    if not value.strip():
        raise InputError("command line", option, f"expected {what}, got an empty string")


def check_writable_dir(target: Path, option: str = "--out") -> Path:
    """Check that ``target`` can be (or already is) a writable folder; return the
    existing ancestor the staging folder goes in. Raises :class:`InputError`."""
    where = str(target)
    if target.exists() and not target.is_dir():
        raise InputError(where, option, "expected a folder, found a file")
    base = nearest_existing(target)
    if not base.is_dir():
        raise InputError(where, option, f"expected a folder path, but {base} is a file")
    for folder in {base, target} if target.exists() else {base}:
        if not os.access(folder, os.W_OK | os.X_OK):
            raise InputError(where, option, f"expected a writable folder; {folder} is not writable")
    return base


@contextlib.contextmanager
def staged_dir(target: str | os.PathLike[str], *, stale: str = "", option: str = "--out") -> Iterator[Path]:
    """Yield a temporary folder to fill; on normal exit move its content into ``target``.

    ``stale`` is a regular expression of names (relative to a folder of the
    result, matched in every subfolder) that older runs may have left in
    ``target`` and that are removed unless written anew.
    """
    dest = Path(target)
    base = check_writable_dir(dest, option)
    anchor = base if not dest.exists() else dest.absolute().parent
    if not os.access(anchor, os.W_OK | os.X_OK):
        anchor = dest.absolute()  # e.g. --out . in a folder whose parent is not ours: stage inside
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{dest.absolute().name}.", suffix=".tmp", dir=anchor))
    except OSError as err:
        raise InputError(str(dest), option, f"expected a writable folder: {err.strerror}") from None
    # mkdtemp makes a private folder (0700); the result folder gets a plain mkdir's mode.
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o777 & ~umask)
    try:
        yield tmp
        try:
            dest.absolute().parent.mkdir(parents=True, exist_ok=True)
            _merge(tmp, dest.absolute(), re.compile(stale) if stale else None)
        except OSError as err:
            raise InputError(str(dest), option, f"cannot write the results: {err.strerror}") from None
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _merge(src: Path, dest: Path, stale: re.Pattern[str] | None) -> None:
    """Move the tree ``src`` into ``dest`` (renamed whole when ``dest`` is new)."""
    if not dest.exists():
        os.replace(src, dest)
        return
    new = {p.name for p in src.iterdir()}
    if stale is not None:
        for old in dest.iterdir():
            if old.name not in new and old.is_file() and stale.fullmatch(old.name):
                old.unlink()
    for item in src.iterdir():
        target = dest / item.name
        if item.is_dir():
            if target.exists() and not target.is_dir():
                target.unlink()
            _merge(item, target, stale)
        else:
            if target.is_dir():
                shutil.rmtree(target)
            os.replace(item, target)
