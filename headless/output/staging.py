"""Build an output folder beside its target, then swap it in whole.

A batch command writes everything into a fresh temporary folder next to
the requested output folder ``DIR``; only when all of it is written does it
replace ``DIR``, in one atomic step (:mod:`headless.output.folder_swap`). If
anything fails (bad input found late, a full disk, Ctrl-C, SIGTERM), the
temporary folder is removed and ``DIR`` is exactly as it was; after a crash
the next run on ``DIR`` cleans up. A run owns exactly what it writes: the
folder's manifest (:data:`headless.output.folder_swap.MANIFEST`) records which files
each command wrote there, and only the files that the previous run of the same
command wrote and this one does not (a ``push-03.csv`` of an earlier replay
with more pushes) are removed. Every other file, at any depth, stays.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from headless.cli.guard import os_error_text
from headless.output.folder_swap import FolderSwap
from sim_core import InputError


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


def _too_wide(target: Path) -> str:
    """Why ``target`` may not be an output folder ('' when it may): the root, the home
    folder, the current folder or any folder above it hold far more than one result."""
    try:
        real = target.resolve()
        cwd = Path.cwd().resolve()
    except (OSError, RuntimeError):
        return ""
    if real == Path(real.anchor):
        return "the root folder"
    with contextlib.suppress(RuntimeError, KeyError):
        if real == Path.home().resolve():
            return "the home folder"
    if real == cwd:
        return "the current folder"
    if real in cwd.parents:
        return "a folder above the current one"
    return ""


def check_writable_dir(target: Path, option: str = "--out") -> Path:
    """Check that ``target`` can be (or already is) a writable folder of its own; return
    the existing ancestor the staging folder goes in. Raises :class:`InputError`."""
    where = str(target)
    wide = _too_wide(target)
    if wide:
        raise InputError(where, option, f"expected a folder of its own for the results, not {wide}")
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
def staged_dir(
    target: str | os.PathLike[str], *, owner: str, option: str = "--out", in_place: bool | None = None
) -> Iterator[Path]:
    """Yield a temporary folder to fill; on normal exit it replaces ``target`` whole.

    ``owner`` names the command: the files its previous run in ``target``
    wrote (the folder's manifest says which) and this run does not write
    are removed; nothing else in ``target`` is touched. The swap and its
    recovery after a crash are :mod:`headless.output.folder_swap`'s; ``in_place``
    forces (True) or forbids (False) its file-by-file mode (default: chosen).
    """
    dest = Path(target)
    check_writable_dir(dest, option)
    swap = FolderSwap(dest, owner=owner, in_place=in_place)
    # One try from before begin() to the end: a signal at any instant in between still
    # reaches the abort (begin and commit are shielded; a signal in them is raised after).
    try:
        try:
            tmp = swap.begin()
        except OSError as err:
            raise InputError(str(dest), option, f"expected a writable folder: {err.strerror}") from None
        try:
            yield tmp
            swap.commit()
        except OSError as err:
            name = str(err.filename or "")
            inside = os.path.relpath(name, tmp) if name.startswith(str(tmp)) else ""
            what = f" {inside}" if inside and not inside.startswith("..") else ""
            raise InputError(
                str(dest), option, f"cannot write the results{what}: {os_error_text(err)}; left as it was"
            ) from None
    finally:
        swap.abort()
