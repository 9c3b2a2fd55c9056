"""Drawing a prediction over the video frames it predicts, and writing the comparison video.

The overlay uses the project renderer's colours and pieces (stress path,
legend, roles as in Fig. 2A), through a :class:`View` that puts every um
exactly where :class:`observe.pixels.PixelMap` says it is in the image:
pixel ``(col, row)``'s centre is surface point ``((col + 0.5) z, (row + 0.5) z)``
for a zoom of ``z`` screen pixels per image pixel.

The title (time, step, mean and Hausdorff distance in µm) and the legend are
placed once per video (:func:`hud_layout`), in the corners that keep clear of
the burned-in overlays of the first frame (scale bar and its text,
:func:`burned_in_boxes`) and of every pixel the robot takes in the video
(each predicted state and the first traced centreline); they never move.
"""

from __future__ import annotations

import itertools
import os
from dataclasses import dataclass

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
    (ROLE_COLOURS[PASSIVE], "prediction (passive)"),
    (ROLE_COLOURS[ACTIVE], "prediction, active"),
    (ROLE_COLOURS[STRESS], "prediction, stress point"),
    (ROLE_COLOURS[THRESHOLD], "prediction, threshold point"),
    (PATH, "stress path"),
    (OBSERVED, "traced in the video"),
)
TITLE_SIZE = 16
LEGEND_SIZE = 14
MARGIN_PX = 8
"""Gap between the HUD's boxes and the frame's edge."""
CLEAR_PX = 6
"""The HUD keeps this far from the robot's drawn points (its lines are 3 px, its markers 5 px)."""
SATURATED = 0.98
"""Burned-in overlays are drawn at full scale: grey >= this (or <= 1 - this)."""

MAX_OVERLAY_SHARE = 0.25
"""A saturated group covering more of the frame than this is the ground, not an overlay."""

Box = tuple[int, int, int, int]
"""(left, top, right, bottom) surface pixels, right and bottom exclusive."""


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
    # In place, one scratch array: the same float32 arithmetic as clip(grey) * 255 + 0.5, 4.4 ms
    # a 640 x 480 frame faster (each fresh 1.2 MB temporary costs its page faults).
    scaled = np.clip(grey, 0.0, 1.0, dtype=np.float32)
    scaled *= 255
    scaled += 0.5
    g8 = np.ascontiguousarray(scaled.astype(np.uint8))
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
    layout: HudLayout | None = None,
) -> None:
    """Predicted chain (role colours), stress paths, the traced centrelines, the title and the
    legend where ``layout`` puts them (default: placed for this frame alone)."""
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
    if layout is None:
        layout = hud_layout(surface.get_size(), [], view.to_px(positions), title)
    _label_box(surface, [((255, 255, 255), title)], layout.title[:2], TITLE_SIZE, width=_w(layout.title))
    _label_box(surface, list(LEGEND), layout.legend[:2], LEGEND_SIZE, swatches=True, width=_w(layout.legend))


def _w(box: Box) -> int:
    return box[2] - box[0]


@dataclass(frozen=True)
class HudLayout:
    """Where the title and the legend go, the same in every frame of a video (surface pixels)."""

    title: Box
    legend: Box


def title_box_size(sample: str) -> tuple[int, int]:
    """Width and height of the title box for titles as long as ``sample``."""
    return font(TITLE_SIZE).size(sample)[0] + 12, TITLE_SIZE + 2 + 8


def legend_box_size() -> tuple[int, int]:
    """Width and height of the legend box."""
    f = font(LEGEND_SIZE)
    return max(f.size(t)[0] for _, t in LEGEND) + 34, (LEGEND_SIZE + 2) * len(LEGEND) + 8


def hud_layout(size: tuple[int, int], keep_clear: list[Box], robot_px: np.ndarray, title: str) -> HudLayout:
    """Where the title and the legend go: no box over a ``keep_clear`` box (burned-in
    overlays) and over the fewest robot points (``robot_px``, (n, 2) surface px, kept
    :data:`CLEAR_PX` clear). The legend takes a corner (top right, bottom right, bottom left,
    top left: the first of the best); the title a corner or, when the corners are taken,
    the middle of an edge (top left first)."""
    w, h = size

    def at(place: str, bw: int, bh: int) -> Box:
        # Corners (tl, tr, br, bl) and, for the title, the middles of the edges (tc, bc, ml, mr).
        x = {"l": MARGIN_PX, "r": w - bw - MARGIN_PX}.get(place[1], (w - bw) // 2)
        y = {"t": MARGIN_PX, "b": h - bh - MARGIN_PX}.get(place[0], (h - bh) // 2)
        return x, y, x + bw, y + bh

    def cost(box: Box) -> int:
        blocked = sum(_overlap(box, c, 2) for c in keep_clear)
        x, y = robot_px[:, 0], robot_px[:, 1]
        x0, y0, x1, y1 = box[0] - CLEAR_PX, box[1] - CLEAR_PX, box[2] + CLEAR_PX, box[3] + CLEAR_PX
        return 1_000_000 * blocked + int(((x >= x0) & (x < x1) & (y >= y0) & (y < y1)).sum())

    tw, th = title_box_size(title)
    lw, lh = legend_box_size()
    best: tuple[int, Box, Box] | None = None
    for tc in ("tl", "tr", "bl", "br", "tc", "bc", "ml", "mr"):
        for lc in ("tr", "br", "bl", "tl"):
            tb, lb = at(tc, tw, th), at(lc, lw, lh)
            if tc == lc or _overlap(tb, lb, 2):
                continue
            c = cost(tb) + cost(lb)
            if best is None or c < best[0]:
                best = (c, tb, lb)
    if best is None:  # a frame too small for both apart: the legend below the title
        tb = at("tl", tw, th)
        return HudLayout(tb, (tb[0], tb[3] + 4, tb[0] + lw, tb[3] + 4 + lh))
    return HudLayout(best[1], best[2])


def _overlap(a: Box, b: Box, pad: int = 0) -> bool:
    return a[0] < b[2] + pad and b[0] < a[2] + pad and a[1] < b[3] + pad and b[1] < a[3] + pad


def burned_in_boxes(grey: np.ndarray, zoom: int, min_px: int = 12) -> list[Box]:
    """Boxes (surface px at ``zoom``) of what is burned in at full scale (scale bars and their
    text, drawn at full white or black by the microscope's software): groups of at least
    ``min_px`` saturated pixels, letters of a label joined to their bar within 4 px."""
    from scipy.ndimage import binary_dilation, find_objects, label

    out: list[Box] = []
    rows, cols = grey.shape
    for mask in (grey >= SATURATED, grey <= 1 - SATURATED):
        if mask.sum() < min_px:
            continue
        groups, _ = label(binary_dilation(mask, iterations=4))
        for k, sl in enumerate(find_objects(groups), start=1):
            if sl is None or int((mask[sl] & (groups[sl] == k)).sum()) < min_px:
                continue
            rs, cs = sl
            # A saturated ground (a dark field at 0) is no overlay: overlays are small.
            if (rs.stop - rs.start) * (cs.stop - cs.start) <= MAX_OVERLAY_SHARE * rows * cols:
                out.append((cs.start * zoom, rs.start * zoom, cs.stop * zoom, rs.stop * zoom))
    return out


def _label_box(
    surface: pygame.Surface,
    entries: list[tuple[tuple[int, int, int], str]],
    at: tuple[int, int],
    size: int,
    *,
    swatches: bool = False,
    width: int | None = None,
) -> None:
    line_h = size + 2
    w = width or max(font(size).size(t)[0] for _, t in entries) + 12
    box = pygame.Surface((w, line_h * len(entries) + 8), pygame.SRCALPHA)  # the size legend_box_size says
    box.fill((0, 0, 0, 150))
    surface.blit(box, at)
    for k, (colour, text) in enumerate(entries):
        y = at[1] + 4 + k * line_h
        x = at[0] + 6
        if swatches:
            pygame.draw.line(surface, colour, (x, y + line_h // 2), (x + 16, y + line_h // 2), 3)
            x += 22
        surface.blit(_text(text, size, (255, 255, 255) if swatches else colour, cache=swatches), (x, y))


_TEXTS: dict[tuple[str, int, tuple[int, int, int]], pygame.Surface] = {}


def _text(text: str, size: int, colour: tuple[int, int, int], cache: bool) -> pygame.Surface:
    """``text`` rendered (antialiased) at ``size`` px; the legend's lines are rendered once per
    process and reused (the same pixels: rendering them anew cost 0.4 ms a frame), a title
    that changes every frame is rendered each time."""
    key = (text, size, colour)
    hit = _TEXTS.get(key) if cache else None
    if hit is None:
        hit = font(size).render(text, True, colour)
        if cache:
            _TEXTS[key] = hit
    return hit


ENCODE_QUALITY = 5.5
"""imageio-ffmpeg's quality (0-10) of compare.mp4: crf 22 for H.264."""


class Mp4Writer:
    """Streams RGB surfaces into an H.264 MP4 (imageio-ffmpeg's own ffmpeg), read back at
    :meth:`close` (:class:`observe.video_out.CheckedMp4`)."""

    def __init__(self, path: str | os.PathLike[str], size: tuple[int, int], fps: float) -> None:
        from observe.video_out import CheckedMp4

        self._mp4 = CheckedMp4(
            path,
            size,
            fps,
            pix_fmt_in="bgr0",  # the byte order of pygame's 32-bit surfaces: no conversion per frame
            # crf 22 and "ultrafast": a microscope video is mostly noise, which x264 codes bit by bit
            # at a higher quality (crf 15 and "veryfast": 14 MB and 13 CPU s for 300 frames of
            # 640 x 480, more than all the rest of compare); here 0.8 MB and 2 CPU s, the filament
            # and the drawn lines as sharp, the noise smoother (bench/bench_observe.py).
            quality=ENCODE_QUALITY,
            output_params=["-f", "mp4", "-preset", "ultrafast"],
            name=os.path.basename(path),
        )

    def add(self, surface: pygame.Surface) -> None:
        """Append one frame (a surface of the writer's size)."""
        native = surface.get_bitsize() == 32 and surface.get_shifts()[:3] == (16, 8, 0)
        if native and surface.get_pitch() == 4 * surface.get_width():
            self._mp4.add(surface.get_buffer().raw)  # a copy of its pixels: 15 times tobytes' speed
            return
        self._mp4.add(pygame.image.tobytes(surface, "BGRA"))  # any other surface, converted

    def close(self) -> None:
        """Finish the file; :class:`InputError` unless it holds every frame added."""
        self._mp4.close()

    def abandon(self) -> None:
        """Stop without checking (the run is failing anyway)."""
        self._mp4.abandon()
