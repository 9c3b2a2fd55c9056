"""The camera: micrometres <-> screen pixels, zoom and pan.

World y points up (as in the paper's figures); screen y points down, so
the view flips it. Pure arithmetic, no pygame, so it is cheap to test.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

MIN_PX_PER_UM = 1e-3
MAX_PX_PER_UM = 1e4


@dataclass
class View:
    """A view of the plane: ``center_um`` shown at the middle of a ``size_px`` area.

    Attributes:
        center_um: world point at the centre of the view, um.
        px_per_um: zoom, screen pixels per micrometre.
        size_px: (width, height) of the drawing area, px.
    """

    center_um: tuple[float, float] = (0.0, 0.0)
    px_per_um: float = 4.0
    size_px: tuple[int, int] = (960, 640)

    def to_px(self, xy_um: np.ndarray | Sequence[float]) -> np.ndarray:
        """World points (..., 2) in um to screen points in px (float)."""
        p = np.asarray(xy_um, dtype=np.float64)
        out = np.empty_like(p)
        out[..., 0] = (p[..., 0] - self.center_um[0]) * self.px_per_um + self.size_px[0] / 2
        out[..., 1] = self.size_px[1] / 2 - (p[..., 1] - self.center_um[1]) * self.px_per_um
        return out

    def to_um(self, xy_px: Sequence[float]) -> tuple[float, float]:
        """A screen point (px) to the world point under it (um)."""
        x = (xy_px[0] - self.size_px[0] / 2) / self.px_per_um + self.center_um[0]
        y = (self.size_px[1] / 2 - xy_px[1]) / self.px_per_um + self.center_um[1]
        return (x, y)

    def zoom_at(self, xy_px: Sequence[float], factor: float) -> None:
        """Zoom by ``factor`` keeping the world point under ``xy_px`` fixed."""
        anchor = self.to_um(xy_px)
        self.px_per_um = min(MAX_PX_PER_UM, max(MIN_PX_PER_UM, self.px_per_um * factor))
        after = self.to_um(xy_px)
        self.center_um = (
            self.center_um[0] + anchor[0] - after[0],
            self.center_um[1] + anchor[1] - after[1],
        )

    def pan_px(self, dx_px: float, dy_px: float) -> None:
        """Move the picture by (dx, dy) screen pixels (drag direction)."""
        self.center_um = (
            self.center_um[0] - dx_px / self.px_per_um,
            self.center_um[1] + dy_px / self.px_per_um,
        )

    def frame(self, points_um: np.ndarray, margin: float = 0.12) -> None:
        """Centre and zoom so that all ``points_um`` (N, 2) fit with a margin."""
        pts = np.asarray(points_um, dtype=np.float64).reshape(-1, 2)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        span = np.maximum(hi - lo, 1.0)
        self.center_um = (float(lo[0] + hi[0]) / 2, float(lo[1] + hi[1]) / 2)
        usable = (1 - 2 * margin) * np.asarray(self.size_px, dtype=np.float64)
        self.px_per_um = float(min(usable[0] / span[0], usable[1] / span[1]))
        self.px_per_um = min(MAX_PX_PER_UM, max(MIN_PX_PER_UM, self.px_per_um))

    def visible_um(self) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) of the visible world, um."""
        x0, y1 = self.to_um((0, 0))
        x1, y0 = self.to_um(self.size_px)
        return (x0, y0, x1, y1)


def nice_step(target: float) -> float:
    """The 1-2-5 step (um) nearest above ``target`` um: 1, 2, 5, 10, 20, 50, ..."""
    if not target > 0 or not math.isfinite(target):
        return 1.0
    exp = math.floor(math.log10(target))
    for m in (1, 2, 5, 10):
        step = m * 10.0**exp
        if step >= target * (1 - 1e-9):
            return step
    return 10.0 ** (exp + 1)
