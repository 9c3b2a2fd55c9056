"""Batch runs: many independent variants of a scene, spread over the CPU cores.

A *variant* is a whole scene (its own parameters and pushes); variants never
share state, so they can run in any order on any core. :func:`run_variants`
cuts the list into chunks, runs them in worker processes and returns one
:class:`VariantResult` per variant **in input order**; each variant is run by
exactly the code of :func:`sim_core.model.runner.run_scene`, so its result is
bit-identical to a direct run whatever the scheduling.

Processes, not threads: the Python work around the compiled kernel per time
step (path advance, stationarity checks) holds the GIL, and for small scenes
it costs as much as the kernel itself. Measured in ``bench/bench_sweep.py``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass
from typing import Any

import numpy as np

from sim_core.errors import InputError
from sim_core.model.params import PARAM_NAMES, ModelParams
from sim_core.model.push import STATIONARY_REASONS
from sim_core.model.runner import run_scene
from sim_core.model.specs import Scene

SERIAL_BELOW = 48
"""Fewer variants than this run in this process: starting workers costs more."""

CHUNKS_PER_WORKER = 4
"""Chunks per worker: enough for load balance and a smooth progress bar, few
enough that per-chunk overhead (pickling scenes and results) stays small."""


@dataclass(frozen=True)
class VariantResult:
    """The outcome of one variant.

    Attributes:
        index: position of the variant in the input list.
        final: final (n, 2) positions per robot name, um.
        steps: time steps per push.
        reasons: stop reason per push (see :data:`sim_core.model.push.STOP_REASONS`).
    """

    index: int
    final: dict[str, np.ndarray]
    steps: tuple[int, ...]
    reasons: tuple[str, ...]

    @property
    def converged(self) -> bool:
        """True if every push ended stationary."""
        return all(r in STATIONARY_REASONS for r in self.reasons)


ProgressFn = Callable[[int, int], None]
"""``on_progress(done, total)``: called as variants finish (in the parent process)."""


def default_workers() -> int:
    """Cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def run_variant(scene: Scene, index: int = 0, engine: str = "auto") -> VariantResult:
    """Run one variant in this process."""
    result = run_scene(scene, engine=engine)
    return VariantResult(
        index=index,
        final=result.final_points(),
        steps=tuple(p.steps for p in result.pushes),
        reasons=tuple(p.reason for p in result.pushes),
    )


@dataclass(frozen=True)
class VariantError:
    """A variant whose push could not start: its index and the error (pickles intact)."""

    index: int
    error: InputError


def _run_chunk(items: list[tuple[int, Scene]], engine: str) -> list[VariantResult | VariantError]:
    """Worker side: run a chunk; a bad-input error travels back typed, as a :class:`VariantError`."""
    out: list[VariantResult | VariantError] = []
    for index, scene in items:
        try:
            out.append(run_variant(scene, index, engine))
        except InputError as err:
            out.append(VariantError(index, err))
    return out


def run_variants(
    scenes: Sequence[Scene],
    *,
    workers: int | None = None,
    engine: str = "auto",
    on_progress: ProgressFn | None = None,
) -> list[VariantResult]:
    """Run every scene of ``scenes`` from its initial state; results in input order.

    ``workers`` defaults to the usable cores; 1 (or a short list) runs in this
    process. Raises :class:`InputError` for the first variant (in input order)
    whose push cannot start.
    """
    total = len(scenes)
    workers = default_workers() if workers is None else max(1, int(workers))
    results: list[VariantResult | None] = [None] * total
    done = 0

    def collect(items: list[VariantResult | VariantError]) -> None:
        nonlocal done
        for item in items:
            if isinstance(item, VariantResult):
                results[item.index] = item
            else:
                errors[item.index] = item.error
        done += len(items)
        if on_progress is not None:
            on_progress(done, total)

    errors: dict[int, InputError] = {}
    indexed = list(enumerate(scenes))
    if workers == 1 or total < SERIAL_BELOW:
        for item in indexed:
            collect(_run_chunk([item], engine))
    else:
        if engine in ("auto", "compiled"):
            # Compile or load once here, before the workers fork, not once per worker.
            from sim_core.model.readings import registry as engines

            engines.warm_up()
        size = max(1, math.ceil(total / (workers * CHUNKS_PER_WORKER)))
        chunks = [indexed[i : i + size] for i in range(0, total, size)]
        from sim_core.execution.workers import new_pool, stop_pool

        with new_pool(min(workers, len(chunks))) as pool:
            try:
                pending: set[Future[Any]] = {pool.submit(_run_chunk, c, engine) for c in chunks}
                while pending:
                    finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                    for f in finished:
                        collect(f.result())
            except BaseException:  # Ctrl-C, SIGTERM, a broken worker: no worker keeps running
                stop_pool(pool)
                raise
    if errors:
        first = min(errors)
        raise errors[first]
    return [r for r in results if r is not None]


# --- building variants -----------------------------------------------------------------


def param_variants(scene: Scene, grid: Sequence[Mapping[str, Any]]) -> list[Scene]:
    """``scene`` with its model parameters changed as each mapping of ``grid`` says.

    For a scene that derives alpha from a material, changing ``rest_length_um``
    or ``dt_s`` (and not ``alpha``) derives alpha again by the paper's formula.
    Raises ``KeyError`` for an unknown parameter name and
    :class:`~sim_core.errors.ParamError` (field, expected) for a value the model does not accept.
    """
    out = []
    for changes in grid:
        unknown = [k for k in changes if k not in PARAM_NAMES]
        if unknown:
            raise KeyError(unknown[0])
        values = dict(changes)
        if scene.material is not None and "alpha" not in values and {"rest_length_um", "dt_s"} & set(values):
            values["alpha"] = scene.material.alpha(
                values.get("rest_length_um", scene.params.rest_length_um),
                values.get("dt_s", scene.params.dt_s),
            )
        params: ModelParams = scene.params.with_changes(**values)
        out.append(scene.with_params(params))
    return out
