"""The compiled time step around a relaxation: path advance and stop rules (numba).

Each helper does, statement for statement, what :class:`sim_core.model.push.PushRun`
and :class:`sim_core.model.path.StressPath` do in Python, with the same
floating-point operations in the same order, so a compiled whole push ends
where the stepped one ends, to the last bit. The whole-push loops themselves sit
beside each relaxation (:func:`.sweep_kernel.sweep_push`, :func:`.net_kernel.net_push`).

numba's disk cache tracks the source of the file a function is defined in, not
of the files it calls: the whole pushes are compiled with
:func:`.kernel._jit_depending` on this file, so an edit here compiles them again.
"""

from __future__ import annotations

import math

import numpy as np

from .kernel import _jit

DIVERGED_UM = 1e12
"""The same limit as :data:`sim_core.model.push.DIVERGED_UM` (a test holds them equal)."""


@_jit
def advance_paths(
    positions: np.ndarray,
    stress: np.ndarray,
    offsets: np.ndarray,
    way_x: np.ndarray,
    way_y: np.ndarray,
    cum: np.ndarray,
    known: np.ndarray,
    arc: np.ndarray,
    step_length: float,
    n: int,
) -> None:
    """Move every stress point along its path for time step ``n`` (``StressPath.advance``)."""
    for k in range(stress.shape[0]):
        a = offsets[k]
        b = offsets[k + 1]
        # available_um: the waypoints known before step n (bisect_left(known_after, n) - 1).
        m = a + np.searchsorted(known[a:b], n) - 1
        limit = cum[m]
        walked = arc[k] + step_length
        # Python's min(walked, limit) keeps the first of two equal values.
        arc[k] = limit if limit < walked else walked
        s = stress[k]
        if arc[k] >= cum[b - 1]:
            positions[s, 0] = way_x[b - 1]
            positions[s, 1] = way_y[b - 1]
        else:
            j = a + np.searchsorted(cum[a:b], arc[k], side="right") - 1
            t = (arc[k] - cum[j]) / (cum[j + 1] - cum[j])
            positions[s, 0] = way_x[j] + (way_x[j + 1] - way_x[j]) * t
            positions[s, 1] = way_y[j] + (way_y[j + 1] - way_y[j]) * t


@_jit
def largest_move(positions: np.ndarray, before: np.ndarray) -> float:
    """The largest distance a point moved, um; NaN when any move is NaN (as NumPy's max)."""
    worst = 0.0
    for i in range(positions.shape[0]):
        dx = positions[i, 0] - before[i, 0]
        dy = positions[i, 1] - before[i, 1]
        sq = dx * dx + dy * dy
        if sq != sq:
            return math.nan
        if sq > worst:
            worst = sq
    return math.sqrt(worst)


@_jit
def diverged(positions: np.ndarray, move: float) -> bool:
    """True when the move or any coordinate is beyond :data:`DIVERGED_UM` or not finite."""
    if not move <= DIVERGED_UM:
        return True
    for i in range(positions.shape[0]):
        if not abs(positions[i, 0]) <= DIVERGED_UM or not abs(positions[i, 1]) <= DIVERGED_UM:
            return True
    return False


@_jit
def within_threshold(
    positions: np.ndarray,
    rest_um: np.ndarray,
    robot_start: np.ndarray,
    robot_stop: np.ndarray,
    threshold: float,
) -> bool:
    """True when no spring of the robots is beyond its deadband (``max_stretch_excess <= 0``)."""
    for r in range(robot_start.shape[0]):
        for i in range(robot_start[r], robot_stop[r] - 1):
            dx = positions[i + 1, 0] - positions[i, 0]
            dy = positions[i + 1, 1] - positions[i, 1]
            rest = rest_um[i]
            if math.sqrt(dx * dx + dy * dy) - rest - threshold * rest > 0:
                return False
    return True


@_jit
def path_finished(
    offsets: np.ndarray,
    cum: np.ndarray,
    known: np.ndarray,
    arc: np.ndarray,
    released: bool,
    release_step: int,
    n: int,
) -> bool:
    """True after step ``n`` when released and every point is at its last waypoint, none pending."""
    if not (released and release_step < n):
        return False
    for k in range(arc.shape[0]):
        last = offsets[k + 1] - 1
        if not (arc[k] >= cum[last] and known[last] < n):
            return False
    return True


@_jit
def end_of_step(
    positions: np.ndarray,
    before: np.ndarray,
    n: int,
    offsets: np.ndarray,
    cum: np.ndarray,
    known: np.ndarray,
    arc: np.ndarray,
    robot_start: np.ndarray,
    robot_stop: np.ndarray,
    rest_um: np.ndarray,
    threshold: float,
    tolerance: float,
    released: bool,
    release_step: int,
    max_steps: int,
) -> tuple[int, float]:
    """The stop code after step ``n`` (0: go on; see :mod:`.loop`) and the step's largest move, um.

    A diverged step puts ``before`` back, as ``PushRun.step`` does."""
    move = largest_move(positions, before)
    if diverged(positions, move):
        positions[:, :] = before
        return 4, 0.0
    if path_finished(offsets, cum, known, arc, released, release_step, n):
        if within_threshold(positions, rest_um, robot_start, robot_stop, threshold):
            return 1, move
        if move <= tolerance:
            return 2, move
    if n >= max_steps:
        return 3, move
    return 0, move
