"""The sandbox's state in owned pieces, each given only to the parts that use it.

- :class:`Window`: the pygame window, the pygame_gui manager and the side panel.
- :class:`ViewState`: what the view shows and where (the um <-> px view, the
  display toggles, the mouse over the view, the help overlay).
- :class:`ToolState`: the inspecting tools (the ruler, recording the window).
- :class:`PlaybackState`: how time runs (pause, steps per frame, running to the
  end) and the plan being made or played back.
- :class:`SessionState`: the live :class:`sandbox.session.Session` (replaced
  when a scene opens), its target shapes, the rod ghost, the mouse's drag.
- :class:`FileState`: the files of the open scene (its path, where it saves,
  the recovery file, the last files written).

The message line is :class:`sandbox.status_line.StatusLine`. The parts that
act on the pieces (:mod:`sandbox.dialogs`, :mod:`sandbox.plan_control`,
:mod:`sandbox.saving`, :mod:`sandbox.image_tools`, :mod:`sandbox.hud`,
:mod:`sandbox.storage`, :mod:`sandbox.actions`, :mod:`sandbox.events`) call
only the parts before them in that list, so their imports never run in a
circle; :mod:`sandbox.app` makes the pieces and wires the parts, each given
only the pieces it uses.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pygame
import pygame_gui

from draw.render import RenderFrame
from draw.view import View
from sim_core.model import Scene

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


@dataclass
class Window:
    """The window (``size`` in px), its widget manager and the side panel; ``alive`` until quit."""

    screen: pygame.Surface
    manager: pygame_gui.UIManager
    panel: Panel
    size: tuple[int, int]
    alive: bool = True


class ViewState:
    """What the view shows and where, in a window of ``size`` px."""

    def __init__(self, size: tuple[int, int]) -> None:
        self.size = size
        self.show_ui = True
        """The side panel is shown (the view is then narrower)."""
        self.view = View(size_px=self.view_size())
        self.show_path = True
        self.show_ghosts = True
        self.show_target = True
        self.hover: int | None = None
        """The flat index of the point under the cursor."""
        self.panning_from: tuple[int, int] | None = None
        w, h = size
        self.mouse_pos: tuple[int, int] = (w // 2, h // 2)
        self.mouse_held = False
        """The left button is down (a slider being dragged applies on release)."""
        self.help_visible = False
        self.help_rows: list[tuple[str, str]] = []  # what the help overlay drew last frame

    def view_size(self) -> tuple[int, int]:
        """The view's size (px): the window without the panel (if shown) and the status bar."""
        w, h = self.size
        return (w - (PANEL_WIDTH if self.show_ui else 0), h - STATUS_HEIGHT)

    def in_view(self, pos: tuple[int, int]) -> bool:
        """``pos`` (px) is inside the view."""
        w, h = self.view.size_px
        return 0 <= pos[0] < w and 0 <= pos[1] < h

    def frame(self, positions: np.ndarray, targets: TargetDistance | None, scene: Scene | None) -> None:
        """Fit ``positions`` and the targets (um) in the view (the scene's own view box if it has one)."""
        self.view.size_px = self.view_size()
        pts = positions
        if targets is not None:
            pts = np.concatenate([pts, *targets.targets.values()])
        self.view.frame(pts)
        v = (scene.view if scene is not None else None) or {}
        if "center_um" in v:
            self.view.center_um = tuple(v["center_um"])
        if "span_um" in v:
            self.view.px_per_um = min(self.view.size_px) / float(v["span_um"])

    def frame_drawn(
        self, shown: RenderFrame, targets: TargetDistance | None, extra: Sequence[np.ndarray] = ()
    ) -> None:
        """Fit everything the view draws (um): the robots, the stress paths and before-push
        outlines ``shown`` holds, every target shape while targets are shown, and ``extra``
        (the rod ghost while drawn). What Home / F does."""
        self.view.size_px = self.view_size()
        pts = [shown.positions, *shown.paths, *shown.ghosts, *extra]
        if targets is not None and self.show_target:
            pts.extend(targets.targets.values())
        self.view.frame(np.concatenate([np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in pts]))


@dataclass
class ToolState:
    """The inspecting tools: the ruler (until removed) and the window's recording."""

    ruler: Ruler | None = None
    ruler_dragging: bool = False
    recorder: Recorder | None = None
    recorded_steps: int = 0
    """Model time steps already written to the recording."""
    last_recording: Path | None = None


@dataclass
class PlaybackState:
    """How the model's time runs, and the plan being made (``planner``) or played (``playback``)."""

    steps_per_frame: int = 1
    paused: bool = False
    running_to_end: bool = False
    planner: PlanJob | None = None
    playback: Playback | None = None
    engine_ms: float = 0.0
    """Wall time the last frame's steps took (ms; for the HUD only)."""
    fps: float = 0.0


@dataclass
class SessionState:
    """The live session and what goes with its scene.

    ``session`` is set when the first scene opens
    (:meth:`sandbox.storage.Storage.open_scene`) and replaced with each scene.
    """

    rod_ghost: RodGhost = field(default_factory=RodGhost)
    targets: TargetDistance | None = None
    dragging: bool = False
    """The mouse is feeding the live push its path."""
    session: Session = field(init=False)


@dataclass
class FileState:
    """The files of the open scene; set when the first scene opens."""

    scene_path: Path = field(init=False)
    save_path: Path = field(init=False)
    recovery: Path = field(init=False)
    """The recovery file of unsaved pushes beside ``save_path``."""
    last_screenshot: Path | None = None
    last_save: Path | None = None


def model_steps(live: SessionState, play: PlaybackState) -> int:
    """Time steps the model has taken in the session so far (pushes recorded, in progress, playing)."""
    s = live.session
    total = sum(e.steps for e in s.history) + (s.drag.run.steps if s.drag is not None else 0)
    playback = play.playback
    if playback is not None and playback.run is not None:
        total += playback.run.steps
    return total
