"""Drawing a prediction over the video frames it predicts, and writing the comparison video.

The overlay uses the project renderer's colours and pieces (stress path,
legend, roles as in Fig. 2A), through a :class:`View` that puts every um
exactly where :class:`observe.pixels.PixelMap` says it is in the image:
pixel ``(col, row)``'s centre is surface point ``((col + 0.5) z, (row + 0.5) z)``
for a zoom of ``z`` screen pixels per image pixel.
"""

from __future__ import annotations

import itertools
import os

import numpy as np
import pygame

from draw.render import PATH, ROLE_COLOURS, TARGET, draw_path, draw_polyline, font
from draw.view import View
from observe.pixels import PixelMap
from sim_core.model import ACTIVE, PASSIVE, STRESS, THRESHOLD, RobotSlice

MIN_WIDTH_PX = 640
"""Frames narrower than half this are enlarged by a whole factor, so the overlay stays readable."""
OBSERVED = TARGET
LEGEND = (
    (ROLE_COLOURS[STRESS], "stress point"),
    (ROLE_COLOURS[ACTIVE], "active"),
    (ROLE_COLOURS[THRESHOLD], "threshold point"),
    (ROLE_COLOURS[PASSIVE], "passive"),
    (PATH, "stress path"),
    (OBSERVED, "traced in the video"),
)


def zoom_for(cols: int) -> int:
    """Whole enlargement factor for a frame ``cols`` pixels wide: the most that stays within
    :data:`MIN_WIDTH_PX` (at least 1), so small frames are enlarged and large ones are not."""
    return max(1, MIN_WIDTH_PX // cols)


def image_view(pixel_map: PixelMap, cols: int, rows: int, zoom: int) -> View:
    """The view in which um land on the (enlarged) image's pixels (see the module docstring)."""
    s = pixel_map.um_per_px
    w, h = cols * zoom + (cols * zoom) % 2, rows * zoom + (rows * zoom) % 2
    # View maps center_um to (w/2, h/2); that surface point is image position (w/(2z) - 0.5, h/(2z) - 0.5).
    center = pixel_map.to_um(np.array([w / (2 * zoom) - 0.5, h / (2 * zoom) - 0.5]))
    return View(center_um=(float(center[0]), float(center[1])), px_per_um=zoom / s, size_px=(w, h))


GREYS = [(i, i, i) for i in range(256)]


def frame_surface(grey: np.ndarray, view: View, zoom: int) -> pygame.Surface:
    """A grey frame (rows, cols; 0..1) as an RGB surface of the view's size.

    Made as an 8-bit palette surface and blitted onto the RGB one (SDL converts),
    several times faster than building the RGB array in NumPy.
    """
    rows, cols = grey.shape
    g8 = np.ascontiguousarray((np.clip(grey, 0.0, 1.0) * 255 + 0.5).astype(np.uint8))
    indexed = pygame.image.frombuffer(g8.tobytes(), (cols, rows), "P")
    indexed.set_palette(GREYS)
    if zoom > 1:
        indexed = pygame.transform.scale(indexed, (cols * zoom, rows * zoom))
    out = pygame.Surface(view.size_px)
    out.blit(indexed, (0, 0))
    return out


def draw_overlay(
    surface: pygame.Surface,
    view: View,
    robots: list[RobotSlice],
    positions: np.ndarray,
    roles: np.ndarray | None,
    paths: list[np.ndarray],
    observed: dict[str, np.ndarray],
    title: str,
) -> None:
    """Predicted chain (role colours), stress paths, the traced centrelines and a title and legend."""
    for line in observed.values():
        draw_polyline(surface, view, line, OBSERVED, 1)
    for path in paths:
        draw_path(surface, view, path)
    for r in robots:
        px = view.to_px(positions[r.start : r.stop])
        rr = roles[r.start : r.stop] if roles is not None else np.full(r.count, PASSIVE)
        cuts = np.flatnonzero(np.diff(rr)) + 1
        for a, b in itertools.pairwise([0, *cuts.tolist(), len(px)]):
            role = int(rr[a])
            seg = px[a : min(b + 1, len(px))]
            if len(seg) >= 2:
                colour = ROLE_COLOURS[ACTIVE if role == THRESHOLD else role]
                pygame.draw.lines(surface, colour, False, seg.tolist(), 3)
        for k in np.flatnonzero((rr == STRESS) | (rr == THRESHOLD)).tolist():
            pygame.draw.circle(surface, ROLE_COLOURS[int(rr[k])], px[k], 5)
    _label_box(surface, [((255, 255, 255), title)], (8, 8), 20)
    f = font(16)
    width = max(f.size(t)[0] for _, t in LEGEND) + 34
    height = 18 * len(LEGEND) + 8
    _label_box(
        surface,
        list(LEGEND),
        legend_corner(surface, view.to_px(positions), width, height),
        16,
        swatches=True,
        width=width,
    )


def legend_corner(surface: pygame.Surface, px: np.ndarray, width: int, height: int) -> tuple[int, int]:
    """Top-left of the legend: the corner (top right, bottom right, bottom left) over the fewest
    chain points, so the legend does not hide the robot (ties keep that order)."""
    w, h = surface.get_size()
    corners = [(w - width - 8, 8), (w - width - 8, h - height - 8), (8, h - height - 8)]

    def covered(c: tuple[int, int]) -> int:
        x, y = px[:, 0], px[:, 1]
        return int(((x > c[0] - 8) & (x < c[0] + width + 8) & (y > c[1] - 8) & (y < c[1] + height + 8)).sum())

    counts = [covered(c) for c in corners]
    return corners[counts.index(min(counts))]


def _label_box(
    surface: pygame.Surface,
    entries: list[tuple[tuple[int, int, int], str]],
    at: tuple[int, int],
    size: int,
    *,
    swatches: bool = False,
    width: int | None = None,
) -> None:
    f = font(size)
    line_h = size + 2
    w = width or max(f.size(t)[0] for _, t in entries) + 12
    box = pygame.Surface((w, line_h * len(entries) + 8), pygame.SRCALPHA)
    box.fill((0, 0, 0, 150))
    surface.blit(box, at)
    for k, (colour, text) in enumerate(entries):
        y = at[1] + 4 + k * line_h
        x = at[0] + 6
        if swatches:
            pygame.draw.line(surface, colour, (x, y + line_h // 2), (x + 16, y + line_h // 2), 3)
            x += 22
        surface.blit(f.render(text, True, (255, 255, 255) if swatches else colour), (x, y))


class Mp4Writer:
    """Streams RGB surfaces into an H.264 MP4 (imageio-ffmpeg's own ffmpeg), read back at
    :meth:`close` (:class:`observe.video_out.CheckedMp4`)."""

    def __init__(self, path: str | os.PathLike[str], size: tuple[int, int], fps: float) -> None:
        from observe.video_out import CheckedMp4

        self._mp4 = CheckedMp4(
            path,
            size,
            fps,
            pix_fmt_in="rgb24",
            quality=7,
            # "veryfast": several times the speed of the default preset, for a slightly larger file.
            output_params=["-f", "mp4", "-preset", "veryfast"],
            name=os.path.basename(path),
        )

    def add(self, surface: pygame.Surface) -> None:
        """Append one frame."""
        self._mp4.add(pygame.image.tobytes(surface, "RGB"))

    def close(self) -> None:
        """Finish the file; :class:`InputError` unless it holds every frame added."""
        self._mp4.close()

    def abandon(self) -> None:
        """Stop without checking (the run is failing anyway)."""
        self._mp4.abandon()
