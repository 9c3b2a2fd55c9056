"""Worker processes that never outlive their parent, and a pool that stops at once.

:func:`worker_init` is the initializer of every pool worker
(:func:`sim_core.studies.batch.run_variants`): it ignores SIGINT (a Ctrl-C reaches the
whole process group; the parent decides), restores the default SIGTERM action,
and ties the worker's life to its parent's: on Linux the kernel sends it
SIGKILL when the parent dies, even by SIGKILL (``PR_SET_PDEATHSIG``); elsewhere
a daemon thread polls the parent id twice a second. :func:`stop_pool` kills a
pool's workers when the parent is interrupted, so no worker keeps computing.
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import multiprocessing
import os
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor

_PR_SET_PDEATHSIG = 1
WATCH_INTERVAL_S = 0.5
"""How often the fallback watchdog checks that the parent is alive, s."""


def new_pool(max_workers: int) -> ProcessPoolExecutor:
    """A process pool whose workers ignore Ctrl+C and die with this process (:func:`worker_init`).

    fork starts workers in milliseconds and they inherit the loaded modules (the
    compiled kernel among them); elsewhere (macOS, Windows) spawn imports the project
    again in each worker and loads the kernel from the disk cache. Forking after the
    parent loaded the kernel beat forking before it, a fork server preloading only the
    kernel, and spawn (``bench/bench_workers.py``, docs/performance.md)."""
    methods = multiprocessing.get_all_start_methods()
    return ProcessPoolExecutor(
        max_workers=max_workers,
        mp_context=multiprocessing.get_context("fork" if "fork" in methods else "spawn"),
        initializer=worker_init,
        initargs=(os.getpid(),),
    )


def worker_init(parent_pid: int | None = None) -> None:
    """Initializer of a pool worker: signals as above, and die with the parent."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    die_with_parent(os.getppid() if parent_pid is None else parent_pid)


def die_with_parent(parent_pid: int) -> str:
    """Arrange for this process to end when ``parent_pid`` does; return how ("pdeathsig" or
    "watchdog")."""
    if sys.platform.startswith("linux") and _set_pdeathsig():
        if os.getppid() != parent_pid:  # the parent died before the call took effect
            os._exit(1)
        return "pdeathsig"
    threading.Thread(target=_watch, args=(parent_pid,), name="parent-watchdog", daemon=True).start()
    return "watchdog"


def _set_pdeathsig() -> bool:
    with contextlib.suppress(OSError, AttributeError):
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        return libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0
    return False


def _watch(parent_pid: int) -> None:
    while os.getppid() == parent_pid:
        time.sleep(WATCH_INTERVAL_S)
    os._exit(1)


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Kill every worker of ``pool`` now and drop its queued work (the parent is stopping)."""
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for proc in processes:
        with contextlib.suppress(Exception):
            proc.kill()
    manager = getattr(pool, "_executor_manager_thread", None)
    pool.shutdown(wait=False, cancel_futures=True)
    for proc in processes:
        with contextlib.suppress(Exception):
            proc.join(1.0)
    # The pool's manager thread sees its workers gone and ends; wait for it, then forget its
    # wake-up pipe: at exit CPython 3.11 would write to that closed pipe and print a traceback
    # ("Bad file descriptor") after the one-line "interrupted".
    with contextlib.suppress(Exception):
        pool.shutdown(wait=True)
        from concurrent.futures import process as futures_process

        getattr(futures_process, "_threads_wakeups", {}).pop(manager, None)
