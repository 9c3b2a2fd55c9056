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
coordinates run off to infinity (``tests/test_net.py``).
:class:`sim_core.params.ModelParams` refuses ``net`` with ``alpha > 0.5``
(:data:`NET_ALPHA_MAX`); ``N`` sub-steps at ``alpha`` are close to ``2N`` at
``alpha / 2`` (docs/model.md gives the measured distance), which is the way
to get the effect of a larger alpha.

A :class:`NetPlan` lists one row per free point with its two neighbours
(-1 where the robot ends). :func:`relax_net_plain` is the reference
implementation; the compiled kernel (:mod:`sim_core.kernel`) does the same
floating-point operations in the same order and registers itself here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import relax
from .chain import ChainState, RobotSlice
from .params import NET_ALPHA_MAX
from .relax import RelaxFn

__all__ = [
    "NET_ALPHA_MAX",
    "NetPlan",
    "build_net_plan",
    "get_net_engine",
    "register_net_engine",
    "relax_net_plain",
]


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


def relax_net_plain(
    positions: np.ndarray, plan: NetPlan, alpha: float, substeps: int, two_sided: bool = False
) -> None:
    """Run ``substeps`` Jacobi sub-steps of ``plan``, updating ``positions`` (P, 2, um) in place.

    The reference implementation every faster net kernel is tested against.
    ``two_sided`` is ignored (it is there so that every kernel has the
    signature :data:`sim_core.relax.RelaxFn`).
    """
    if len(plan) == 0:
        return
    x = positions[:, 0].tolist()
    y = positions[:, 1].tolist()
    rows = list(
        zip(
            plan.point.tolist(),
            plan.left.tolist(),
            plan.right.tolist(),
            plan.rest_left.tolist(),
            plan.limit_left.tolist(),
            plan.rest_right.tolist(),
            plan.limit_right.tolist(),
        )
    )
    sqrt = math.sqrt
    new_x = [0.0] * len(rows)
    new_y = [0.0] * len(rows)
    for _ in range(substeps):
        # Every pull reads the positions at the start of the sub-step; the moves are written after.
        for k, (p, a, b, la, lima, lb, limb) in enumerate(rows):
            px = x[p]
            py = y[p]
            fx = 0.0
            fy = 0.0
            if a >= 0:
                dx = x[a] - px
                dy = y[a] - py
                d = sqrt(dx * dx + dy * dy)
                s = d - la
                if s > lima:
                    f = s / d
                    fx = fx + f * dx
                    fy = fy + f * dy
            if b >= 0:
                dx = x[b] - px
                dy = y[b] - py
                d = sqrt(dx * dx + dy * dy)
                s = d - lb
                if s > limb:
                    f = s / d
                    fx = fx + f * dx
                    fy = fy + f * dy
            new_x[k] = px + alpha * fx
            new_y[k] = py + alpha * fy
        for k, row in enumerate(rows):
            x[row[0]] = new_x[k]
            y[row[0]] = new_y[k]
    positions[:, 0] = x
    positions[:, 1] = y


_NET_ENGINES: dict[str, RelaxFn] = {"plain": relax_net_plain}


def register_net_engine(name: str, fn: RelaxFn) -> None:
    """Make a net kernel available by name (the compiled kernel registers itself)."""
    _NET_ENGINES[name] = fn


def get_net_engine(name: str = "auto") -> RelaxFn:
    """The net kernel called ``name``; ``"auto"`` is the fastest one available.

    Engine names are those of :func:`sim_core.relax.get_engine`; every engine
    gives results bit-identical to ``"plain"`` (tested).
    """
    relax.get_engine(name)  # loads the compiled kernel when asked for; rejects unknown names
    if name == "auto":
        return _NET_ENGINES.get("compiled", relax_net_plain)
    try:
        return _NET_ENGINES[name]
    except KeyError:
        raise ValueError(f"unknown engine {name!r}; known: {', '.join(sorted(_NET_ENGINES))}") from None
