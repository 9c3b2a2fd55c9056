"""Reading a target shape (``--target``): a CSV file, or a name of ``assets/targets/``.

The planner, the fitter and the sandbox read targets here, so a name or a
file means the same shape to all three.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .assets import TARGETS_DIR
from .errors import InputError
from .scene import Scene


def resolve_target_path(value: str) -> Path:
    """The target file: ``value`` itself, or ``assets/targets/<value>.csv``."""
    path = Path(value)
    if path.exists():
        return path
    named = TARGETS_DIR / f"{value}.csv"
    if "/" not in value and "\\" not in value and named.is_file():
        return named
    known = ", ".join(sorted(p.stem for p in TARGETS_DIR.glob("*.csv")))
    raise InputError(value, "--target", f"file not found; expected a CSV file or one of {known}")


def load_targets(value: str, scene: Scene) -> dict[str, np.ndarray]:
    """Read the target and match its shapes to the scene's robots (robot name -> (n, 2) um)."""
    from .csv_shapes import read_shapes
    from .plan import match_targets

    path = resolve_target_path(value)
    return match_targets(read_shapes(path), scene, str(path))
