"""Replace an output folder whole or not at all (a small file-system transaction).

A run on ``P/DIR`` works in ``P/.DIR.<random>.tmp/`` (the *work folder*),
which it holds locked (``flock``) while it lives:

- ``new/``: the new result is built here; at commit, the files of the old
  ``DIR`` that the run does not replace (and that are not stale outputs) are
  hard-linked (or copied) in, so ``new/`` is the complete folder to be;
- ``journal``: written atomically once ``new/`` is complete; it records the
  identity (device, inode) of ``new/``;
- the swap: ``renameat2(RENAME_EXCHANGE)`` exchanges ``new/`` and ``DIR`` in
  one atomic step (Linux); elsewhere two renames (``DIR`` -> ``old``, then
  ``new/`` -> ``DIR``) with the journal telling the next run to finish them;
- the work folder (now holding the old tree) is removed.

Every run on ``DIR`` first looks for work folders of ``DIR`` whose owner is
dead (the lock is free) and finishes or undoes them (:func:`recover`): if the
crash came between the two renames of the fallback (``DIR`` is missing), the
complete new result is moved in; otherwise the leftover is deleted. So at any
instant ``DIR`` is wholly old or wholly new; see docs/guarantees.md.

When ``DIR`` cannot be renamed (its parent is not writable, or it is the
current folder or one of its ancestors, which a shell may be sitting in), the
work folder is ``DIR/.mfcr-work.<random>.tmp/`` and the result is merged file
by file, driven by a journal listing every name, that the next run finishes:
whole after the next run, but a reader may see a mix between a crash and it.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import json
import os
import re
import shutil
import signal
import tempfile
from collections.abc import Iterator
from pathlib import Path

from sim_core.atomic import UMASK, atomic_write_text

try:
    import fcntl
except ImportError:  # Windows: no flock; a leftover is then only removed when it has a journal
    fcntl = None  # type: ignore[assignment]

JOURNAL = "journal"
NEW = "new"
OLD = "old"
IN_PLACE_PREFIX = ".mfcr-work."
_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def work_pattern(dest: Path) -> re.Pattern[str]:
    """Names of work folders of ``dest`` beside it (``.DIR.<8 random chars>.tmp``)."""
    return re.compile(rf"\.{re.escape(dest.name)}\.[A-Za-z0-9_]{{8}}\.tmp")


IN_PLACE_PATTERN = re.compile(rf"{re.escape(IN_PLACE_PREFIX)}[A-Za-z0-9_]{{8}}\.tmp")


def fsync_dir(path: Path) -> None:
    """Make the entries of folder ``path`` durable (no-op where folders cannot be opened)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


_libc: ctypes.CDLL | bool | None = False


def _renameat2() -> ctypes.CDLL | None:
    global _libc
    if _libc is False:
        _libc = None
        if os.name == "posix":
            with contextlib.suppress(OSError, AttributeError):
                lib = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
                lib.renameat2  # noqa: B018  (glibc >= 2.28)
                _libc = lib
    return _libc  # type: ignore[return-value]


def exchange(a: Path, b: Path) -> bool:
    """Atomically exchange the names ``a`` and ``b``; False if this system cannot."""
    lib = _renameat2()
    if lib is None:
        return False
    rc = lib.renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False  # kernel or file system without RENAME_EXCHANGE: the caller falls back
    raise OSError(err, os.strerror(err), str(b))


def _identity(path: Path) -> tuple[int, int] | None:
    try:
        st = os.lstat(path)
    except OSError:
        return None
    return (st.st_dev, st.st_ino)


def _try_lock(folder: Path) -> int | None:
    """An open, exclusively locked descriptor of ``folder``, or None if a live run holds it."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return None
    if fcntl is not None:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            return None
    return fd


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Hold SIGINT/SIGTERM for the few renames of a swap, so a signal never lands between them."""
    held = {signal.SIGINT, signal.SIGTERM}
    if hasattr(signal, "pthread_sigmask"):
        old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
        try:
            yield
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
    else:
        yield


# --- recovery ---------------------------------------------------------------------------


def recover(dest: Path) -> list[str]:
    """Finish or undo every interrupted run on ``dest`` whose owner is gone; remove its
    leftovers. Work folders of live runs are left alone. Returns what was done (for logs)."""
    dest = dest.absolute()
    done: list[str] = []
    parent = dest.parent
    pattern = work_pattern(dest)
    with contextlib.suppress(OSError):
        for entry in sorted(os.listdir(parent)):
            if pattern.fullmatch(entry) and os.path.isdir(parent / entry):
                done += _recover_one(parent / entry, dest)
    if dest.is_dir():
        with contextlib.suppress(OSError):
            for entry in sorted(os.listdir(dest)):
                if IN_PLACE_PATTERN.fullmatch(entry) and os.path.isdir(dest / entry):
                    done += _recover_in_place(dest / entry, dest)
                elif pattern.fullmatch(entry) and os.path.isdir(dest / entry):
                    done += _remove_unlocked(dest / entry)  # left inside by versions before this one
    return done


def _remove_unlocked(work: Path) -> list[str]:
    fd = _try_lock(work)
    if fd is None:
        return []
    try:
        shutil.rmtree(work, ignore_errors=True)
        return [f"removed the leftover {work.parent.name}/{work.name}"]
    finally:
        os.close(fd)


def _read_journal(work: Path) -> dict[str, object] | None:
    try:
        data = json.loads((work / JOURNAL).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None  # no journal (or, impossibly, a torn one: it is written atomically)
    return data if isinstance(data, dict) else None


def _recover_one(work: Path, dest: Path) -> list[str]:
    fd = _try_lock(work)
    if fd is None:
        return []
    try:
        journal = _read_journal(work)
        done = f"removed the leftover {work.name}"
        if journal is not None and not dest.exists() and _identity(work / NEW) == tuple(journal["new"]):
            # The fallback swap stopped between its two renames: the new result is complete.
            os.rename(work / NEW, dest)
            fsync_dir(dest.parent)
            done = f"finished the interrupted swap of {dest.name} ({work.name})"
        elif journal is not None and not dest.exists() and (work / OLD).is_dir():
            os.rename(work / OLD, dest)
            fsync_dir(dest.parent)
            done = f"undid the interrupted swap of {dest.name} ({work.name})"
        shutil.rmtree(work, ignore_errors=True)
        return [done]
    finally:
        os.close(fd)


def _recover_in_place(work: Path, dest: Path) -> list[str]:
    fd = _try_lock(work)
    if fd is None:
        return []
    try:
        journal = _read_journal(work)
        done = f"removed the leftover {dest.name}/{work.name}"
        if journal is not None:
            _merge_by_journal(work / NEW, dest, journal)
            done = f"finished the interrupted merge into {dest.name} ({work.name})"
        shutil.rmtree(work, ignore_errors=True)
        return [done]
    finally:
        os.close(fd)


# --- one run ----------------------------------------------------------------------------


class FolderSwap:
    """One transaction on an output folder: :meth:`begin`, fill :attr:`build`, :meth:`commit`
    (or :meth:`abort`)."""

    def __init__(self, dest: Path, *, stale: str = "", in_place: bool | None = None) -> None:
        self.dest = dest.absolute()
        if self.dest.is_symlink():  # --out names a link to a folder: replace the folder, keep the link
            self.dest = Path(os.path.realpath(self.dest))
        self.stale = re.compile(stale) if stale else None
        self.in_place = _needs_in_place(self.dest) if in_place is None else in_place
        self.work: Path | None = None
        self._fd: int | None = None

    @property
    def build(self) -> Path:
        """The folder to fill with the new result."""
        assert self.work is not None
        return self.work / NEW

    def begin(self) -> Path:
        """Recover interrupted runs, make and lock the work folder; return :attr:`build`."""
        recover(self.dest)
        anchor = self.dest if self.in_place else self.dest.parent
        anchor.mkdir(parents=True, exist_ok=True)
        prefix = IN_PLACE_PREFIX if self.in_place else f".{self.dest.name}."
        self.work = Path(tempfile.mkdtemp(prefix=prefix, suffix=".tmp", dir=anchor))
        self._fd = _try_lock(self.work)
        os.mkdir(self.build)
        # mkdtemp makes a private folder (0700); the result gets the old folder's mode, or a mkdir's.
        mode = (os.stat(self.dest).st_mode & 0o7777) if self.dest.is_dir() else 0o777 & ~UMASK
        os.chmod(self.build, mode)
        return self.build

    def commit(self) -> None:
        """Put the built result in place (whole), then remove the work folder."""
        assert self.work is not None
        if self.in_place:
            names = _relative_files(self.build)
            journal = {"version": 1, "names": names, "stale": self.stale.pattern if self.stale else ""}
            atomic_write_text(self.work / JOURNAL, json.dumps(journal) + "\n")
            fsync_dir(self.work)
            with _signals_held():
                _merge_by_journal(self.build, self.dest, journal)
        else:
            if self.dest.is_dir():
                _carry_over(self.dest, self.build, self.stale)
            new_id = _identity(self.build)
            journal_text = json.dumps({"version": 1, "new": list(new_id or ())}) + "\n"
            atomic_write_text(self.work / JOURNAL, journal_text)
            fsync_dir(self.work)
            with _signals_held():
                if not self.dest.exists():
                    os.rename(self.build, self.dest)
                elif not exchange(self.build, self.dest):
                    os.rename(self.dest, self.work / OLD)
                    os.rename(self.build, self.dest)
                fsync_dir(self.dest.parent)
        self.abort()

    def abort(self) -> None:
        """Remove the work folder (the old result, if swapped out, goes with it) and unlock."""
        if self.work is not None:
            shutil.rmtree(self.work, ignore_errors=True)
            self.work = None
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def _needs_in_place(dest: Path) -> bool:
    if not dest.exists():
        return False
    if not os.access(dest.parent, os.W_OK | os.X_OK):
        return True
    try:
        cwd = Path.cwd().resolve()
    except OSError:
        return False
    real = dest.resolve()
    return cwd == real or real in cwd.parents


def _carry_over(old: Path, new: Path, stale: re.Pattern[str] | None) -> None:
    """Link (or copy) into ``new`` every entry of ``old`` that ``new`` does not have, except
    stale outputs: after the swap, files the run does not write are still there."""
    for entry in os.scandir(old):
        target = new / entry.name
        if IN_PLACE_PATTERN.fullmatch(entry.name):
            continue  # another run's work folder, never part of a result
        if entry.is_dir(follow_symlinks=False):
            if not os.path.lexists(target):
                os.mkdir(target)
                shutil.copystat(entry.path, target, follow_symlinks=False)
            if os.path.isdir(target) and not os.path.islink(target):
                _carry_over(Path(entry.path), target, stale)
            continue
        if os.path.lexists(target) or (stale is not None and stale.fullmatch(entry.name)):
            continue
        if entry.is_symlink():
            os.symlink(os.readlink(entry.path), target)
            continue
        try:
            os.link(entry.path, target)
        except OSError:
            shutil.copy2(entry.path, target)


def _relative_files(root: Path) -> list[str]:
    out = []
    for folder, dirs, files in os.walk(root):
        rel = os.path.relpath(folder, root)
        out += [os.path.normpath(os.path.join(rel, f)) for f in files]
        dirs.sort()
    return sorted(out)


def _merge_by_journal(src: Path, dest: Path, journal: dict[str, object]) -> None:
    """Move every file named in the journal from ``src`` into ``dest`` (idempotent: a file
    already moved is skipped), after removing stale outputs not written anew."""
    names = [str(n) for n in journal.get("names", [])]  # type: ignore[union-attr]
    stale_text = str(journal.get("stale", ""))
    stale = re.compile(stale_text) if stale_text else None
    written = set(names)
    if stale is not None:
        for folder, dirs, files in os.walk(dest):
            dirs[:] = [d for d in dirs if not IN_PLACE_PATTERN.fullmatch(d)]
            rel = os.path.relpath(folder, dest)
            for f in files:
                if stale.fullmatch(f) and os.path.normpath(os.path.join(rel, f)) not in written:
                    os.unlink(os.path.join(folder, f))
    for name in names:
        source, target = src / name, dest / name
        if not os.path.lexists(source):
            continue  # moved before the crash
        target.parent.mkdir(parents=True, exist_ok=True)
        if target.is_dir() and not target.is_symlink():
            shutil.rmtree(target)
        os.replace(source, target)
