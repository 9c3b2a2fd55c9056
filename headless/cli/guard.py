"""How every command ends: signals, file-system errors and bugs, mapped to exit statuses.

- SIGINT and SIGTERM raise :class:`Interrupted` (a ``KeyboardInterrupt``) in
  the main thread, so every ``finally`` runs (a staging folder is removed,
  the output folder stays as it was) and the command exits 130 / 143
  (128 + the signal number, as a shell reports a signal's death).
- Signals to the last instruction: one interruption is raised, never two.
  A signal that arrives while the first is on its way up, while a cleanup
  runs inside :func:`shielded` (a staging folder's removal, a folder swap)
  or after the command has returned is noted, not raised, so no cleanup is
  ever cut short; one arriving inside a shield is raised when it ends. A
  signal before the command starts (its imports) ends the process at once
  with the status and the one line (nothing was written yet). A signal that
  Python drops inside a finalizer is raised again at once
  (:func:`_dropped`); one that some library swallowed is raised again by a
  watchdog after :data:`RETRY_S`.
- :func:`finish` ends the process: it runs the exit handlers with the
  signals still noted, never by their default action, then ``os._exit``, so
  a signal during the interpreter's teardown cannot end the process without
  its line (Python resets the handlers to the default early in its teardown).
- An ``OSError`` of the machine (a full disk, a read-only or vanished
  folder) is reported on one line naming the file, exit 2.
- Any other exception is a bug: one line says so and names a log file
  holding the traceback, exit 3, so it is never taken for a model result.
"""

from __future__ import annotations

import atexit
import contextlib
import errno
import os
import signal
import sys
import threading

TYPE_CHECKING = False  # not typing's: main.py imports this module first thing, so it stays light
if TYPE_CHECKING:  # the rest is imported where used
    from collections.abc import Callable, Iterator
    from pathlib import Path
    from types import TracebackType
    from typing import NoReturn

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


RETRY_S = 0.3
"""If the command is still running this long after a signal was turned into an exception
(and no cleanup is running), the exception was swallowed somewhere: it is raised again."""
RETRIES = 2
"""Raised again this often; then the process ends at once, after removing the staging
folders it registered (:func:`on_hard_exit`)."""

STARTING, RUNNING, ENDING = "starting", "running", "ending"


class _State:
    """What the handler knows (read by the watchdog thread; written in the main thread)."""

    phase = RUNNING
    signum: int | None = None
    """The first signal that arrived (it decides the exit status)."""
    live = False
    """An :class:`Interrupted` is on its way up (raised, not dropped, not yet handled)."""
    shield = 0
    """How many :func:`shielded` blocks are running."""
    finished_outputs = 0
    """Outputs put in place whole before the signal (for the one line)."""


_state = _State()
_installed = False
_handled = threading.Event()
_watch_started = threading.Lock()
_hard_exit_cleanups: dict[int, Callable[[], None]] = {}
_previous_hook: Callable[..., object] = sys.__unraisablehook__


def _name(signum: int) -> str:
    return signal.Signals(signum).name


def _on_signal(signum: int, _frame: object) -> None:
    if _state.signum is None:
        _state.signum = signum
    if _state.phase == STARTING:
        _write_line(f"interrupted ({_name(signum)}) while starting; nothing was written")
        os._exit(128 + signum)
    if _state.phase == ENDING or _state.shield or _state.live or _handled.is_set():
        return  # noted: the interruption already on its way (or owed) is the one reported
    _raise_now()


def _raise_now() -> NoReturn:
    assert _state.signum is not None
    _state.live = True
    if _watch_started.acquire(blocking=False):
        threading.Thread(target=_watch, name="signal-retry", daemon=True).start()
    raise Interrupted(_state.signum)


def _watch() -> None:
    """Raise the interruption again if it was swallowed; end the process if that fails."""
    try:
        _watch_until_handled()
    finally:
        _watch_started.release()


def _watch_until_handled() -> None:
    assert _state.signum is not None
    signum = _state.signum
    tries = 0
    while not _handled.wait(RETRY_S):
        if _state.shield or _state.phase == ENDING:
            continue  # a cleanup is running: it finishes, whatever its length
        if tries < RETRIES:
            tries += 1
            _state.live = False
            os.kill(os.getpid(), signum)
            continue
        for cleanup in list(_hard_exit_cleanups.values()):
            cleanup()
        _write_line(f"interrupted ({_name(signum)}); stopped at once, the output was left as it was")
        os._exit(128 + signum)


def _dropped(unraisable: object) -> None:
    """``sys.unraisablehook``: an :class:`Interrupted` raised inside a finalizer (which Python
    drops) is raised again at once, outside it; everything else goes to the usual hook."""
    err = getattr(unraisable, "exc_value", None)
    if isinstance(err, Interrupted):
        _state.live = False
        if _state.phase == RUNNING and not _state.shield and not _handled.is_set():
            os.kill(os.getpid(), err.signum)
        return
    if _policy_depth:
        # Inside a command an error a finalizer dropped (a file closed on a full disk: a
        # 10-line "Exception ignored" traceback) goes to the bug log, not the terminal.
        where = getattr(unraisable, "object", None)
        _keep(f"dropped in a finalizer ({where!r}): {type(err).__name__}: {err}")
        return
    _previous_hook(unraisable)


class shielded:  # noqa: N801 (used as a context manager, like contextlib's)
    """A block that a signal never cuts short: a signal arriving inside it is raised as
    :class:`Interrupted` when the block ends (unless one is already on its way up).

    Wrap cleanups and the steps of a swap in it. It relies on this module's handlers
    (installed by the commands); without them it changes nothing.
    """

    def __enter__(self) -> None:
        _state.shield += 1

    def __exit__(
        self, kind: type[BaseException] | None, err: BaseException | None, tb: TracebackType | None
    ) -> None:
        _state.shield -= 1
        owed = _state.signum is not None and not _state.live and not _handled.is_set()
        if _state.shield == 0 and _state.phase == RUNNING and owed:
            _raise_now()


def output_finished() -> None:
    """An output was put in place whole (the one line of a later interruption says so)."""
    _state.finished_outputs += 1


def on_hard_exit(cleanup: Callable[[], None]) -> int:
    """Run ``cleanup`` (from the watchdog thread) if the process has to end at once; returns
    a key for :func:`drop_hard_exit`. It must be quick and never raise."""
    key = id(cleanup)
    _hard_exit_cleanups[key] = cleanup
    return key


def drop_hard_exit(key: int) -> None:
    """Forget a cleanup registered with :func:`on_hard_exit`."""
    _hard_exit_cleanups.pop(key, None)


def remove_tree_quietly(path: Path) -> None:
    """``shutil.rmtree`` that never raises (for :func:`on_hard_exit`)."""
    import shutil

    shutil.rmtree(path, ignore_errors=True)


def signal_handled() -> None:
    """The interruption reached the top level: later signals are only noted."""
    _handled.set()
    _state.live = False


def install_early() -> None:
    """Before a command's imports (main thread): a signal ends the process at once with its
    status and one line, since nothing is written yet. :func:`install_signal_handlers` (in
    :func:`mfcr_cli.main`) then makes signals raise."""
    _install()
    _state.phase = STARTING


def install_signal_handlers() -> None:
    """SIGINT and SIGTERM raise :class:`Interrupted` (call from the main thread).

    Called before pygame starts (SDL only takes signals whose action is the
    default) and again after it (:func:`headless.cli.headless_env.init_headless_display`).
    """
    _install()
    _begin_command()


def _begin_command() -> None:
    """A fresh state for the command starting now (main() may run several in one process)."""
    _state.phase = RUNNING
    _state.signum = None
    _state.live = False
    _state.shield = 0
    _state.finished_outputs = 0
    _handled.clear()


def _install() -> None:
    global _installed, _previous_hook
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _on_signal)
    if sys.unraisablehook is not _dropped:
        _previous_hook = sys.unraisablehook
        sys.unraisablehook = _dropped
    _installed = True


def reinstall_signal_handlers() -> None:
    """Install them again if :func:`install_signal_handlers` did before (main thread only):
    Python's record of a handler does not see a C library replacing it."""
    if _installed and threading.current_thread() is threading.main_thread():
        _install()


def exit_status_of(err: KeyboardInterrupt) -> int:
    """130 for SIGINT (or a plain Ctrl-C), 143 for SIGTERM."""
    return EXIT_SIGTERM if getattr(err, "signum", signal.SIGINT) == signal.SIGTERM else EXIT_SIGINT


def interrupted_line(err: KeyboardInterrupt) -> str:
    """The one line of an interrupted command."""
    name = str(err) or "SIGINT"
    if _state.finished_outputs:
        return f"interrupted ({name}); outputs finished before it are complete, the rest left as it was"
    return f"interrupted ({name}); the output was left as it was"


def finish(status: int) -> NoReturn:
    """End the process with ``status`` (from the main thread, after the command returned).

    Signals from here on are only noted. The interpreter's exit work that matters
    (joining threads, ``atexit`` handlers: pools, clusters, temporary folders) runs
    here; its teardown of modules is skipped (seconds with numba and pygame loaded,
    and Python resets the signal handlers to their default before it). A signal that
    arrived after a command that succeeded turns its status into 130 / 143 with one
    line; an error's own line stands.
    """
    _state.phase = ENDING
    _handled.set()
    try:
        shutdown = getattr(threading, "_shutdown", None)
        if shutdown is not None:
            shutdown()  # what Python does first at exit: join threads, run their exit hooks
        atexit._run_exitfuncs()
    except BaseException as err:  # an exit handler failing is no reason to lose the status
        if not isinstance(err, KeyboardInterrupt) and status == 0:
            _write_line(report_bug(err, sys.argv[1:]))
            status = EXIT_BUG
    if _state.signum is not None and status in (0, 1):
        name = _name(_state.signum)
        _write_line(f"interrupted ({name}) as the command ended; what it wrote is complete")
        status = 128 + _state.signum
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError, AttributeError):
            stream.flush()
    os._exit(status)


def _write_line(text: str) -> None:
    try:
        sys.stderr.write(text + "\n")
        sys.stderr.flush()
    except (OSError, ValueError, AttributeError):
        with contextlib.suppress(OSError):
            os.write(2, (text + "\n").encode("utf-8", "backslashreplace"))


LOG_KEPT = 200
"""Log records and warnings of libraries kept in memory per command (the last ones)."""
_held: list[str] = []
_policy_depth = 0


@contextlib.contextmanager
def command_policy(strict: bool = True) -> Iterator[None]:
    """Silence by design, around a command's run:

    - a ``RuntimeWarning`` (NumPy's floating-point warnings: overflow, invalid value,
      division by zero) is an error: a result computed through one is not trusted, and
      the command ends with one line (exit 3, the traceback in the log) instead of
      printing warning lines beside a wrong answer;
    - other warnings, every log record of a library (tifffile on a truncated stack,
      dask.distributed losing its scheduler, imageio) and errors dropped in finalizers
      (with this module's handlers installed) are kept in memory, never printed: the
      command's own line says what went wrong, and a bug's log file holds them.

    A root handler is what keeps dask.distributed from adding its own terminal handler
    when it is imported (it adds one only while the root logger has none). ``strict``
    False (the interactive sandbox) keeps the warnings off the terminal but not errors.
    """
    import logging
    import warnings

    class Held(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            _keep(f"log {record.name} {record.levelname}: {record.getMessage()}")

    def show(
        message: Warning | str,
        category: type[Warning],
        filename: str,
        lineno: int,
        file: object = None,
        line: str | None = None,
    ) -> None:
        _keep(f"warning {category.__name__} at {filename}:{lineno}: {message}")

    global _policy_depth
    _held.clear()
    root = logging.getLogger()
    handler = Held(logging.INFO)
    root.addHandler(handler)
    _policy_depth += 1
    try:
        with warnings.catch_warnings():
            if strict:
                warnings.simplefilter("error", RuntimeWarning)
            warnings.showwarning = show  # restored by catch_warnings
            yield
    finally:
        _policy_depth -= 1
        root.removeHandler(handler)


def _keep(line: str) -> None:
    _held.append(" ".join(line.split())[:500])
    del _held[:-LOG_KEPT]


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
    import datetime as _dt
    import tempfile
    import traceback
    from pathlib import Path

    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    folder = Path(os.environ.get(LOG_ENV) or tempfile.gettempdir())
    text = "".join(traceback.format_exception(err))
    where = "(no log: could not write one)"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f"mfcr-shape-bug-{stamp}-", suffix=".log", dir=folder)
        with os.fdopen(fd, "w", encoding="utf-8", errors="backslashreplace") as fh:
            held = "".join(f"{line}\n" for line in _held)
            fh.write(f"argv: {argv!r}\npython: {sys.version}\n\n{text}")
            if held:
                fh.write(f"\nwarnings and log records of the run (last {LOG_KEPT}):\n{held}")
        where = name
    except OSError:
        pass
    summary = f"{type(err).__name__}: {err}"
    if len(summary) > 120:
        summary = summary[:120] + "..."
    summary = " ".join(summary.split()).encode("utf-8", "backslashreplace").decode("utf-8")
    return f"internal error (a bug in mfcr-shape, not a result of the model): {summary}; traceback in {where}"
