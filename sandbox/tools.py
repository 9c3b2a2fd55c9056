"""The inspecting tools' mouse gestures: the ruler's drag.

:mod:`sandbox.events` hands a left press here first; what the tools then show
is drawn by :func:`draw_tools` (on the view, after the chain).
"""

from __future__ import annotations

import pygame

from draw.view import View

from .ruler import Ruler, draw_ruler
from .state import AppState


def press(state: AppState, pos: tuple[int, int], mods: int) -> bool:
    """A left press at ``pos`` (px): start the ruler (with Ctrl). True if it took the press."""
    if mods & pygame.KMOD_CTRL:
        here = state.view.to_um(pos)
        state.ruler = Ruler(here, here)
        state.ruler_dragging = True
        return True
    return False


def drag_ruler(state: AppState, pos: tuple[int, int]) -> None:
    """Move the ruler's end to ``pos`` (px)."""
    if state.ruler is not None:
        state.ruler.end_um = state.view.to_um(pos)
        state.message = f"ruler: {state.ruler.text()}"


def draw_tools(surface: pygame.Surface, view: View, state: AppState) -> None:
    """The ruler, until dismissed."""
    if state.ruler is not None:
        draw_ruler(surface, view, state.ruler)
