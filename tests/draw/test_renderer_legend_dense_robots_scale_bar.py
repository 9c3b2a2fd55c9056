"""The shared renderer: legend placement, dense robots, layout of the scale bar."""

from __future__ import annotations

import numpy as np
import pygame

from draw.render import (
    AXIS_BAND_PX,
    PATH,
    ROLE_COLOURS,
    RenderFrame,
    draw_frame,
    legend_rect,
)
from draw.view import View
from sim_core.model.chain import RobotSlice
from sim_core.model.roles import ACTIVE, PASSIVE, STRESS


def _surface(size: tuple[int, int]) -> pygame.Surface:
    pygame.display.init()
    pygame.font.init()
    return pygame.Surface(size)


def _count(surface: pygame.Surface, colour: tuple[int, int, int]) -> int:
    px = pygame.surfarray.array3d(surface).reshape(-1, 3).astype(int)
    return int((np.abs(px - colour).sum(axis=1) < 20).sum())


def test_legend_moves_off_a_robot_in_the_top_right_corner() -> None:
    surface = _surface((800, 600))
    view = View(center_um=(0.0, 0.0), px_per_um=1.0, size_px=(800, 600))
    # A robot along the top edge on the right: exactly where the legend would go by default.
    x = np.linspace(100, 390, 60)
    pos = np.column_stack([x, np.full_like(x, 280.0)])
    frame = RenderFrame(positions=pos, robots=[RobotSlice("r", 0, len(pos))])
    box = legend_rect(surface, frame, view)
    px = view.to_px(pos)
    inside = (
        (px[:, 0] >= box.left) & (px[:, 0] <= box.right) & (px[:, 1] >= box.top) & (px[:, 1] <= box.bottom)
    )
    assert not inside.any()
    assert box.left < 400  # it left the top-right corner
    # A robot in the middle keeps the legend top right.
    mid = RenderFrame(positions=pos * 0.1, robots=[RobotSlice("r", 0, len(pos))])
    assert legend_rect(surface, mid, view).right > 700


def test_dense_robot_is_drawn_in_role_colours_without_gaps() -> None:
    surface = _surface((1000, 300))
    n = 10_001
    x = np.linspace(0.0, 50_000.0, n)
    pos = np.column_stack([x, np.zeros(n)])
    roles = np.full(n, PASSIVE, dtype=np.int8)
    roles[-2000:-1] = ACTIVE
    roles[-1] = STRESS
    view = View(size_px=(1000, 300))
    view.frame(pos)
    frame = RenderFrame(positions=pos, robots=[RobotSlice("r", 0, n)], roles=roles)
    draw_frame(surface, view, frame, legend=False)
    assert _count(surface, ROLE_COLOURS[PASSIVE]) > 1000
    assert _count(surface, ROLE_COLOURS[ACTIVE]) > 200
    assert _count(surface, ROLE_COLOURS[STRESS]) > 10
    # The line is continuous: every screen column along the robot has robot colour on its row.
    row = round(view.to_px(pos[0])[1])
    x0, x1 = (round(v) for v in view.to_px(pos[[0, -1]])[:, 0])
    band = pygame.surfarray.array3d(surface)[x0 + 2 : x1 - 8, row - 2 : row + 3].astype(int)
    robot = np.zeros(band.shape[:2], dtype=bool)
    for role in (PASSIVE, ACTIVE):
        robot |= np.abs(band - ROLE_COLOURS[role]).sum(axis=2) < 20
    assert robot.any(axis=1).all()


def test_scale_bar_box_stays_above_the_x_labels() -> None:
    surface = _surface((600, 400))
    view = View(center_um=(0.0, 0.0), px_per_um=2.0, size_px=(600, 400))
    frame = RenderFrame(positions=np.zeros((0, 2)), robots=[])
    draw_frame(surface, view, frame, legend=False)
    white = pygame.surfarray.array3d(surface)[:, :, :].astype(int)
    # The scale bar box is white; it must not reach into the bottom label band.
    band = white[:, 400 - AXIS_BAND_PX :]
    assert not (np.abs(band - (255, 255, 255)).sum(axis=2) == 0).any()
    assert (np.abs(white[:, : 400 - AXIS_BAND_PX] - (255, 255, 255)).sum(axis=2) == 0).sum() > 2000


def _path_pixels(path: np.ndarray) -> int:
    surface = _surface((600, 400))
    view = View(center_um=(0.0, 0.0), px_per_um=2.0, size_px=(600, 400))
    frame = RenderFrame(positions=np.zeros((0, 2)), robots=[], paths=[path])
    draw_frame(surface, view, frame, legend=False)
    return _count(surface, PATH)


def test_stress_path_is_a_clear_line_with_waypoint_marks_only_when_few() -> None:
    line = np.array([[-100.0, -60.0], [100.0, 60.0]])  # about 466 px long on screen
    plain = _path_pixels(line)
    assert plain > 2.5 * 466  # at least ~3 px wide, not a hairline
    dragged = _path_pixels(np.column_stack([np.linspace(-100, 100, 300), np.linspace(-60, 60, 300)]))
    assert dragged < plain + 100  # hundreds of waypoints: no marks hatching the line
    few = _path_pixels(np.column_stack([np.linspace(-100, 100, 5), np.linspace(-60, 60, 5)]))
    assert few > plain + 5 * 5  # a small dot on each of 5 waypoints


def test_axis_numbers_are_dark_and_clear_of_the_left_edge() -> None:
    surface = _surface((600, 400))
    view = View(center_um=(0.0, 0.0), px_per_um=2.0, size_px=(600, 400))
    draw_frame(surface, view, RenderFrame(positions=np.zeros((0, 2)), robots=[]), legend=False)
    rgb = pygame.surfarray.array3d(surface).astype(int)  # (x, y, 3)
    # The y labels sit in the left strip between the title band and the x-label band.
    strip = rgb[:40, 40 : 400 - AXIS_BAND_PX - 4].sum(axis=2)
    text = strip < 3 * 150
    assert text.any()
    assert strip.min() < 3 * 70  # dark text, not a faint grey
    assert np.flatnonzero(text.any(axis=1)).min() >= 6  # a margin from the left edge
