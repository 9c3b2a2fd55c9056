"""The relaxation sweep shared by the ``follow`` and ``two-sided`` readings (:mod:`.follow`,
:mod:`.two_sided`): their plan and its plain-Python reference kernel.

A sweep plan lists, in update order, every free point with the neighbour it
is pulled toward (its *inner* neighbour, on the side of its stress point) and,
for the two-sided reading, its *outer* neighbour. Points are ordered outward
from their stress point, so each point sees its inner neighbour already
updated in the same sub-step (Gauss-Seidel), as in the paper's pseudocode.

Under ``follow`` a stretch of chain that ends, away from its stress point,
at an *anchor* (a pinned point, or the boundary with another stress point's
region) is also swept back inward from the anchor in each sub-step: every
point of it is pulled toward its outer neighbour. Without that return sweep
nothing would ever shorten the springs near the anchor, and a robot held by
a pin or driven at both ends (the letter U) would tear. The return rows are
ordinary plan rows (their "inner" field names the neighbour they pull
toward), appended after the outward rows, so every kernel runs them as is.

One pull moves point ``p`` toward neighbour ``q`` by ``alpha * (d - l)``
along ``q - p``, where ``d`` is their distance and ``l`` the spring's rest
length, and only when ``d - l > threshold * l`` (the deadband; a slack or
compressed spring never pushes).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim_core.model.chain import ChainState, RobotSlice


@dataclass(frozen=True)
class SweepPlan:
    """Update order for one push (arrays of equal length, one row per update).

    The outward rows come first, one per free point. Under ``follow``, the
    return rows from anchors (see the module docstring) follow them: there a
    point appears a second time, ``inner`` names the neighbour it is pulled
    toward (away from the stress point) and ``outer`` is -1.

    Attributes:
        point: flat index of the point updated.
        inner: flat index of the neighbour the point is pulled toward (toward
            the stress point in an outward row).
        outer: flat index of the neighbour away from it, -1 at a robot's end
            and in return rows.
        rest_inner: rest length of spring (point, inner), um.
        rest_outer: rest length of spring (point, outer), um (0 where none).
        limit_inner: ``threshold * rest_inner``, um: the deadband.
        limit_outer: ``threshold * rest_outer``, um.
        two_sided: True for the two-sided reading: every outward row is also pulled
            back toward its ``outer`` neighbour; False (follow): ``outer`` is not read.
    """

    point: np.ndarray
    inner: np.ndarray
    outer: np.ndarray
    rest_inner: np.ndarray
    rest_outer: np.ndarray
    limit_inner: np.ndarray
    limit_outer: np.ndarray
    two_sided: bool = False

    def __len__(self) -> int:
        return len(self.point)


def stress_regions(start: int, stop: int, stress: Sequence[int]) -> list[tuple[int, int, int]]:
    """``(s, lo, hi)`` for each stress point ``s`` of the chain ``start .. stop - 1``.

    ``s`` owns the points ``lo .. hi`` (inclusive): those nearer to it, counted
    in points along the chain, than to any other of ``stress``; a point midway
    between two stress points belongs to the lower-index one, so the choice is
    deterministic. The sweep, the roles and the planner all split a chain this
    way. ``stress`` outside the chain is ignored.
    """
    own = sorted(s for s in stress if start <= s < stop)
    regions = []
    for k, s in enumerate(own):
        lo = start if k == 0 else (own[k - 1] + s) // 2 + 1
        hi = stop - 1 if k + 1 == len(own) else (s + own[k + 1]) // 2
        regions.append((s, lo, hi))
    return regions


def build_plan(
    state: ChainState, stress: Sequence[int], threshold: float, *, two_sided: bool = False
) -> tuple[SweepPlan, tuple[RobotSlice, ...]]:
    """Plan the sweep for stress points ``stress`` (flat indices).

    Each free point of a robot that holds at least one stress point is
    assigned to its nearest stress point (:func:`stress_regions`) and swept
    outward from it. Pinned points and stress points are never updated, but
    they are neighbours of the points beside them. Robots with no stress
    point are left out (nothing drives them). Under ``follow``
    (``two_sided=False``) the return sweeps from anchors described in the
    module docstring follow the outward rows. Returns the plan and the
    robots it covers.
    """
    # Each stress point's two sides are ranges (stress_regions); built with NumPy
    # because a live drag on 10,000 points plans every mouse press.
    point_parts: list[np.ndarray] = []
    inner_parts: list[np.ndarray] = []
    outer_parts: list[np.ndarray] = []
    back_parts: list[tuple[np.ndarray, np.ndarray]] = []
    involved: list[RobotSlice] = []
    for robot in state.robots:
        regions = stress_regions(robot.start, robot.stop, stress)
        if not regions:
            continue
        involved.append(robot)
        for s, lo, hi in regions:
            for direction, side in ((1, np.arange(s + 1, hi + 1)), (-1, np.arange(s - 1, lo - 1, -1))):
                if not two_sided:
                    back_parts.extend(_return_sweeps(state, side, direction, robot))
                side = side[~state.pinned[side]]
                outer = side + direction
                outer[(outer < robot.start) | (outer >= robot.stop)] = -1
                point_parts.append(side)
                inner_parts.append(side - direction)
                outer_parts.append(outer)
    for back, toward in back_parts:
        # A return row pulls its point toward its outer neighbour, which it names as
        # "inner" (the neighbour pulled toward); it has no second pull.
        point_parts.append(back)
        inner_parts.append(toward)
        outer_parts.append(np.full(len(back), -1, dtype=np.int64))
    point = np.concatenate([np.zeros(0, dtype=np.int64), *point_parts]).astype(np.int64)
    inner = np.concatenate([np.zeros(0, dtype=np.int64), *inner_parts]).astype(np.int64)
    outer = np.concatenate([np.zeros(0, dtype=np.int64), *outer_parts]).astype(np.int64)
    # Spring (i, i + 1) has rest length rest_um[i]; no outer neighbour: rest 0.
    rest_inner = state.rest_um[np.minimum(point, inner)].astype(np.float64)
    has_outer = outer >= 0
    rest_outer = np.where(has_outer, state.rest_um[np.minimum(point, np.where(has_outer, outer, point))], 0.0)
    plan = SweepPlan(
        point=point,
        inner=inner,
        outer=outer,
        rest_inner=rest_inner,
        rest_outer=rest_outer,
        limit_inner=threshold * rest_inner,
        limit_outer=threshold * rest_outer,
        two_sided=two_sided,
    )
    return plan, tuple(involved)


def _return_sweeps(
    state: ChainState, side: np.ndarray, direction: int, robot: RobotSlice
) -> list[tuple[np.ndarray, np.ndarray]]:
    """Return sweeps (points, the neighbour each pulls toward) for one side of a stress point.

    ``side`` lists the side's points outward from the stress point, pins
    included. Each run of free points that ends at an anchor (a pin on the
    side, or the first point beyond the side when that is still on the robot:
    another stress point or its region) is swept back from the anchor.
    """
    if len(side) == 0:
        return []
    sweeps: list[tuple[np.ndarray, np.ndarray]] = []
    beyond = int(side[-1]) + direction
    ends = [int(k) for k in np.flatnonzero(state.pinned[side])]
    if robot.start <= beyond < robot.stop:
        ends.append(len(side))
    begin = 0
    for end in ends:
        run = side[begin:end]
        if len(run):
            back = run[::-1].astype(np.int64)
            sweeps.append((back, back + direction))
        begin = end + 1
    return sweeps


SWEEP_COMPILED_FROM_VISITS = 2_200_000
"""Estimated visits from which ``--engine auto`` compiles a sweep reading (``follow``,
``two-sided``), whose plain kernel (:func:`relax_plain`) visits one point at a time in
Python: ``bench/bench_engine_auto.py --cpu --reading follow`` (whole replays of 100 to
4,000 points, CPU times, load 12-14) fitted 0.94 s + 0.83 us per estimated visit plain
against 2.38 s + 0.18 us compiled: the crossover at 2.2 million."""


def relax_plain(positions: np.ndarray, plan: SweepPlan, alpha: float, substeps: int) -> None:
    """Run ``substeps`` sub-steps of ``plan`` (every row in order), updating ``positions`` (P, 2, um)
    in place; a two-sided plan (``plan.two_sided``) also pulls each row toward its outer neighbour.

    This is the reference implementation every faster kernel is tested
    against. It works on Python floats (faster than indexing NumPy scalars)
    and writes the result back once at the end.
    """
    if len(plan) == 0:
        return
    x = positions[:, 0].tolist()
    y = positions[:, 1].tolist()
    rows = list(
        zip(
            plan.point.tolist(),
            plan.inner.tolist(),
            plan.outer.tolist(),
            plan.rest_inner.tolist(),
            plan.limit_inner.tolist(),
            plan.rest_outer.tolist(),
            plan.limit_outer.tolist(),
        )
    )
    sqrt = math.sqrt
    two_sided = bool(plan.two_sided)
    for _ in range(substeps):
        for p, q, o, lq, limq, lo, limo in rows:
            px = x[p]
            py = y[p]
            dx = x[q] - px
            dy = y[q] - py
            d = sqrt(dx * dx + dy * dy)
            s = d - lq
            if s > limq:
                f = alpha * s / d
                px = px + f * dx
                py = py + f * dy
            if two_sided and o >= 0:
                dx = x[o] - px
                dy = y[o] - py
                d = sqrt(dx * dx + dy * dy)
                s = d - lo
                if s > limo:
                    f = alpha * s / d
                    px = px + f * dx
                    py = py + f * dy
            x[p] = px
            y[p] = py
    positions[:, 0] = x
    positions[:, 1] = y
