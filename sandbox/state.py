"""What the parts of the sandbox share: the window's widgets, the session, the flags.

Each part acts on one :class:`AppState`: :mod:`sandbox.dialogs` (the
confirmation dialog), :mod:`sandbox.hud` (drawing the window),
:mod:`sandbox.plan_control` (planning and playback), :mod:`sandbox.storage`
(files), :mod:`sandbox.actions` (the handlers of the key/button table) and
:mod:`sandbox.events` (input). A part calls only the parts before it in that
list, so their imports never run in a circle; the loop (:mod:`sandbox.app`)
wires them.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pygame
import pygame_gui
from pygame_gui.windows import UIConfirmationDialog

from draw.view import View
from sim_core.model import Scene

from .image_tools import ImageTools
from .options import AppOptions
from .panel import PANEL_WIDTH, Panel
from .planning import PlanJob, Playback
from .recorder import Recorder
from .rod_ghost import RodGhost
from .ruler import Ruler
from .session import Session
from .target import TargetDistance

STATUS_HEIGHT = 64
"""Height (px) of the status bar under the view."""
MAX_STEPS_PER_FRAME = 200


class AppState:
    """The sandbox's shared state; :class:`sandbox.app.SandboxApp` is one.

    ``session``, ``scene_path``, ``save_path`` and ``recovery`` are set when
    the first scene opens (:meth:`sandbox.storage.Storage.open_scene`).
    """

    session: Session
    scene_path: Path
    save_path: Path
    recovery: Path
    """The recovery file of unsaved pushes beside ``save_path``."""

    def __init__(
        self, options: AppOptions, screen: pygame.Surface, manager: pygame_gui.UIManager, panel: Panel
    ) -> None:
        self.options = options
        self.screen = screen
        self.manager = manager
        self.panel = panel
        self.show_ui = True
        self.view = View(size_px=self.view_size())
        self.paused = False
        self.running_to_end = False
        self.steps_per_frame = max(1, min(MAX_STEPS_PER_FRAME, options.steps_per_frame))
        self.show_path = True
        self.show_ghosts = True
        self.show_target = True
        self.rod_ghost = RodGhost()
        self.targets: TargetDistance | None = None
        self.hover: int | None = None
        self.dragging = False
        self.panning_from: tuple[int, int] | None = None
        w, h = options.size
        self.mouse_pos: tuple[int, int] = (w // 2, h // 2)
        self.message = ""
        self.engine_ms = 0.0
        self.fps = 0.0
        self.alive = True
        self.dialog: UIConfirmationDialog | None = None
        self.help_visible = False
        self.help_rows: list[tuple[str, str]] = []  # what the help overlay drew last frame
        self.last_screenshot: Path | None = None
        self.last_save: Path | None = None
        self.planner: PlanJob | None = None
        self.playback: Playback | None = None
        # The inspecting tools (sandbox.tool_actions): the ruler, recording the window.
        self.ruler: Ruler | None = None
        self.ruler_dragging = False
        self.recorder: Recorder | None = None
        self.recorded_steps = 0
        self.last_recording: Path | None = None
        self.mouse_held = False
        """The left button is down (a slider being dragged applies on release)."""
        self.image_tools: ImageTools | None = None  # set with each scene (sandbox.storage)

    def view_size(self) -> tuple[int, int]:
        """The view's size (px): the window without the panel (if shown) and the status bar."""
        w, h = self.options.size
        return (w - (PANEL_WIDTH if self.show_ui else 0), h - STATUS_HEIGHT)

    def frame_view(self, scene: Scene | None = None) -> None:
        """Fit the whole scene in the view (the scene's own view box if it has one)."""
        self.view.size_px = self.view_size()
        pts = self.session.state.positions
        if self.targets is not None:
            pts = np.concatenate([pts, *self.targets.targets.values()])
        self.view.frame(pts)
        v = (scene.view if scene is not None else None) or {}
        if "center_um" in v:
            self.view.center_um = tuple(v["center_um"])  # type: ignore[assignment]
        if "span_um" in v:
            self.view.px_per_um = min(self.view.size_px) / float(v["span_um"])
