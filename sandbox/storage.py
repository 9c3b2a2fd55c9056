"""The sandbox's files: opening scenes, saving sessions, the recovery file, screenshots.

Where each file goes is :mod:`sandbox.files`; this module does the opening
and writing while the window runs. A file that cannot be read or written is
said on the status line and the sandbox carries on; only the scene (and
target) given at start-up raise :class:`sim_core.errors.InputError`, which
the command line turns into exit status 2.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pygame

from draw.render import RenderFrame, draw_frame
from draw.view import View
from sim_core import InputError
from sim_core.files import SCENES_DIR, atomic_write_with, load_scene, save_scene
from sim_core.model import Scene

from . import files
from .dialogs import Dialogs
from .file_dialogs import FileDialogs, read_recent, remember
from .image_tools import ImageTools
from .panel import RECENT_PREFIX
from .plan_control import PlanController
from .session import Session
from .state import AppState
from .target import TargetDistance, load_target


def scene_paths() -> list[Path]:
    """The scene files of :data:`sim_core.files.assets.SCENES_DIR`, sorted by name."""
    return sorted(SCENES_DIR.glob("*.json"))


class Storage:
    """Opens scenes and sessions and writes the sandbox's files for one :class:`AppState`.

    ``render`` gives what the view shows now (a screenshot draws it again at
    its own scale); ``scenes`` are the files ``[`` and ``]`` cycle through
    (:func:`scene_paths`).
    """

    def __init__(
        self,
        state: AppState,
        dialogs: Dialogs,
        plans: PlanController,
        render: Callable[[], RenderFrame],
        scenes: list[Path],
    ) -> None:
        self.state = state
        self.dialogs = dialogs
        self.plans = plans
        self.render = render
        self.scene_paths = scenes
        self.file_dialogs = FileDialogs(state, self.picked)
        self.state_file = state.options.state_file or files.default_state_file()
        state.panel.set_recent(read_recent(self.state_file))

    # ------------------------------------------------------------ scenes
    def open_scene(self, path: Path, *, save_path: Path | None = None, startup: bool = False) -> None:
        """Load ``path`` and start a session on it (its pushes wait on the redo stack).

        Raises InputError at start-up (the CLI exits 2); later, a bad file is
        reported on the status line and the current scene stays.
        """
        st = self.state
        try:
            scene = load_scene(path)
        except InputError as err:
            if startup:
                raise
            st.message = f"error: {err}"
            return
        self.plans.drop()
        st.scene_path = path
        st.save_path = save_path or files.default_save_path(path)
        st.recovery = files.recovery_path(st.save_path)
        self._load_target(path, scene, startup)
        scene = st.rod_ghost.adopt(scene)
        st.session = Session(scene, engine=st.options.engine, on_push=self.write_recovery)
        st.image_tools = ImageTools.for_scene(
            st, scene, st.options.background, st.options.um_per_px, self.save, self.write_recovery
        )
        st.dragging = False
        st.hover = None
        st.running_to_end = False
        st.panel.show_params(st.session.params)
        st.panel.set_steps_per_frame(st.steps_per_frame)
        st.panel.select_scene(path.stem)
        st.frame_view(scene)
        n = len(st.session.redo_stack)
        st.message = f"opened {path}" + (f" ({n} push(es) of the file: Ctrl+Y replays them)" if n else "")
        if st.recovery.exists():
            self._offer_recovery()

    def _load_target(self, path: Path, scene: Scene, startup: bool) -> None:
        """The ``--target`` shape for ``scene`` (kept as it was if there is no ``--target``)."""
        st = self.state
        if st.options.target is None:
            return
        try:
            st.targets = TargetDistance(load_target(st.options.target, scene))
        except InputError as err:
            if startup:
                raise
            st.targets = None
            st.message = f"target not shown for {path.name}: {err}"

    def picked(self, kind: str, path: Path) -> None:
        """The file dialog chose ``path``: open it, or save the session there (save as)."""
        st = self.state
        if kind == "open":
            self.open_scene(path)
            if st.scene_path != path:
                return  # not opened (the status line says why)
        else:
            st.save_path = path
            st.recovery = files.recovery_path(path)
            if self.save() is None:
                return
        st.panel.set_recent(remember(self.state_file, path))

    def open_named(self, name: str) -> None:
        """The scene picker chose ``name``: open ``assets/scenes/NAME.json`` (or a recent file)
        unless it is open."""
        if name.startswith(RECENT_PREFIX):
            path = Path(name.removeprefix(RECENT_PREFIX))
            if path != self.state.scene_path:
                self.open_scene(path)
            return
        path = SCENES_DIR / f"{name}.json"
        if name in self.state.panel.scene_names and path != self.state.scene_path:
            self.open_scene(path)

    def next_scene(self, direction: int) -> None:
        """Open the next (``+1``) or previous (``-1``) scene of ``assets/scenes/``, cycling."""
        if not self.scene_paths:
            return
        try:
            k = self.scene_paths.index(self.state.scene_path.resolve())
        except ValueError:
            k = -1 if direction > 0 else 0
        self.open_scene(self.scene_paths[(k + direction) % len(self.scene_paths)])

    # ------------------------------------------------------------ recovery
    def _offer_recovery(self) -> None:
        choice = self.state.options.recover
        if choice is True:
            self.restore_recovery()
        elif choice is None:
            self.dialogs.ask(
                f"A recovery file of unsaved pushes exists: {self.state.recovery}. Restore it?",
                self.restore_recovery,
                title="Restore unsaved pushes?",
                ok="Restore",
            )

    def restore_recovery(self) -> None:
        """Load the recovery file and re-run its pushes (the state it recorded)."""
        st = self.state
        try:
            scene = load_scene(st.recovery)
        except InputError as err:
            st.message = f"cannot restore: {err}"
            return
        self.plans.drop()
        st.session = Session(scene, engine=st.options.engine, apply_pushes=True, on_push=self.write_recovery)
        st.panel.show_params(st.session.params)
        st.message = f"restored {len(st.session.history)} push(es) from {st.recovery}"

    def write_recovery(self, session: Session) -> None:
        """Keep the recovery file equal to the recorded pushes.

        With no push recorded (all undone, or reset) the file is left as it was:
        it then holds more than the screen, never less.
        """
        try:
            if session.history:
                save_scene(session.recorded_scene(), self.state.recovery)
        except OSError as err:
            self.state.message = f"could not write the recovery file {self.state.recovery}: {err.strerror}"

    # ------------------------------------------------------------ saving
    def save(self) -> Path | None:
        """Ctrl+S: write the scene with its finished pushes (atomically); drop the recovery file.

        Returns the path, or None if the file could not be written (said on the status line).
        """
        st = self.state
        if st.playback is not None:  # a save holds the whole plan
            st.playback.finish_all()
            st.playback = None
        st.session.finish()
        st.dragging = False
        try:
            save_scene(st.session.recorded_scene(), st.save_path)
        except OSError as err:
            st.message = f"not saved: cannot write {st.save_path}: {err.strerror}"
            return None
        st.recovery.unlink(missing_ok=True)
        st.last_save = st.save_path
        st.message = f"saved {len(st.session.history)} push(es) to {st.save_path}"
        return st.save_path

    def screenshot(self) -> Path | None:
        """A PNG of the view (no panel, no status bar) at the chosen scale; returns its path."""
        st = self.state
        scale = st.options.screenshot_scale
        w, h = st.view.size_px
        view = View(
            center_um=st.view.center_um,
            px_per_um=st.view.px_per_um * scale,
            size_px=(max(1, round(w * scale)), max(1, round(h * scale))),
        )
        surface = pygame.Surface(view.size_px)
        draw_frame(surface, view, self.render())
        folder = st.options.screenshots
        path = files.screenshot_path(folder, st.scene_path.stem.removesuffix(".session"))
        try:
            folder.mkdir(parents=True, exist_ok=True)
            atomic_write_with(path, lambda tmp: pygame.image.save(surface, tmp))
        except (OSError, pygame.error) as err:
            st.message = f"no screenshot: cannot write {path}: {getattr(err, 'strerror', None) or err}"
            return None
        st.last_screenshot = path
        st.message = f"screenshot: {path}"
        return path

    def window_shot(self, path: Path) -> Path | None:
        """A PNG of the whole window as last drawn (panel and status line included)."""
        try:
            atomic_write_with(path, lambda tmp: pygame.image.save(self.state.screen, tmp))
        except (OSError, pygame.error) as err:
            why = getattr(err, "strerror", None) or err
            self.state.message = f"no screenshot: cannot write {path}: {why}"
            return None
        self.state.message = f"screenshot: {path}"
        return path
