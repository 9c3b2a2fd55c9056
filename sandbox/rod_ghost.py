"""The rod reference as a ghost beside the live prediction (key M; off by default).

The ghost runs the session's pushes on its own copy of the robots under the
rod reference (:mod:`sim_core.rod.push`): the pushes already made, then the
live drag with the waypoints the mouse has given so far. It spends at most
:data:`BUDGET_S` of each frame, so during a fast drag it may lag and it
catches up when the push ends. It is a display: its own history restarts
whenever the session's pushes change (undo, reset, other parameters), and
its live pushes use the waypoints as they arrive, without the live run's
waiting times (the replay's ``--compare rod`` is the reproducible
comparison).
"""

from __future__ import annotations

import json
import time

import numpy as np
import pygame

from draw.render import draw_polyline, font
from draw.view import View
from sim_core.files import REFERENCE_ROD
from sim_core.model import READINGS, ROD_READING, ChainState, ModelParams, PushSpec, Scene, StressSpec
from sim_core.rod import RodModel, RodParams, RodPushRun, rod_from_dict

from .session import LiveDrag, Session

BUDGET_S = 0.006
"""Wall time per frame the ghost may spend on rod steps (its result does not depend on it)."""

COLOUR = (0, 150, 170)
"""Teal: apart from the role colours (red, orange, purple, blue), the path's magenta,
the grey outlines and the target's green."""
WIDTH = 4
PLAN_COLOUR = (0, 95, 110)
"""A darker teal: the path planned again from the ghost's shape, drawn thin over it."""


def default_rod() -> RodParams:
    """The reference rod of ``assets/rods/reference.json`` (bending length 10 um)."""
    return rod_from_dict(json.loads(REFERENCE_ROD.read_text(encoding="utf-8")))


class RodGhost:
    """The rod's shape for a session's pushes."""

    def __init__(self, rod: RodParams | None = None) -> None:
        self.rod = rod or default_rod()
        self.visible = False
        self._session: Session | None = None
        self._done: list[PushSpec] = []
        self._run: RodPushRun | None = None
        self._live: LiveDrag | None = None
        self._fed = 0
        self.state: ChainState | None = None
        self.model: RodModel | None = None
        self.plan_paths: list[np.ndarray] = []
        """The stress paths (um, start first) last planned again from the ghost's shape
        (:meth:`show_plan`); dropped when the ghost restarts or hides."""

    def toggle(self) -> str:
        """Show or hide the ghost; the status message."""
        self.visible = not self.visible
        if not self.visible:
            self.plan_paths = []
            return "rod ghost hidden"
        lb = self.rod.bending_length_um()
        return f"rod ghost: elastic rod with Coulomb friction, bending length {lb:.3g} um (M hides it)"

    def adopt(self, scene: Scene) -> Scene:
        """The scene the sandbox runs live: a scene under the rod reading gives its rod to
        the ghost (shown) and runs live under the default geometric reading (or, if its
        alpha does not suit that one, the first reading that takes it)."""
        if scene.params.reading != ROD_READING or scene.rod is None:
            return scene
        self.rod = scene.rod
        self.visible = True
        self._session = None
        for reading in dict.fromkeys((ModelParams().reading, *READINGS)):
            try:
                return scene.with_params(scene.params.with_changes(reading=reading))
            except ValueError:
                continue
        raise AssertionError("every geometric reading accepts alpha <= 0.5")  # pragma: no cover

    def _restart(self, session: Session) -> None:
        self._session = session
        self.state = session.scene.initial_state()
        self.model = RodModel(session.scene.initial_state(), self.rod)
        self._done, self._run, self._live, self._fed = [], None, None, 0
        self.plan_paths = []

    def update(self, session: Session, budget_s: float = BUDGET_S) -> None:
        """Advance the ghost toward the session's pushes within ``budget_s`` of wall time."""
        if not self.visible:
            return
        finished = [e.spec for e in session.history]
        if session is not self._session or finished[: len(self._done)] != self._done:
            self._restart(session)
        deadline = time.perf_counter() + budget_s
        while time.perf_counter() < deadline:
            if not self._advance(session, finished):
                return

    def _advance(self, session: Session, finished: list[PushSpec]) -> bool:
        """One rod step (starting the next push if needed); False when nothing is left to do."""
        assert self.model is not None and self.state is not None
        if self._run is None:
            k = len(self._done)
            if k < len(finished):
                self._run = RodPushRun.from_spec(self.state, session.params, self.model, finished[k])
            elif session.drag is not None:
                drag = session.drag
                spec = PushSpec(
                    stress=(StressSpec(robot=drag.robot, index=drag.local_index, path_um=()),),
                    pins=drag.pins,
                )
                self._run = RodPushRun.from_spec(self.state, session.params, self.model, spec, released=False)
                self._live, self._fed = drag, 0
            else:
                return False
            self.plan_paths = []  # a new push: the path planned from the old shape is stale
        run = self._run
        if self._live is not None:
            drag = self._live
            for xy in drag.waypoints[self._fed :]:
                run.paths[0].add(xy, 0)
            self._fed = len(drag.waypoints)
            if drag.run.released or session.drag is not drag:  # the mouse let go: path complete
                run.release()
            elif run.paths[0].reached_end(run.steps + 1):
                return False  # waiting for the mouse
        run.step()
        if run.done:
            if self._live is not None:
                k = len(self._done)
                self._done.append(finished[k] if k < len(finished) else PushSpec(stress=()))
            else:
                self._done.append(finished[len(self._done)])
            self._run, self._live = None, None
        return True

    def settled(self, session: Session) -> ChainState | None:
        """A copy of the ghost's shape once it has made every push of ``session`` (nothing
        running, no drag), else None: a plan from a shape still moving would start from a
        shape the rod is about to leave."""
        if not self.visible or self.state is None or self._session is not session:
            return None
        if self._run is not None or session.drag is not None:
            return None
        if self._done != [e.spec for e in session.history]:
            return None
        s = self.state
        return ChainState(s.positions.copy(), s.rest_um.copy(), s.pinned.copy(), s.robots)

    def show_plan(self, start: ChainState, pushes: tuple[PushSpec, ...]) -> None:
        """Draw ``pushes``' stress paths, each from its stress point's place in ``start`` (um)."""
        self.plan_paths = [
            np.array([_stress_start(start, s), *s.path_um], dtype=np.float64)
            for push in pushes
            for s in push.stress
        ]

    def shown(self) -> np.ndarray | None:
        """The ghost's positions (um) while it is drawn, else None (what Home frames with the rest)."""
        return self.state.positions if self.visible and self.state is not None else None

    def draw(self, surface: pygame.Surface, view: View) -> None:
        """Draw the ghost's robots (when shown and started)."""
        if not self.visible or self.state is None:
            return
        for r in self.state.robots:
            pts = np.asarray(self.state.positions[r.start : r.stop])
            draw_polyline(surface, view, pts, COLOUR, WIDTH)
        for path in self.plan_paths:
            draw_polyline(surface, view, path, PLAN_COLOUR, 2)
        r = self.state.robots[0]
        x, y = view.to_px(self.state.positions[r.start : r.start + 1])[0]
        label = font(14).render("rod (mechanics)", True, COLOUR)
        surface.blit(label, (int(x) + 6, int(y) + 4))


def _stress_start(state: ChainState, s: StressSpec) -> np.ndarray:
    """Where stress point ``s`` is in ``state`` (planned pushes name it by index), um."""
    if s.index is None:
        return np.asarray(s.near_um, dtype=np.float64)
    return state.positions[state.robot(s.robot).start + s.index]
