"""Drawing a scene state onto any pygame surface through a :class:`View`.

The sandbox and the headless replay both draw with :func:`draw_frame`, so a
sandbox screenshot and a replay PNG of the same state look alike. Roles are
coloured as in the paper's Fig. 2A: stress point, active points, threshold
point and passive points, each in its own colour, with a legend.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pygame

from sim_core.model import ACTIVE, PASSIVE, STRESS, THRESHOLD, RobotSlice

from . import palette
from .view import View, nice_step

BACKGROUND = (250, 250, 247)
GRID_MINOR = (232, 232, 228)
GRID_MAJOR = (205, 205, 200)
AXIS_TEXT = (40, 40, 40)
ROBOT_LINE = (60, 60, 70)
GHOST = palette.GHOST
PATH = palette.PATH
TARGET = palette.TARGET
PIN = palette.PIN
HOVER = palette.HOVER
ROLE_COLOURS = palette.ROLE_COLOURS
ROLE_LABELS = palette.ROLE_LABELS

_FONTS: dict[int, pygame.font.Font] = {}


def font(size: int) -> pygame.font.Font:
    """pygame's bundled default font at ``size`` px (needs no fontconfig)."""
    if not pygame.font.get_init():
        pygame.font.init()
    cached = _FONTS.get(size)
    if cached is not None:
        try:
            cached.get_height()  # fails if pygame was quit (and re-initialised) since it was made
            return cached
        except pygame.error:
            _FONTS.clear()
    _FONTS[size] = pygame.font.Font(None, size)
    return _FONTS[size]


@dataclass
class RenderFrame:
    """Everything drawn for one state of a scene (positions in um).

    Attributes:
        positions: (P, 2) current positions of every robot's points.
        robots: robot slices into ``positions``.
        roles: (P,) role codes, or None to draw every point alike.
        pinned: (P,) bool, or None.
        paths: stress-point paths to draw, each an (n, 2) polyline.
        ghosts: earlier shapes to outline, each (P, 2).
        target: a target polyline (n, 2), or None.
        hover: flat index of the point under the cursor, or None.
        title: text drawn at the top left.
        y_stretch: (factor, y0 um): the y values are drawn stretched ``factor`` times about
            ``y0`` (a vertical exaggeration); the y grid and its labels still read true um.
    """

    positions: np.ndarray
    robots: Sequence[RobotSlice]
    roles: np.ndarray | None = None
    pinned: np.ndarray | None = None
    paths: Sequence[np.ndarray] = field(default_factory=list)
    ghosts: Sequence[np.ndarray] = field(default_factory=list)
    target: np.ndarray | None = None
    hover: int | None = None
    title: str = ""
    y_stretch: tuple[float, float] = (1.0, 0.0)


DENSE_SPACING_PX = 5.0
"""Below this mean spacing between neighbouring points (px) a robot is drawn as
coloured line runs instead of one circle per point: the circles would overlap
anyway, and 10,000 circle calls per frame are too slow for a live view."""

LEGEND_MARGIN_PX = 10

PATH_WIDTH_PX = 3
MAX_WAYPOINT_MARKS = 12
"""A stress path with at most this many points (waypoints) gets a small dot on
each; a dragged path has hundreds, whose marks would turn the line into a hatch."""
WAYPOINT_MIN_SPACING_PX = 10.0
"""...and only when its points are on average at least this far apart on screen."""
Y_LABEL_MARGIN_PX = 8

MAX_LINE_POINTS = 1500
"""A polyline with more vertices than twice this is thinned before drawing (see
:func:`_decimate`): handing SDL 10,000 vertices costs more in Python lists than the
sub-pixel detail is worth."""


def draw_frame(
    surface: pygame.Surface,
    view: View,
    frame: RenderFrame,
    *,
    legend: bool = True,
    underlay: Callable[[pygame.Surface, View], None] | None = None,
) -> None:
    """Draw grid, axes, scale bar, robots, roles, paths and legend on ``surface``.

    The legend goes to the corner of the view that covers the fewest robot
    points, so it never hides the part of the robot being looked at.
    ``underlay(surface, view)``, if given, draws after the grid and before
    everything else (the sandbox's micrograph beneath the chain).
    """
    surface.fill(BACKGROUND)
    draw_grid(surface, view, frame.y_stretch)
    if underlay is not None:
        underlay(surface, view)
    if frame.target is not None and len(frame.target) >= 2:
        draw_polyline(surface, view, frame.target, TARGET, 3)
    for ghost in frame.ghosts:
        for r in frame.robots:
            draw_polyline(surface, view, ghost[r.start : r.stop], GHOST, 1)
    for path in frame.paths:
        draw_path(surface, view, path)
    radius = int(max(2, min(6, view.px_per_um * 0.8)))
    for r in frame.robots:
        _draw_robot(surface, view, frame, r, radius)
    if frame.hover is not None:
        pygame.draw.circle(surface, HOVER, view.to_px(frame.positions[frame.hover]), radius + 5, 2)
    draw_scale_bar(surface, view)
    if frame.title:
        surface.blit(font(22).render(frame.title, True, (30, 30, 30)), (10, 8))
    if legend:
        draw_legend(surface, frame, view)


def _draw_robot(surface: pygame.Surface, view: View, frame: RenderFrame, r: RobotSlice, radius: int) -> None:
    pts = frame.positions[r.start : r.stop]
    px = view.to_px(pts)
    roles = frame.roles[r.start : r.stop] if frame.roles is not None else None
    if len(px) >= 2:
        step = np.diff(px, axis=0)
        spacing = float(np.sqrt((step * step).sum(axis=1)).mean())
    else:
        spacing = np.inf
    if spacing >= DENSE_SPACING_PX:
        _polyline_px(surface, px, ROBOT_LINE, 2)
        if roles is None:
            for p in px:
                draw_marker(surface, PASSIVE, p, radius)
        else:
            for p, role in zip(px, roles.tolist()):
                draw_marker(surface, role, p, radius)
    else:
        # Dense: one polyline per run of equal roles; stress and threshold points still get a dot.
        width = 4
        if roles is None:
            _polyline_px(surface, px, ROLE_COLOURS[PASSIVE], width)
        else:
            cuts = np.flatnonzero(np.diff(roles)) + 1
            bounds = [0, *cuts.tolist(), len(px)]
            for a, b in itertools.pairwise(bounds):
                role = int(roles[a])
                # Each run includes the next run's first point so the line has no gaps.
                seg = px[a : min(b + 1, len(px))]
                colour = ROLE_COLOURS[ACTIVE if role == THRESHOLD else role]
                _polyline_px(surface, seg, colour, width)
            for k in np.flatnonzero((roles == STRESS) | (roles == THRESHOLD)).tolist():
                draw_marker(surface, int(roles[k]), px[k], radius)
    if frame.pinned is not None:
        for k in np.flatnonzero(frame.pinned[r.start : r.stop]).tolist():
            x, y = px[k]
            pygame.draw.rect(
                surface,
                PIN,
                pygame.Rect(int(x) - radius - 2, int(y) - radius - 2, 2 * radius + 5, 2 * radius + 5),
                2,
            )


def draw_marker(surface: pygame.Surface, role: int, centre: Sequence[float], radius: int) -> None:
    """A role's marker at ``centre`` (px), the shape of :data:`draw.palette.ROLE_MARKERS`:
    a star (stress point), a diamond (threshold point), a disc (active), a small disc (passive)."""
    x, y = float(centre[0]), float(centre[1])
    colour = ROLE_COLOURS[role]
    if role == STRESS:
        r_out, r_in = radius + 5, (radius + 5) * 0.45
        star = [
            (x + (r_out if k % 2 == 0 else r_in) * np.sin(k * np.pi / 5),
             y - (r_out if k % 2 == 0 else r_in) * np.cos(k * np.pi / 5))
            for k in range(10)
        ]  # fmt: skip
        pygame.draw.polygon(surface, colour, star)
        pygame.draw.polygon(surface, (40, 40, 40), star, 1)
    elif role == THRESHOLD:
        r = radius + 3
        diamond = [(x, y - r), (x + r, y), (x, y + r), (x - r, y)]
        pygame.draw.polygon(surface, colour, diamond)
        pygame.draw.polygon(surface, (40, 40, 40), diamond, 1)
    elif role == ACTIVE:
        pygame.draw.circle(surface, colour, (x, y), radius)
    else:
        pygame.draw.circle(surface, colour, (x, y), max(2, radius - 1))


def draw_path(surface: pygame.Surface, view: View, path_um: np.ndarray) -> None:
    """A stress path (n, 2) um: a solid line, with small waypoint dots when there are few."""
    px = view.to_px(path_um)
    if len(px) >= 2:
        _polyline_px(surface, px, PATH, PATH_WIDTH_PX)
    spacing = float(np.hypot(*np.diff(px, axis=0).T).mean()) if len(px) >= 2 else np.inf
    if len(px) <= MAX_WAYPOINT_MARKS and spacing >= WAYPOINT_MIN_SPACING_PX:
        for p in px:
            pygame.draw.circle(surface, PATH, p, PATH_WIDTH_PX)


def draw_polyline(
    surface: pygame.Surface, view: View, pts_um: np.ndarray, colour: tuple[int, int, int], width: int
) -> None:
    """A polyline given in um, drawn through ``view`` (thinned if very dense)."""
    if len(pts_um) >= 2:
        _polyline_px(surface, view.to_px(pts_um), colour, width)


def _polyline_px(surface: pygame.Surface, px: np.ndarray, colour: tuple[int, int, int], width: int) -> None:
    if len(px) > 2 * MAX_LINE_POINTS:
        px = _decimate(px)
    if len(px) >= 2:
        # Clamp far-off points: SDL's line drawing misbehaves with huge coordinates.
        pygame.draw.lines(surface, colour, False, np.clip(px, -1e5, 1e5).tolist(), width)


def _decimate(px: np.ndarray) -> np.ndarray:
    """Thin a dense screen polyline (n, 2) px: keep every k-th vertex and both ends.

    k is chosen so that at most about :data:`MAX_LINE_POINTS` vertices remain;
    a vertex dropped lies between kept ones along the chain, so on a chain
    whose points are a pixel or less apart the picture changes by at most a
    few pixels.
    """
    k = int(np.ceil(len(px) / MAX_LINE_POINTS))
    keep = px[::k]
    if (len(px) - 1) % k:
        keep = np.concatenate([keep, px[-1:]])
    return keep


UM = "\u00b5m"
"""The unit as every label writes it."""
AXIS_BAND_PX = 20
"""Height of the band at the bottom that holds the x labels; nothing else goes there."""


def y_grid(
    view: View, y_stretch: tuple[float, float] = (1.0, 0.0)
) -> tuple[float, list[tuple[float, float]]]:
    """The y grid of ``view``: (major step in true um, [(drawn y um, true y um) of every line every
    major / 5]). Under a vertical stretch ``(factor, y0)`` a drawn y is ``y0 + (true - y0) * factor``,
    so the lines fall on round *true* values and the labels read the shape's real heights."""
    factor, y0 = y_stretch
    _, lo, _, hi = view.visible_um()
    true_lo, true_hi = sorted((y0 + (lo - y0) / factor, y0 + (hi - y0) / factor))
    major = nice_step(80.0 / (view.px_per_um * factor))
    minor = major / 5
    lines = [
        (y0 + (k * minor - y0) * factor, k * minor)
        for k in range(int(np.floor(true_lo / minor)), int(np.ceil(true_hi / minor)) + 1)
    ]
    return major, lines


def draw_grid(surface: pygame.Surface, view: View, y_stretch: tuple[float, float] = (1.0, 0.0)) -> None:
    """Grid lines every 1-2-5 um step (about 80 px apart) with labels in um; under a vertical
    stretch ``(factor, y0 um)`` the y lines and labels are at true heights (:func:`y_grid`)."""
    w, h = view.size_px
    x0, _, x1, _ = view.visible_um()
    major = nice_step(80.0 / view.px_per_um)
    minor = major / 5
    y_major, y_lines = y_grid(view, y_stretch)
    y_minor_px = y_major / 5 * view.px_per_um * y_stretch[0]
    label_font = font(16)
    for step, colour, majors_only in ((minor, GRID_MINOR, False), (major, GRID_MAJOR, True)):
        if step * view.px_per_um >= 6:
            for k in range(int(np.floor(x0 / step)), int(np.ceil(x1 / step)) + 1):
                x = view.to_px((k * step, 0.0))[0]
                pygame.draw.line(surface, colour, (x, 0), (x, h))
        if majors_only or y_minor_px >= 6:  # minor lines first, majors drawn over them
            for drawn, true in y_lines:
                if majors_only and not _on_step(true, y_major):
                    continue
                y = view.to_px((0.0, drawn))[1]
                pygame.draw.line(surface, colour, (0, y), (w, y))
    x_title_left = w - 12 - font(18).size(f"x ({UM})")[0]
    for k in range(int(np.floor(x0 / major)), int(np.ceil(x1 / major)) + 1):
        x = view.to_px((k * major, 0.0))[0]
        img = label_font.render(_fmt(k * major), True, AXIS_TEXT)
        if x + 3 + img.get_width() < x_title_left:  # the axis title keeps the band's right end
            surface.blit(img, (x + 3, h - 16))
    for drawn, true in y_lines:
        y = view.to_px((0.0, drawn))[1]
        if not _on_step(true, y_major) or y > h - AXIS_BAND_PX - 4 or y < 52:
            continue  # keep the bottom band for the x labels, the top for the title and y title
        img = label_font.render(_fmt(round(true / y_major) * y_major), True, AXIS_TEXT)
        surface.blit(img, (Y_LABEL_MARGIN_PX, y - 14))
    _axis_titles(surface, view)


def _on_step(value: float, step: float) -> bool:
    """Whether ``value`` (um) is a whole number of ``step`` (to a part in 10^6 of the step)."""
    return abs(value / step - round(value / step)) < 1e-6


def _axis_titles(surface: pygame.Surface, view: View) -> None:
    """``x (µm)`` at the right end of the x-label band, ``y (µm)`` above the y labels."""
    w, h = view.size_px
    title_font = font(18)
    x_title = title_font.render(f"x ({UM})", True, AXIS_TEXT)
    surface.blit(x_title, x_title.get_rect(bottomright=(w - 6, h - 2)))
    surface.blit(title_font.render(f"y ({UM})", True, AXIS_TEXT), (Y_LABEL_MARGIN_PX, 32))


def draw_scale_bar(surface: pygame.Surface, view: View) -> None:
    """A scale bar of a round length (um) at the bottom right, on its own white box
    above the x-label band, so it never overlaps the axis labels."""
    w, h = view.size_px
    length = nice_step(120.0 / view.px_per_um)
    px = length * view.px_per_um
    text = font(18).render(f"{_fmt(length)} {UM}", True, (20, 20, 20))
    box_w = max(px, text.get_width()) + 20
    box = pygame.Rect(int(w - box_w - 10), int(h - AXIS_BAND_PX - 46), int(box_w), 42)
    pygame.draw.rect(surface, (255, 255, 255), box)
    pygame.draw.rect(surface, (180, 180, 180), box, 1)
    x1, y = box.right - 10, box.bottom - 10
    x0 = x1 - px
    pygame.draw.line(surface, (20, 20, 20), (x0, y), (x1, y), 3)
    pygame.draw.line(surface, (20, 20, 20), (x0, y - 5), (x0, y + 5), 2)
    pygame.draw.line(surface, (20, 20, 20), (x1, y - 5), (x1, y + 5), 2)
    surface.blit(text, (box.right - 10 - text.get_width(), box.top + 5))


LegendEntry = tuple[tuple[int, int, int], str, str]
"""(colour, label, how it is drawn: a role name ``role:N``, ``line``, ``faint``, ``thick`` or ``square``)."""


def legend_entries(frame: RenderFrame) -> list[LegendEntry]:
    """(colour, label, glyph) of every legend line for ``frame``, drawn as the thing is drawn."""
    entries: list[LegendEntry] = [
        (ROLE_COLOURS[c], ROLE_LABELS[c], f"role:{c}") for c in (STRESS, ACTIVE, THRESHOLD, PASSIVE)
    ]
    if frame.pinned is not None and frame.pinned.any():
        entries.append((PIN, "pinned", "square"))
    if frame.paths:
        entries.append((PATH, "stress path", "line"))
    if frame.ghosts:
        entries.append((GHOST, "before push", "faint"))
    if frame.target is not None:
        entries.append((TARGET, "target", "thick"))
    return entries


def legend_rect(surface: pygame.Surface, frame: RenderFrame, view: View | None = None) -> pygame.Rect:
    """Where the legend goes: the candidate corner covering the fewest robot points.

    Candidates are top right, top left (below the title) and bottom left
    (above the x labels); ties keep that order. Without a view, top right.
    """
    f = font(18)
    entries = legend_entries(frame)
    width = max(f.size(label)[0] for _, label, _ in entries) + 34
    height = 20 * len(entries) + 8
    w, h = surface.get_size()
    m = LEGEND_MARGIN_PX
    candidates = [
        pygame.Rect(w - width - m, 8, width, height),
        pygame.Rect(m, 34, width, height),
        pygame.Rect(m + 30, h - AXIS_BAND_PX - height - 4, width, height),
    ]
    if view is None or len(frame.positions) == 0:
        return candidates[0]
    px = view.to_px(frame.positions)

    def covered(rect: pygame.Rect) -> int:
        pad = 8  # points just outside the box are hidden by their own radius
        inside = (
            (px[:, 0] >= rect.left - pad)
            & (px[:, 0] <= rect.right + pad)
            & (px[:, 1] >= rect.top - pad)
            & (px[:, 1] <= rect.bottom + pad)
        )
        return int(inside.sum())

    counts = [covered(c) for c in candidates]
    return candidates[counts.index(min(counts))]


def draw_legend(surface: pygame.Surface, frame: RenderFrame, view: View | None = None) -> None:
    """The role colours (and pins, paths, ghosts, target when shown) in a box."""
    f = font(18)
    box = legend_rect(surface, frame, view)
    pygame.draw.rect(surface, (255, 255, 255), box)
    pygame.draw.rect(surface, (180, 180, 180), box, 1)
    for k, (colour, label, glyph) in enumerate(legend_entries(frame)):
        cy = box.top + 14 + 20 * k
        a, b = (box.left + 6, cy), (box.left + 22, cy)
        if glyph.startswith("role:"):
            draw_marker(surface, int(glyph[5:]), (box.left + 14, cy), 4)
        elif glyph == "square":
            pygame.draw.rect(surface, colour, pygame.Rect(box.left + 8, cy - 6, 13, 13), 2)
        else:  # lines as the view draws them: path, ghost (1 px), target (3 px)
            pygame.draw.line(surface, colour, a, b, {"line": PATH_WIDTH_PX, "faint": 1, "thick": 3}[glyph])
        surface.blit(f.render(label, True, (30, 30, 30)), (box.left + 26, cy - 7))


def _fmt(value: float) -> str:
    return f"{value:g}"
