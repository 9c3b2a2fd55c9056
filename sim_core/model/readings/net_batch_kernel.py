"""The ``net`` reading's batched push (numba): many variants of one push in one compiled call.

Each variant runs exactly the compiled whole push of :mod:`.net_kernel` (``_net_push``, called
per variant from inside the compiled loop, with that variant's alpha, sub-steps, deadbands,
path and stop rule), so a variant's result is bit-identical to its own run, one at a time;
the Python work per variant and per time step of today's path is gone. Imported only when the
batched path is asked for (:meth:`sim_core.model.readings.registry.ChainReading.batch_push`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import loop_kernel, net_kernel
from .batch import PushBatch, check_positions, shared_args, tiny_batch, variant_args, variant_limits
from .kernel import _jit_depending, numba
from .net import NetPlan
from .net_kernel import _net_push, _tiny_loop, _tiny_plan


@_jit_depending(net_kernel.__file__, loop_kernel.__file__)
def _net_batch(
    positions: np.ndarray,
    point: np.ndarray,
    left: np.ndarray,
    right: np.ndarray,
    rest_left: np.ndarray,
    limit_left: np.ndarray,
    rest_right: np.ndarray,
    limit_right: np.ndarray,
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
        n, code, _ = _net_push(
            positions[v], point, left, right, rest_left, limit_left[v], rest_right, limit_right[v],
            alpha[v], substeps[v], stress, offsets, way_x[v], way_y[v], cum[v], known, arc[v],
            step_length[v], robot_start, robot_stop, rest_um, threshold[v], tolerance[v], released,
            release_step, max_steps[v], 0, max_steps[v], no_frames,
        )
        steps_out[v] = n
        codes_out[v] = code


def net_push_batch(positions: np.ndarray, plan: NetPlan, batch: PushBatch) -> tuple[np.ndarray, np.ndarray]:
    """Run every variant of ``batch`` (a :data:`.batch.BatchPush`): ``positions`` (V, P, 2) and
    ``batch.arc`` updated in place; returns (V,) steps and stop codes.

    The plan's limits are ignored: each variant's are ``batch.threshold[v] * rest``.
    """
    check_positions(positions, batch)
    return _run(positions, plan, batch)


def _run(positions: np.ndarray, plan: NetPlan, batch: PushBatch) -> tuple[np.ndarray, np.ndarray]:
    steps = np.zeros(len(batch), dtype=np.int64)
    codes = np.zeros(len(batch), dtype=np.int64)
    _net_batch(*_batch_args(positions, plan, batch), steps, codes)
    return steps, codes


def _batch_args(positions: np.ndarray, plan: NetPlan, batch: PushBatch) -> tuple[Any, ...]:
    """The arguments of ``_net_batch`` but the outputs, in its one type signature."""
    return (
        positions,
        plan.point,
        plan.left,
        plan.right,
        plan.rest_left,
        variant_limits(batch.threshold, plan.rest_left),
        plan.rest_right,
        variant_limits(batch.threshold, plan.rest_right),
        *shared_args(batch.loop),
        *variant_args(batch),
    )


def _tiny() -> tuple[np.ndarray, NetPlan, PushBatch]:
    """Two variants of the tiny chain of :mod:`.net_kernel`, in the canonical argument types."""
    positions, plan = _tiny_plan()
    batch = tiny_batch(_tiny_loop(positions), [(0.5, 1, 0.05), (0.25, 2, 0.1)])
    return np.stack([positions, positions]), plan, batch


def signatures() -> list[tuple[Any, tuple[object, ...]]]:
    """The compiled function of this module with its one argument signature (the cache key)."""
    positions, plan, batch = _tiny()
    out = np.zeros(2, dtype=np.int64)
    args = (*_batch_args(positions, plan, batch), out, out)
    return [(_net_batch, tuple(numba.typeof(a) for a in args))]


def warm_up() -> None:
    """Compile the batched net push, or load it from the disk cache, on the tiny chain."""
    positions, plan, batch = _tiny()
    net_push_batch(positions, plan, batch)
