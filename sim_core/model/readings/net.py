"""The ``net`` reading: every free point moves by the resultant of its two springs, all at once.

The paper writes the force on a point as the sum of its two springs' forces,
``F_i = F_(i-1,i) + F_(i+1,i)``, and its displacement over a step as
``r_i(dt) = c * dL_i * dt^2``, with the approximation that a point's position
barely changes within the step. Read that way, one sub-step is a Jacobi
update: take the positions at the start of the sub-step; every free point
(not a stress point, not pinned, on a robot that holds a stress point) adds,
for each of its springs stretched beyond the deadband (``d - l > threshold *
l``, tension only: a slack or compressed spring never pushes), the pull
``(d - l) * (unit vector toward that neighbour)``; then every free point
moves by ``alpha`` times its sum, from those same starting positions. No
update order, so no stress regions and no return sweeps: pins and several
stress points need nothing special.

Stability: on a straight chain the update multiplies the zig-zag mode (every
other point displaced the opposite way) by ``1 - 4 * alpha`` along the chain
and by ``1 - 4 * alpha * (d - l) / d`` across it, so for ``alpha > 0.5`` the
update overshoots and kinks grow from sub-step to sub-step. Along the chain
the tension-only deadband caps that growth (a spring that goes slack stops
pulling: the paper's scenes still end within the deadband at alpha 0.9);
across a taut chain (``d > 2.25 l`` at alpha 0.9) nothing caps it and the
coordinates run off to infinity (``tests/model/readings/test_net_reading_update_and_deadband.py``).
:class:`sim_core.model.params.ModelParams` refuses ``net`` with ``alpha > 0.5``
(:data:`NET_ALPHA_MAX`); ``N`` sub-steps at ``alpha`` are close to ``2N`` at
``alpha / 2`` (docs/model.md gives the measured distance), which is the way
to get the effect of a larger alpha.

A :class:`NetPlan` lists one row per free point with its two neighbours
(-1 where the robot ends). :func:`relax_net_plain` is the reference
implementation; the compiled kernel (:mod:`.net_kernel`, imported only when asked for) does
the same floating-point operations in the same order. The reading registers itself
(:data:`NET`) in :mod:`.registry`, which picks a kernel by engine name.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim_core.model.chain import ChainState, RobotSlice

from .registry import ChainReading, register

__all__ = ["NET", "NET_ALPHA_MAX", "NetPlan", "build_net_plan", "relax_net_plain"]

NET_ALPHA_MAX = 0.5
"""Largest alpha of the net reading (see the module docstring)."""


@dataclass(frozen=True)
class NetPlan:
    """The free points of one push and their springs (arrays of equal length, one row per point).

    Attributes:
        point: flat index of the free point.
        left: flat index of its neighbour ``point - 1``, -1 at a robot's first point.
        right: flat index of ``point + 1``, -1 at a robot's last point.
        rest_left, rest_right: rest lengths of those springs, um (0 where none).
        limit_left, limit_right: ``threshold * rest``, um: the deadbands.
    """

    point: np.ndarray
    left: np.ndarray
    right: np.ndarray
    rest_left: np.ndarray
    rest_right: np.ndarray
    limit_left: np.ndarray
    limit_right: np.ndarray

    def __len__(self) -> int:
        return len(self.point)


def build_net_plan(
    state: ChainState, stress: Sequence[int], threshold: float
) -> tuple[NetPlan, tuple[RobotSlice, ...]]:
    """The net plan for stress points ``stress`` (flat indices) and the robots it covers.

    Every point of a robot that holds a stress point is a row, except the
    stress points and the pinned points (they never move, but they pull
    their neighbours). Robots with no stress point are left out.
    """
    stress_set = {int(s) for s in stress}
    parts: list[np.ndarray] = []
    involved: list[RobotSlice] = []
    for robot in state.robots:
        if not any(robot.start <= s < robot.stop for s in stress_set):
            continue
        involved.append(robot)
        idx = np.arange(robot.start, robot.stop, dtype=np.int64)
        free = ~state.pinned[robot.start : robot.stop]
        free &= ~np.isin(idx, list(stress_set))
        parts.append(idx[free])
    point = np.concatenate([np.zeros(0, dtype=np.int64), *parts]).astype(np.int64)
    starts = np.array([r.start for r in state.robots], dtype=np.int64)
    stops = np.array([r.stop for r in state.robots], dtype=np.int64)
    owner = np.searchsorted(starts, point, side="right") - 1
    has_left = point > starts[owner] if len(point) else np.zeros(0, dtype=bool)
    has_right = point + 1 < stops[owner] if len(point) else np.zeros(0, dtype=bool)
    left = np.where(has_left, point - 1, -1).astype(np.int64)
    right = np.where(has_right, point + 1, -1).astype(np.int64)
    # Spring (i, i + 1) has rest length rest_um[i].
    rest_left = np.where(has_left, state.rest_um[np.maximum(point - 1, 0)], 0.0).astype(np.float64)
    rest_right = np.where(has_right, state.rest_um[point], 0.0).astype(np.float64)
    plan = NetPlan(
        point=point,
        left=left,
        right=right,
        rest_left=rest_left,
        rest_right=rest_right,
        limit_left=threshold * rest_left,
        limit_right=threshold * rest_right,
    )
    return plan, tuple(involved)


def relax_net_plain(positions: np.ndarray, plan: NetPlan, alpha: float, substeps: int) -> None:
    """Run ``substeps`` Jacobi sub-steps of ``plan``, updating ``positions`` (P, 2, um) in place.

    The reference implementation every faster net kernel is tested against.
    Since every point of a sub-step reads the same starting positions, it is
    written with NumPy arrays, one operation for all points at a time; per
    point these are exactly the operations, in the order, of one scalar
    visit (see :func:`_pull`), so the compiled kernel's scalar loop gives the
    same bits.
    """
    if len(plan) == 0:
        return
    n = len(plan.point)
    # Both springs of every point in one set of arrays: the left pulls first, then the right
    # ones (2n entries), so each sub-step is half as many NumPy calls (each costs about a
    # microsecond whatever its length, which is what a short chain's sub-step is made of).
    point = np.concatenate([plan.point, plan.point])
    has = np.concatenate([plan.left >= 0, plan.right >= 0])
    # A missing neighbour reads the point itself (distance 0); its pull is masked off.
    other = np.where(has, np.concatenate([plan.left, plan.right]), point)
    rest = np.concatenate([plan.rest_left, plan.rest_right])
    limit = np.concatenate([plan.limit_left, plan.limit_right])
    inner = plan.point
    x = positions[:, 0].copy()
    y = positions[:, 1].copy()
    for _ in range(substeps):
        px = x[point]
        py = y[point]
        pull_x, pull_y = _pull(x, y, px, py, other, has, rest, limit)
        # The scalar visit starts from fx = 0.0 and adds each pull that acts: 0.0 + l then + r.
        # 0.0 + l is never -0.0, so adding a masked-off +0.0 for r leaves it as the scalar
        # code leaves it; the first 0.0 + turns a -0.0 pull into +0.0 as the scalar code does.
        fx = (0.0 + pull_x[:n]) + pull_x[n:]
        fy = (0.0 + pull_y[:n]) + pull_y[n:]
        x[inner] = px[:n] + alpha * fx
        y[inner] = py[:n] + alpha * fy
    positions[:, 0] = x
    positions[:, 1] = y


def _pull(
    x: np.ndarray,
    y: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
    other: np.ndarray,
    has: np.ndarray,
    rest: np.ndarray,
    limit: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Each point's pull toward neighbour ``other`` (um), 0 where it has none or the spring is
    within its deadband: ``(d - l) / d * (r_other - r)`` where ``d - l > limit``."""
    dx = x[other] - px
    dy = y[other] - py
    d = np.sqrt(dx * dx + dy * dy)
    s = d - rest
    acts = has & (s > limit)
    f = np.divide(s, d, out=np.zeros_like(s), where=acts)  # d > l > 0 wherever it acts
    return np.where(acts, f * dx, 0.0), np.where(acts, f * dy, 0.0)


NET_COMPILED_FROM_VISITS = 2_400_000
"""Estimated visits from which ``--engine auto`` compiles under ``net``:
``bench/bench_engine_auto.py --cpu --reading net`` (whole replays of 100 to 4,000 points,
CPU times, load 12-14) fitted 1.13 s + 0.71 us per estimated visit plain against 2.10 s +
0.30 us compiled: the crossover at 2.4 million (plain faster at 1.5 million, compiled at
3.1). Per estimated visit the NumPy kernel costs about as much as the sweeps' Python loop
because ``net`` relaxes well past the path the estimate counts (Fig. 2A: 87 steps, 20
estimated)."""


def _alpha_note(alpha: float) -> str:
    """Why the net reading refuses ``alpha > NET_ALPHA_MAX`` (the tail of the error line)."""
    return (
        f"the net update amplifies the zig-zag mode by 1 - 4*alpha = {1 - 4 * alpha:.3g} per sub-step "
        f"(|.| > 1: it overshoots, and a taut chain's kinks grow without bound); lower alpha, or use 2N "
        f"substeps at alpha/2 instead of N at alpha (the same shape to within the deadband "
        f"on Fig. 2A, docs/model.md)"
    )


NET: ChainReading[NetPlan] = ChainReading(
    name="net",
    description="every point moved by the sum of its two springs' pulls, all at once (stable to alpha 0.5)",
    alpha_max=NET_ALPHA_MAX,
    alpha_note=_alpha_note,
    plan=build_net_plan,
    plain=relax_net_plain,
    compiled="sim_core.model.readings.net_kernel:relax_net_compiled",
    compiled_push="sim_core.model.readings.net_kernel:net_push",
    compiled_from_visits=NET_COMPILED_FROM_VISITS,
    compiled_batch="sim_core.model.readings.net_batch_kernel:net_push_batch",
    plain_batch="sim_core.model.readings.net_batch_plain:net_push_batch_plain",
)
register(NET)
