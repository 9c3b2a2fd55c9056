"""The sweep readings' batched push (numba, ``follow`` and ``two-sided``): many variants of one
push in one compiled call.

Each variant runs exactly the compiled whole push of :mod:`.sweep_kernel` (``_sweep_push``,
called per variant from inside the compiled loop, with that variant's alpha, sub-steps,
deadbands, path and stop rule), so a variant's result is bit-identical to its own run, one at
a time. Imported only when the batched path is asked for
(:meth:`sim_core.model.readings.registry.ChainReading.batch_push`).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from . import loop_kernel, sweep_kernel
from .batch import PushBatch, check_positions, shared_args, tiny_batch, variant_args, variant_limits
from .kernel import _jit_depending, numba
from .sweep_kernel import _sweep_push, _tiny_loop, _tiny_plan
from .sweeps import SweepPlan


@_jit_depending(sweep_kernel.__file__, loop_kernel.__file__)
def _sweep_batch(
    positions: np.ndarray,
    point: np.ndarray,
    inner: np.ndarray,
    outer: np.ndarray,
    rest_inner: np.ndarray,
    limit_inner: np.ndarray,
    rest_outer: np.ndarray,
    limit_outer: np.ndarray,
    two_sided: bool,
    stress: np.ndarray,
    offsets: np.ndarray,
    known: np.ndarray,
    robot_start: np.ndarray,
    robot_stop: np.ndarray,
    rest_um: np.ndarray,
    released: bool,
    release_step: int,
    alpha: np.ndarray,
    substeps: np.ndarray,
    way_x: np.ndarray,
    way_y: np.ndarray,
    cum: np.ndarray,
    arc: np.ndarray,
    step_length: np.ndarray,
    threshold: np.ndarray,
    tolerance: np.ndarray,
    max_steps: np.ndarray,
    steps_out: np.ndarray,
    codes_out: np.ndarray,
) -> None:
    # One variant after the other, each the whole push from step 0 to its own end.
    no_frames = np.zeros((0, positions.shape[1], 2))
    for v in range(positions.shape[0]):
        n, code, _ = _sweep_push(
            positions[v], point, inner, outer, rest_inner, limit_inner[v], rest_outer, limit_outer[v],
            alpha[v], substeps[v], two_sided, stress, offsets, way_x[v], way_y[v], cum[v], known, arc[v],
            step_length[v], robot_start, robot_stop, rest_um, threshold[v], tolerance[v], released,
            release_step, max_steps[v], 0, max_steps[v], no_frames,
        )
        steps_out[v] = n
        codes_out[v] = code


def sweep_push_batch(
    positions: np.ndarray, plan: SweepPlan, batch: PushBatch
) -> tuple[np.ndarray, np.ndarray]:
    """Run every variant of ``batch`` (a :data:`.batch.BatchPush`): ``positions`` (V, P, 2) and
    ``batch.arc`` updated in place; returns (V,) steps and stop codes.

    The plan's limits are ignored: each variant's are ``batch.threshold[v] * rest``.
    """
    check_positions(positions, batch)
    steps = np.zeros(len(batch), dtype=np.int64)
    codes = np.zeros(len(batch), dtype=np.int64)
    _sweep_batch(*_batch_args(positions, plan, batch), steps, codes)
    return steps, codes


def _batch_args(positions: np.ndarray, plan: SweepPlan, batch: PushBatch) -> tuple[Any, ...]:
    """The arguments of ``_sweep_batch`` but the outputs, in its one type signature."""
    return (
        positions,
        plan.point,
        plan.inner,
        plan.outer,
        plan.rest_inner,
        variant_limits(batch.threshold, plan.rest_inner),
        plan.rest_outer,
        variant_limits(batch.threshold, plan.rest_outer),
        bool(plan.two_sided),
        *shared_args(batch.loop),
        *variant_args(batch),
    )


def _tiny() -> tuple[np.ndarray, SweepPlan, PushBatch]:
    """Two variants of the tiny chain of :mod:`.sweep_kernel`, in the canonical argument types."""
    positions, plan = _tiny_plan()
    batch = tiny_batch(_tiny_loop(positions), [(0.5, 1, 0.05), (0.25, 2, 0.1)])
    return np.stack([positions, positions]), plan, batch


def signatures() -> list[tuple[Any, tuple[object, ...]]]:
    """The compiled function of this module with its one argument signature (the cache key)."""
    positions, plan, batch = _tiny()
    out = np.zeros(2, dtype=np.int64)
    args = (*_batch_args(positions, plan, batch), out, out)
    return [(_sweep_batch, tuple(numba.typeof(a) for a in args))]


def warm_up() -> None:
    """Compile the batched sweep push, or load it from the disk cache, on the tiny chain."""
    positions, plan, batch = _tiny()
    sweep_push_batch(positions, plan, batch)
    follow = tiny_batch(batch.loop, [(0.5, 1, 0.05)] * 2)
    sweep_push_batch(positions.copy(), replace(plan, two_sided=False), follow)
