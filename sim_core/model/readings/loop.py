"""A push's time-step loop as plain arrays, for the compiled whole push.

:class:`sim_core.model.push.PushRun` steps a push in Python, one call per time
step. The compiled whole push (:mod:`.loop_kernel`, and the ``*_push`` functions
of :mod:`.sweep_kernel` and :mod:`.net_kernel`) runs many time steps in one
call; it needs the stress paths, the robots the stop rule looks at and the stop
rule's numbers as flat arrays, which :class:`PushLoop` holds. This module imports
no numba: the push builds a loop whatever engine it runs.

Stop codes returned by a whole push: :data:`RUNNING` (the call's step or frame
budget ran out first) or ``1 + REASONS.index(reason)``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

RUNNING = 0
"""The call returned before the push ended (its step or frame budget was used up)."""

REASONS = ("within_threshold", "fixed_point", "step_limit", "diverged")
"""The push's stop reasons by code: code ``c > 0`` is ``REASONS[c - 1]``."""


class PathLike(Protocol):
    """What the loop reads of a stress path (:class:`sim_core.model.path.StressPath`)."""

    points: list[tuple[float, float]]
    known_after: list[int]
    cum: list[float]
    arc_um: float


@dataclass
class PushLoop:
    """One push's loop as arrays (um, time steps); ``arc`` is updated by the kernel.

    Attributes:
        stress: (S,) int64 flat indices of the stress points.
        offsets: (S + 1,) int64: path ``k``'s waypoints are rows ``offsets[k] .. offsets[k + 1] - 1``.
        way_x, way_y: (W,) float64 waypoint coordinates, um (each path's start first).
        cum: (W,) float64 arc length from the path's start to each waypoint, um.
        known: (W,) int64 the time step after which each waypoint is usable.
        arc: (S,) float64 arc length walked so far along each path, um (in and out).
        step_length_um: arc length a stress point walks per time step, um.
        robot_start, robot_stop: (R,) int64 the robots whose springs the deadband rule checks.
        rest_um: (P,) float64 rest lengths of the springs (i, i + 1), um.
        threshold: the deadband as a fraction of the rest length.
        tolerance_um: the fixed-point rule's largest move, um.
        released: True once the path is complete (a scene's push always is).
        release_step: the time step at which it was released.
        max_steps: the push's time-step limit.
    """

    stress: np.ndarray
    offsets: np.ndarray
    way_x: np.ndarray
    way_y: np.ndarray
    cum: np.ndarray
    known: np.ndarray
    arc: np.ndarray
    step_length_um: float
    robot_start: np.ndarray
    robot_stop: np.ndarray
    rest_um: np.ndarray
    threshold: float
    tolerance_um: float
    released: bool
    release_step: int
    max_steps: int

    def args(self) -> tuple[Any, ...]:
        """The loop's arguments of a compiled whole push, in their one type signature."""
        return (
            self.stress,
            self.offsets,
            self.way_x,
            self.way_y,
            self.cum,
            self.known,
            self.arc,
            float(self.step_length_um),
            self.robot_start,
            self.robot_stop,
            self.rest_um,
            float(self.threshold),
            float(self.tolerance_um),
            bool(self.released),
            int(self.release_step),
            int(self.max_steps),
        )


def push_loop(
    stress: Sequence[int],
    paths: Sequence[PathLike],
    robots: Sequence[tuple[int, int]],
    rest_um: np.ndarray,
    *,
    step_length_um: float,
    threshold: float,
    tolerance_um: float,
    released: bool,
    release_step: int,
    max_steps: int,
) -> PushLoop:
    """The loop of a push with stress points ``stress`` walking ``paths``; ``robots`` are
    ``(start, stop)`` flat ranges of the robots the deadband rule checks."""
    i64, f64 = np.int64, np.float64
    lengths = [len(p.points) for p in paths]
    flat = [xy for p in paths for xy in p.points]
    return PushLoop(
        stress=np.asarray(stress, dtype=i64).reshape(-1),
        offsets=np.concatenate(([0], np.cumsum(lengths))).astype(i64),
        way_x=np.array([x for x, _ in flat], dtype=f64),
        way_y=np.array([y for _, y in flat], dtype=f64),
        cum=np.array([c for p in paths for c in p.cum], dtype=f64),
        known=np.array([k for p in paths for k in p.known_after], dtype=i64),
        arc=np.array([p.arc_um for p in paths], dtype=f64),
        step_length_um=float(step_length_um),
        robot_start=np.array([a for a, _ in robots], dtype=i64),
        robot_stop=np.array([b for _, b in robots], dtype=i64),
        rest_um=np.ascontiguousarray(rest_um, dtype=f64),
        threshold=float(threshold),
        tolerance_um=float(tolerance_um),
        released=bool(released),
        release_step=int(release_step),
        max_steps=int(max_steps),
    )


WholePush = Callable[[np.ndarray, Any, float, int, PushLoop, int, int, np.ndarray], tuple[int, int, float]]
"""A compiled whole push: ``(positions, plan, alpha, substeps, loop, steps, step_cap, frames)``
runs time steps ``steps + 1 ..`` (at most ``step_cap`` of them, and at most ``len(frames)``
when ``frames`` (F, P, 2) has rows, each filled with the positions after its step), updating
``positions`` and ``loop.arc`` in place; returns ``(steps now, stop code, largest move of the
last step, um)``."""


def tiny_loop(positions: np.ndarray, stress: int, rest_um: np.ndarray) -> PushLoop:
    """A loop in the canonical argument types, for the kernels' warm-up and cache check: stress
    point ``stress`` walks 1 um along x from where it is, the whole chain checked."""
    from sim_core.model.path import StressPath

    path = StressPath(positions[stress], 2.5)
    path.add((float(positions[stress, 0]) + 1.0, float(positions[stress, 1])))
    return push_loop(
        [stress],
        [path],
        [(0, len(positions))],
        rest_um,
        step_length_um=2.5,
        threshold=0.05,
        tolerance_um=1e-9,
        released=True,
        release_step=0,
        max_steps=3,
    )
