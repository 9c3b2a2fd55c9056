"""compare.mp4 shows the colours drawn: the writer hands ffmpeg each surface's own bytes (``bgr0``)
where the surface is pygame's 32-bit layout, and converts any other surface first.

A red and a blue half, written through :class:`headless.reports.compare_video.Mp4Writer` from
a 32-bit surface, a 32-bit surface with alpha and a 24-bit one, and read back: a byte order
taken wrongly swaps red and blue (or shears the picture), which this sees.
"""

from __future__ import annotations

from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

RED = (230, 40, 20)
BLUE = (20, 60, 220)
W, H = 64, 48


def _read_rgb(path: Path) -> list[np.ndarray]:
    gen = imageio_ffmpeg.read_frames(str(path), pix_fmt="rgb24")
    next(gen)  # the metadata
    return [np.frombuffer(raw, dtype=np.uint8).reshape(H, W, 3) for raw in gen]


@pytest.mark.parametrize("kind", ["32-bit", "32-bit with alpha", "24-bit"])
def test_written_frames_keep_red_left_and_blue_right(tmp_path: Path, kind: str) -> None:
    from headless.cli.headless_env import init_headless_display

    init_headless_display()
    import pygame

    from headless.reports.compare_video import Mp4Writer

    if kind == "24-bit":
        surface = pygame.Surface((W, H), depth=24)
    elif kind == "32-bit with alpha":
        surface = pygame.Surface((W, H), pygame.SRCALPHA)
    else:
        surface = pygame.Surface((W, H))
    surface.fill(RED, pygame.Rect(0, 0, W // 2, H))
    surface.fill(BLUE, pygame.Rect(W // 2, 0, W // 2, H))
    mp4 = Mp4Writer(tmp_path / "c.mp4", (W, H), 30.0)
    for _ in range(3):
        mp4.add(surface)
    mp4.close()
    frames = _read_rgb(tmp_path / "c.mp4")
    assert len(frames) == 3
    for frame in frames:
        # away from the edge between the halves, where chroma subsampling blends them
        left = frame[4:-4, 4 : W // 2 - 6].reshape(-1, 3).mean(axis=0)
        right = frame[4:-4, W // 2 + 6 : -4].reshape(-1, 3).mean(axis=0)
        assert np.abs(left - RED).max() < 12, left
        assert np.abs(right - BLUE).max() < 12, right
