"""The inspecting tools' mouse gestures: the ruler's drag and the clicks that draw a robot.

:mod:`sandbox.events` hands a left press here first; what the tools then show
is drawn by :func:`draw_tools` (on the view, after the chain).
"""

from __future__ import annotations

import pygame

from draw.palette import PREDICTED
from draw.view import View

from .ruler import Ruler, draw_ruler
from .state import AppState


def press(state: AppState, pos: tuple[int, int], mods: int) -> bool:
    """A left press at ``pos`` (px): start the ruler (with Ctrl) or add a vertex of the
    robot being drawn. True if a tool took the press."""
    if mods & pygame.KMOD_CTRL:
        here = state.view.to_um(pos)
        state.ruler = Ruler(here, here)
        state.ruler_dragging = True
        return True
    if state.drawing is not None:
        state.drawing.append(state.view.to_um(pos))
        n = len(state.drawing)
        state.message = f"drawing a robot: {n} vertex(es); Enter finishes, N or Esc cancels"
        return True
    return False


def drag_ruler(state: AppState, pos: tuple[int, int]) -> None:
    """Move the ruler's end to ``pos`` (px)."""
    if state.ruler is not None:
        state.ruler.end_um = state.view.to_um(pos)
        state.message = f"ruler: {state.ruler.text()}"


def draw_tools(surface: pygame.Surface, view: View, state: AppState) -> None:
    """The robot being drawn (its vertices and the segment to the cursor) and the ruler."""
    if state.drawing:
        px = [tuple(view.to_px(p)) for p in state.drawing]
        if len(px) >= 2:
            pygame.draw.lines(surface, PREDICTED, False, px, 3)
        pygame.draw.line(surface, PREDICTED, px[-1], state.mouse_pos, 1)
        for p in px:
            pygame.draw.circle(surface, PREDICTED, p, 4)
    if state.ruler is not None:
        draw_ruler(surface, view, state.ruler)
