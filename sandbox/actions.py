"""The handlers of the sandbox's actions: what each row of :data:`sandbox.controls.TABLE` does.

:meth:`Actions.do` looks the action up in the table and calls the handler the
row names (with the row's ``args``) from :attr:`Actions.handlers`: the methods
of :class:`Actions` and the image tools' handlers
(:meth:`sandbox.image_tools.ImageTools.handlers`). A key press and a panel
button of the same action therefore do the same thing. Actions that change the pushes or
take time steps are refused while a plan is being made; the ones that change
the pushes first stop a plan playing back.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from sim_core.model import ModelParams

from . import controls
from .dialogs import Dialogs
from .image_tools import ImageTools
from .options import AppOptions
from .plan_control import PlanController
from .saving import Saver
from .state import (
    MAX_STEPS_PER_FRAME,
    FileState,
    PlaybackState,
    SessionState,
    ToolState,
    ViewState,
    Window,
)
from .status_line import StatusLine
from .storage import Storage
from .tool_actions import ToolActions

PLANNING_REFUSAL = "planning: wait for the plan, or press Esc (or L) to cancel it"


def shown_or_hidden(what: str, shown: bool, key: str) -> str:
    """The status line after a display toggle, e.g. ``stress path hidden (T to show)``."""
    return f"{what} shown" if shown else f"{what} hidden ({key} to show)"


@dataclass(frozen=True)
class ActionParts:
    """The parts the handlers call."""

    dialogs: Dialogs
    plans: PlanController
    storage: Storage
    saver: Saver
    image_tools: ImageTools


class Actions(ToolActions):
    """Carries out the actions of the table on the sandbox's state pieces (the inspecting
    tools' handlers are those of :class:`sandbox.tool_actions.ToolActions`)."""

    def __init__(
        self,
        window: Window,
        view: ViewState,
        tools: ToolState,
        play: PlaybackState,
        live: SessionState,
        paths: FileState,
        status: StatusLine,
        options: AppOptions,
        parts: ActionParts,
    ) -> None:
        self.window, self.view, self.tools, self.play = window, view, tools, play
        self.live, self.paths, self.status, self.options = live, paths, status, options
        self.dialogs = parts.dialogs
        self.plans = parts.plans
        self.storage = parts.storage
        self.saver = parts.saver
        image = parts.image_tools.handlers()
        # Every handler a row names, found once by its name (a row naming none fails here, at start).
        self.handlers: dict[str, Callable[..., None]] = {
            row.handler: image[row.handler] if row.handler in image else getattr(self, row.handler)
            for row in controls.TABLE
            if row.handler
        }

    def do(self, action: str) -> None:
        """Carry out one action of :data:`sandbox.controls.TABLE` (a key or a panel button)."""
        row = controls.control(action)
        if row.blocked_while_planning and self.play.planner is not None:
            self.status.say(PLANNING_REFUSAL)
            return
        self.handlers[row.handler](*row.args)

    # ------------------------------------------------------------ time steps
    def pause(self) -> None:
        play = self.play
        play.paused = not play.paused
        self.status.say("paused" if play.paused else "stepping")

    def step(self) -> None:
        play = self.play
        play.paused = True
        if play.playback is not None:
            play.playback.step(1)
        else:
            self.live.session.step(1)

    def run(self) -> None:
        live = self.live
        if live.session.running and live.dragging:
            self.status.say("release the mouse first: the drag is still feeding the path")
        else:
            self.play.running_to_end = live.session.running or self.play.playback is not None

    def faster(self) -> None:
        self._set_steps_per_frame(min(MAX_STEPS_PER_FRAME, self.play.steps_per_frame * 2))

    def slower(self) -> None:
        self._set_steps_per_frame(max(1, self.play.steps_per_frame // 2))

    def _set_steps_per_frame(self, n: int) -> None:
        self.play.steps_per_frame = n
        self.window.panel.set_steps_per_frame(n)

    # ------------------------------------------------------------ pushes
    def undo(self) -> None:
        playback = self.play.playback
        if playback is not None and playback.run is not None:
            # As for a drag, undo first takes back the push in progress (it stays on redo).
            self.plans.stop_playback()
            self.status.say("undone: playback stopped (Ctrl+Y makes the planned push)")
            return
        self.plans.stop_playback()
        self.live.dragging = False
        s = self.live.session
        self.status.say("undone" if s.undo() else "nothing to undo")
        self.saver.write_recovery(s)

    def redo(self) -> None:
        self.plans.stop_playback()
        self.live.dragging = False
        s = self.live.session
        self.status.say("redone" if s.redo() else "nothing to redo")
        self.saver.write_recovery(s)

    def reset(self) -> None:
        self.plans.stop_playback()
        self.live.dragging = False
        s = self.live.session
        s.reset()
        self.status.say(f"reset to the initial state ({len(s.redo_stack)} push(es) to redo with Ctrl+Y)")
        self.saver.write_recovery(s)

    def plan(self) -> None:
        self.plans.request()

    def plan_from_rod(self) -> None:
        self.plans.request_from_rod()

    def quit(self) -> None:
        planner = self.play.planner
        if planner is not None:
            planner.cancel()
            self.status.say("cancelling the plan...")
        else:
            self.window.alive = False

    # ------------------------------------------------------------ parameters
    def apply_params(self) -> None:
        """The panel's Apply button: the parameters typed in, or a message naming the bad field."""
        self.plans.stop_playback()
        try:
            params = self.window.panel.read_params(self.live.session.params)
        except ValueError as err:
            self.status.say(f"not applied: {err}")
            return
        self.request_params(params)

    def request_params(self, params: ModelParams) -> str:
        """Apply new parameters, asking first when recorded pushes are affected.

        Returns ``"applied"``, ``"unchanged"`` or ``"asked"`` (a dialog is open).
        """
        s = self.live.session
        if params == s.params:
            return "unchanged"
        n = len(s.history) + (1 if s.running else 0)

        def apply() -> None:
            self.plans.stop_playback()
            s.set_params(params)
            self.saver.write_recovery(s)
            self.live.dragging = False
            self.window.panel.show_params(s.params)
            self.status.say("parameters applied")

        if params.rest_length_um != s.params.rest_length_um and (n or s.redo_stack):
            self.dialogs.ask(
                "A new rest length re-discretizes the robots and clears the pushes (and redo). Continue?",
                apply,
                title="Change the rest length?",
            )
            return "asked"
        if n:
            self.dialogs.ask(
                f"A scene file holds one parameter set, so the {n} recorded push(es) will be re-run "
                "from the initial shape under the new parameters. Continue?",
                apply,
                title="Re-run the pushes?",
            )
            return "asked"
        apply()
        return "applied"

    # ------------------------------------------------------------ files
    def next_scene(self, direction: int) -> None:
        self.storage.next_scene(direction)

    def save(self) -> None:
        self.saver.save()

    def screenshot(self) -> None:
        self.storage.screenshot()

    # ------------------------------------------------------------ the view
    def frame(self) -> None:
        rod = self.live.rod_ghost.shown()
        self.view.frame_drawn(self.storage.render(), self.live.targets, [] if rod is None else [rod])

    def zoom(self, factor: float) -> None:
        """Zoom by ``factor`` at the view's centre."""
        w, h = self.view.view.size_px
        self.view.view.zoom_at((w / 2, h / 2), factor)

    def pan(self, dx_px: float, dy_px: float) -> None:
        self.view.view.pan_px(dx_px, dy_px)

    def toggle_help(self) -> None:
        self.view.help_visible = not self.view.help_visible

    def toggle_path(self) -> None:
        self.view.show_path = not self.view.show_path
        self.status.say(shown_or_hidden("stress path", self.view.show_path, "T"))

    def toggle_ghosts(self) -> None:
        self.view.show_ghosts = not self.view.show_ghosts
        self.status.say(shown_or_hidden("before-push outlines", self.view.show_ghosts, "G"))

    def toggle_rod(self) -> None:
        self.status.say(self.live.rod_ghost.toggle())

    def toggle_target(self) -> None:
        self.view.show_target = not self.view.show_target
        if self.live.targets is None:
            self.status.say("no target: start with --target CSV (or a name from assets/targets/)")
        else:
            self.status.say(shown_or_hidden("target", self.view.show_target, "K"))

    def toggle_ui(self) -> None:
        view = self.view
        view.show_ui = not view.show_ui
        self.window.panel.set_visible(view.show_ui)
        view.view.size_px = view.view_size()
