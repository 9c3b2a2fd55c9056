"""Local pool workers (sim_core.execution.executors, sim_core.studies.batch) ignore Ctrl+C and die
with their parent.

A Ctrl+C reaches the whole process group; the parent decides what happens,
so a worker must ignore SIGINT (else every worker prints its own
KeyboardInterrupt traceback) and must not outlive a parent killed by
SIGKILL: on Linux the kernel's parent-death signal is SIGKILL.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import signal
import sys

from sim_core.execution.executors import Executor, Where
from sim_core.files.scene import scene_from_dict
from sim_core.model.runner import run_scene
from sim_core.studies.batch import run_variant
from tests.builders import scene_dict

_PR_GET_PDEATHSIG = 2


def worker_signals(_: int) -> tuple[object, int]:
    """In a worker: its SIGINT handler and its parent-death signal (0: none, Linux only)."""
    death = ctypes.c_int(0)
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        libc.prctl(_PR_GET_PDEATHSIG, ctypes.byref(death), 0, 0, 0)
    return signal.getsignal(signal.SIGINT), death.value


def test_pool_workers_ignore_ctrl_c_and_are_killed_with_the_parent() -> None:
    # A suite started as a background job inherits SIGINT ignored: compare with what it had.
    before = signal.getsignal(signal.SIGINT)
    with Executor(Where(workers=2)) as ex:
        seen = ex.run_ordered(worker_signals, [(k,) for k in range(4)])
    assert [s for s, _ in seen] == [signal.SIG_IGN] * 4
    if sys.platform.startswith("linux"):
        assert [d for _, d in seen] == [int(signal.SIGKILL)] * 4
    # This process keeps its own Ctrl+C.
    assert signal.getsignal(signal.SIGINT) is before


def test_one_variant_run_here_is_the_direct_run() -> None:
    scene = scene_from_dict(
        scene_dict(
            [{"name": "r", "polyline_um": [[0, 0], [20, 0]]}],
            [{"stress": [{"robot": "r", "index": 4, "path_um": [[26, 0]]}]}],
            name="one",
            model={"reading": "follow"},
        )
    )
    result = run_variant(scene, engine="plain")
    direct = run_scene(scene, engine="plain")
    assert result.index == 0  # a lone variant is the first of its list
    assert result.final["r"].tolist() == direct.final_points()["r"].tolist()
    assert result.steps == tuple(p.steps for p in direct.pushes) and result.steps[0] > 0
    assert result.reasons == tuple(p.reason for p in direct.pushes)
    assert result.converged
