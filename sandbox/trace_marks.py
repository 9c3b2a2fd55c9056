"""The trace tool's candidates: what ``trace`` finds in the background, each with its verdict.

When the trace tool starts (key ``A``) over a background image, the image the
sandbox shows (a video's current frame) is traced once by
:func:`observe.trace.find_filaments`, the detection the ``trace`` command runs,
and :func:`observe.preview.marks` turns the result into the marks that
``trace --preview PNG`` draws: each robot's centreline with its name and length
(um), each scale bar's box with its length (px), its text labels' boxes, and
each rejected candidate's path with why (too short, too faint, artefact). Here
they are drawn with pygame over the view, placed through the background's
:class:`observe.pixels.PixelMap`, so they lie on the filaments at any zoom.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pygame

from draw.render import font
from draw.view import View
from observe.pixels import PixelMap

if TYPE_CHECKING:
    from observe.preview import Mark

    from .background import Background

TEXT_PX = 18
TEXT_GROUND = (20, 20, 20)


def trace_marks(grey: np.ndarray, pixel_map: PixelMap) -> list[Mark]:
    """The preview's marks of ``grey`` (0..1): the trace command's detection and verdicts, with
    lengths in um through ``pixel_map``."""
    from observe.candidates import robot_names
    from observe.preview import marks
    from observe.trace import find_filaments

    result = find_filaments(grey)
    return marks(result, robot_names(len(result.filaments)), pixel_map.um_per_px, "µm")


def shown_grey(bg: Background) -> np.ndarray:
    """The image the background shows now (0..1): a video's current frame, else the still."""
    if bg.frames is not None:
        return bg.frames[bg.frame_index].astype(float) / 255.0
    return bg.grey


def summary(found: list[Mark]) -> str:
    """``trace: 1 robot, 1 scale bar, 3 rejected`` for the status line."""
    counts = {k: sum(m.kind == k for m in found) for k in ("robot", "scale bar", "rejected")}
    words = [f"{n} {k}{'s' if n != 1 and k != 'rejected' else ''}" for k, n in counts.items()]
    return "trace: " + ", ".join(words)


def draw_marks(surface: pygame.Surface, found: list[Mark], pixel_map: PixelMap, view: View) -> None:
    """Each mark's line and text on the screen, image px -> um -> screen px."""
    text_font = font(TEXT_PX)
    for m in found:
        if len(m.points_px) >= 2:
            screen = view.to_px(pixel_map.to_um(m.points_px))
            pygame.draw.lines(surface, m.colour, False, screen.tolist(), m.width)
        if m.text:
            picture = text_font.render(m.text, True, m.colour, TEXT_GROUND)  # readable on any image
            x, y = view.to_px(pixel_map.to_um(np.asarray([m.text_px], float))[0])
            box = picture.get_rect()
            if m.anchor == "mm":
                box.center = (round(x), round(y))
            else:  # left, on the baseline (near enough: the font's bottom)
                box.bottomleft = (round(x), round(y))
            surface.blit(picture, box)
