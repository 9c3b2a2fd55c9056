"""The sandbox's files: opening scenes and sessions, the recovery offer, screenshots.

Where each file goes is :mod:`sandbox.files`; this module does the opening
and writing while the window runs (saving is :mod:`sandbox.saving`). A file
that cannot be read or written is said on the status line and the sandbox
carries on; only the scene (and target) given at start-up raise
:class:`sim_core.errors.InputError`, which the command line turns into exit
status 2.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path

import pygame

from draw.render import RenderFrame, draw_frame
from draw.view import View
from sim_core import InputError
from sim_core.files import SCENES_DIR, atomic_write_with, load_scene
from sim_core.model import Scene

from . import files
from .dialogs import Dialogs
from .file_dialogs import FileDialogs, read_recent, remember
from .image_tools import ImageTools
from .options import AppOptions
from .panel import RECENT_PREFIX
from .plan_control import PlanController
from .saving import Saver
from .session import Session
from .state import FileState, PlaybackState, SessionState, ViewState, Window
from .status_line import StatusLine
from .target import TargetDistance, load_target


def scene_paths() -> list[Path]:
    """The scene files of :data:`sim_core.files.assets.SCENES_DIR`, sorted by name."""
    return sorted(SCENES_DIR.glob("*.json"))


class Storage:
    """Opens scenes and sessions into ``live`` and writes the window's pictures.

    ``render`` gives what the view shows now (a screenshot draws it again at
    its own scale); ``scenes`` are the files ``[`` and ``]`` cycle through
    (:func:`scene_paths`).
    """

    def __init__(
        self,
        window: Window,
        view: ViewState,
        play: PlaybackState,
        live: SessionState,
        paths: FileState,
        status: StatusLine,
        options: AppOptions,
        parts: StorageParts,
    ) -> None:
        self.window = window
        self.view = view
        self.play = play
        self.live = live
        self.paths = paths
        self.status = status
        self.options = options
        self.dialogs = parts.dialogs
        self.plans = parts.plans
        self.saver = parts.saver
        self.image_tools = parts.image_tools
        self.render = parts.render
        self.scene_paths = parts.scenes
        self.file_dialogs = FileDialogs(window, paths, self.picked)
        self.state_file = options.state_file or files.default_state_file()
        window.panel.set_recent(read_recent(self.state_file))

    # ------------------------------------------------------------ scenes
    def open_scene(self, path: Path, *, save_path: Path | None = None, startup: bool = False) -> None:
        """Load ``path`` and start a session on it (its pushes wait on the redo stack).

        Raises InputError at start-up (the CLI exits 2); later, a bad file is
        reported on the status line and the current scene stays.
        """
        try:
            scene = load_scene(path)
        except InputError as err:
            if startup:
                raise
            self.status.say(f"error: {err}")
            return
        self.plans.drop()
        paths, live = self.paths, self.live
        paths.scene_path = path
        paths.save_path = save_path or files.default_save_path(path)
        paths.recovery = files.recovery_path(paths.save_path)
        self._load_target(path, scene, startup)
        scene = live.rod_ghost.adopt(scene)
        live.session = Session(scene, engine=self.options.engine, on_push=self.saver.write_recovery)
        self.image_tools.load(scene)
        live.dragging = False
        self.view.hover = None
        self.play.running_to_end = False
        panel = self.window.panel
        panel.show_params(live.session.params)
        panel.set_steps_per_frame(self.play.steps_per_frame)
        panel.select_scene(path.stem)
        self.view.frame(live.session.state.positions, live.targets, scene)
        n = len(live.session.redo_stack)
        self.status.say(f"opened {path}" + (f" ({n} push(es) of the file: Ctrl+Y replays them)" if n else ""))
        if paths.recovery.exists():
            self._offer_recovery()

    def _load_target(self, path: Path, scene: Scene, startup: bool) -> None:
        """The ``--target`` shape for ``scene`` (kept as it was if there is no ``--target``)."""
        if self.options.target is None:
            return
        try:
            self.live.targets = TargetDistance(load_target(self.options.target, scene))
        except InputError as err:
            if startup:
                raise
            self.live.targets = None
            self.status.say(f"target not shown for {path.name}: {err}")

    def picked(self, kind: str, path: Path) -> None:
        """The file dialog chose ``path``: open it, or save the session there (save as)."""
        paths = self.paths
        if kind == "open":
            self.open_scene(path)
            if paths.scene_path != path:
                return  # not opened (the status line says why)
        else:
            paths.save_path = path
            paths.recovery = files.recovery_path(path)
            if self.saver.save() is None:
                return
        self.window.panel.set_recent(remember(self.state_file, path))

    def open_named(self, name: str) -> None:
        """The scene picker chose ``name``: open ``assets/scenes/NAME.json`` (or a recent file)
        unless it is open."""
        if name.startswith(RECENT_PREFIX):
            path = Path(name.removeprefix(RECENT_PREFIX))
            if path != self.paths.scene_path:
                self.open_scene(path)
            return
        path = SCENES_DIR / f"{name}.json"
        if name in self.window.panel.scene_names and path != self.paths.scene_path:
            self.open_scene(path)

    def next_scene(self, direction: int) -> None:
        """Open the next (``+1``) or previous (``-1``) scene of ``assets/scenes/``, cycling."""
        if not self.scene_paths:
            return
        try:
            k = self.scene_paths.index(self.paths.scene_path.resolve())
        except ValueError:
            k = -1 if direction > 0 else 0
        self.open_scene(self.scene_paths[(k + direction) % len(self.scene_paths)])

    # ------------------------------------------------------------ recovery
    def _offer_recovery(self) -> None:
        choice = self.options.recover
        if choice is True:
            self.restore_recovery()
        elif choice is None:
            self.dialogs.ask(
                f"A recovery file of unsaved pushes exists: {self.paths.recovery}. Restore it?",
                self.restore_recovery,
                title="Restore unsaved pushes?",
                ok="Restore",
            )

    def restore_recovery(self) -> None:
        """Load the recovery file and re-run its pushes (the state it recorded)."""
        recovery = self.paths.recovery
        try:
            scene = load_scene(recovery)
        except InputError as err:
            self.status.say(f"cannot restore: {err}")
            return
        self.plans.drop()
        live = self.live
        live.session = Session(
            scene, engine=self.options.engine, apply_pushes=True, on_push=self.saver.write_recovery
        )
        self.window.panel.show_params(live.session.params)
        self.status.say(f"restored {len(live.session.history)} push(es) from {recovery}")

    # ------------------------------------------------------------ pictures
    def screenshot(self) -> Path | None:
        """A PNG of the view (no panel, no status bar) at the chosen scale; returns its path."""
        scale = self.options.screenshot_scale
        shown = self.view.view
        w, h = shown.size_px
        view = View(
            center_um=shown.center_um,
            px_per_um=shown.px_per_um * scale,
            size_px=(max(1, round(w * scale)), max(1, round(h * scale))),
        )
        surface = pygame.Surface(view.size_px)
        # The scene, not the cursor: the hover ring marks where the mouse is, not the model.
        draw_frame(surface, view, replace(self.render(), hover=None))
        folder = self.options.screenshots
        path = files.screenshot_path(folder, self.paths.scene_path.stem.removesuffix(".session"))
        try:
            folder.mkdir(parents=True, exist_ok=True)
            atomic_write_with(path, lambda tmp: pygame.image.save(surface, tmp))
        except (OSError, pygame.error) as err:
            self.status.say(f"no screenshot: cannot write {path}: {getattr(err, 'strerror', None) or err}")
            return None
        self.paths.last_screenshot = path
        self.status.say(f"screenshot: {path}")
        return path

    def window_shot(self, path: Path) -> Path | None:
        """A PNG of the whole window as last drawn (panel and status line included)."""
        try:
            atomic_write_with(path, lambda tmp: pygame.image.save(self.window.screen, tmp))
        except (OSError, pygame.error) as err:
            why = getattr(err, "strerror", None) or err
            self.status.say(f"no screenshot: cannot write {path}: {why}")
            return None
        self.status.say(f"screenshot: {path}")
        return path


@dataclass(frozen=True)
class StorageParts:
    """The parts :class:`Storage` calls: the dialog, the planner (dropped before another
    scene), the saver, the image tools (loaded with each scene), what the view draws
    (``render``) and the scenes ``[`` and ``]`` cycle through."""

    dialogs: Dialogs
    plans: PlanController
    saver: Saver
    image_tools: ImageTools
    render: Callable[[], RenderFrame]
    scenes: list[Path]
