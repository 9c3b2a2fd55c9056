"""Refuse, up front, runs whose estimated work is beyond a budget.

The scene format's bounds keep every number finite, but their product can
still mean hours (``max_steps`` 1e8 with ``release_step`` 1e8, a speed of
1e-300 um/s, 100,000 points with 1e5 sub-steps). Before a command runs, it
estimates the work of every push as

    steps x (points x substeps + STEP_OVERHEAD)

where *steps* is the fewest time steps the push must take (its release step,
its last waypoint's step, the path length over the step length; at most
``max_steps``) and *points* the robots' points together; STEP_OVERHEAD is the
per-step Python cost expressed in visits. Work above the budget (default
:data:`DEFAULT_MAX_WORK`, about a minute with the compiled kernel; raise it
with ``main.py --max-work N``, which the command passes down as ``budget``) is
refused with one line.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable

from sim_core.errors import InputError
from sim_core.model.chain import ChainState
from sim_core.model.specs import Scene

DEFAULT_MAX_WORK = 2e10
"""Default budget, in visits (a point relaxed once in one sub-step). Measured rates:
about 3e8 visits/s with the compiled kernel, 7e6 with the plain one (README, Speed)."""
STEP_OVERHEAD = 3000
"""The Python work of one time step (path, stationarity, roles: about 10 us) in visits."""


def push_steps(scene: Scene, k: int, state: ChainState | None = None) -> int:
    """The fewest time steps push ``k`` of ``scene`` takes (capped at ``max_steps``).

    The path is measured from the stress point's place in ``state`` (default: the
    initial state; later pushes start elsewhere, so this is an estimate)."""
    p = scene.params
    push = scene.pushes[k]
    state = scene.initial_state() if state is None else state
    need = max(1, push.release_step)
    for s in push.stress:
        if s.path_steps:
            need = max(need, s.path_steps[-1] + 1)
        if s.index is not None:
            start = tuple(state.positions[state.robot(s.robot).start + s.index])
        else:
            start = s.near_um or s.path_um[0]
        waypoints = [start, *s.path_um]
        length = sum(math.dist(a, b) for a, b in itertools.pairwise(waypoints))
        if length > 0:
            ratio = length / p.step_length_um
            need = max(need, p.max_steps if not math.isfinite(ratio) else min(p.max_steps, math.ceil(ratio)))
    return min(need, p.max_steps)


def scene_work(scene: Scene) -> float:
    """Estimated visits of replaying every push of ``scene``."""
    state = scene.initial_state()
    per_step = len(state.positions) * scene.params.substeps + STEP_OVERHEAD
    return float(sum(push_steps(scene, k, state) for k in range(len(scene.pushes))) * per_step)


def check_budget(scenes: Iterable[Scene], what: str, budget: float = DEFAULT_MAX_WORK) -> float:
    """Raise :class:`InputError` when the scenes' work together exceeds ``budget`` visits; return it."""
    limit = budget
    total = 0.0
    for scene in scenes:
        total += scene_work(scene)
        refuse_over_budget(total, limit, what)
    return total


def refuse_over_budget(total: float, limit: float, what: str) -> None:
    """Raise :class:`InputError` (at ``what``) when ``total`` visits exceed ``limit``."""
    if total > limit:
        raise InputError(
            what,
            "",
            f"the estimated work is over {total:.3g} visits (steps x points x substeps), "
            f"beyond the budget of {limit:.3g} (about a minute); expected a smaller run, "
            "or raise the budget with main.py --max-work N",
        )
