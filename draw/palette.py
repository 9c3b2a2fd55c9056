"""The one palette of every picture: the sandbox, the replay PNGs and the matplotlib figures.

Colours are Okabe and Ito's colour-blind-safe set ("Color Universal Design",
2008), one colour per meaning wherever it is drawn: the target shape is
bluish green in the sandbox and in ``plan.png`` alike. Roles differ by marker
shape as well as colour (:data:`ROLE_MARKERS`), so a reader who cannot tell
two colours apart still can tell the roles. No pygame import: the figure
writers use this module without a display.

``tests/draw/test_palette_colours_stay_apart.py`` checks that the role colours stay apart under
simulated deuteranopia, protanopia and tritanopia (Machado et al. 2009,
severity 1) by at least :data:`MIN_ROLE_DELTA_E` (CIEDE2000).
"""

from __future__ import annotations

import functools

from sim_core.model import ACTIVE, PASSIVE, STRESS, THRESHOLD

RGB = tuple[int, int, int]

# Okabe-Ito
BLACK: RGB = (0, 0, 0)
ORANGE: RGB = (230, 159, 0)
SKY_BLUE: RGB = (86, 180, 233)
BLUISH_GREEN: RGB = (0, 158, 115)
YELLOW: RGB = (240, 228, 66)
BLUE: RGB = (0, 114, 178)
VERMILLION: RGB = (213, 94, 0)
REDDISH_PURPLE: RGB = (204, 121, 167)

ROLE_COLOURS: dict[int, RGB] = {
    STRESS: VERMILLION,
    ACTIVE: ORANGE,
    THRESHOLD: SKY_BLUE,
    PASSIVE: BLUE,
}
ROLE_LABELS = {STRESS: "stress point", ACTIVE: "active", THRESHOLD: "threshold point", PASSIVE: "passive"}
ROLE_MARKERS = {STRESS: "*", ACTIVE: "o", THRESHOLD: "D", PASSIVE: "."}
"""matplotlib marker codes; the renderer draws the same shapes (star, disc, diamond, small disc)."""
MIN_ROLE_DELTA_E = 10.0
"""Smallest CIEDE2000 distance between two role colours, seen normally or under any of the
three simulated colour-vision deficiencies (the palette reaches 12.5)."""

PATH: RGB = REDDISH_PURPLE
"""A stress point's path (sandbox, replay PNGs, figures, planned paths)."""
TARGET: RGB = BLUISH_GREEN
"""A target shape, everywhere."""
PREDICTED: RGB = BLUE
"""The model's predicted shape in plan and fit figures."""
OBSERVED: RGB = BLACK
"""An observed shape (fit)."""
PIN: RGB = BLACK
GHOST: RGB = (150, 150, 160)
"""The shape before a push / the initial shape: a faint grey line."""
RULER: RGB = BLACK
HOVER: RGB = YELLOW

PUSH_COLOURS: tuple[RGB, ...] = (BLUE, VERMILLION, BLUISH_GREEN, BLACK, REDDISH_PURPLE)
"""The shape after push 1, 2, ... in figures (cycling): each at least 3:1 (WCAG) on white,
so orange, sky blue and yellow are left out."""

DRIVEN_COLOURS: tuple[RGB, ...] = (VERMILLION, REDDISH_PURPLE, ORANGE, BLACK, SKY_BLUE)
"""One colour per driven point in plan figures (not the target's or the prediction's)."""


def hex_colour(rgb: RGB) -> str:
    """``#rrggbb`` for matplotlib."""
    return "#{:02x}{:02x}{:02x}".format(*rgb)


def push_colour(k: int) -> str:
    """The figure colour of the shape after push ``k`` (0-based), as ``#rrggbb``."""
    return hex_colour(PUSH_COLOURS[k % len(PUSH_COLOURS)])


SEQUENTIAL_RANGE = (0.0, 0.82)
"""The stretch of viridis that colours a sweep's many values: its palest quarter of yellow
vanishes on white, so it stops short of it."""
SEQUENTIAL_ANCHORS: tuple[RGB, ...] = (
    (68, 1, 84), (72, 20, 103), (72, 37, 118), (69, 53, 129), (64, 69, 136), (58, 83, 139),
    (51, 98, 141), (46, 111, 142), (41, 123, 142), (36, 135, 142), (32, 147, 140), (31, 160, 136),
    (38, 173, 129), (55, 184, 120), (78, 195, 107), (105, 205, 91), (134, 213, 73),
)  # fmt: skip
"""viridis over :data:`SEQUENTIAL_RANGE` at 17 evenly spaced places (entries 0, 16, ..., 240 and
255 of the 256-entry map matplotlib made from it), joined linearly: within 3.6/255 of viridis
everywhere, without loading matplotlib."""
SEQUENTIAL_SIZE = 256
"""Entries of the sequential map (as matplotlib's maps: a value picks the nearest below)."""


@functools.cache
def sequential_table() -> tuple[RGB, ...]:
    """The sequential map's :data:`SEQUENTIAL_SIZE` colours, dark to light."""
    last = SEQUENTIAL_SIZE - 1
    step = last / (len(SEQUENTIAL_ANCHORS) - 1)
    out = []
    for i in range(SEQUENTIAL_SIZE):
        k = min(int(i / step), len(SEQUENTIAL_ANCHORS) - 2)
        t = (i - k * step) / step
        a, b = SEQUENTIAL_ANCHORS[k], SEQUENTIAL_ANCHORS[k + 1]
        out.append(tuple(round(x + (y - x) * t) for x, y in zip(a, b)))
    return tuple(out)  # type: ignore[return-value]


def sequential_rgb(t: float) -> RGB:
    """The sequential map's colour at ``t`` in 0..1 (clipped), as matplotlib would pick it."""
    return sequential_table()[min(SEQUENTIAL_SIZE - 1, max(0, int(t * SEQUENTIAL_SIZE)))]
