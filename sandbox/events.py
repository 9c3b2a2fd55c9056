"""The sandbox's input: pygame events to pushes, pins, pans, zooms and table actions.

Keys and panel buttons go through :data:`sandbox.controls.TABLE` to
:meth:`sandbox.actions.Actions.do`; the mouse gestures of that table (drag
to push, Shift+click to pin, right-drag to pan, wheel to zoom) are handled
here, as are the scene picker and the confirmation dialog's buttons.
"""

from __future__ import annotations

import numpy as np
import pygame
import pygame_gui

from . import controls, tools
from .actions import PLANNING_REFUSAL, Actions
from .dialogs import Dialogs
from .plan_control import PlanController
from .state import AppState
from .storage import Storage

PICK_PX = 8.0
"""A press picks the nearest point within this many screen pixels."""
WHEEL_ZOOM = 1.15
"""Zoom factor per wheel notch."""


class Input:
    """Handles one pygame event at a time for one :class:`AppState`."""

    def __init__(
        self, state: AppState, actions: Actions, dialogs: Dialogs, plans: PlanController, storage: Storage
    ) -> None:
        self.state = state
        self.actions = actions
        self.dialogs = dialogs
        self.plans = plans
        self.storage = storage

    def handle(self, event: pygame.event.Event) -> None:
        """One event: the panel and dialogs see it first, then the keys, then the mouse."""
        st = self.state
        if event.type == pygame.QUIT:
            st.alive = False
            return
        if event.type == pygame.MOUSEMOTION:
            st.mouse_pos = tuple(event.pos)  # type: ignore[assignment]
        if event.type in (pygame.MOUSEBUTTONDOWN, pygame.MOUSEBUTTONUP) and event.button == 1:
            st.mouse_held = event.type == pygame.MOUSEBUTTONDOWN
            if not st.mouse_held and st.panel.sliders.released():  # a slider let go: apply
                self.actions.apply_params()
        consumed = st.show_ui and st.manager.process_events(event)
        if event.type >= pygame.USEREVENT:  # pygame_gui's own events
            self._ui_event(event)
            return
        if event.type == pygame.KEYDOWN:
            busy = st.dialog is not None or self.storage.file_dialogs.dialog is not None
            if consumed or (st.show_ui and st.panel.focused_entry()) or busy:
                return
            if st.image_tools is not None and st.image_tools.handle_event(event):
                return  # a calibration or hand trace in progress takes every key
            action = controls.action_for_key(event.key, event.mod)
            if action is not None:
                self.actions.do(action)
            return
        if consumed and not st.dragging:
            return
        if st.image_tools is not None and st.image_tools.handle_event(event):
            return  # a click of a calibration or hand trace
        if event.type == pygame.MOUSEBUTTONDOWN:
            self._mouse_down(event)
        elif event.type == pygame.MOUSEMOTION:
            self._mouse_motion(event)
        elif event.type == pygame.MOUSEBUTTONUP:
            self._mouse_up(event)
        elif event.type == pygame.MOUSEWHEEL and self._in_view(st.mouse_pos):
            st.view.zoom_at(st.mouse_pos, WHEEL_ZOOM ** float(getattr(event, "precise_y", event.y)))

    def _in_view(self, pos: tuple[int, int]) -> bool:
        w, h = self.state.view.size_px
        return 0 <= pos[0] < w and 0 <= pos[1] < h and self.state.dialog is None

    def pick(self, pos: tuple[float, float], *, free_only: bool) -> int | None:
        """The flat index of the nearest point within :data:`PICK_PX` of screen ``pos``."""
        state = self.state.session.state
        px = self.state.view.to_px(state.positions)
        d2 = (px[:, 0] - pos[0]) ** 2 + (px[:, 1] - pos[1]) ** 2
        if free_only:
            d2 = np.where(state.pinned, np.inf, d2)
        k = int(np.argmin(d2))
        return k if d2[k] <= PICK_PX * PICK_PX else None

    def _mouse_down(self, event: pygame.event.Event) -> None:
        st = self.state
        pos = tuple(event.pos)
        if not self._in_view(pos):
            return
        if event.button == 1:
            if st.planner is not None:
                st.message = PLANNING_REFUSAL
                return
            mods = pygame.key.get_mods() | getattr(event, "mod", 0)
            if tools.press(st, pos, mods):  # the ruler (Ctrl) or a robot being drawn
                return
            if mods & pygame.KMOD_SHIFT:
                self._toggle_pin(pos)
                return
            k = self.pick(pos, free_only=True)
            if k is not None:
                self.plans.stop_playback()
                st.running_to_end = False
                st.message = ""
                st.session.begin_push(k)
                st.dragging = True
        elif event.button == 3:
            st.panning_from = pos  # type: ignore[assignment]

    def _toggle_pin(self, pos: tuple[int, int]) -> None:
        k = self.pick(pos, free_only=False)
        if k is not None:
            self.plans.stop_playback()
            pinned = self.state.session.toggle_pin(k)
            what = "pinned" if pinned else "unpinned"
            self.state.message = f"point {k} {what} (recorded with the next push)"

    def _mouse_motion(self, event: pygame.event.Event) -> None:
        st = self.state
        pos = tuple(event.pos)
        if st.ruler_dragging:
            tools.drag_ruler(st, pos)
        elif st.dragging:
            st.session.add_waypoint(st.view.to_um(pos))
        elif st.panning_from is not None:
            st.view.pan_px(pos[0] - st.panning_from[0], pos[1] - st.panning_from[1])
            st.panning_from = pos  # type: ignore[assignment]
        else:
            st.hover = self.pick(pos, free_only=False) if self._in_view(pos) else None

    def _mouse_up(self, event: pygame.event.Event) -> None:
        st = self.state
        if event.button == 1 and st.ruler_dragging:
            tools.drag_ruler(st, tuple(event.pos))
            st.ruler_dragging = False
        elif event.button == 1 and st.dragging:
            st.session.add_waypoint(st.view.to_um(tuple(event.pos)))
            st.session.release()
            st.dragging = False
        elif event.button == 3:
            st.panning_from = None

    def _ui_event(self, event: pygame.event.Event) -> None:
        st = self.state
        if self.storage.file_dialogs.handle(event):
            return
        if event.type == pygame_gui.UI_BUTTON_PRESSED and event.ui_element in st.panel.buttons:
            self.actions.do(st.panel.buttons[event.ui_element])
        elif st.panel.sliders.handle(event, st.mouse_held):
            self.actions.apply_params()
        elif event.type == pygame_gui.UI_DROP_DOWN_MENU_CHANGED and event.ui_element is st.panel.scene_menu:
            self.storage.open_named(event.text)
        elif event.type == pygame_gui.UI_CONFIRMATION_DIALOG_CONFIRMED and event.ui_element is st.dialog:
            self.dialogs.confirmed()
        elif event.type == pygame_gui.UI_WINDOW_CLOSE and event.ui_element is st.dialog:
            self.dialogs.closed()
