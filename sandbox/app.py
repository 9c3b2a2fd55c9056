"""The sandbox window: input -> engine steps -> drawing, one frame at a time.

:meth:`SandboxApp.frame` is the whole loop body (read events, take a fixed
number of time steps, draw), so a test can post pygame events and run N
frames under the SDL dummy driver without a clock. Wall-clock time is only
measured for the HUD (FPS, engine milliseconds); it never drives the model.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pygame
import pygame_gui
from pygame_gui.windows import UIConfirmationDialog

from draw.render import TARGET, RenderFrame, draw_frame, draw_polyline, font
from draw.view import View
from sim_core.assets import SCENES_DIR
from sim_core.atomic import atomic_write_with
from sim_core.errors import InputError
from sim_core.params import ModelParams
from sim_core.relax import RelaxFn
from sim_core.roles import ACTIVE
from sim_core.scene import Scene, load_scene, save_scene

from . import controls, files
from .panel import PANEL_WIDTH, Panel
from .planning import PlanJob, Playback
from .session import Session
from .target import TargetDistance, load_target

STATUS_HEIGHT = 44
PICK_PX = 8.0
"""A press picks the nearest point within this many screen pixels."""
MAX_STEPS_PER_FRAME = 200
RUN_STEPS_PER_FRAME = 2000
"""Time steps per frame while running to stationary (the result does not depend on it)."""


@dataclass
class AppOptions:
    """What the command line chose (see :mod:`sandbox.cli`)."""

    size: tuple[int, int] = (1280, 780)
    screenshots: Path = Path("screenshots")
    screenshot_scale: float = 1.0
    save_path: Path | None = None
    state_file: Path | None = None
    show_help: bool | None = None
    recover: bool | None = None
    engine: str | RelaxFn = "auto"
    steps_per_frame: int = 1
    target: str | None = None
    plan_evaluations: int = 400
    """Model runs the planner's optimiser may make (the ``plan`` command's ``--evaluations``)."""


PLANNER_SHARE_S = 0.004
"""Wall time (s) each frame waits for the planner's thread while it runs; the
model's steps never depend on it, only how soon the plan arrives."""


PUSH_ACTIONS = frozenset({"undo", "redo", "reset", "apply_params", "step", "run"})
"""Actions that change the pushes or take time steps: refused while a plan is being made."""


class SandboxApp:
    """The interactive sandbox on one scene at a time."""

    def __init__(self, scene_path: Path, options: AppOptions | None = None) -> None:
        self.options = options or AppOptions()
        # Only what the sandbox uses: initialising audio would probe sound cards for nothing.
        pygame.display.init()
        pygame.font.init()
        pygame.display.set_caption("mfcr-shape sandbox")
        self.screen = pygame.display.set_mode(self.options.size)
        self.manager = pygame_gui.UIManager(self.options.size)
        self.scene_paths = sorted(SCENES_DIR.glob("*.json"))
        w, h = self.options.size
        self.panel = Panel(
            self.manager, pygame.Rect(w - PANEL_WIDTH, 0, PANEL_WIDTH, h), [p.stem for p in self.scene_paths]
        )
        self.show_ui = True
        self.view = View(size_px=self._view_size())
        self.paused = False
        self.running_to_end = False
        self.steps_per_frame = max(1, min(MAX_STEPS_PER_FRAME, self.options.steps_per_frame))
        self.show_path = True
        self.show_ghosts = True
        self.show_target = True
        self.targets: TargetDistance | None = None
        self.hover: int | None = None
        self.dragging = False
        self.panning_from: tuple[int, int] | None = None
        self.mouse_pos: tuple[int, int] = (w // 2, h // 2)
        self.message = ""
        self.engine_ms = 0.0
        self.fps = 0.0
        self.alive = True
        self.dialog: UIConfirmationDialog | None = None
        self.on_confirm: Callable[[], None] | None = None
        self.help_rows: list[tuple[str, str]] = []  # what the help overlay drew last frame
        self.last_screenshot: Path | None = None
        self.last_save: Path | None = None
        self.planner: PlanJob | None = None
        self.playback: Playback | None = None
        self._warm_kernel()
        state_file = self.options.state_file or files.default_state_file()
        prefs = files.read_state(state_file)
        self.help_visible = (
            self.options.show_help if self.options.show_help is not None else not prefs.get("help_seen")
        )
        if not prefs.get("help_seen"):
            files.write_state(state_file, {**prefs, "help_seen": True})
        self.open_scene(Path(scene_path), save_path=self.options.save_path, startup=True)
        # Move everything loaded so far (numba, pygame_gui, the scene) out of the garbage
        # collector's sight: full collections then stay short and do not stall frames.
        gc.collect()
        gc.freeze()

    # ------------------------------------------------------------ start-up
    def _warm_kernel(self) -> None:
        """Compile the relaxation kernel if it exists and needs it, saying so on screen."""
        try:
            from sim_core import engines as kernel
        except ImportError:
            return
        try:
            status = kernel.compile_status()
            if status == "needs-compile":
                self.screen.fill((250, 250, 247))
                text = font(28).render(
                    "Compiling the relaxation kernel (first start only)...", True, (30, 30, 30)
                )
                rect = text.get_rect(center=(self.options.size[0] // 2, self.options.size[1] // 2))
                self.screen.blit(text, rect)
                pygame.display.flip()
                pygame.event.pump()
            if status != "unavailable":
                kernel.warm_up()
        except Exception as err:  # a broken kernel must not stop the sandbox: plain engine
            self.options.engine = "plain"
            self.message = f"compiled kernel unavailable ({err}); using the plain engine"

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
            self.message = f"error: {err}"
            return
        self._drop_plan()
        self.scene_path = path
        self.save_path = save_path or files.default_save_path(path)
        self.recovery = files.recovery_path(self.save_path)
        if self.options.target is not None:
            try:
                self.targets = TargetDistance(load_target(self.options.target, scene))
            except InputError as err:
                if startup:
                    raise
                self.targets = None
                self.message = f"target not shown for {path.name}: {err}"
        self.session = Session(scene, engine=self.options.engine, on_push=self._write_recovery)
        self.dragging = False
        self.hover = None
        self.running_to_end = False
        self.panel.show_params(self.session.params)
        self.panel.set_steps_per_frame(self.steps_per_frame)
        self.panel.select_scene(path.stem)
        self.frame_view(scene)
        n = len(self.session.redo_stack)
        self.message = f"opened {path}" + (f" ({n} push(es) of the file: Ctrl+Y replays them)" if n else "")
        if self.recovery.exists():
            self._offer_recovery()

    def _offer_recovery(self) -> None:
        choice = self.options.recover
        if choice is True:
            self.restore_recovery()
        elif choice is None:
            self.ask(
                f"A recovery file of unsaved pushes exists: {self.recovery}. Restore it?",
                self.restore_recovery,
                title="Restore unsaved pushes?",
                ok="Restore",
            )

    def restore_recovery(self) -> None:
        """Load the recovery file and re-run its pushes (the state it recorded)."""
        try:
            scene = load_scene(self.recovery)
        except InputError as err:
            self.message = f"cannot restore: {err}"
            return
        self._drop_plan()
        self.session = Session(
            scene, engine=self.options.engine, apply_pushes=True, on_push=self._write_recovery
        )
        self.panel.show_params(self.session.params)
        self.message = f"restored {len(self.session.history)} push(es) from {self.recovery}"

    def frame_view(self, scene: Scene | None = None) -> None:
        """Fit the whole scene in the view (the scene's own view box if it has one)."""
        self.view.size_px = self._view_size()
        pts = self.session.state.positions
        if self.targets is not None:
            pts = np.concatenate([pts, *self.targets.targets.values()])
        self.view.frame(pts)
        v = (scene.view if scene is not None else None) or {}
        if "center_um" in v:
            self.view.center_um = tuple(v["center_um"])  # type: ignore[assignment]
        if "span_um" in v:
            self.view.px_per_um = min(self.view.size_px) / float(v["span_um"])

    def _view_size(self) -> tuple[int, int]:
        w, h = self.options.size
        return (w - (PANEL_WIDTH if self.show_ui else 0), h - STATUS_HEIGHT)

    # ------------------------------------------------------------ the loop
    def run(self, frames: int | None = None) -> int:
        """The real window loop until quit (or ``frames`` frames); returns the exit status."""
        clock = pygame.time.Clock()
        dt = 1 / 60
        while self.alive and (frames is None or frames > 0):
            self.frame(dt)
            dt = clock.tick(60) / 1000.0
            frames = None if frames is None else frames - 1
        self._drop_plan()
        pygame.quit()
        return 0

    def frame(self, dt_s: float = 1 / 60) -> bool:
        """One frame: handle queued events, take this frame's time steps, draw. False once quit."""
        if dt_s > 0:  # smoothed frames per second for the HUD
            self.fps = 1.0 / dt_s if self.fps == 0 else 0.9 * self.fps + 0.1 / dt_s
        for event in pygame.event.get():
            self.handle_event(event)
        self._poll_plan()
        t0 = time.perf_counter()
        playback = self.playback
        if playback is not None and playback.active:
            if self.running_to_end:  # Enter: the push playing runs to its end, faster
                playback.finish_current(limit=RUN_STEPS_PER_FRAME)
                self.running_to_end = playback.run is not None
            elif not self.paused:
                playback.step(self.steps_per_frame)
        elif self.running_to_end:
            self.session.finish(limit=RUN_STEPS_PER_FRAME)
            self.running_to_end = self.session.running
        elif not self.paused:
            self.session.step(self.steps_per_frame)
        if playback is not None and not playback.active:  # the last planned push has ended
            self.playback = None
            self.running_to_end = False
            self.message = f"plan played back: {len(self.session.history)} push(es); Ctrl+S saves it"
        self.engine_ms = (time.perf_counter() - t0) * 1000.0
        self.manager.update(dt_s)
        self.draw()
        pygame.display.flip()
        if self.planner is not None:
            # Hand the planner's thread the interpreter for a moment each frame: frames
            # drawn back to back (no clock wait, as in tests or a busy loop) otherwise keep
            # the GIL at every NumPy call the planner makes, and a 1 s plan takes a minute.
            self.planner.thread.join(timeout=PLANNER_SHARE_S)
        return self.alive

    # ------------------------------------------------------------ input
    def handle_event(self, event: pygame.event.Event) -> None:
        if event.type == pygame.QUIT:
            self.alive = False
            return
        if event.type == pygame.MOUSEMOTION:
            self.mouse_pos = tuple(event.pos)  # type: ignore[assignment]
        consumed = self.show_ui and self.manager.process_events(event)
        if event.type >= pygame.USEREVENT:  # pygame_gui's own events
            self._ui_event(event)
            return
        if event.type == pygame.KEYDOWN:
            if consumed or (self.show_ui and self.panel.focused_entry()) or self.dialog is not None:
                return
            action = controls.action_for_key(event.key, event.mod)
            if action is not None:
                self.do(action)
            return
        if consumed and not self.dragging:
            return
        if event.type == pygame.MOUSEBUTTONDOWN:
            self._mouse_down(event)
        elif event.type == pygame.MOUSEMOTION:
            self._mouse_motion(event)
        elif event.type == pygame.MOUSEBUTTONUP:
            self._mouse_up(event)
        elif event.type == pygame.MOUSEWHEEL and self._in_view(self.mouse_pos):
            self.view.zoom_at(self.mouse_pos, 1.15 ** float(getattr(event, "precise_y", event.y)))

    def _in_view(self, pos: tuple[int, int]) -> bool:
        w, h = self.view.size_px
        return 0 <= pos[0] < w and 0 <= pos[1] < h and self.dialog is None

    def pick(self, pos: tuple[float, float], *, free_only: bool) -> int | None:
        """The flat index of the nearest point within :data:`PICK_PX` of screen ``pos``."""
        px = self.view.to_px(self.session.state.positions)
        d2 = (px[:, 0] - pos[0]) ** 2 + (px[:, 1] - pos[1]) ** 2
        if free_only:
            d2 = np.where(self.session.state.pinned, np.inf, d2)
        k = int(np.argmin(d2))
        return k if d2[k] <= PICK_PX * PICK_PX else None

    def _mouse_down(self, event: pygame.event.Event) -> None:
        pos = tuple(event.pos)
        if not self._in_view(pos):
            return
        if event.button == 1:
            if self.planner is not None:
                self.message = "planning: wait for the plan, or press Esc (or L) to cancel it"
                return
            mods = pygame.key.get_mods() | getattr(event, "mod", 0)
            if mods & pygame.KMOD_SHIFT:
                k = self.pick(pos, free_only=False)
                if k is not None:
                    self._stop_playback()
                    pinned = self.session.toggle_pin(k)
                    what = "pinned" if pinned else "unpinned"
                    self.message = f"point {k} {what} (recorded with the next push)"
                return
            k = self.pick(pos, free_only=True)
            if k is not None:
                self._stop_playback()
                self.running_to_end = False
                self.message = ""
                self.session.begin_push(k)
                self.dragging = True
        elif event.button == 3:
            self.panning_from = pos  # type: ignore[assignment]

    def _mouse_motion(self, event: pygame.event.Event) -> None:
        pos = tuple(event.pos)
        if self.dragging:
            self.session.add_waypoint(self.view.to_um(pos))
        elif self.panning_from is not None:
            self.view.pan_px(pos[0] - self.panning_from[0], pos[1] - self.panning_from[1])
            self.panning_from = pos  # type: ignore[assignment]
        else:
            self.hover = self.pick(pos, free_only=False) if self._in_view(pos) else None

    def _mouse_up(self, event: pygame.event.Event) -> None:
        if event.button == 1 and self.dragging:
            self.session.add_waypoint(self.view.to_um(tuple(event.pos)))
            self.session.release()
            self.dragging = False
        elif event.button == 3:
            self.panning_from = None

    def _ui_event(self, event: pygame.event.Event) -> None:
        if event.type == pygame_gui.UI_BUTTON_PRESSED and event.ui_element in self.panel.buttons:
            self.do(self.panel.buttons[event.ui_element])
        elif event.type == pygame_gui.UI_DROP_DOWN_MENU_CHANGED and event.ui_element is self.panel.scene_menu:
            path = SCENES_DIR / f"{event.text}.json"
            if event.text in self.panel.scene_names and path != self.scene_path:
                self.open_scene(path)
        elif event.type == pygame_gui.UI_CONFIRMATION_DIALOG_CONFIRMED and event.ui_element is self.dialog:
            self.dialog = None
            callback, self.on_confirm = self.on_confirm, None
            if callback is not None:
                callback()
        elif event.type == pygame_gui.UI_WINDOW_CLOSE and event.ui_element is self.dialog:
            self.dialog = None
            self.on_confirm = None
            self.panel.show_params(self.session.params)

    def ask(
        self, question: str, on_yes: Callable[[], None], *, title: str = "Confirm", ok: str = "OK"
    ) -> None:
        """Show a confirmation dialog; ``on_yes`` runs if the user confirms."""
        if self.dialog is not None:
            self.dialog.kill()
        w, h = self.options.size
        self.dialog = UIConfirmationDialog(
            pygame.Rect(w // 2 - 220, h // 2 - 120, 440, 240),
            question,
            self.manager,
            window_title=title,
            action_short_name=ok,
        )
        self.on_confirm = on_yes

    def confirm(self) -> None:
        """Accept the open dialog (as its OK button does)."""
        if self.dialog is not None:
            self.dialog.kill()
            self.dialog = None
            callback, self.on_confirm = self.on_confirm, None
            if callback is not None:
                callback()

    # ------------------------------------------------------------ actions
    def do(self, action: str) -> None:
        """Carry out one action of :data:`sandbox.controls.CONTROLS` (or a panel button)."""
        if self.planner is not None and action in PUSH_ACTIONS:
            self.message = "planning: wait for the plan, or press Esc (or L) to cancel it"
            return
        if self.playback is not None and action == "undo" and self.playback.run is not None:
            # As for a drag, undo first takes back the push in progress (it stays on redo).
            self._stop_playback()
            self.message = "undone: playback stopped (Ctrl+Y makes the planned push)"
            return
        if self.playback is not None and action in PUSH_ACTIONS - {"run", "step"}:
            self._stop_playback()
        s = self.session
        if action == "help":
            self.help_visible = not self.help_visible
        elif action == "quit" and self.planner is not None:
            self.planner.cancel()
            self.message = "cancelling the plan..."
        elif action == "quit":
            self.alive = False
        elif action == "plan":
            self.request_plan()
        elif action == "pause":
            self.paused = not self.paused
            self.message = "paused" if self.paused else "stepping"
        elif action == "step":
            self.paused = True
            if self.playback is not None:
                self.playback.step(1)
            else:
                s.step(1)
        elif action == "run":
            if s.running and self.dragging:
                self.message = "release the mouse first: the drag is still feeding the path"
            else:
                self.running_to_end = s.running or self.playback is not None
        elif action == "faster":
            self.steps_per_frame = min(MAX_STEPS_PER_FRAME, self.steps_per_frame * 2)
            self.panel.set_steps_per_frame(self.steps_per_frame)
        elif action == "slower":
            self.steps_per_frame = max(1, self.steps_per_frame // 2)
            self.panel.set_steps_per_frame(self.steps_per_frame)
        elif action == "undo":
            self.dragging = False
            self.message = "undone" if s.undo() else "nothing to undo"
            self._write_recovery(s)
        elif action == "redo":
            self.dragging = False
            self.message = "redone" if s.redo() else "nothing to redo"
            self._write_recovery(s)
        elif action == "reset":
            self.dragging = False
            s.reset()
            self.message = f"reset to the initial state ({len(s.redo_stack)} push(es) to redo with Ctrl+Y)"
            self._write_recovery(s)
        elif action in ("prev_scene", "next_scene"):
            self._next_scene(-1 if action == "prev_scene" else 1)
        elif action == "save":
            self.save()
        elif action == "screenshot":
            self.screenshot()
        elif action == "frame":
            self.frame_view()
        elif action in ("zoom_in", "zoom_out"):
            w, h = self.view.size_px
            self.view.zoom_at((w / 2, h / 2), 1.25 if action == "zoom_in" else 0.8)
        elif action.startswith("pan_") and action != "pan_drag":
            d = 60
            dx, dy = {"pan_left": (d, 0), "pan_right": (-d, 0), "pan_up": (0, d), "pan_down": (0, -d)}[action]
            self.view.pan_px(dx, dy)
        elif action == "toggle_path":
            self.show_path = not self.show_path
        elif action == "toggle_ghosts":
            self.show_ghosts = not self.show_ghosts
        elif action == "toggle_target":
            self.show_target = not self.show_target
            if self.targets is None:
                self.message = "no target: start with --target CSV (or a name from assets/targets/)"
        elif action == "toggle_ui":
            self.show_ui = not self.show_ui
            self.panel.set_visible(self.show_ui)
            self.view.size_px = self._view_size()
        elif action == "apply_params":
            try:
                params = self.panel.read_params(s.params)
            except ValueError as err:
                self.message = f"not applied: {err}"
                return
            self.request_params(params)

    # ------------------------------------------------------------ planning
    def request_plan(self) -> str:
        """The plan action: cancel a plan being made, or start one (asking first if pushes exist).

        Returns ``"cancelling"``, ``"started"``, ``"asked"`` or ``"refused"`` (said on the status line).
        """
        if self.planner is not None:
            self.planner.cancel()
            self.message = "cancelling the plan..."
            return "cancelling"
        if self.targets is None:
            self.message = "no target to plan for: start with --target CSV (or P, K, U of assets/targets/)"
            return "refused"
        s = self.session
        n = len(s.history) + (1 if s.running else 0) + (1 if self.playback is not None else 0)
        if n or s.redo_stack:
            self.ask(
                f"A plan is a sequence of pushes from the initial state: it replaces the {n} push(es) "
                f"made and the {len(s.redo_stack)} on the redo stack. Continue?",
                self._start_plan,
                title="Replace the pushes with a plan?",
                ok="Plan",
            )
            return "asked"
        return "started" if self._start_plan() else "refused"

    def _start_plan(self) -> bool:
        assert self.targets is not None
        self._stop_playback()
        self.session.cancel()
        self.dragging = False
        self.running_to_end = False
        job = PlanJob(
            self.session.scene,
            self.targets.targets,
            evaluations=self.options.plan_evaluations,
            engine=self.options.engine,
        )
        if not job.has_driven:
            self.message = "nothing to plan: the target is the robot's present shape already"
            return False
        # The plan starts from the initial shape: show it while the planner works.
        self.session.reset()
        self.planner = job
        self.panel.set_planning(True)
        job.start()
        self.message = ""
        return True

    def _poll_plan(self) -> None:
        """Once the worker has finished: put the plan on the redo stack and start playing it."""
        job = self.planner
        if job is None or not job.finished:
            return
        self.planner = None
        self.panel.set_planning(False)
        if job.cancelled:
            self.message = "plan cancelled (the pushes are on the redo stack as before)"
            return
        if job.error is not None or job.result is None:
            self.message = f"plan failed: {job.error}"
            return
        s = self.session
        if s.scene is not job.scene and s.scene != job.scene:
            self.message = "plan dropped: the scene changed while planning"
            return
        result = job.result
        s.reset()
        s.redo_stack = list(reversed(result.scene.pushes))
        self.playback = Playback(s, len(result.scene.pushes))
        self.paused = False
        d = result.distance
        self.message = (
            f"plan: mean {d.mean_um:.2f} um ({d.mean_pct:.2f} %), max {d.max_um:.2f} um, "
            f"{result.evaluations} model runs, {result.seconds:.1f} s; playing it back"
        )

    def _stop_playback(self) -> None:
        """Stop a playback; a push playing goes back to before it (its pushes stay on redo)."""
        if self.playback is not None:
            self.playback.abandon()
            self.playback = None

    def _drop_plan(self) -> None:
        """Before another scene or session: cancel a plan being made, stop a playback."""
        if self.planner is not None:
            self.planner.cancel()
            self.planner.thread.join(timeout=5.0)
            self.planner = None
            self.panel.set_planning(False)
        self._stop_playback()

    def _next_scene(self, direction: int) -> None:
        if not self.scene_paths:
            return
        try:
            k = self.scene_paths.index(self.scene_path.resolve())
        except ValueError:
            k = -1 if direction > 0 else 0
        self.open_scene(self.scene_paths[(k + direction) % len(self.scene_paths)])

    def request_params(self, params: ModelParams) -> str:
        """Apply new parameters, asking first when recorded pushes are affected.

        Returns ``"applied"``, ``"unchanged"`` or ``"asked"`` (a dialog is open).
        """
        s = self.session
        if params == s.params:
            return "unchanged"
        n = len(s.history) + (1 if s.running else 0)

        def apply() -> None:
            self._stop_playback()
            s.set_params(params)
            self._write_recovery(s)
            self.dragging = False
            self.panel.show_params(s.params)
            self.message = "parameters applied"

        if params.rest_length_um != s.params.rest_length_um and (n or s.redo_stack):
            self.ask(
                "A new rest length re-discretizes the robots and clears the pushes (and redo). Continue?",
                apply,
                title="Change the rest length?",
            )
            return "asked"
        if n:
            self.ask(
                f"A scene file holds one parameter set, so the {n} recorded push(es) will be re-run "
                "from the initial shape under the new parameters. Continue?",
                apply,
                title="Re-run the pushes?",
            )
            return "asked"
        apply()
        return "applied"

    # ------------------------------------------------------------ files
    def save(self) -> Path | None:
        """Ctrl+S: write the scene with its finished pushes (atomically); drop the recovery file.

        Returns the path, or None if the file could not be written (said on the status line).
        """
        if self.playback is not None:  # a save holds the whole plan
            self.playback.finish_all()
            self.playback = None
        self.session.finish()
        self.dragging = False
        try:
            save_scene(self.session.recorded_scene(), self.save_path)
        except OSError as err:
            self.message = f"not saved: cannot write {self.save_path}: {err.strerror}"
            return None
        self.recovery.unlink(missing_ok=True)
        self.last_save = self.save_path
        self.message = f"saved {len(self.session.history)} push(es) to {self.save_path}"
        return self.save_path

    def _write_recovery(self, session: Session) -> None:
        """Keep the recovery file equal to the recorded pushes.

        With no push recorded (all undone, or reset) the file is left as it was:
        it then holds more than the screen, never less.
        """
        try:
            if session.history:
                save_scene(session.recorded_scene(), self.recovery)
        except OSError as err:
            self.message = f"could not write the recovery file {self.recovery}: {err.strerror}"

    def screenshot(self) -> Path | None:
        """A PNG of the view (no panel, no status bar) at the chosen scale; returns its path."""
        scale = self.options.screenshot_scale
        w, h = self.view.size_px
        view = View(
            center_um=self.view.center_um,
            px_per_um=self.view.px_per_um * scale,
            size_px=(max(1, round(w * scale)), max(1, round(h * scale))),
        )
        surface = pygame.Surface(view.size_px)
        draw_frame(surface, view, self.render_frame())
        folder = self.options.screenshots
        path = files.screenshot_path(folder, self.scene_path.stem.removesuffix(".session"))
        try:
            folder.mkdir(parents=True, exist_ok=True)
            atomic_write_with(path, lambda tmp: pygame.image.save(surface, tmp))
        except (OSError, pygame.error) as err:
            self.message = f"no screenshot: cannot write {path}: {getattr(err, 'strerror', None) or err}"
            return None
        self.last_screenshot = path
        self.message = f"screenshot: {path}"
        return path

    # ------------------------------------------------------------ drawing
    def shown_roles(self) -> np.ndarray:
        """Role codes shown now: the planned push playing, else the session's (live push or last)."""
        if self.playback is not None and self.playback.run is not None:
            return self.playback.roles()  # type: ignore[return-value]
        return self.session.roles()

    def render_frame(self, roles: np.ndarray | None = None) -> RenderFrame:
        """What the view draws; ``roles`` if already classified this frame (it costs a pass)."""
        s = self.session
        play = self.playback if self.playback is not None and self.playback.run is not None else None
        path = s.current_path() if self.show_path else None
        paths = [path] if path is not None and len(path) >= 2 else []
        roles = self.shown_roles() if roles is None else roles
        ghosts = s.ghosts()
        if play is not None:  # the planned push playing: its paths, the shape before it
            paths = play.paths() if self.show_path else []
            ghosts = [*ghosts, play.before.positions]  # type: ignore[union-attr]
        return RenderFrame(
            positions=s.state.positions,
            robots=s.state.robots,
            roles=roles,
            pinned=s.state.pinned,
            paths=paths,
            ghosts=ghosts if self.show_ghosts else [],
            target=self._first_target() if self.show_target else None,
            hover=self.hover,
            title=f"{s.scene.name}  ({s.params.reading}, alpha {s.params.alpha:g})",
        )

    def _first_target(self) -> np.ndarray | None:
        if self.targets is None:
            return None
        return next(iter(self.targets.targets.values()))

    def draw(self) -> None:
        self.screen.fill((255, 255, 255))
        area = self.screen.subsurface(pygame.Rect((0, 0), self.view.size_px))
        roles = self.shown_roles()  # once per frame: the view and the HUD both show it
        draw_frame(area, self.view, self.render_frame(roles))
        if self.targets is not None and self.show_target:
            # RenderFrame holds one target; the other robots' targets are drawn the same way here.
            for extra in list(self.targets.targets.values())[1:]:
                draw_polyline(area, self.view, extra, TARGET, 3)
        self._draw_status(roles)
        if self.help_visible:
            self._draw_help(area)
        else:
            self.help_rows = []
        if self.show_ui:
            self.manager.draw_ui(self.screen)

    def status_lines(self, roles: np.ndarray | None = None) -> tuple[str, str]:
        """The status line and the HUD line shown under the view (``roles`` as in render_frame)."""
        s = self.session
        roles = self.shown_roles() if roles is None else roles
        state = s.status()
        push_steps = s.push_steps()
        if self.planner is not None:
            state = f"{self.planner.progress_text()} (from the initial state; Esc cancels)"
        elif self.playback is not None:
            state = self.playback.status()
            if self.playback.run is not None:
                push_steps = self.playback.run.steps
        active = int(np.count_nonzero(roles == ACTIVE))
        if self.paused:
            state = f"PAUSED - {state}"
        hud = (
            f"FPS {self.fps:.0f} | points {len(s.state.positions)} | active {active} | "
            f"push steps {push_steps} | engine {self.engine_ms:.1f} ms/frame | "
            f"{self.steps_per_frame} step/frame | pushes {len(s.history)}"
        )
        if self.targets is not None:
            d = self.targets.distance(s.state)
            hud += f" | target: mean {d.mean_um:.2f} um ({d.mean_pct:.1f} %), max {d.max_um:.1f} um"
        return state + (f"  -  {self.message}" if self.message else ""), hud

    def _draw_status(self, roles: np.ndarray) -> None:
        h = self.options.size[1]
        bar = pygame.Rect(0, h - STATUS_HEIGHT, self.view.size_px[0], STATUS_HEIGHT)
        self.screen.fill((235, 235, 232), bar)
        line, hud = self.status_lines(roles)
        f = font(19)
        self.screen.blit(f.render(line[:200], True, (20, 20, 20)), (8, bar.top + 4))
        self.screen.blit(f.render(hud, True, (70, 70, 70)), (8, bar.top + 24))

    def _draw_help(self, area: pygame.Surface) -> None:
        rows = controls.help_lines()
        f = font(20)
        key_w = max(f.size(t)[0] for t, _ in rows) + 24
        line_h = 21
        box = pygame.Rect(0, 0, key_w + max(f.size(d)[0] for _, d in rows) + 30, line_h * len(rows) + 50)
        box.center = area.get_rect().center
        shade = pygame.Surface(box.size, pygame.SRCALPHA)
        shade.fill((255, 255, 255, 235))
        area.blit(shade, box.topleft)
        pygame.draw.rect(area, (120, 120, 120), box, 1)
        area.blit(
            font(24).render("Keys and mouse (H or F1 closes)", True, (20, 20, 20)),
            (box.left + 12, box.top + 8),
        )
        y = box.top + 36
        for trigger, description in rows:
            area.blit(f.render(trigger, True, (150, 30, 30)), (box.left + 12, y))
            area.blit(f.render(description, True, (30, 30, 30)), (box.left + 12 + key_w, y))
            y += line_h
        self.help_rows = rows
