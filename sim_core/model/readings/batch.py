"""Many variants of one push as plain arrays, for the compiled batched push.

Variants that share a robot, its pins, the stress points and the waypoints but differ in model
numbers (alpha, threshold, sub-steps, speed and dt through the step length, the step limit, the
tolerance) run in one compiled call (:mod:`.net_batch_kernel`, :mod:`.sweep_batch_kernel`): the
positions as a (V, P, 2) array, one stop rule per variant, each variant ending on its own.
:class:`PushBatch` holds what differs per variant as arrays with a leading variant axis and
what they share once. This module imports no numba.

The plan's rows are shared; its deadbands (``threshold * rest``) are made per variant by
:func:`variant_limits` with the same multiplication the plan builders use, so each variant's
limits are the bits its own plan would hold.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .loop import PushLoop


@dataclass
class PushBatch:
    """V variants of one push (um, time steps); ``arc`` is updated by the kernel.

    Attributes:
        alpha: (V,) float64 relaxation factor per variant.
        substeps: (V,) int64 sub-steps per time step per variant.
        threshold: (V,) float64 deadband fraction per variant (stop rule and plan limits).
        tolerance_um: (V,) float64 the fixed-point rule's largest move per variant, um.
        step_length_um: (V,) float64 arc length walked per time step per variant, um.
        max_steps: (V,) int64 time-step limit per variant.
        way_x, way_y, cum: (V, W) float64 each variant's waypoints and arc lengths, um.
        arc: (V, S) float64 arc length walked along each path, um (in and out).
        loop: the shared part: stress points, path offsets, waypoint times, robots, rest lengths,
            release (its per-variant fields are those of the first variant and are not read).
    """

    alpha: np.ndarray
    substeps: np.ndarray
    threshold: np.ndarray
    tolerance_um: np.ndarray
    step_length_um: np.ndarray
    max_steps: np.ndarray
    way_x: np.ndarray
    way_y: np.ndarray
    cum: np.ndarray
    arc: np.ndarray
    loop: PushLoop

    def __len__(self) -> int:
        return len(self.alpha)

    def rows(self, keep: np.ndarray) -> PushBatch:
        """The variants ``keep`` (indices) as a batch of their own (copies)."""
        return PushBatch(
            alpha=self.alpha[keep],
            substeps=self.substeps[keep],
            threshold=self.threshold[keep],
            tolerance_um=self.tolerance_um[keep],
            step_length_um=self.step_length_um[keep],
            max_steps=self.max_steps[keep],
            way_x=np.ascontiguousarray(self.way_x[keep]),
            way_y=np.ascontiguousarray(self.way_y[keep]),
            cum=np.ascontiguousarray(self.cum[keep]),
            arc=np.ascontiguousarray(self.arc[keep]),
            loop=self.loop,
        )


def variant_limits(threshold: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """(V, n) deadbands ``threshold[v] * rest`` (um): per element the product the plan builders
    compute, ``threshold * rest``, so the bits equal those of each variant's own plan."""
    return np.ascontiguousarray(threshold[:, None] * rest[None, :])


def shared_args(loop: PushLoop) -> tuple[Any, ...]:
    """What every variant shares, in the batched kernels' argument order."""
    return (
        loop.stress,
        loop.offsets,
        loop.known,
        loop.robot_start,
        loop.robot_stop,
        loop.rest_um,
        bool(loop.released),
        int(loop.release_step),
    )


def variant_args(batch: PushBatch) -> tuple[Any, ...]:
    """What differs per variant (besides the positions and the plan's limits), in argument order."""
    return (
        batch.alpha,
        batch.substeps,
        batch.way_x,
        batch.way_y,
        batch.cum,
        batch.arc,
        batch.step_length_um,
        batch.threshold,
        batch.tolerance_um,
        batch.max_steps,
    )


def check_positions(positions: np.ndarray, batch: PushBatch) -> None:
    """TypeError unless ``positions`` is a writable C-contiguous float64 (V, P, 2) array of the batch."""
    if positions.dtype != np.float64 or not positions.flags.c_contiguous or not positions.flags.writeable:
        raise TypeError("a batched push needs the positions as a writable C-contiguous float64 array")
    if positions.ndim != 3 or positions.shape[0] != len(batch) or positions.shape[2] != 2:
        raise ValueError(f"expected positions of shape ({len(batch)}, P, 2), got {positions.shape}")


BatchPush = Callable[[np.ndarray, Any, PushBatch], tuple[np.ndarray, np.ndarray]]
"""A compiled batched push: ``(positions (V, P, 2), plan, batch)`` runs every variant's push from
time step 1 to its own end, updating ``positions`` and ``batch.arc`` in place; returns
``(steps, codes)``, (V,) int64 each (codes as a whole push's, :mod:`.loop`)."""


def tiny_batch(loop: PushLoop, variants: Sequence[tuple[float, int, float]]) -> PushBatch:
    """A batch over ``loop`` with ``(alpha, substeps, threshold)`` per variant and the loop's other
    numbers (the kernels' warm-up and cache check use it)."""
    v = len(variants)
    return PushBatch(
        alpha=np.array([a for a, _, _ in variants], dtype=np.float64),
        substeps=np.array([n for _, n, _ in variants], dtype=np.int64),
        threshold=np.array([t for _, _, t in variants], dtype=np.float64),
        tolerance_um=np.full(v, loop.tolerance_um),
        step_length_um=np.full(v, loop.step_length_um),
        max_steps=np.full(v, loop.max_steps, dtype=np.int64),
        way_x=np.tile(loop.way_x, (v, 1)),
        way_y=np.tile(loop.way_y, (v, 1)),
        cum=np.tile(loop.cum, (v, 1)),
        arc=np.tile(loop.arc, (v, 1)),
        loop=loop,
    )
