"""The one mapping between image pixels and scene micrometres.

Images count rows down from the top; scenes count y up (as the paper's
figures do). The convention, used by every reader, tracer, tracker, overlay
and the sandbox background:

- A pixel index ``(col, row)`` names the *centre* of that pixel; sub-pixel
  positions are fractions of it (``(0.5, 0)`` is the edge between the first
  two pixels of the top row).
- ``x_um = origin_um[0] + col * um_per_px``
- ``y_um = origin_um[1] + (height_px - 1 - row) * um_per_px``

so ``origin_um`` is the scene position of the centre of the bottom-left
pixel (default ``(0, 0)``: every pixel of the image then has x, y >= 0 um).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PixelMap:
    """Pixels <-> um for one image size and scale (see the module docstring).

    Attributes:
        um_per_px: size of one pixel, um (> 0).
        height_px: number of image rows (the y flip needs it).
        origin_um: scene position of the bottom-left pixel's centre, um.
    """

    um_per_px: float
    height_px: int
    origin_um: tuple[float, float] = (0.0, 0.0)

    def to_um(self, px: np.ndarray) -> np.ndarray:
        """Pixel positions (..., 2) as (col, row) to scene points (..., 2) in um."""
        p = np.asarray(px, dtype=np.float64)
        out = np.empty_like(p)
        out[..., 0] = self.origin_um[0] + p[..., 0] * self.um_per_px
        out[..., 1] = self.origin_um[1] + (self.height_px - 1 - p[..., 1]) * self.um_per_px
        return out

    def to_px(self, um: np.ndarray) -> np.ndarray:
        """Scene points (..., 2) in um to pixel positions (..., 2) as (col, row)."""
        p = np.asarray(um, dtype=np.float64)
        out = np.empty_like(p)
        out[..., 0] = (p[..., 0] - self.origin_um[0]) / self.um_per_px
        out[..., 1] = self.height_px - 1 - (p[..., 1] - self.origin_um[1]) / self.um_per_px
        return out
