"""The sandbox's input: pygame events to pushes, pins, pans, zooms and table actions.

Keys and panel buttons go through :data:`sandbox.controls.TABLE` to
:meth:`sandbox.actions.Actions.do`; the mouse gestures of that table (drag
to push, Shift+click to pin, right-drag to pan, wheel to zoom) are handled
here, as are the scene picker and the confirmation dialog's buttons.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pygame
import pygame_gui

from . import controls, tools
from .actions import PLANNING_REFUSAL, Actions
from .dialogs import Dialogs
from .image_tools import ImageTools
from .plan_control import PlanController
from .state import PlaybackState, SessionState, ToolState, ViewState, Window
from .status_line import StatusLine
from .storage import Storage

PICK_PX = 8.0
"""A press picks the nearest point within this many screen pixels."""
WHEEL_ZOOM = 1.15
"""Zoom factor per wheel notch."""


@dataclass(frozen=True)
class InputParts:
    """The parts events are handed to."""

    actions: Actions
    dialogs: Dialogs
    plans: PlanController
    storage: Storage
    image_tools: ImageTools


class Input:
    """Handles one pygame event at a time."""

    def __init__(
        self,
        window: Window,
        view: ViewState,
        tools: ToolState,
        play: PlaybackState,
        live: SessionState,
        status: StatusLine,
        parts: InputParts,
    ) -> None:
        self.window, self.view, self.tools, self.play = window, view, tools, play
        self.live, self.status = live, status
        self.actions = parts.actions
        self.dialogs = parts.dialogs
        self.plans = parts.plans
        self.storage = parts.storage
        self.image_tools = parts.image_tools

    def handle(self, event: pygame.event.Event) -> None:
        """One event: the panel and dialogs see it first, then the keys, then the mouse."""
        window, view = self.window, self.view
        if event.type == pygame.QUIT:
            window.alive = False
            return
        if event.type == pygame.MOUSEMOTION:
            view.mouse_pos = _pos(event)
        if event.type in (pygame.MOUSEBUTTONDOWN, pygame.MOUSEBUTTONUP) and event.button == 1:
            view.mouse_held = event.type == pygame.MOUSEBUTTONDOWN
            if not view.mouse_held and window.panel.sliders.released():  # a slider let go: apply
                self.actions.apply_params()
        consumed = view.show_ui and window.manager.process_events(event)
        if event.type >= pygame.USEREVENT:  # pygame_gui's own events
            self._ui_event(event)
        elif event.type == pygame.KEYDOWN:
            self._key(event, consumed)
        elif not consumed or self.live.dragging:
            self._mouse(event)

    def _key(self, event: pygame.event.Event, consumed: bool) -> None:
        busy = self.dialogs.dialog is not None or self.storage.file_dialogs.dialog is not None
        if consumed or (self.view.show_ui and self.window.panel.focused_entry()) or busy:
            return
        if self.image_tools.handle_event(event):
            return  # a calibration or hand trace in progress takes every key
        action = controls.action_for_key(event.key, event.mod)
        if action is not None:
            self.actions.do(action)

    def _mouse(self, event: pygame.event.Event) -> None:
        if self.image_tools.handle_event(event):
            return  # a click of a calibration or hand trace
        if event.type == pygame.MOUSEBUTTONDOWN:
            self._mouse_down(event)
        elif event.type == pygame.MOUSEMOTION:
            self._mouse_motion(event)
        elif event.type == pygame.MOUSEBUTTONUP:
            self._mouse_up(event)
        elif event.type == pygame.MOUSEWHEEL and self._in_view(self.view.mouse_pos):
            zoom = WHEEL_ZOOM ** float(getattr(event, "precise_y", event.y))
            self.view.view.zoom_at(self.view.mouse_pos, zoom)

    def _in_view(self, pos: tuple[int, int]) -> bool:
        return self.view.in_view(pos) and self.dialogs.dialog is None

    def pick(self, pos: tuple[float, float], *, free_only: bool) -> int | None:
        """The flat index of the nearest point within :data:`PICK_PX` of screen ``pos``."""
        state = self.live.session.state
        px = self.view.view.to_px(state.positions)
        d2 = (px[:, 0] - pos[0]) ** 2 + (px[:, 1] - pos[1]) ** 2
        if free_only:
            d2 = np.where(state.pinned, np.inf, d2)
        k = int(np.argmin(d2))
        return k if d2[k] <= PICK_PX * PICK_PX else None

    def _mouse_down(self, event: pygame.event.Event) -> None:
        pos = _pos(event)
        if not self._in_view(pos):
            return
        if event.button == 1:
            if self.play.planner is not None:
                self.status.say(PLANNING_REFUSAL)
                return
            mods = pygame.key.get_mods() | getattr(event, "mod", 0)
            if tools.press(self.tools, self.view.view, pos, mods):  # the ruler (Ctrl)
                return
            if mods & pygame.KMOD_SHIFT:
                self._toggle_pin(pos)
                return
            k = self.pick(pos, free_only=True)
            if k is not None:
                self.plans.stop_playback()
                self.play.running_to_end = False
                self.status.clear()
                self.live.session.begin_push(k)
                self.live.dragging = True
        elif event.button == 3:
            self.view.panning_from = pos

    def _toggle_pin(self, pos: tuple[int, int]) -> None:
        k = self.pick(pos, free_only=False)
        if k is not None:
            self.plans.stop_playback()
            pinned = self.live.session.toggle_pin(k)
            what = "pinned" if pinned else "unpinned"
            self.status.say(f"point {k} {what} (recorded with the next push)")

    def _mouse_motion(self, event: pygame.event.Event) -> None:
        view, pos = self.view, _pos(event)
        if self.tools.ruler_dragging:
            tools.drag_ruler(self.tools, view.view, self.status, pos)
        elif self.live.dragging:
            self.live.session.add_waypoint(view.view.to_um(pos))
        elif view.panning_from is not None:
            view.view.pan_px(pos[0] - view.panning_from[0], pos[1] - view.panning_from[1])
            view.panning_from = pos
        else:
            view.hover = self.pick(pos, free_only=False) if self._in_view(pos) else None

    def _mouse_up(self, event: pygame.event.Event) -> None:
        pos = _pos(event)
        if event.button == 1 and self.tools.ruler_dragging:
            tools.drag_ruler(self.tools, self.view.view, self.status, pos)
            self.tools.ruler_dragging = False
        elif event.button == 1 and self.live.dragging:
            self.live.session.add_waypoint(self.view.view.to_um(pos))
            self.live.session.release()
            self.live.dragging = False
        elif event.button == 3:
            self.view.panning_from = None

    def _ui_event(self, event: pygame.event.Event) -> None:
        panel, dialog = self.window.panel, self.dialogs.dialog
        if self.storage.file_dialogs.handle(event):
            return
        if event.type == pygame_gui.UI_BUTTON_PRESSED and event.ui_element in panel.buttons:
            self.actions.do(panel.buttons[event.ui_element])
        elif panel.sliders.handle(event, self.view.mouse_held):
            self.actions.apply_params()
        elif event.type == pygame_gui.UI_DROP_DOWN_MENU_CHANGED and event.ui_element is panel.scene_menu:
            self.storage.open_named(event.text)
        elif event.type == pygame_gui.UI_CONFIRMATION_DIALOG_CONFIRMED and event.ui_element is dialog:
            self.dialogs.confirmed()
        elif event.type == pygame_gui.UI_WINDOW_CLOSE and event.ui_element is dialog:
            self.dialogs.closed()


def _pos(event: pygame.event.Event) -> tuple[int, int]:
    """The event's position (px) as two ints."""
    x, y = event.pos
    return (int(x), int(y))
