"""The sandbox's planning controller: start, cancel and collect a plan, then play it back.

The plan itself runs in :class:`sandbox.planning.PlanJob`'s worker thread and
is played back by :class:`sandbox.planning.Playback`; this module decides
when (asking before the pushes made are replaced), puts the finished plan on
the session's redo stack and says on the status line how it went.

"Plan again from here" (Shift+L, with the rod ghost shown) plans from the rod
ghost's shape instead (the loop of ``main.py loop`` by hand: the rod stands
for the real robot): the session's pushes stay, and the new path is drawn
over the ghost (:meth:`sandbox.rod_ghost.RodGhost.show_plan`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim_core.model import ChainState, PushSpec
from sim_core.studies import StartedScene

from .dialogs import Dialogs
from .options import AppOptions
from .panel import Panel
from .planning import PlanJob, Playback
from .session import Session
from .state import PlaybackState, SessionState
from .status_line import StatusLine

NO_TARGET = "no target to plan for: start with --target CSV (or P, K, U of assets/targets/)"


@dataclass(frozen=True)
class _Replan:
    """A plan again from the rod ghost's shape: the session and pushes it was made for, and
    the shape it starts from (the path is shown only if these still hold when it arrives)."""

    session: Session
    pushes: tuple[PushSpec, ...]
    start: ChainState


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
        self._replan: _Replan | None = None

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
            self.status.say(NO_TARGET)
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

    def request_from_rod(self) -> str:
        """Plan again toward the target from the rod ghost's shape; ``"started"`` or ``"refused"``
        (the status line says why: no target, no ghost shown, the ghost still moving)."""
        live, ghost = self.live, self.live.rod_ghost
        if live.targets is None:
            self.status.say(NO_TARGET)
            return "refused"
        if not ghost.visible:
            self.status.say("no rod ghost to plan from: press M to show it, then Shift+L")
            return "refused"
        start = ghost.settled(live.session)
        if start is None:
            self.status.say("the rod ghost is still moving: plan again once it has made every push")
            return "refused"
        self.stop_playback()
        job = PlanJob(
            StartedScene.of(live.session.scene, start),
            live.targets.targets,
            evaluations=self.options.plan_evaluations,
            engine=self.options.engine,
            origin="the rod ghost's shape",
        )
        if not job.has_driven:
            self.status.say("nothing to plan: the rod ghost is on the target already")
            return "refused"
        pushes = tuple(e.spec for e in live.session.history)
        self._replan = _Replan(live.session, pushes, start)
        ghost.plan_paths = []
        self.play.planner = job
        self.panel.set_planning(True)
        job.start()
        self.status.clear()
        return "started"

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
        replan, self._replan = self._replan, None
        if replan is not None and job.result is not None:
            self._show_replan(replan, job)
            return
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

    def _show_replan(self, replan: _Replan, job: PlanJob) -> None:
        """Draw the plan made from the rod ghost's shape over it, unless the pushes changed meanwhile."""
        live = self.live
        if live.session is not replan.session or tuple(e.spec for e in live.session.history) != replan.pushes:
            self.status.say("plan from the rod ghost dropped: the pushes changed while planning")
            return
        result = job.result
        assert result is not None
        pushes = result.scene.pushes
        live.rod_ghost.show_plan(replan.start, pushes)
        length = sum(float(np.sum(np.hypot(*np.diff(p, axis=0).T))) for p in live.rod_ghost.plan_paths)
        d = result.distance
        self.status.say(
            f"planned again from the rod ghost's shape: {len(pushes)} push(es), path {length:.0f} um "
            f"(dark teal); the model predicts mean {d.mean_um:.2f} um ({d.mean_pct:.2f} %) from the target"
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
