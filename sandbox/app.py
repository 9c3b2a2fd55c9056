"""The sandbox window: input -> engine steps -> drawing, one frame at a time.

:meth:`SandboxApp.frame` is the whole loop body (read events, take a fixed
number of time steps, draw), so a test can post pygame events and run N
frames under the SDL dummy driver without a clock. Wall-clock time is only
measured for the HUD (FPS, engine milliseconds); it never drives the model.

The app composes the state's pieces (:mod:`sandbox.state`: window, view,
tools, playback, session, files; the message line
:class:`sandbox.status_line.StatusLine`) and the parts that act on them, each
with one job and given only the pieces it uses: :class:`sandbox.events.Input`
(events), :class:`sandbox.actions.Actions` (the handlers of the key/button
table), :class:`sandbox.plan_control.PlanController` (planning and playback),
:class:`sandbox.storage.Storage` (scenes, recovery, screenshots),
:class:`sandbox.saving.Saver` (saves, the recovery file),
:class:`sandbox.image_tools.ImageTools` (background, calibration, tracing) and
:class:`sandbox.hud.Hud` (drawing the window).
"""

from __future__ import annotations

import gc
import time
from pathlib import Path

import numpy as np
import pygame
import pygame_gui

from draw.render import RenderFrame, font
from draw.view import View
from sim_core.model import ModelParams

from . import files
from .actions import ActionParts, Actions
from .dialogs import Dialogs
from .events import Input, InputParts
from .hud import Hud
from .image_tools import ImageTools
from .options import AppOptions
from .panel import PANEL_WIDTH, Panel
from .plan_control import PlanController
from .recorder import draw_indicator
from .saving import Saver
from .session import Session
from .state import (
    MAX_STEPS_PER_FRAME,
    FileState,
    PlaybackState,
    SessionState,
    ToolState,
    ViewState,
    Window,
    model_steps,
)
from .status_line import StatusLine
from .storage import Storage, StorageParts, scene_paths

__all__ = ["AppOptions", "SandboxApp"]

RUN_STEPS_PER_FRAME = 2000
"""Time steps per frame while running to stationary (the result does not depend on it)."""
PLANNER_SHARE_S = 0.004
"""Wall time (s) each frame waits for the planner's thread while it runs; the
model's steps never depend on it, only how soon the plan arrives."""


class SandboxApp:
    """The interactive sandbox on one scene at a time."""

    def __init__(self, scene_path: Path, options: AppOptions | None = None) -> None:
        options = options or AppOptions()
        self.options = options
        # Only what the sandbox uses: initialising audio would probe sound cards for nothing.
        pygame.display.init()
        pygame.font.init()
        pygame.display.set_caption("mfcr-shape sandbox")
        screen = pygame.display.set_mode(options.size)
        manager = pygame_gui.UIManager(options.size)
        w, h = options.size
        scenes = scene_paths()
        panel = Panel(manager, pygame.Rect(w - PANEL_WIDTH, 0, PANEL_WIDTH, h), [p.stem for p in scenes])
        self._make_pieces(screen, manager, panel)
        self._make_parts(scenes)
        self._warm_kernel()
        self._first_start_help()
        self.storage.open_scene(Path(scene_path), save_path=options.save_path, startup=True)
        # Move everything loaded so far (numba, pygame_gui, the scene) out of the garbage
        # collector's sight: full collections then stay short and do not stall frames.
        gc.collect()
        gc.freeze()

    def _make_pieces(self, screen: pygame.Surface, manager: pygame_gui.UIManager, panel: Panel) -> None:
        """The state's pieces, each owned by the parts given it."""
        options = self.options
        self.window = Window(screen, manager, panel, options.size)
        self.view_state = ViewState(options.size)
        self.tool_state = ToolState()
        steps = max(1, min(MAX_STEPS_PER_FRAME, options.steps_per_frame))
        self.play_state = PlaybackState(steps_per_frame=steps)
        self.session_state = SessionState()
        self.file_state = FileState()
        self.status = StatusLine()

    def _make_parts(self, scenes: list[Path]) -> None:
        """The parts, each given only the pieces (and parts) it uses; a part comes after those it calls."""
        window, view, tools, play = self.window, self.view_state, self.tool_state, self.play_state
        live, paths, status, options = self.session_state, self.file_state, self.status, self.options
        self.dialogs = Dialogs(window, live)
        self.plans = PlanController(play, live, window.panel, status, options, self.dialogs)
        self.saver = Saver(live, play, paths, status)
        self.image_tools = ImageTools(view, live, play, paths, status, options, self.saver)
        self.hud = Hud(window, view, tools, play, live, status, self.image_tools)
        self.storage = Storage(
            window,
            view,
            play,
            live,
            paths,
            status,
            options,
            StorageParts(
                self.dialogs, self.plans, self.saver, self.image_tools, self.hud.render_frame, scenes
            ),
        )
        self.actions = Actions(
            window,
            view,
            tools,
            play,
            live,
            paths,
            status,
            options,
            ActionParts(self.dialogs, self.plans, self.storage, self.saver, self.image_tools),
        )
        self.input = Input(
            window,
            view,
            tools,
            play,
            live,
            status,
            InputParts(self.actions, self.dialogs, self.plans, self.storage, self.image_tools),
        )

    # ------------------------------------------------------------ start-up
    def _warm_kernel(self) -> None:
        """Compile the relaxation kernel if it exists and needs it, saying so on screen."""
        if self.options.engine == "plain":
            return  # chosen for a small scene (or by the user): numba is never loaded
        try:
            from sim_core import model as kernel
        except ImportError:
            return
        try:
            status = kernel.compile_status()
            if status == "needs-compile":
                screen = self.window.screen
                screen.fill((250, 250, 247))
                text = font(28).render(
                    "Compiling the relaxation kernel (first start only)...", True, (30, 30, 30)
                )
                rect = text.get_rect(center=(self.options.size[0] // 2, self.options.size[1] // 2))
                screen.blit(text, rect)
                pygame.display.flip()
                pygame.event.pump()
            if status != "unavailable":
                kernel.warm_up()
        except Exception as err:  # a broken kernel must not stop the sandbox: plain engine
            self.options.engine = "plain"
            self.status.say(f"compiled kernel unavailable ({err}); using the plain engine")

    def _first_start_help(self) -> None:
        """Open the help on the very first start (remembered in the state file) unless told."""
        state_file = self.options.state_file or files.default_state_file()
        prefs = files.read_state(state_file)
        shown = self.options.show_help
        self.view_state.help_visible = shown if shown is not None else not prefs.get("help_seen")
        # Seen once it has been on screen: a run told not to show it (--frames) leaves it for the next start.
        if self.view_state.help_visible and not prefs.get("help_seen"):
            files.write_state(state_file, {**prefs, "help_seen": True})

    # ------------------------------------------------------------ the loop
    def run(self, frames: int | None = None, shot: Path | None = None, save: bool = False) -> int:
        """The real window loop until quit (or ``frames`` frames); returns the exit status.

        At the end, ``shot`` gets a PNG of the window's last frame and ``save``
        writes the session (to ``--save``); a file that cannot be written is exit 2.
        """
        clock = pygame.time.Clock()
        dt = 1 / 60
        drawn = 0
        while self.window.alive and (frames is None or drawn < frames):
            self.frame(dt)
            dt = clock.tick(60) / 1000.0
            drawn += 1
        self.plans.drop()
        if self.tool_state.recorder is not None:  # quitting while recording keeps the video
            self.actions.toggle_recording()
        status = 0
        saved = self.saver.save() if save else None
        if save and saved is None:
            status = 2
        if shot is not None and self.storage.window_shot(shot) is None:
            status = 2
        if status:
            import sys

            print(f"error: {self.status.text}", file=sys.stderr)
        elif frames is not None:
            print(self._written_line(drawn, shot, saved))
        pygame.quit()
        return status

    def _written_line(self, frames: int, shot: Path | None, session: Path | None) -> str:
        """The one line a run of ``frames`` frames prints on success: what it wrote."""
        written = []
        if shot is not None:
            w, h = self.window.screen.get_size()
            written.append(f"{shot} ({w} x {h} px)")
        if session is not None:
            written.append(f"{session} ({len(self.session.history)} push(es))")
        after = f"{frames} frame" if frames == 1 else f"{frames} frames"
        if not written:
            return f"ran {after}; nothing written (--shot PNG, --save SESSION)"
        return f"wrote {' and '.join(written)} after {after}"

    def frame(self, dt_s: float = 1 / 60) -> bool:
        """One frame: handle queued events, take this frame's time steps, draw. False once quit."""
        play, tools, window = self.play_state, self.tool_state, self.window
        if dt_s > 0:  # smoothed frames per second for the HUD
            play.fps = 1.0 / dt_s if play.fps == 0 else 0.9 * play.fps + 0.1 / dt_s
        for event in pygame.event.get():
            self.input.handle(event)
        self.plans.poll()
        t0 = time.perf_counter()
        self._take_steps()
        play.engine_ms = (time.perf_counter() - t0) * 1000.0
        self.session_state.rod_ghost.update(self.session)
        window.manager.update(dt_s)
        self.hud.draw()
        if tools.recorder is not None:  # captured before the indicator: it is not in the video
            steps = model_steps(self.session_state, play)
            tools.recorder.add(window.screen, max(0, steps - tools.recorded_steps))
            tools.recorded_steps = steps
            draw_indicator(window.screen, tools.recorder, self.session.params.dt_s)
        pygame.display.flip()
        if play.planner is not None:
            # Hand the planner's thread the interpreter for a moment each frame: frames
            # drawn back to back (no clock wait, as in tests or a busy loop) otherwise keep
            # the GIL at every NumPy call the planner makes, and a 1 s plan takes a minute.
            play.planner.thread.join(timeout=PLANNER_SHARE_S)
        return window.alive

    def _take_steps(self) -> None:
        """This frame's time steps: of the planned push playing, else of the session's push."""
        play, session = self.play_state, self.session
        playback = play.playback
        if playback is not None and playback.active:
            if play.running_to_end:  # Enter: the push playing runs to its end, faster
                playback.finish_current(limit=RUN_STEPS_PER_FRAME)
                play.running_to_end = playback.run is not None
            elif not play.paused:
                playback.step(play.steps_per_frame)
        elif play.running_to_end:
            session.finish(limit=RUN_STEPS_PER_FRAME)
            play.running_to_end = session.running
        elif not play.paused:
            session.step(play.steps_per_frame)
        if playback is not None and not playback.active:  # the last planned push has ended
            play.playback = None
            play.running_to_end = False
            self.status.say(f"plan played back: {len(session.history)} push(es); Ctrl+S saves it")

    # ------------------------------------------------------------ what scripts and tests call
    @property
    def session(self) -> Session:
        """The live session (replaced when a scene opens)."""
        return self.session_state.session

    @property
    def view(self) -> View:
        """The view (um <-> px) of the window."""
        return self.view_state.view

    @property
    def message(self) -> str:
        """The status line's message."""
        return self.status.text

    @property
    def screen(self) -> pygame.Surface:
        """The window's surface, as last drawn."""
        return self.window.screen

    @property
    def panel(self) -> Panel:
        """The side panel's widgets."""
        return self.window.panel

    def do(self, action: str) -> None:
        """Carry out one action of :data:`sandbox.controls.TABLE` (as its key or button does)."""
        self.actions.do(action)

    def confirm(self) -> None:
        """Accept the open dialog (as its OK button does)."""
        self.dialogs.confirm()

    def request_params(self, params: ModelParams) -> str:
        """Apply new parameters, asking first when recorded pushes are affected (see
        :meth:`sandbox.actions.Actions.request_params`)."""
        return self.actions.request_params(params)

    def save(self) -> Path | None:
        """Ctrl+S: write the session; the path, or None if it could not be written."""
        return self.saver.save()

    def render_frame(self, roles: np.ndarray | None = None) -> RenderFrame:
        """What the view draws now."""
        return self.hud.render_frame(roles)

    def status_lines(self, roles: np.ndarray | None = None) -> tuple[str, str]:
        """The status line and the HUD line shown under the view."""
        return self.hud.status_lines(roles)
