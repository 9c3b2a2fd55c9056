"""The compiled kernel (numba) of the ``net`` reading: the same Jacobi sub-steps as
:func:`sim_core.model.readings.net.relax_net_plain`, fast and bit-identical.

Imported only when the net reading's compiled engine is asked for, so importing
sim_core never needs numba. Caching on disk: see :mod:`sim_core.model.readings.kernel`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from . import loop_kernel
from .kernel import _jit, _jit_depending, numba, on_float64
from .loop import PushLoop, tiny_loop
from .loop_kernel import advance_paths, end_of_step
from .net import NetPlan


@_jit
def _check_indices(point: np.ndarray, left: np.ndarray, right: np.ndarray, n_points: int) -> None:
    # Once per call, before the sub-steps index positions unsigned (no bounds check, no wrap-around):
    # a plan row naming a point outside the array is an IndexError, not a write into other memory.
    for k in range(point.shape[0]):
        if not (0 <= point[k] < n_points and -1 <= left[k] < n_points and -1 <= right[k] < n_points):
            raise IndexError("net plan refers to a point outside the positions array")


@_jit
def _net_sweep(
    positions: np.ndarray,
    point: np.ndarray,
    left: np.ndarray,
    right: np.ndarray,
    rest_left: np.ndarray,
    limit_left: np.ndarray,
    rest_right: np.ndarray,
    limit_right: np.ndarray,
    alpha: float,
    substeps: int,
) -> None:
    # Statement for statement the loop body of sim_core.model.readings.net.relax_net_plain: every pull
    # reads the sub-step's starting positions, the moves are written after all pulls.
    n = point.shape[0]
    _check_indices(point, left, right, positions.shape[0])
    _net_substeps(
        positions, point, left, right, rest_left, limit_left, rest_right, limit_right, alpha, substeps,
        np.empty(n), np.empty(n),
    )


@_jit
def _net_substeps(
    positions: np.ndarray,
    point: np.ndarray,
    left: np.ndarray,
    right: np.ndarray,
    rest_left: np.ndarray,
    limit_left: np.ndarray,
    rest_right: np.ndarray,
    limit_right: np.ndarray,
    alpha: float,
    substeps: int,
    new_x: np.ndarray,
    new_y: np.ndarray,
) -> None:
    # The sub-steps of _net_sweep once its indices are checked; new_x, new_y: (n,) scratch.
    n = point.shape[0]
    for _ in range(substeps):
        for k in range(n):
            # Unsigned: indices were checked, so no negative-index wrap-around per access.
            p = np.uint64(point[k])
            px = positions[p, 0]
            py = positions[p, 1]
            fx = 0.0
            fy = 0.0
            a = left[k]
            if a >= 0:
                dx = positions[np.uint64(a), 0] - px
                dy = positions[np.uint64(a), 1] - py
                d = math.sqrt(dx * dx + dy * dy)
                s = d - rest_left[k]
                if s > limit_left[k]:
                    f = s / d
                    fx = fx + f * dx
                    fy = fy + f * dy
            b = right[k]
            if b >= 0:
                dx = positions[np.uint64(b), 0] - px
                dy = positions[np.uint64(b), 1] - py
                d = math.sqrt(dx * dx + dy * dy)
                s = d - rest_right[k]
                if s > limit_right[k]:
                    f = s / d
                    fx = fx + f * dx
                    fy = fy + f * dy
            new_x[k] = px + alpha * fx
            new_y[k] = py + alpha * fy
        for k in range(n):
            p = np.uint64(point[k])
            positions[p, 0] = new_x[k]
            positions[p, 1] = new_y[k]


def relax_net_compiled(positions: np.ndarray, plan: NetPlan, alpha: float, substeps: int) -> None:
    """Run ``substeps`` net sub-steps of ``plan``, updating ``positions`` (P, 2, um) in place.

    Same contract and bit-identical results as :func:`sim_core.model.readings.net.relax_net_plain`.
    Arguments are normalised to one type signature (C-contiguous float64 positions, int64 /
    float64 plan arrays, Python scalars) so a single compiled specialisation serves every
    call and the on-disk cache always matches.
    """
    if len(plan) == 0:
        return
    on_float64(positions, lambda work: _net_sweep(*_net_args(work, plan, alpha, substeps)))


@_jit_depending(loop_kernel.__file__)
def _net_push(
    positions: np.ndarray,
    point: np.ndarray,
    left: np.ndarray,
    right: np.ndarray,
    rest_left: np.ndarray,
    limit_left: np.ndarray,
    rest_right: np.ndarray,
    limit_right: np.ndarray,
    alpha: float,
    substeps: int,
    stress: np.ndarray,
    offsets: np.ndarray,
    way_x: np.ndarray,
    way_y: np.ndarray,
    cum: np.ndarray,
    known: np.ndarray,
    arc: np.ndarray,
    step_length: float,
    robot_start: np.ndarray,
    robot_stop: np.ndarray,
    rest_um: np.ndarray,
    threshold: float,
    tolerance: float,
    released: bool,
    release_step: int,
    max_steps: int,
    steps: int,
    step_cap: int,
    frames: np.ndarray,
) -> tuple[int, int, float]:
    # PushRun.step, time step after time step: advance the paths, relax, the stop rules.
    n_rows = point.shape[0]
    _check_indices(point, left, right, positions.shape[0])
    new_x = np.empty(n_rows)
    new_y = np.empty(n_rows)
    before = np.empty_like(positions)
    n = steps
    move = 0.0
    while n - steps < step_cap and (frames.shape[0] == 0 or n - steps < frames.shape[0]):
        n += 1
        before[:, :] = positions
        advance_paths(positions, stress, offsets, way_x, way_y, cum, known, arc, step_length, n)
        _net_substeps(
            positions, point, left, right, rest_left, limit_left, rest_right, limit_right, alpha, substeps,
            new_x, new_y,
        )
        code, move = end_of_step(
            positions, before, n, offsets, cum, known, arc, robot_start, robot_stop, rest_um, threshold,
            tolerance, released, release_step, max_steps,
        )
        if code == 4:
            return n, code, move
        if frames.shape[0] > 0:
            frames[n - steps - 1, :, :] = positions
        if code != 0:
            return n, code, move
    return n, 0, move


def net_push(
    positions: np.ndarray, plan: NetPlan, alpha: float, substeps: int, loop: PushLoop, steps: int,
    step_cap: int, frames: np.ndarray,
) -> tuple[int, int, float]:
    """Run time steps ``steps + 1 ..`` of a net push in one call (a :data:`.loop.WholePush`).

    Bit-identical to as many calls of :meth:`sim_core.model.push.PushRun.step` with
    :func:`relax_net_compiled`; ``positions`` must be C-contiguous float64 (the push's own array is).
    """
    if positions.dtype != np.float64 or not positions.flags.c_contiguous or not positions.flags.writeable:
        raise TypeError("a whole push needs the positions as a writable C-contiguous float64 array")
    args = _net_args(positions, plan, alpha, substeps)
    return _net_push(*args, *loop.args(), int(steps), int(step_cap), frames)


def _net_args(positions: np.ndarray, plan: NetPlan, alpha: float, substeps: int) -> tuple[Any, ...]:
    """The arguments of ``_net_sweep``, in its one type signature (the on-disk cache key)."""
    return (
        positions,
        plan.point,
        plan.left,
        plan.right,
        plan.rest_left,
        plan.limit_left,
        plan.rest_right,
        plan.limit_right,
        float(alpha),
        int(substeps),
    )


def _tiny_plan() -> tuple[np.ndarray, NetPlan]:
    """A three-point chain, stress point 0, in the canonical argument types."""
    positions = np.array([[0.0, 1.0], [5.0, 0.0], [10.0, 0.0]])
    i64 = np.int64
    f64 = np.float64
    plan = NetPlan(
        point=np.array([1, 2], dtype=i64),
        left=np.array([0, 1], dtype=i64),
        right=np.array([2, -1], dtype=i64),
        rest_left=np.array([5.0, 5.0], dtype=f64),
        rest_right=np.array([5.0, 0.0], dtype=f64),
        limit_left=np.array([0.25, 0.25], dtype=f64),
        limit_right=np.array([0.25, 0.0], dtype=f64),
    )
    return positions, plan


def signatures() -> list[tuple[Any, tuple[object, ...]]]:
    """Each compiled function of this module with its one argument signature (the cache key)."""
    positions, plan = _tiny_plan()
    relax = _net_args(positions, plan, 0.5, 1)
    push = (*relax, *_tiny_loop(positions).args(), 0, 1, np.zeros((0, 3, 2)))
    return [
        (_net_sweep, tuple(numba.typeof(a) for a in relax)),
        (_net_push, tuple(numba.typeof(a) for a in push)),
    ]


def _tiny_loop(positions: np.ndarray) -> PushLoop:
    """The tiny chain's loop: its stress point 0 walks 1 um, the chain's rest lengths 5 um."""
    return tiny_loop(positions, 0, np.array([5.0, 5.0, np.nan]))


def warm_up() -> None:
    """Compile the net kernel, or load it from the disk cache, by running it on a tiny chain."""
    positions, plan = _tiny_plan()
    relax_net_compiled(positions, plan, 0.5, 1)
    net_push(positions, plan, 0.5, 1, _tiny_loop(positions), 0, 3, np.zeros((0, 3, 2)))
