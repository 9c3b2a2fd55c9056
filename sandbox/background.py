"""A micrograph drawn beneath the chain in the sandbox, aligned in micrometres.

The image is placed by :class:`observe.pixels.PixelMap` (the one pixel <-> um
mapping): pixel ``(col, row)`` covers the square of side ``um_per_px``
centred on ``x = origin_x + col * s``, ``y = origin_y + (rows - 1 - row) * s``.
Only the part of the image inside the view is scaled each time the view
changes, so zooming into a large image stays cheap.

A video (with a frame rate) plays in step with the model: :meth:`Background.show_time`
shows frame ``floor(t * fps)`` for model time ``t`` (the last frame after the
end). Its frames are kept in memory as 8-bit grey, up to :data:`MAX_VIDEO_BYTES`;
a longer video shows its first frame only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pygame

from draw.view import View
from observe.pixels import PixelMap
from sim_core.model import Scene

OPACITY_STEP = 0.1
MAX_VIDEO_BYTES = 256 * 1024 * 1024
DEFAULT_UM_PER_PX = 1.0
"""Used when neither the scene, the file nor the command line gives a scale (calibrate with C)."""


@dataclass
class Background:
    """A grey image, where it lies in um, and how it is shown.

    Attributes:
        grey: (rows, cols) values 0..1.
        pixel_map: the image's pixel <-> um mapping.
        path: the file it came from (for the scene's image record).
        scale_source: where ``pixel_map.um_per_px`` came from.
        opacity: 0 (invisible) .. 1 (opaque).
        visible: shown at all (the toggle).
    """

    grey: np.ndarray
    pixel_map: PixelMap
    path: str
    scale_source: str = "none"
    opacity: float = 0.7
    visible: bool = True
    frames: list[np.ndarray] | None = None
    """A video's frames (8-bit grey), or None for a still."""
    fps: float | None = None
    frame_index: int = 0
    _surface: pygame.Surface | None = field(default=None, repr=False)
    _cache: tuple[tuple[object, ...], pygame.Surface, tuple[int, int]] | None = field(
        default=None, repr=False
    )

    @classmethod
    def load(cls, path: str | Path, scene: Scene, um_per_px: float | None = None) -> Background:
        """The first frame of ``path`` (image or video); scale from the arguments, the file or
        the scene's image record, else :data:`DEFAULT_UM_PER_PX`. Raises InputError if unreadable."""
        from observe.video import open_video

        video = open_video(path)
        grey = video.frame(0)
        frames = None
        if video.n_frames > 1 and video.fps is not None and video.n_frames * grey.size <= MAX_VIDEO_BYTES:
            frames = [np.clip(np.round(g * 255), 0, 255).astype(np.uint8) for _, g in video.frames()]
        origin = (0.0, 0.0)
        record = scene.image or {}
        if record:
            origin = (float(record["origin_um"][0]), float(record["origin_um"][1]))
        if um_per_px is not None:
            s, source = um_per_px, "--um-per-px"
        elif video.um_per_px is not None:
            s, source = video.um_per_px, video.scale_source
        elif record:
            s, source = float(record["um_per_px"]), "the scene's image record"
        else:
            s, source = DEFAULT_UM_PER_PX, "none (1 um per px assumed; calibrate with C)"
        return cls(grey, PixelMap(s, grey.shape[0], origin), str(path), source, frames=frames, fps=video.fps)

    def show_time(self, time_s: float) -> None:
        """Show the video frame of model time ``time_s`` (a still: nothing changes)."""
        if self.frames is None or self.fps is None:
            return
        k = min(len(self.frames) - 1, max(0, math.floor(time_s * self.fps + 1e-9)))
        if k != self.frame_index:
            self.frame_index = k
            self._surface = None
            self._cache = None

    @property
    def size_px(self) -> tuple[int, int]:
        """(cols, rows) of the image."""
        return (self.grey.shape[1], self.grey.shape[0])

    def set_pixel_map(self, pixel_map: PixelMap, source: str) -> None:
        """A new scale or origin (after a calibration)."""
        self.pixel_map = pixel_map
        self.scale_source = source
        self._cache = None

    def change_opacity(self, delta: float) -> float:
        """Opacity up or down by ``delta``, kept within 0..1; returns it."""
        self.opacity = round(min(1.0, max(0.0, self.opacity + delta)), 3)
        return self.opacity

    def image_px(self, view: View, screen_xy: tuple[float, float]) -> np.ndarray:
        """The image position (col, row) under a screen point."""
        return self.pixel_map.to_px(np.asarray(view.to_um(screen_xy)))

    def _base(self) -> pygame.Surface:
        if self._surface is None:
            if self.frames is not None:
                g8 = self.frames[self.frame_index]
            else:
                g8 = np.clip(np.round(self.grey * 255), 0, 255).astype(np.uint8)
            self._surface = pygame.surfarray.make_surface(np.repeat(g8.T[:, :, None], 3, axis=2))
        return self._surface

    def draw(self, surface: pygame.Surface, view: View) -> None:
        """Blit the visible part of the image, scaled to the view, at its opacity."""
        if not self.visible or self.opacity <= 0:
            return
        cols, rows = self.size_px
        scale = self.pixel_map.um_per_px * view.px_per_um  # screen px per image px
        left, top = view.to_px(self.pixel_map.to_um(np.array([-0.5, -0.5])))
        w, h = surface.get_size()
        c0, c1 = max(0, math.floor(-left / scale)), min(cols, math.ceil((w - left) / scale))
        r0, r1 = max(0, math.floor(-top / scale)), min(rows, math.ceil((h - top) / scale))
        if c1 <= c0 or r1 <= r0:
            return
        size = (max(1, round((c1 - c0) * scale)), max(1, round((r1 - r0) * scale)))
        key = (c0, c1, r0, r1, size, self.opacity)
        if self._cache is None or self._cache[0] != key:
            part = self._base().subsurface(pygame.Rect(c0, r0, c1 - c0, r1 - r0))
            scaled = pygame.transform.scale(part, size)
            scaled.set_alpha(round(255 * self.opacity))
            self._cache = (key, scaled, size)
        surface.blit(self._cache[1], (round(left + c0 * scale), round(top + r0 * scale)))
