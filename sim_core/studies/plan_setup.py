"""The planner's inputs named by a user: driven points (``ROBOT:INDEX``), push starts.

Shared by ``main.py plan`` and the README's letters figure
(:mod:`headless.reports.shape_figures`), so a ``--driven`` value means the same
point in both.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from sim_core.errors import InputError
from sim_core.model.specs import Scene

if TYPE_CHECKING:  # sim_core.studies.plan loads SciPy: only when a plan is really made
    from .plan import Driven

WHERE = "command line"


def parse_driven(values: list[str], scene: Scene, where: str = WHERE) -> tuple[Driven, ...]:
    """``ROBOT:INDEX`` (or ``INDEX`` for a one-robot scene) -> :class:`~.plan.Driven` points."""
    from .plan import Driven

    state = scene.initial_state()
    out = []
    for value in values:
        robot, sep, index_text = value.rpartition(":")
        if not sep:
            if len(scene.robots) != 1:
                raise InputError(
                    where, "--driven", f"expected ROBOT:INDEX (the scene has several robots), got {value!r}"
                )
            robot = scene.robots[0].name
        try:
            r = state.robot(robot)
        except KeyError:
            names = ", ".join(x.name for x in scene.robots)
            raise InputError(
                where, "--driven", f"expected ROBOT:INDEX with a robot of the scene ({names}), got {value!r}"
            ) from None
        try:
            index = int(index_text)
        except ValueError:
            raise InputError(
                where, "--driven", f"expected ROBOT:INDEX with an integer index, got {value!r}"
            ) from None
        if not -r.count <= index < r.count:
            raise InputError(where, "--driven", f"robot {robot!r} has points 0..{r.count - 1}, got {value!r}")
        index %= r.count
        if state.pinned[r.start + index]:
            raise InputError(
                where, "--driven", f"point {index} of robot {robot!r} is pinned; a driven point must be free"
            )
        d = Driven(robot, index)
        if d in out:
            raise InputError(where, "--driven", f"point {value!r} is given twice")
        out.append(d)
    return tuple(out)


def plan_starts(scene: Scene) -> list[np.ndarray]:
    """The state (P, 2) at the start of each push of ``scene`` (for drawing paths)."""
    from sim_core.model.runner import run_scene

    result = run_scene(scene, engine="auto")
    return [p.start for p in result.pushes]
