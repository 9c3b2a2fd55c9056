"""The local executor: results by task index, the start callback, tasks built as they go, no
worker left after it closes."""

from __future__ import annotations

import os

import pytest

from sim_core.execution.executors import IN_FLIGHT_PER_WORKER, Executor, Where


def square(x: int) -> int:
    return x * x


def pid(_: int) -> int:
    return os.getpid()


@pytest.mark.parametrize("workers", [1, 2])
def test_results_come_with_their_task_index_and_the_callback_runs_once(workers: int) -> None:
    calls: list[int] = []
    with Executor(Where(workers=workers)) as ex:
        out = dict(ex.run(square, [(k,) for k in range(7)], on_submitted=lambda: calls.append(1)))
        assert ex.run_ordered(square, [(3,), (4,)]) == [9, 16]
        assert dict(ex.run(square, [(5,)])) == {0: 25}  # no callback: none called
    assert out == {k: k * k for k in range(7)}
    assert calls == [1]


def test_tasks_are_built_only_as_workers_take_them() -> None:
    pulled: list[int] = []

    def tasks():
        for k in range(40):
            pulled.append(k)
            yield (k,)

    with Executor(Where(workers=2)) as ex:
        run = ex.run(square, tasks())
        next(run)
        # The first handed-out batch (3 per worker) and one more after the first result.
        assert len(pulled) <= IN_FLIGHT_PER_WORKER * 2 + 1
        rest = list(run)
    assert len(rest) == 39 and len(pulled) == 40


def test_pool_workers_are_gone_when_the_executor_closes() -> None:
    with Executor(Where(workers=2)) as ex:
        pids = set(ex.run_ordered(pid, [(k,) for k in range(6)]))
    assert os.getpid() not in pids
    for p in pids:
        with pytest.raises(ProcessLookupError):
            os.kill(p, 0)
