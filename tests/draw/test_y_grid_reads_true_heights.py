"""Under a vertical exaggeration the replay PNG's y grid is placed and labelled in true um.

Worked by hand for a 960 x 640 px view centred on (0, 10) um at 4 px/um: it shows y from
-70 to 90 um as drawn. Stretched 4 times about y = 10 um, that is true y -10 to 30 um; the
major step is the 1-2-5 step above 80 px / (4 px/um * 4) = 5 um, so 5 um, and a true height
t is drawn at 10 + 4 (t - 10) um, on pixel row 320 - 4 (drawn - 10).
"""

from __future__ import annotations

import os

import numpy as np
import pygame

from draw.render import BACKGROUND, GRID_MAJOR, draw_grid, y_grid
from draw.view import View

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

VIEW = View(center_um=(0.0, 10.0), px_per_um=4.0, size_px=(960, 640))


def test_the_major_lines_fall_on_round_true_heights() -> None:
    major, lines = y_grid(VIEW, (4.0, 10.0))
    assert major == 5.0
    majors = [(drawn, true) for drawn, true in lines if abs(true / major - round(true / major)) < 1e-9]
    assert [true for _, true in majors] == [-10.0, -5.0, 0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0]
    assert [drawn for drawn, _ in majors] == [-70.0, -50.0, -30.0, -10.0, 10.0, 30.0, 50.0, 70.0, 90.0]


def test_without_a_stretch_the_grid_is_the_drawn_one() -> None:
    major, lines = y_grid(VIEW)
    assert major == 20.0  # 80 px / 4 px/um = 20 um
    assert all(drawn == true for drawn, true in lines)
    assert lines[0][1] <= -70.0 and lines[-1][1] >= 90.0  # the whole visible height is covered


def test_the_drawn_grid_line_of_true_zero_is_where_the_stretch_puts_it() -> None:
    pygame.init()
    surface = pygame.Surface(VIEW.size_px)
    surface.fill(BACKGROUND)
    draw_grid(surface, VIEW, (4.0, 10.0))
    column = 488  # between the x lines (every 16 px from column 480)
    # true 0 um -> drawn -30 um -> row 320 - 4 * (-40) = 480: a major line.
    assert tuple(surface.get_at((column, 480)))[:3] == GRID_MAJOR
    # drawn 0 um (row 360) is true 7.5 um: no line there (the old grid put a major line on it).
    assert tuple(surface.get_at((column, 360)))[:3] == BACKGROUND
    assert np.isclose(VIEW.to_px((0.0, -30.0))[1], 480.0)
