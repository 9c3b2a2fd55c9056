"""A target shape under the robot and its live shape distance (``--target CSV``).

The target file is read as the planner reads it (:mod:`sim_core.files.targets`: a
CSV of ``x_um,y_um`` rows, with a ``robot`` column for several robots, or
the name of a file of ``assets/targets/``). The distance is
:func:`sim_core.studies.plan.live_distance` (:func:`sim_core.studies.metrics.shape_distance`
per robot), the one measure the planner and the fitter use, so the number
on screen is the number they optimise.
"""

from __future__ import annotations

import numpy as np

from sim_core.files import load_targets
from sim_core.model import ChainState, Scene
from sim_core.studies import ShapeDistance, live_distance


def load_target(value: str, scene: Scene) -> dict[str, np.ndarray]:
    """Robot name -> target polyline (n, 2) um; InputError naming the file if bad."""
    return load_targets(value, scene)


class TargetDistance:
    """The live distance of the robots to their targets, recomputed only when they move."""

    def __init__(self, targets: dict[str, np.ndarray]) -> None:
        self.targets = targets
        self._key: bytes | None = None
        self._value: ShapeDistance | None = None

    def distance(self, state: ChainState) -> ShapeDistance:
        """Length-weighted over the robots that have a target (see :func:`~sim_core.studies.combine`)."""
        key = state.positions.tobytes()
        if key != self._key or self._value is None:
            # The planner's own readout, so the HUD shows the number a plan reports.
            self._value = live_distance(state, self.targets)[0]
            self._key = key
        return self._value
