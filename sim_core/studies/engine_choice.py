"""What ``--engine auto`` means for a command: plain for small work, compiled for large.

The two engines give bit-identical results (tested), so the choice only
changes how long a command takes, never what it predicts. The compiled kernel
runs a point visit about 50 times faster, but using it first costs a fixed
start-up: importing numba (and LLVM, and SciPy through it) and loading the
kernel from numba's disk cache. Measured on the 2-core test machine
(``python bench/bench_engine_auto.py``): about 0.45 s of start-up against a
plain visit of about 0.15 us, so the plain path wins below a few million visits.

The rule: a command estimates the point visits of all the model runs it will
make (:func:`estimated_visits` per scene, times the number of runs) and
:func:`choose_engine` picks ``"plain"`` below the reading's own
``compiled_from_visits`` (:func:`compiled_from_visits`; each reading's plain kernel is
its own, so is its crossover: 2.4 million under ``net``, 2.2 million under ``follow`` and
``two-sided``, measured by ``bench/bench_engine_auto.py --cpu --reading R``; without a
reading :data:`COMPILED_FROM_VISITS`), else ``"auto"`` (the compiled kernel where numba
is installed). A process that
has already loaded the kernel (the sandbox after its warm-up, a test run) uses
it whatever the size: its start-up is paid.

The estimate is the budget's (:mod:`sim_core.studies.budget`, one count of
the same quantity): per push, the robots' points times the sub-steps times
the fewest time steps the push takes. Relaxing after the path is usually a
few steps under the follow reading; under the two-sided reading it can be
much longer, which only makes a "plain" choice slower, never wrong.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from sim_core.model.readings import registry
from sim_core.model.specs import Scene

from .budget import plan_cost, run_cost

COMPILED_FROM_VISITS = 3_000_000
"""Estimated point visits from which ``auto`` uses the compiled kernel when the reading
does not say (start-up about 0.45 s / saving about 0.15 us per visit on the test machine)."""

KNOWN_ENGINES = ("auto", "plain", "compiled")

BATCHED_COMPILED_FROM_VISITS = 40_000_000
"""Estimated point visits of a whole batched sweep from which ``auto`` compiles, for readings with
a NumPy batched push (``net``). ``python bench/bench_batch_crossover.py --runs 1`` (Fig. 2A x N
thresholds, CPU s of the batched call in a fresh process, numba's import and cache load counted
for the compiled one; load 11 on the 2-core machine): N = 1,000, 3,000, 10,000, 30,000 took 0.60,
1.50, 6.2, 13.5 s in the NumPy batch against 1.65, 2.80, 5.2, 11.6 s compiled: the crossover near
7,000 variants (5,800 estimated visits each), 40 million visits."""


def estimated_visits(scene: Scene) -> int:
    """Point visits of one run of ``scene``: the budget's own estimate
    (:func:`sim_core.studies.budget.run_cost`), so the two never disagree."""
    return int(run_cost(scene).visits)


def estimated_plan_visits(scene: Scene, pushes: int) -> int:
    """Point visits of one planner run of ``pushes`` pushes (:func:`budget.plan_cost`)."""
    return int(plan_cost(scene, pushes, 1, 0).visits)


def kernel_loaded() -> bool:
    """True if this process has already imported the compiled kernel (its start-up is paid)."""
    return "sim_core.model.readings.kernel" in sys.modules and "numba" in sys.modules


def compiled_from_visits(reading: str | None) -> int:
    """Estimated visits from which ``auto`` compiles under ``reading`` (the reading's own
    ``compiled_from_visits``); :data:`COMPILED_FROM_VISITS` for None, an unknown name or a
    reading that is no spring chain (the rod runs its own solver whatever the engine)."""
    if reading is None:
        return COMPILED_FROM_VISITS
    try:
        found = registry.get(reading)
    except ValueError:
        return COMPILED_FROM_VISITS
    return found.compiled_from_visits if isinstance(found, registry.ChainReading) else COMPILED_FROM_VISITS


def has_plain_batch(reading: str) -> bool:
    """True if the chain reading ``reading`` has a NumPy batched push (variants batched without numba)."""
    try:
        found = registry.get(reading)
    except ValueError:
        return False
    return isinstance(found, registry.ChainReading) and found.plain_batch is not None


def choose_batch_engine(name: str, visits: int, readings: Sequence[str]) -> str:
    """The engine for a batched run of many variants: ``visits`` estimated point visits in all,
    under ``readings`` (every reading the variants use).

    Names other than ``"auto"`` are returned unchanged. ``"auto"`` gives ``"plain"`` (the NumPy
    batched push) below :data:`BATCHED_COMPILED_FROM_VISITS` when every reading has one and the
    kernel is not loaded yet, else ``"auto"`` (the compiled batched push where available).
    """
    if name != "auto":
        return name
    small = visits < BATCHED_COMPILED_FROM_VISITS and not kernel_loaded()
    return "plain" if small and readings and all(has_plain_batch(r) for r in readings) else "auto"


def choose_engine(name: str, visits: int, reading: str | None = None) -> str:
    """The engine to run ``visits`` estimated point visits with (under ``reading``, if given).

    Names other than ``"auto"`` are returned unchanged (the user chose).
    ``"auto"`` gives ``"plain"`` below :func:`compiled_from_visits` of the reading unless
    the kernel is already loaded, else ``"auto"`` (compiled where available).
    """
    if name != "auto":
        return name
    if visits < compiled_from_visits(reading) and not kernel_loaded():
        return "plain"
    return "auto"
