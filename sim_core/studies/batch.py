"""Batch runs: many independent variants of a scene, spread over the CPU cores, batched.

A *variant* is a whole scene (its own parameters and pushes); variants never
share state, so they can run in any order on any core. :func:`run_variants`
cuts the list into chunks, runs them in worker processes and returns one
:class:`VariantResult` per variant **in input order**; each variant is run by
exactly the code of :func:`sim_core.model.runner.run_scene`, so its result is
bit-identical to a direct run whatever the scheduling.

Variants of one scene that differ only in model numbers run batched
(:func:`run_scene_variants`, :mod:`sim_core.model.batch_run`): one compiled call per push over
all of them (NumPy under the plain engine for ``net``), bit-identical per variant to
``run_scene``; the others, and readings without a NumPy batch under the plain engine, run one at
a time.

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
from sim_core.model.batch_run import run_scene_batch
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
    results = run_scene_variants([scene for _, scene in items], engine=engine)
    return [_renumbered(r, index) for (index, _), r in zip(items, results)]


def _renumbered(item: VariantResult | VariantError, index: int) -> VariantResult | VariantError:
    if isinstance(item, VariantError):
        return VariantError(index, item.error)
    return VariantResult(index=index, final=item.final, steps=item.steps, reasons=item.reasons)


def run_scene_variants(
    scenes: Sequence[Scene], *, engine: str = "auto"
) -> list[VariantResult | VariantError]:
    """Run every scene of ``scenes`` in this process; per scene (``index`` its place in the list)
    its :class:`VariantResult`, or a :class:`VariantError` where a push cannot start.

    Scenes that share their robots and pushes (the same objects, as :func:`param_variants` makes
    them), the reading and the rest length run batched (:func:`sim_core.model.batch_run.run_scene_batch`);
    the rest, and all of them where no batched push exists (no numba; plain but for ``net``), run
    one at a time. Either way each result is bit-identical to :func:`run_variant` on that scene.
    """
    groups: dict[tuple[int, int, str, float], list[int]] = {}
    for k, scene in enumerate(scenes):
        key = (id(scene.robots), id(scene.pushes), scene.params.reading, scene.params.rest_length_um)
        groups.setdefault(key, []).append(k)
    out: list[VariantResult | VariantError | None] = [None] * len(scenes)
    for members in groups.values():
        base = scenes[members[0]]
        params = [scenes[k].params for k in members]
        batched = run_scene_batch(base, params, engine) if len(members) > 1 else None
        if batched is None:
            for k in members:
                try:
                    out[k] = run_variant(scenes[k], k, engine)
                except InputError as err:
                    out[k] = VariantError(k, err)
            continue
        robots = base.initial_state().robots
        for k, got in zip(members, batched):
            if isinstance(got, InputError):
                out[k] = VariantError(k, got)
            else:
                final = {r.name: got.final[r.start : r.stop].copy() for r in robots}
                out[k] = VariantResult(index=k, final=final, steps=got.steps, reasons=got.reasons)
    return [r for r in out if r is not None]


def warm_up_batched(params: ModelParams, engine: str = "auto") -> None:
    """Load (or compile) the batched push of ``params``' reading now, if ``engine`` gives one: a
    parent calls it before forking workers, which then inherit it instead of loading it each."""
    from sim_core.model.readings.registry import ChainReading, get

    reading = get(params.reading)
    if not isinstance(reading, ChainReading) or reading.compiled_batch is None:
        return
    if reading.batch_push(engine) is not None:
        from sim_core.model.readings.registry import compiled_module

        module = compiled_module(reading.compiled_batch)
        if module is not None:
            module.warm_up()


def run_param_variants(
    scene: Scene, grid: Sequence[Mapping[str, Any]], *, engine: str = "auto"
) -> list[VariantResult]:
    """``scene`` under each parameter set of ``grid`` (mappings of :data:`PARAM_NAMES` to values,
    as :func:`param_variants` takes them), run in this process; results in grid order.

    The entry point for studies that evaluate many candidates of one scene (a sweep's chunk, a
    fit's grid, a planner's candidates): variants that change only model numbers (alpha,
    threshold, substeps, speed_um_per_s, dt_s, max_steps, tolerance_um) run batched, one compiled
    call per push, each bit-identical to ``run_scene`` on that variant; changing ``reading`` or
    ``rest_length_um`` splits the batch by value. Raises ``KeyError`` / ``ParamError`` as
    :func:`param_variants` does, and the :class:`InputError` of the first variant whose push
    cannot start.
    """
    results = run_scene_variants(param_variants(scene, grid), engine=engine)
    for item in results:
        if isinstance(item, VariantError):
            raise item.error
    return [r for r in results if isinstance(r, VariantResult)]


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
        _run_in_pool(indexed, workers, engine, collect)
    if errors:
        first = min(errors)
        raise errors[first]
    return [r for r in results if r is not None]


def _run_in_pool(
    indexed: list[tuple[int, Scene]],
    workers: int,
    engine: str,
    collect: Callable[[list[VariantResult | VariantError]], None],
) -> None:
    """Run ``indexed`` (index, scene) in chunks on a pool of ``workers`` processes, handing each
    finished chunk to ``collect``; the kernels are loaded here first, so the workers fork with them."""
    if engine in ("auto", "compiled"):
        # Compile or load once here, before the workers fork, not once per worker.
        from sim_core.model.readings import registry as engines

        engines.warm_up()
        # And the batched push of each reading the scenes use (one scene's parameters each).
        for params in {s.params.reading: s.params for _, s in indexed}.values():
            warm_up_batched(params, engine)
    total = len(indexed)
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
