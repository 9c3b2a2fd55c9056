"""Replace an output folder whole or not at all (a small file-system transaction).

A run on ``P/DIR`` works in ``P/.DIR.<random>.tmp/`` (the *work folder*),
which it holds locked (``flock``) while it lives:

- ``new/``: the new result is built here; at commit, the files of the old
  ``DIR`` that the run does not replace are hard-linked (or copied) in,
  except the files that the previous run of the same command wrote there
  and this one does not (its *stale* outputs), so ``new/`` is the complete
  folder to be;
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

**A run owns exactly what it writes.** Each result folder holds a manifest,
``DIR/.mfcr-outputs.json``, naming for each command the files (relative
paths) that its last run there wrote. That list, and nothing else, decides
what a later run of the same command removes: a file named there that the
new run does not write again. A file no manifest names (the user's notes, an
earlier result in a subfolder with a manifest of its own, anything at any
depth) is never removed or replaced. A folder without a manifest (written by
hand, or by a version before this one) loses nothing.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import errno
import functools
import json
import os
import re
import shutil
import tempfile
from pathlib import Path

from headless.cli import guard
from sim_core.files import UMASK, atomic_write_text

try:
    import fcntl
except ImportError:  # Windows: no flock; a leftover is then only removed when it has a journal
    fcntl = None  # type: ignore[assignment]

JOURNAL = "journal"
MANIFEST = ".mfcr-outputs.json"
MANIFEST_FORMAT = "mfcr-outputs"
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


# --- the manifest: which command wrote which file ---------------------------------------


def safe_relative(name: object) -> str | None:
    """``name`` as a normalised relative path inside a folder, or None when it is not one
    (absolute, empty, with ``..``, NUL, or not a string): a manifest is a file on disk
    that anybody may have edited, so its names are never trusted."""
    if not isinstance(name, str) or not name or "\0" in name or name.startswith(("/", "\\")):
        return None
    norm = os.path.normpath(name)
    parts = Path(norm).parts
    if norm in (".", "") or ".." in parts or Path(norm).is_absolute():
        return None
    return norm


def read_manifest(folder: Path) -> dict[str, list[str]]:
    """The owners and their files recorded in ``folder``'s manifest; ``{}`` when there is
    none or it cannot be read (then nothing counts as a stale output: nothing is removed)."""
    path = folder / MANIFEST
    try:
        if not path.is_file() or path.is_symlink():
            return {}
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return {}
    if not isinstance(data, dict) or data.get("format") != MANIFEST_FORMAT:
        return {}
    owners = data.get("written_by")
    if not isinstance(owners, dict):
        return {}
    out: dict[str, list[str]] = {}
    for owner, names in owners.items():
        if isinstance(owner, str) and isinstance(names, list):
            kept = [n for n in (safe_relative(x) for x in names) if n is not None and n != MANIFEST]
            out[owner] = sorted(set(kept))
    return out


def updated_manifest(old: dict[str, list[str]], owner: str, written: list[str]) -> dict[str, list[str]]:
    """``old`` with ``owner``'s files replaced by ``written``; a file written now belongs
    to ``owner`` alone (another command's claim on it is dropped)."""
    now = set(written)
    out = {o: [n for n in names if n not in now] for o, names in old.items() if o != owner}
    out[owner] = sorted(now)
    return {o: names for o, names in sorted(out.items()) if names}


def manifest_text(owners: dict[str, list[str]]) -> str:
    """The manifest file's text (sorted, so two identical runs write identical bytes)."""
    return json.dumps({"format": MANIFEST_FORMAT, "version": 1, "written_by": owners}, indent=1) + "\n"


def stale_outputs(old: dict[str, list[str]], owner: str, written: list[str]) -> set[str]:
    """Files the previous run of ``owner`` wrote that this run does not write again."""
    return set(old.get(owner, [])) - set(written)


def _inside_without_links(root: Path, rel: str) -> bool:
    """True when ``root / rel`` is this result's to remove or replace: no folder on the way
    is a symbolic link (which could lead outside ``root``) or holds a manifest of its own
    (a result written there by a later run with its own ``--out``, which owns it now)."""
    here = root
    for part in Path(rel).parts[:-1]:
        here = here / part
        if here.is_symlink() or not here.is_dir() or os.path.lexists(here / MANIFEST):
            return False
    return True


def remove_stale(root: Path, names: set[str]) -> None:
    """Remove the stale outputs ``names`` from ``root`` (only files and links, never a
    folder's content), then the folders they leave empty, up to ``root`` itself."""
    for rel in sorted(names):
        target = root / rel
        if not _inside_without_links(root, rel):
            continue
        with contextlib.suppress(FileNotFoundError):
            if os.path.isdir(target) and not os.path.islink(target):
                continue  # the user made a folder of that name: not ours
            os.unlink(target)
        parent = target.parent
        while parent != root:
            try:
                os.rmdir(parent)  # only succeeds when empty
            except OSError:
                break
            parent = parent.parent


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

    def __init__(self, dest: Path, *, owner: str, in_place: bool | None = None) -> None:
        self.dest = dest.absolute()
        if self.dest.is_symlink():  # --out names a link to a folder: replace the folder, keep the link
            self.dest = Path(os.path.realpath(self.dest))
        if not owner or safe_relative(owner) != owner or "/" in owner:
            raise ValueError(f"an owner is a plain command name, got {owner!r}")
        self.owner = owner
        self.in_place = _needs_in_place(self.dest) if in_place is None else in_place
        self.work: Path | None = None
        self._fd: int | None = None
        self._hard_exit: int | None = None

    @property
    def build(self) -> Path:
        """The folder to fill with the new result."""
        assert self.work is not None
        return self.work / NEW

    def begin(self) -> Path:
        """Recover interrupted runs, make and lock the work folder; return :attr:`build`.

        Shielded (:func:`headless.cli.guard.shielded`): a signal during it is raised after
        it, when :attr:`work` is known, so the caller's :meth:`abort` removes it."""
        with guard.shielded():
            return self._begin()

    def _begin(self) -> Path:
        recover(self.dest)
        anchor = self.dest if self.in_place else self.dest.parent
        anchor.mkdir(parents=True, exist_ok=True)
        prefix = IN_PLACE_PREFIX if self.in_place else f".{self.dest.name}."
        self.work = Path(tempfile.mkdtemp(prefix=prefix, suffix=".tmp", dir=anchor))
        self._hard_exit = guard.on_hard_exit(functools.partial(guard.remove_tree_quietly, self.work))
        self._fd = _try_lock(self.work)
        os.mkdir(self.build)
        # mkdtemp makes a private folder (0700); the result gets the old folder's mode, or a mkdir's.
        mode = (os.stat(self.dest).st_mode & 0o7777) if self.dest.is_dir() else 0o777 & ~UMASK
        os.chmod(self.build, mode)
        return self.build

    def commit(self) -> None:
        """Put the built result in place (whole), then remove the work folder.

        Shielded: a signal during it waits until the result is in place and the work
        folder gone (the time of linking the old files in and one rename)."""
        with guard.shielded():
            self._commit()

    def _commit(self) -> None:
        assert self.work is not None
        written = [n for n in _relative_files(self.build) if n != MANIFEST]
        old = read_manifest(self.dest) if self.dest.is_dir() else {}
        stale = stale_outputs(old, self.owner, written)
        atomic_write_text(self.build / MANIFEST, manifest_text(updated_manifest(old, self.owner, written)))
        if self.in_place:
            journal = {"version": 2, "names": [*written, MANIFEST], "remove": sorted(stale)}
            atomic_write_text(self.work / JOURNAL, json.dumps(journal) + "\n")
            fsync_dir(self.work)
            _merge_by_journal(self.build, self.dest, journal)
        else:
            if self.dest.is_dir():
                _carry_over(self.dest, self.build, stale)
            new_id = _identity(self.build)
            journal_text = json.dumps({"version": 1, "new": list(new_id or ())}) + "\n"
            atomic_write_text(self.work / JOURNAL, journal_text)
            fsync_dir(self.work)
            if not self.dest.exists():
                os.rename(self.build, self.dest)
            elif not exchange(self.build, self.dest):
                os.rename(self.dest, self.work / OLD)
                os.rename(self.build, self.dest)
            fsync_dir(self.dest.parent)
        guard.output_finished()
        self.abort()

    def abort(self) -> None:
        """Remove the work folder (the old result, if swapped out, goes with it) and unlock.

        Shielded: a second signal never cuts the removal short (10,000 frames take
        seconds on a loaded machine)."""
        with guard.shielded():
            if self.work is not None:
                shutil.rmtree(self.work, ignore_errors=True)
                self.work = None
            if self._hard_exit is not None:
                guard.drop_hard_exit(self._hard_exit)
                self._hard_exit = None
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


def _carry_over(old: Path, new: Path, stale: set[str], rel: str = "") -> None:
    """Link (or copy) into ``new`` every entry of ``old`` that ``new`` does not have, except
    the ``stale`` outputs (relative paths): after the swap, files the run does not write are
    still there. A folder that held only stale outputs is not carried over."""
    for entry in os.scandir(old):
        name = os.path.join(rel, entry.name) if rel else entry.name
        target = new / entry.name
        if IN_PLACE_PATTERN.fullmatch(entry.name):
            continue  # another run's work folder, never part of a result
        if entry.is_dir(follow_symlinks=False):
            made = not os.path.lexists(target)
            if made:
                os.mkdir(target)
                shutil.copystat(entry.path, target, follow_symlinks=False)
            if os.path.isdir(target) and not os.path.islink(target):
                # A subfolder with a manifest of its own is another result: all of it stays.
                nested = os.path.lexists(os.path.join(entry.path, MANIFEST))
                _carry_over(Path(entry.path), target, set() if nested else stale, name)
                if made and not os.listdir(target) and os.listdir(entry.path):
                    os.rmdir(target)  # it held only stale outputs
            continue
        if os.path.lexists(target) or name in stale:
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
    already moved is skipped), after removing the stale outputs the journal lists.

    A journal of a version before manifests (``"stale"``, a pattern) removes nothing: that
    pattern matched names at any depth, including files the run never wrote."""
    names = [n for n in (safe_relative(x) for x in _as_list(journal.get("names"))) if n is not None]
    remove = {n for n in (safe_relative(x) for x in _as_list(journal.get("remove"))) if n is not None}
    remove_stale(dest, remove - set(names))
    for name in names:
        source, target = src / name, dest / name
        if not os.path.lexists(source):
            continue  # moved before the crash
        if not _inside_without_links(dest, name):
            continue  # a folder on the way was replaced by a link since: never write through it
        target.parent.mkdir(parents=True, exist_ok=True)
        if target.is_dir() and not target.is_symlink():
            shutil.rmtree(target)
        os.replace(source, target)


def _as_list(value: object) -> list[object]:
    return list(value) if isinstance(value, list) else []
