"""The sandbox's planning controller: start, cancel and collect a plan, then play it back.

The plan itself runs in :class:`sandbox.planning.PlanJob`'s worker thread and
is played back by :class:`sandbox.planning.Playback`; this module decides
when (asking before the pushes made are replaced), puts the finished plan on
the session's redo stack and says on the status line how it went.
"""

from __future__ import annotations

from .dialogs import Dialogs
from .planning import PlanJob, Playback
from .state import AppState


class PlanController:
    """Owns ``state.planner`` (the plan being made) and ``state.playback`` (the plan playing)."""

    def __init__(self, state: AppState, dialogs: Dialogs) -> None:
        self.state = state
        self.dialogs = dialogs

    def request(self) -> str:
        """The plan action: cancel a plan being made, or start one (asking first if pushes exist).

        Returns ``"cancelling"``, ``"started"``, ``"asked"`` or ``"refused"`` (said on the status line).
        """
        st = self.state
        if st.planner is not None:
            st.planner.cancel()
            st.message = "cancelling the plan..."
            return "cancelling"
        if st.targets is None:
            st.message = "no target to plan for: start with --target CSV (or P, K, U of assets/targets/)"
            return "refused"
        s = st.session
        n = len(s.history) + (1 if s.running else 0) + (1 if st.playback is not None else 0)
        if n or s.redo_stack:
            self.dialogs.ask(
                f"A plan is a sequence of pushes from the initial state: it replaces the {n} push(es) "
                f"made and the {len(s.redo_stack)} on the redo stack. Continue?",
                self._start,
                title="Replace the pushes with a plan?",
                ok="Plan",
            )
            return "asked"
        return "started" if self._start() else "refused"

    def _start(self) -> bool:
        st = self.state
        assert st.targets is not None
        self.stop_playback()
        st.session.cancel()
        st.dragging = False
        st.running_to_end = False
        job = PlanJob(
            st.session.scene,
            st.targets.targets,
            evaluations=st.options.plan_evaluations,
            engine=st.options.engine,
        )
        if not job.has_driven:
            st.message = "nothing to plan: the target is the robot's present shape already"
            return False
        # The plan starts from the initial shape: show it while the planner works.
        st.session.reset()
        st.planner = job
        st.panel.set_planning(True)
        job.start()
        st.message = ""
        return True

    def poll(self) -> None:
        """Once the worker has finished: put the plan on the redo stack and start playing it."""
        st = self.state
        job = st.planner
        if job is None or not job.finished:
            return
        st.planner = None
        st.panel.set_planning(False)
        if job.cancelled:
            st.message = "plan cancelled (the pushes are on the redo stack as before)"
            return
        if job.error is not None or job.result is None:
            st.message = f"plan failed: {job.error}"
            return
        s = st.session
        if s.scene is not job.scene and s.scene != job.scene:
            st.message = "plan dropped: the scene changed while planning"
            return
        result = job.result
        s.reset()
        s.redo_stack = list(reversed(result.scene.pushes))
        st.playback = Playback(s, len(result.scene.pushes))
        st.paused = False
        d = result.distance
        st.message = (
            f"plan: mean {d.mean_um:.2f} um ({d.mean_pct:.2f} %), max {d.max_um:.2f} um, "
            f"{result.evaluations} model runs, {result.seconds:.1f} s; playing it back"
        )

    def stop_playback(self) -> None:
        """Stop a playback; a push playing goes back to before it (its pushes stay on redo)."""
        if self.state.playback is not None:
            self.state.playback.abandon()
            self.state.playback = None

    def drop(self) -> None:
        """Before another scene or session: cancel a plan being made, stop a playback."""
        st = self.state
        if st.planner is not None:
            st.planner.cancel()
            st.planner.thread.join(timeout=5.0)
            st.planner = None
            st.panel.set_planning(False)
        self.stop_playback()
