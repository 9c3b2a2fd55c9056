"""Recording the window to an MP4 (imageio-ffmpeg) or a GIF, in model time.

One video frame per model time step, as ``replay --frames`` writes them: the
video lasts ``steps * dt_s`` seconds at ``1 / dt_s`` frames per second, so it
plays at the model's speed whatever the frame rate of the window was. A
window frame that took ``n`` time steps is written ``n`` times; a paused
frame is not written at all. The first frame is the window when recording
starts.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pygame

from draw.render import font

FORMATS = ("mp4", "gif")
INDICATOR = (213, 94, 0)
"""The recording dot: the palette's vermillion."""


class Recorder:
    """An open video file that takes window frames; :meth:`close` finishes it."""

    def __init__(self, path: Path, dt_s: float) -> None:
        import imageio.v2 as imageio

        self.path = path
        self.frames = 0
        fps = 1.0 / dt_s
        kwargs: dict[str, Any]
        if path.suffix.lower() == ".gif":
            kwargs = {"duration": dt_s * 1000.0, "loop": 0}
        else:  # H.264 needs even sizes: the window is padded by ffmpeg's block size of 2
            kwargs = {"fps": fps, "codec": "libx264", "macro_block_size": 2, "quality": 7}
        self.writer = imageio.get_writer(str(path), **kwargs)

    def add(self, surface: pygame.Surface, repeat: int = 1) -> None:
        """Append the surface ``repeat`` times (the time steps this window frame took)."""
        if repeat <= 0:
            return
        image = np.ascontiguousarray(pygame.surfarray.array3d(surface).transpose(1, 0, 2))
        for _ in range(repeat):
            self.writer.append_data(image)
        self.frames += repeat

    def close(self) -> int:
        """Finish the file; the number of frames written."""
        self.writer.close()
        return self.frames


def draw_indicator(surface: pygame.Surface, recorder: Recorder, dt_s: float) -> None:
    """A red dot and ``REC 12.3 s`` at the top centre (drawn after the frame was captured)."""
    text = font(20).render(f"REC {recorder.frames * dt_s:.1f} s (model time)", True, (20, 20, 20))
    w = surface.get_width()
    box = pygame.Rect(0, 0, text.get_width() + 34, 24)
    box.midtop = (w // 2, 6)
    pygame.draw.rect(surface, (255, 255, 255), box)
    pygame.draw.rect(surface, INDICATOR, box, 2)
    pygame.draw.circle(surface, INDICATOR, (box.left + 13, box.centery), 7)
    surface.blit(text, (box.left + 26, box.top + 4))
