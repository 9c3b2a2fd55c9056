"""Make a folder unwritable for a command, also when the tests run as root (as CI does).

Root ignores permission bits, so ``chmod 0o555`` alone proves nothing there.
:func:`read_only_for` picks the first way that works on this machine:

1. not root: ``chmod 0o555`` (the folder's owner cannot write it);
2. root: run the command in a private mount namespace (``unshare --mount``)
   where the folder is bind-mounted read-only; nothing outside that one
   process sees the change, so a crashed test leaves nothing behind;
3. root without namespaces: the immutable attribute (``chattr +i``), removed
   afterwards;

and skips the test, saying why, only when none works.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

_BIND_RO = 'mount --bind -o ro "$1" "$1" && shift && exec "$@"'


def _works(cmd: list[str]) -> bool:
    try:
        return subprocess.run(cmd, capture_output=True, timeout=20).returncode == 0
    except (OSError, subprocess.SubprocessError):
        return False


@contextlib.contextmanager
def read_only_for(folder: Path) -> Iterator[list[str]]:
    """Within the block, the command prefix (possibly empty) that runs a command with
    ``folder`` unwritable; the folder is writable again after the block."""
    if os.name != "posix":
        pytest.skip("needs POSIX permissions")
    if os.geteuid() != 0:
        mode = folder.stat().st_mode
        folder.chmod(0o555)
        try:
            yield []
        finally:
            folder.chmod(mode)
        return
    unshare = shutil.which("unshare")
    if unshare and _works([unshare, "--mount", "sh", "-c", _BIND_RO, "sh", str(folder), "true"]):
        yield [unshare, "--mount", "sh", "-c", _BIND_RO, "sh", str(folder)]
        return
    chattr = shutil.which("chattr")
    if chattr and _works([chattr, "+i", str(folder)]):
        try:
            yield []
        finally:
            subprocess.run([chattr, "-i", str(folder)], check=True)
        return
    pytest.skip("running as root, and neither a read-only bind mount nor chattr +i works here")


@contextlib.contextmanager
def unwritable_here(folder: Path) -> Iterator[None]:
    """Within the block ``folder`` is unwritable for this very process (for in-process
    checks): ``chmod 0o555`` when not root, ``chattr +i`` as root; else skip."""
    if os.name != "posix":
        pytest.skip("needs POSIX permissions")
    if os.geteuid() != 0:
        mode = folder.stat().st_mode
        folder.chmod(0o555)
        try:
            yield
        finally:
            folder.chmod(mode)
        return
    chattr = shutil.which("chattr")
    if chattr and _works([chattr, "+i", str(folder)]):
        try:
            yield
        finally:
            subprocess.run([chattr, "-i", str(folder)], check=True)
        return
    pytest.skip("running as root, and chattr +i does not work on this file system")
