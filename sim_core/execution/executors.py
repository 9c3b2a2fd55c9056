"""Where independent tasks run: this process, a local process pool, or a Dask cluster.

A *task* is a call ``fn(*args)`` of a module-level function whose result
depends on its arguments only (a chunk of sweep variants, a batch of fit
candidates). :class:`Executor` runs a list of tasks and hands back each result
with the task's index, so a caller that orders by index gets the same output
whatever ran where and in which order tasks finished.

- ``Where()``: up to ``workers`` local worker processes (fork where the OS has
  it, so they start in milliseconds); one worker or one task runs in this
  process.
- ``Where(scheduler="local", workers=N)``: a Dask ``LocalCluster`` of N worker
  processes on this machine (a few seconds to start).
- ``Where(scheduler="tcp://host:8786")``: an existing Dask cluster (see
  docs/cluster.md). The connection must be made within ``connect_timeout_s``
  (default :data:`CONNECT_TIMEOUT_S`), else an :class:`InputError` names the
  address.

Dask recomputes the tasks of a worker that dies (up to its
``allowed-failures``, 3 by default); a lost scheduler, a task that raises or
Ctrl+C end the run with the exception, and every worker of this process (pool
or LocalCluster) is stopped. ``dask.distributed`` is imported only when a Dask
scheduler is asked for.
"""

from __future__ import annotations

import contextlib
import itertools
import logging
import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, CancelledError, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from types import TracebackType
from typing import Any

from sim_core.errors import InputError

CONNECT_TIMEOUT_S = 10.0
"""How long to try to reach a Dask scheduler before giving up, s."""
IN_FLIGHT_PER_WORKER = 3
"""Tasks handed out at a time per worker: enough to keep each busy while a
result travels back, few enough that memory does not grow with the task count."""


@dataclass(frozen=True)
class Where:
    """Where tasks run (see the module docstring).

    Attributes:
        workers: local worker processes (pool or LocalCluster); None: the usable cores.
        scheduler: None (process pool), ``"local"`` (Dask LocalCluster) or a
            Dask scheduler address such as ``tcp://10.0.0.5:8786``.
        connect_timeout_s: how long to try to reach the scheduler, s.
    """

    workers: int | None = None
    scheduler: str | None = None
    connect_timeout_s: float = CONNECT_TIMEOUT_S

    @property
    def on_dask(self) -> bool:
        """True if tasks run on a Dask cluster."""
        return self.scheduler is not None

    def parallel_workers(self) -> int:
        """How many tasks can run at once locally (for sizing chunks); a remote cluster counts as
        the local core count, its real size being unknown until connected."""
        return max(1, self.workers or usable_cores())


def usable_cores() -> int:
    """Cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


TaskFn = Callable[..., Any]


class Executor:
    """Runs tasks where :class:`Where` says; use as a context manager (workers stop on exit)."""

    def __init__(self, where: Where) -> None:
        self.where = where
        self._pool: ProcessPoolExecutor | None = None
        self._client: Any = None
        self._cluster: Any = None
        self._dask_threads = 0

    def parallel_workers(self) -> int:
        """How many tasks can run at once: the local workers, or the Dask cluster's threads."""
        if self.where.on_dask and self._dask_threads > 0:
            return self._dask_threads
        return self.where.parallel_workers()

    def __enter__(self) -> Executor:
        if self.where.on_dask:
            self._connect()
        return self

    def __exit__(
        self, kind: type[BaseException] | None, err: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close(cancel=kind is not None)

    # ------------------------------------------------------------------ Dask
    def _connect(self) -> None:
        from distributed import Client

        # A lost or unreachable scheduler is reported as one line (InputError); Dask's
        # own log of the same event would add a traceback to the command's output.
        logging.getLogger("distributed").setLevel(logging.CRITICAL)

        address = self.where.scheduler
        if address == "local":
            from distributed import LocalCluster

            # One thread per worker process: the model holds the GIL between kernel calls.
            self._cluster = LocalCluster(
                n_workers=self.where.parallel_workers(),
                threads_per_worker=1,
                processes=True,
                dashboard_address=":0",
                silence_logs=40,  # logging.ERROR: no start-up chatter on the terminal
            )
            self._client = Client(self._cluster)
            self._dask_threads = self.where.parallel_workers()
            return
        try:
            self._client = Client(address, timeout=self.where.connect_timeout_s)
        except (OSError, TimeoutError, ValueError) as err:
            reason = " ".join(str(err).split()) or type(err).__name__
            if len(reason) > 160:
                reason = reason[:157] + "..."
            raise InputError(
                "command line",
                f"--scheduler {address}",
                f"no Dask scheduler reachable within {self.where.connect_timeout_s:g} s ({reason})",
            ) from None
        # The cluster's size sets how many tasks to hand out at a time (a cluster
        # still starting may have none yet: then as many as there are local cores).
        with contextlib.suppress(Exception):
            workers = self._client.scheduler_info().get("workers", {})
            self._dask_threads = sum(int(w.get("nthreads", 1)) for w in workers.values())

    @property
    def dask_client(self) -> Any:
        """The ``distributed.Client`` (None unless on Dask)."""
        return self._client

    # ------------------------------------------------------------------ running
    def run(
        self,
        fn: TaskFn,
        tasks: Iterable[tuple[Any, ...]],
        on_submitted: Callable[[], None] | None = None,
        in_flight: int | None = None,
    ) -> Iterator[tuple[int, Any]]:
        """Yield ``(index, fn(*task))`` for every task, in completion order.

        ``tasks`` may be a generator: at most ``in_flight`` tasks (default
        :data:`IN_FLIGHT_PER_WORKER` per worker) are handed out at a time and
        the next one is built only when one finishes, so neither the tasks nor
        their results pile up in memory. ``on_submitted()`` is called once the
        first tasks are handed out (and local workers are forked): from then on
        this process may start threads.
        """
        limit = in_flight or IN_FLIGHT_PER_WORKER * self.parallel_workers()
        if self.where.on_dask:
            yield from self._run_dask(fn, iter(tasks), on_submitted, limit)
        elif self.where.parallel_workers() == 1:
            if on_submitted is not None:
                on_submitted()
            for i, args in enumerate(tasks):
                yield i, fn(*args)
        else:
            yield from self._run_pool(fn, iter(tasks), on_submitted, limit)

    def run_ordered(self, fn: TaskFn, tasks: Sequence[tuple[Any, ...]]) -> list[Any]:
        """``[fn(*t) for t in tasks]``, computed where :class:`Where` says."""
        out: list[Any] = [None] * len(tasks)
        for i, result in self.run(fn, tasks, in_flight=len(tasks)):
            out[i] = result
        return out

    def _run_pool(
        self,
        fn: TaskFn,
        tasks: Iterator[tuple[Any, ...]],
        on_submitted: Callable[[], None] | None,
        limit: int,
    ) -> Iterator[tuple[int, Any]]:
        if self._pool is None:
            from .workers import new_pool

            # Workers ignore Ctrl+C (the parent decides) and die with the parent (sim_core.execution.workers).
            self._pool = new_pool(self.where.parallel_workers())
        pool = self._pool
        numbered = enumerate(tasks)
        futures: dict[Future[Any], int] = {}
        for i, args in itertools.islice(numbered, limit):
            futures[pool.submit(fn, *args)] = i
        if on_submitted is not None:
            # Workers fork at the first submit; a thread started before that could hold an
            # import lock that a forked worker would then wait on forever.
            on_submitted()
        while futures:
            finished, _ = wait(futures, return_when=FIRST_COMPLETED)
            for f in finished:
                i = futures.pop(f)
                result = f.result()
                for j, args in itertools.islice(numbered, 1):
                    futures[pool.submit(fn, *args)] = j
                yield i, result

    def _run_dask(
        self,
        fn: TaskFn,
        tasks: Iterator[tuple[Any, ...]],
        on_submitted: Callable[[], None] | None,
        limit: int,
    ) -> Iterator[tuple[int, Any]]:
        from distributed import KilledWorker, as_completed

        client = self._client
        numbered = enumerate(tasks)
        index: dict[str, int] = {}

        def submit(i: int, args: tuple[Any, ...]) -> Any:
            # pure=False: two equal tasks stay two tasks (each gets its own random key).
            future = client.submit(fn, *args, pure=False)
            index[future.key] = i
            return future

        futures = as_completed([submit(i, args) for i, args in itertools.islice(numbered, limit)])
        if on_submitted is not None:
            on_submitted()
        for f in futures:
            try:
                result = f.result()
            except KilledWorker as err:
                raise InputError(
                    "command line",
                    f"--scheduler {self.where.scheduler}",
                    f"workers died running one task ({err})",
                ) from None
            except RuntimeError as err:
                if "deserializ" not in str(err):
                    raise
                # Recent Dask unpickles the tasks on the scheduler too, so it must import the project.
                raise InputError(
                    "command line",
                    f"--scheduler {self.where.scheduler}",
                    "the scheduler cannot read the tasks: start it (and every worker) with this project "
                    "importable, e.g. PYTHONPATH=/path/to/project dask scheduler (docs/cluster.md)",
                ) from None
            except (OSError, TimeoutError, CancelledError) as err:
                if client.status == "running" and not isinstance(err, CancelledError):
                    raise
                raise InputError(
                    "command line",
                    f"--scheduler {self.where.scheduler}",
                    "lost the connection to the Dask scheduler during the run; nothing was written",
                ) from None
            i = index.pop(f.key)
            # Released once read, so the cluster holds only results not yet read.
            f.release()
            for j, args in itertools.islice(numbered, 1):
                futures.add(submit(j, args))
            yield i, result

    def close(self, cancel: bool = False) -> None:
        """Stop the workers this process started (pool or LocalCluster); disconnect from a scheduler."""
        if self._pool is not None:
            if cancel:
                # An interrupted run must not leave workers computing on.
                from .workers import stop_pool

                stop_pool(self._pool)
            else:
                self._pool.shutdown(wait=True)
            self._pool = None
        if self._client is not None:
            # A lost scheduler cannot be left politely: whatever closing raises, go on.
            with contextlib.suppress(Exception):
                self._client.close(timeout=5)
            self._client = None
        if self._cluster is not None:
            with contextlib.suppress(Exception):
                self._cluster.close(timeout=10)
            self._cluster = None

