"""The sandbox's planning controller: start, cancel and collect a plan, then play it back.

The plan itself runs in :class:`sandbox.planning.PlanJob`'s worker thread and
is played back by :class:`sandbox.planning.Playback`; this module decides
when (asking before the pushes made are replaced), puts the finished plan on
the session's redo stack and says on the status line how it went.
"""

from __future__ import annotations

from .dialogs import Dialogs
from .options import AppOptions
from .panel import Panel
from .planning import PlanJob, Playback
from .state import PlaybackState, SessionState
from .status_line import StatusLine


class PlanController:
    """Owns ``play.planner`` (the plan being made) and ``play.playback`` (the plan playing)."""

    def __init__(
        self,
        play: PlaybackState,
        live: SessionState,
        panel: Panel,
        status: StatusLine,
        options: AppOptions,
        dialogs: Dialogs,
    ) -> None:
        self.play = play
        self.live = live
        self.panel = panel
        self.status = status
        self.options = options
        self.dialogs = dialogs

    def request(self) -> str:
        """The plan action: cancel a plan being made, or start one (asking first if pushes exist).

        Returns ``"cancelling"``, ``"started"``, ``"asked"`` or ``"refused"`` (said on the status line).
        """
        play = self.play
        if play.planner is not None:
            play.planner.cancel()
            self.status.say("cancelling the plan...")
            return "cancelling"
        if self.live.targets is None:
            self.status.say("no target to plan for: start with --target CSV (or P, K, U of assets/targets/)")
            return "refused"
        s = self.live.session
        n = len(s.history) + (1 if s.running else 0) + (1 if play.playback is not None else 0)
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
        live = self.live
        assert live.targets is not None
        self.stop_playback()
        live.session.cancel()
        live.dragging = False
        self.play.running_to_end = False
        job = PlanJob(
            live.session.scene,
            live.targets.targets,
            evaluations=self.options.plan_evaluations,
            engine=self.options.engine,
        )
        if not job.has_driven:
            self.status.say("nothing to plan: the target is the robot's present shape already")
            return False
        # The plan starts from the initial shape: show it while the planner works.
        live.session.reset()
        self.play.planner = job
        self.panel.set_planning(True)
        job.start()
        self.status.clear()
        return True

    def poll(self) -> None:
        """Once the worker has finished: put the plan on the redo stack and start playing it."""
        play = self.play
        job = play.planner
        if job is None or not job.finished:
            return
        play.planner = None
        self.panel.set_planning(False)
        if job.cancelled:
            self.status.say("plan cancelled (the pushes are on the redo stack as before)")
            return
        if job.error is not None or job.result is None:
            self.status.say(f"plan failed: {job.error}")
            return
        s = self.live.session
        if s.scene is not job.scene and s.scene != job.scene:
            self.status.say("plan dropped: the scene changed while planning")
            return
        result = job.result
        s.reset()
        s.redo_stack = list(reversed(result.scene.pushes))
        play.playback = Playback(s, len(result.scene.pushes))
        play.paused = False
        d = result.distance
        self.status.say(
            f"plan: mean {d.mean_um:.2f} um ({d.mean_pct:.2f} %), max {d.max_um:.2f} um, "
            f"{result.evaluations} model runs, {result.seconds:.1f} s; playing it back"
        )

    def stop_playback(self) -> None:
        """Stop a playback; a push playing goes back to before it (its pushes stay on redo)."""
        if self.play.playback is not None:
            self.play.playback.abandon()
            self.play.playback = None

    def drop(self) -> None:
        """Before another scene or session: cancel a plan being made, stop a playback."""
        play = self.play
        if play.planner is not None:
            play.planner.cancel()
            play.planner.thread.join(timeout=5.0)
            play.planner = None
            self.panel.set_planning(False)
        self.stop_playback()
