"""Reading a target shape (``--target``): a CSV file, or a name of ``assets/targets/``.

The planner, the fitter and the sandbox read targets here, so a name or a
file means the same shape to all three.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from sim_core.errors import InputError
from sim_core.model.specs import Scene

from .assets import TARGETS_DIR
from .named import resolve_named
from .userfile import MAX_INPUT_MB


def resolve_target_path(value: str) -> Path:
    """The target file: ``value`` itself, or ``assets/targets/<value>.csv``."""
    return resolve_named(value, TARGETS_DIR, ".csv", "--target", "a CSV file")


def load_targets(value: str, scene: Scene, max_mb: float = MAX_INPUT_MB) -> dict[str, np.ndarray]:
    """Read the target (at most ``max_mb`` MB) and match its shapes to the scene's robots
    (robot name -> (n, 2) um)."""
    from .csv_shapes import read_shapes

    path = resolve_target_path(value)
    return match_targets(read_shapes(path, max_mb), scene, str(path))


def match_targets(shapes: Mapping[str, np.ndarray], scene: Scene, where: str) -> dict[str, np.ndarray]:
    """Give shapes read from a file (robot name, or ``""`` for a file without a
    robot column, -> (n, 2) um) to the scene's robots; raise :class:`InputError`.

    A shape without a robot name belongs to the scene's only robot.
    """
    names = [r.name for r in scene.robots]
    if list(shapes) == [""]:
        if len(names) != 1:
            raise InputError(
                where,
                "robot",
                f"the scene has {len(names)} robots ({', '.join(names)}); expected a robot column naming "
                "the robot of each row",
            )
        return {names[0]: np.asarray(shapes[""], dtype=np.float64)}
    for name in shapes:
        if name not in names:
            raise InputError(
                where,
                "robot",
                f"expected the name of a robot of the scene ({', '.join(names)}), got {name!r}",
            )
    return {name: np.asarray(pts, dtype=np.float64) for name, pts in shapes.items()}
