"""The handlers of the sandbox's actions: what each row of :data:`sandbox.controls.TABLE` does.

:meth:`Actions.do` looks the action up in the table and calls the method the
row names (with the row's ``args``); a key press and a panel button of the
same action therefore do the same thing. Actions that change the pushes or
take time steps are refused while a plan is being made; the ones that change
the pushes first stop a plan playing back.
"""

from __future__ import annotations

from sim_core.model import ModelParams

from . import controls
from .dialogs import Dialogs
from .plan_control import PlanController
from .state import MAX_STEPS_PER_FRAME, AppState
from .storage import Storage
from .tool_actions import ToolActions

PLANNING_REFUSAL = "planning: wait for the plan, or press Esc (or L) to cancel it"


class Actions(ToolActions):
    """Carries out the actions of the table on one :class:`AppState` (the inspecting tools'
    handlers are those of :class:`sandbox.tool_actions.ToolActions`)."""

    def __init__(self, state: AppState, dialogs: Dialogs, plans: PlanController, storage: Storage) -> None:
        self.state = state
        self.dialogs = dialogs
        self.plans = plans
        self.storage = storage

    def do(self, action: str) -> None:
        """Carry out one action of :data:`sandbox.controls.TABLE` (a key or a panel button)."""
        row = controls.control(action)
        if row.blocked_while_planning and self.state.planner is not None:
            self.state.message = PLANNING_REFUSAL
            return
        getattr(self, row.handler)(*row.args)

    # ------------------------------------------------------------ time steps
    def pause(self) -> None:
        st = self.state
        st.paused = not st.paused
        st.message = "paused" if st.paused else "stepping"

    def step(self) -> None:
        st = self.state
        st.paused = True
        if st.playback is not None:
            st.playback.step(1)
        else:
            st.session.step(1)

    def run(self) -> None:
        st = self.state
        if st.session.running and st.dragging:
            st.message = "release the mouse first: the drag is still feeding the path"
        else:
            st.running_to_end = st.session.running or st.playback is not None

    def faster(self) -> None:
        self._set_steps_per_frame(min(MAX_STEPS_PER_FRAME, self.state.steps_per_frame * 2))

    def slower(self) -> None:
        self._set_steps_per_frame(max(1, self.state.steps_per_frame // 2))

    def _set_steps_per_frame(self, n: int) -> None:
        self.state.steps_per_frame = n
        self.state.panel.set_steps_per_frame(n)

    # ------------------------------------------------------------ pushes
    def undo(self) -> None:
        st = self.state
        if st.playback is not None and st.playback.run is not None:
            # As for a drag, undo first takes back the push in progress (it stays on redo).
            self.plans.stop_playback()
            st.message = "undone: playback stopped (Ctrl+Y makes the planned push)"
            return
        self.plans.stop_playback()
        st.dragging = False
        st.message = "undone" if st.session.undo() else "nothing to undo"
        self.storage.write_recovery(st.session)

    def redo(self) -> None:
        st = self.state
        self.plans.stop_playback()
        st.dragging = False
        st.message = "redone" if st.session.redo() else "nothing to redo"
        self.storage.write_recovery(st.session)

    def reset(self) -> None:
        st = self.state
        self.plans.stop_playback()
        st.dragging = False
        s = st.session
        s.reset()
        st.message = f"reset to the initial state ({len(s.redo_stack)} push(es) to redo with Ctrl+Y)"
        self.storage.write_recovery(s)

    def plan(self) -> None:
        self.plans.request()

    def quit(self) -> None:
        st = self.state
        if st.planner is not None:
            st.planner.cancel()
            st.message = "cancelling the plan..."
        else:
            st.alive = False

    # ------------------------------------------------------------ parameters
    def apply_params(self) -> None:
        """The panel's Apply button: the parameters typed in, or a message naming the bad field."""
        st = self.state
        self.plans.stop_playback()
        try:
            params = st.panel.read_params(st.session.params)
        except ValueError as err:
            st.message = f"not applied: {err}"
            return
        self.request_params(params)

    def request_params(self, params: ModelParams) -> str:
        """Apply new parameters, asking first when recorded pushes are affected.

        Returns ``"applied"``, ``"unchanged"`` or ``"asked"`` (a dialog is open).
        """
        st = self.state
        s = st.session
        if params == s.params:
            return "unchanged"
        n = len(s.history) + (1 if s.running else 0)

        def apply() -> None:
            self.plans.stop_playback()
            s.set_params(params)
            self.storage.write_recovery(s)
            st.dragging = False
            st.panel.show_params(s.params)
            st.message = "parameters applied"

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
        self.storage.save()

    def screenshot(self) -> None:
        self.storage.screenshot()

    # ------------------------------------------------------------ the view
    def frame(self) -> None:
        self.state.frame_view()

    def zoom(self, factor: float) -> None:
        """Zoom by ``factor`` at the view's centre."""
        w, h = self.state.view.size_px
        self.state.view.zoom_at((w / 2, h / 2), factor)

    def pan(self, dx_px: float, dy_px: float) -> None:
        self.state.view.pan_px(dx_px, dy_px)

    def toggle_help(self) -> None:
        self.state.help_visible = not self.state.help_visible

    def toggle_path(self) -> None:
        self.state.show_path = not self.state.show_path

    def toggle_ghosts(self) -> None:
        self.state.show_ghosts = not self.state.show_ghosts

    def toggle_rod(self) -> None:
        self.state.message = self.state.rod_ghost.toggle()

    def toggle_target(self) -> None:
        st = self.state
        st.show_target = not st.show_target
        if st.targets is None:
            st.message = "no target: start with --target CSV (or a name from assets/targets/)"

    def image_tool(self, which: float) -> None:
        """The background, calibration and hand-trace keys (``sandbox.image_tools.ACTIONS``, by number)."""
        if self.state.image_tools is not None:
            self.state.image_tools.do(int(which))

    def toggle_ui(self) -> None:
        st = self.state
        st.show_ui = not st.show_ui
        st.panel.set_visible(st.show_ui)
        st.view.size_px = st.view_size()
