"""numba's compiled kernels written to its disk cache once, before pytest-xdist starts its workers.

In a fresh clone the cache is empty. Each worker then compiles every kernel its first tests
call, both at the same time (the readings' and batched kernels alone: 44 s of CPU in one process
at load 8; docs/testing.md), and so does each command a test starts in a fresh interpreter
before a cache entry exists. ``tests/conftest.py`` runs this
module in two processes (the two halves of :data:`GROUPS`, about the same compile time each)
before the workers start, when some kernel has no cache entry yet; the workers and the commands
they start then load the kernels from the cache (a second or two).

Run as ``python -m tests.kernel_warm_up GROUP``; it compiles exactly what the tests would
(the kernels' own ``warm_up`` on their tiny chains, and one rod evaluation with the types the
rod solver passes), so a run's results do not depend on whether it ran.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def warm_readings() -> None:
    """The per-push kernels of every chain reading (follow, two-sided, net; the loop's helpers)."""
    from sim_core.model import warm_up

    warm_up()


def warm_batches_and_rod() -> None:
    """The batched pushes of sweep, plan and fit, and the rod's energy, gradient and Hessian."""
    import numpy as np

    from sim_core.model.readings import net_batch_kernel, sweep_batch_kernel
    from sim_core.rod.energy import RodLayout, energy_compiled, load_kernel

    sweep_batch_kernel.warm_up()
    net_batch_kernel.warm_up()
    kernel = load_kernel()
    if kernel is None:
        return
    m = 4  # the dtypes the rod solver passes (sim_core/rod/solver.py), so the signature matches
    x = np.cumsum(np.ones((m, 2)), axis=0)
    lay = RodLayout(
        points=np.arange(m),
        fixed=np.array([True, False, False, False]),
        s0=np.arange(m - 1, dtype=np.int64),
        rest_um=np.ones(m - 1),
        k_stretch=np.ones(m - 1),
        j0=np.arange(m - 2, dtype=np.int64),
        theta0=np.zeros(m - 2),
        k_bend=np.ones(m - 2),
        friction_force=np.zeros(m),
        eps_um=1e-3,
    )
    energy_compiled(x, x.copy(), lay, 2, False, kernel)
    kernel.pin_dofs(np.zeros((6, 2 * m)), np.flatnonzero(np.repeat(lay.fixed, 2)))


GROUPS: dict[str, Callable[[], None]] = {"readings": warm_readings, "batches-and-rod": warm_batches_and_rod}
"""Two halves of about the same compile time (the readings' kernels: 29 s of CPU at load 8; the
batched ones 15 s, the rod's about 11 s by sim_core/rod/energy.py's note)."""

KERNEL_FILES = (
    "sim_core/model/readings/sweep_kernel.py",
    "sim_core/model/readings/net_kernel.py",
    "sim_core/model/readings/loop_kernel.py",
    "sim_core/model/readings/sweep_batch_kernel.py",
    "sim_core/model/readings/net_batch_kernel.py",
    "sim_core/rod/energy_kernel.py",
)
"""The files whose functions numba compiles (``tests/layers`` keeps the list complete)."""


def cache_looks_warm(root: Path = ROOT) -> bool:
    """Whether every kernel file has a cache index in its ``__pycache__`` no older than itself.

    A cheap look instead of importing numba (a second of CPU on every run): an index that
    numba still finds stale (another numba version, another CPU) only means the workers
    compile as they would have without the warm-up. With ``NUMBA_CACHE_DIR`` set, where numba
    names its folders after the source path, the answer is False and the warm-up runs (it
    then loads the kernels, a second or two, when they are there)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return False
    for name in KERNEL_FILES:
        source = root / name
        indexes = list(source.parent.joinpath("__pycache__").glob(f"{source.stem}.*.nbi"))
        if not indexes or min(i.stat().st_mtime for i in indexes) < source.stat().st_mtime:
            return False
    return True


def warm_in_parallel(root: Path = ROOT) -> list[int]:
    """Run every group of :data:`GROUPS` in a process of its own, at once; their exit codes.

    A failing warm-up is not an error of the run: the tests that call the kernel then fail
    (or compile) on their own, with the test's name on it."""
    starts = [
        subprocess.Popen(
            [sys.executable, "-m", "tests.kernel_warm_up", group],
            cwd=root,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for group in GROUPS
    ]
    return [p.wait() for p in starts]


def main(argv: list[str]) -> int:
    """Warm the one group named in ``argv``; exit 2 for anything else."""
    if len(argv) != 1 or argv[0] not in GROUPS:
        print(f"usage: python -m tests.kernel_warm_up {{{','.join(GROUPS)}}}", file=sys.stderr)
        return 2
    GROUPS[argv[0]]()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
