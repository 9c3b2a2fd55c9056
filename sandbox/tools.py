"""The inspecting tools' mouse gestures: the ruler's drag.

:mod:`sandbox.events` hands a left press here first; what the tools then show
is drawn by :func:`draw_tools` (on the view, after the chain).
"""

from __future__ import annotations

import pygame

from draw.view import View

from .ruler import Ruler, draw_ruler
from .state import ToolState
from .status_line import StatusLine


def press(tools: ToolState, view: View, pos: tuple[int, int], mods: int) -> bool:
    """A left press at ``pos`` (px): start the ruler (with Ctrl). True if it took the press."""
    if mods & pygame.KMOD_CTRL:
        here = view.to_um(pos)
        tools.ruler = Ruler(here, here)
        tools.ruler_dragging = True
        return True
    return False


def drag_ruler(tools: ToolState, view: View, status: StatusLine, pos: tuple[int, int]) -> None:
    """Move the ruler's end to ``pos`` (px)."""
    if tools.ruler is not None:
        tools.ruler.end_um = view.to_um(pos)
        status.say(f"ruler: {tools.ruler.text()}")


def draw_tools(surface: pygame.Surface, view: View, tools: ToolState) -> None:
    """The ruler, until dismissed."""
    if tools.ruler is not None:
        draw_ruler(surface, view, tools.ruler)
