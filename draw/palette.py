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

from typing import TYPE_CHECKING

from sim_core.model import ACTIVE, PASSIVE, STRESS, THRESHOLD

if TYPE_CHECKING:  # matplotlib loads only where a colour map is made
    from matplotlib.colors import ListedColormap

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


def sequential_map() -> ListedColormap:
    """The colour map for many ordered values (a sweep's lines and colour bar): viridis over
    :data:`SEQUENTIAL_RANGE`, colour-blind safe and monotonic in lightness. matplotlib loads
    here only (the sandbox never calls it)."""
    import numpy as np
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap

    lo, hi = SEQUENTIAL_RANGE
    return ListedColormap(colormaps["viridis"](np.linspace(lo, hi, 256)), name="mfcr_sequential")
