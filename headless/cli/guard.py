"""How every command ends: signals, file-system errors and bugs, mapped to exit statuses.

- SIGINT and SIGTERM raise :class:`Interrupted` (a ``KeyboardInterrupt``) in
  the main thread, so every ``finally`` runs (a staging folder is removed,
  the output folder stays as it was) and the command exits 130 / 143
  (128 + the signal number, as a shell reports a signal's death).
- An ``OSError`` of the machine (a full disk, a read-only or vanished
  folder) is reported on one line naming the file, exit 2.
- Any other exception is a bug: one line says so and names a log file
  holding the traceback, exit 3, so it is never taken for a model result.
"""

from __future__ import annotations

import datetime as _dt
import errno
import os
import signal
import sys
import tempfile
import threading
import traceback
from pathlib import Path

EXIT_BAD_INPUT = 2
EXIT_BUG = 3
EXIT_SIGINT = 128 + int(signal.SIGINT)
EXIT_SIGTERM = 128 + int(signal.SIGTERM)
LOG_ENV = "MFCR_CRASH_DIR"
"""Folder for crash logs (default: the system's temporary folder)."""

_DISK_FULL = {errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC)}


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived; ``signum`` says which."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


_installed = False


RETRY_S = 0.3
"""If the command is still running this long after a signal was turned into an exception
(which Python drops when it lands inside a finalizer), the signal is raised again."""
RETRIES = 2
"""Raised again this often; then the process ends at once (the next run on the output folder
removes what it left, see headless/output/folder_swap.py)."""

_handled = threading.Event()
_watch_started = threading.Lock()


def _raise(signum: int, _frame: object) -> None:
    if _watch_started.acquire(blocking=False):
        threading.Thread(target=_retry, args=(signum,), name="signal-retry", daemon=True).start()
    raise Interrupted(signum)


def _retry(signum: int) -> None:
    for _ in range(RETRIES):
        if _handled.wait(RETRY_S):
            return
        os.kill(os.getpid(), signum)
    if not _handled.wait(RETRY_S):
        sys.stderr.write(f"interrupted ({signal.Signals(signum).name}); stopped at once\n")
        sys.stderr.flush()
        os._exit(128 + signum)


def signal_handled() -> None:
    """The interruption reached the top level: stop re-raising it."""
    _handled.set()


def install_signal_handlers() -> None:
    """SIGINT and SIGTERM raise :class:`Interrupted` (call from the main thread).

    Called before pygame starts (SDL only takes signals whose action is the
    default) and again after it (:func:`headless.cli.headless_env.init_headless_display`).
    """
    global _installed
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _raise)
    _installed = True


def reinstall_signal_handlers() -> None:
    """Install them again if :func:`install_signal_handlers` did before (main thread only):
    Python's record of a handler does not see a C library replacing it."""
    if _installed and threading.current_thread() is threading.main_thread():
        install_signal_handlers()


def exit_status_of(err: KeyboardInterrupt) -> int:
    """130 for SIGINT (or a plain Ctrl-C), 143 for SIGTERM."""
    return EXIT_SIGTERM if getattr(err, "signum", signal.SIGINT) == signal.SIGTERM else EXIT_SIGINT


def os_error_text(err: OSError) -> str:
    """What went wrong, in words (a full disk or quota said so plainly)."""
    if err.errno in _DISK_FULL:
        return "no space left on the device (disk or quota full)"
    return err.strerror or type(err).__name__


def os_error_line(err: OSError) -> str:
    """One line for an ``OSError``: the file, and what went wrong."""
    name = err.filename if err.filename is not None else "output"
    return f"error: {name}: {os_error_text(err)}"


def report_bug(err: BaseException, argv: list[str]) -> str:
    """Write the traceback to a log file; return the one line to print."""
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    folder = Path(os.environ.get(LOG_ENV) or tempfile.gettempdir())
    text = "".join(traceback.format_exception(err))
    where = "(no log: could not write one)"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f"mfcr-shape-bug-{stamp}-", suffix=".log", dir=folder)
        with os.fdopen(fd, "w", encoding="utf-8", errors="backslashreplace") as fh:
            fh.write(f"argv: {argv!r}\npython: {sys.version}\n\n{text}")
        where = name
    except OSError:
        pass
    summary = f"{type(err).__name__}: {err}"
    if len(summary) > 120:
        summary = summary[:120] + "..."
    summary = " ".join(summary.split()).encode("utf-8", "backslashreplace").decode("utf-8")
    return f"internal error (a bug in mfcr-shape, not a result of the model): {summary}; traceback in {where}"
