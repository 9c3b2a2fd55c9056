"""What the sandbox does to a scene, without any drawing: pushes, recording, undo.

A :class:`Session` holds the live chain and the record of what the user did.
It never moves a point itself: a drag is a :class:`sim_core.model.push.PushRun`
fed with the cursor's positions as waypoints (each stamped with the number
of time steps taken when it arrived), and every finished push is recorded as
a :class:`sim_core.model.push.PushSpec`. Replaying :meth:`Session.recorded_scene`
through :func:`sim_core.model.runner.run_scene` therefore gives the live positions
to the last bit.

Parameters: a scene file holds one parameter set, so a change applies from
the next push only when no push is recorded yet. With pushes recorded,
:meth:`Session.set_params` re-runs the recorded pushes under the new
parameters from the initial shape (the shape on screen changes; the saved
scene then replays exactly); a new rest length re-discretizes the robots and
clears the pushes. The app asks the user before either.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sim_core.model import (
    PASSIVE,
    STATIONARY_REASONS,
    ChainState,
    ModelParams,
    PushRun,
    PushSpec,
    RelaxFn,
    Scene,
    StressSpec,
    apply_pins,
)


@dataclass(frozen=True)
class Snapshot:
    """Exact copies of the positions (um) and pins at one moment."""

    positions: np.ndarray
    pinned: np.ndarray

    @classmethod
    def of(cls, state: ChainState) -> Snapshot:
        return cls(state.positions.copy(), state.pinned.copy())

    def restore(self, state: ChainState) -> None:
        state.positions[:] = self.positions
        state.pinned[:] = self.pinned


@dataclass
class Entry:
    """One recorded push: its spec, the state before it, and how it ended."""

    spec: PushSpec
    before: Snapshot
    steps: int
    reason: str
    roles: np.ndarray
    paths_um: tuple[np.ndarray, ...]
    """Every stress point's path (um), its start first, in the push's stress order."""


@dataclass
class LiveDrag:
    """The push in progress: the stress point and the waypoints fed so far."""

    run: PushRun
    robot: str
    local_index: int
    before: Snapshot
    pins: tuple[tuple[str, tuple[int, ...]], ...]
    waypoints: list[tuple[float, float]] = field(default_factory=list)
    path_steps: list[int] = field(default_factory=list)


class Session:
    """The live state of a scene in the sandbox and the pushes made on it.

    ``on_push(session)`` is called after every finished push (the app writes
    the recovery file there).
    """

    def __init__(
        self,
        scene: Scene,
        *,
        engine: str | RelaxFn = "auto",
        apply_pushes: bool = False,
        on_push: Callable[[Session], None] | None = None,
    ) -> None:
        self.scene = scene.with_pushes(())
        self.params = scene.params
        self.engine = engine
        self.on_push = on_push
        self.state = self.scene.initial_state()
        self.initial = Snapshot.of(self.state)
        self.history: list[Entry] = []
        # Pushes that redo would make, next one last. A scene's own pushes start here,
        # so the user sees the initial shape and can step through them with redo.
        self.redo_stack: list[PushSpec] = []
        self.drag: LiveDrag | None = None
        self.last_message = ""
        if apply_pushes:
            for spec in scene.pushes:
                self._run_spec(spec)
        else:
            self.redo_stack = list(reversed(scene.pushes))

    # ------------------------------------------------------------------ pushes
    @property
    def running(self) -> bool:
        """True while a push is in progress (dragging or relaxing)."""
        return self.drag is not None

    def begin_push(self, index: int) -> None:
        """Start a live drag on flat point ``index`` (finishing any push still relaxing).

        Raises ValueError if the point is pinned.
        """
        if self.state.pinned[index]:
            raise ValueError(f"point {index} is pinned")
        self.finish()
        robot = self.state.robot_of(index)
        pins = self._pin_changes()
        before = Snapshot.of(self.state)
        run = PushRun(self.state, self.params, [index], released=False, engine=self.engine)
        self.drag = LiveDrag(run, robot.name, index - robot.start, before, pins)

    def add_waypoint(self, xy_um: tuple[float, float]) -> None:
        """The cursor moved to ``xy_um`` during a drag: the stress point heads there next."""
        drag = self.drag
        if drag is None or drag.run.released:
            return
        xy = (float(xy_um[0]), float(xy_um[1]))
        if drag.waypoints and drag.waypoints[-1] == xy:
            return
        drag.run.add_waypoint(0, xy)
        drag.waypoints.append(xy)
        drag.path_steps.append(drag.run.steps)

    def release(self) -> None:
        """Mouse up: the path is complete; the push relaxes to its end.

        A click without any motion is no push: the state before it is restored
        exactly and nothing is recorded.
        """
        drag = self.drag
        if drag is None or drag.run.released:
            return
        if not drag.waypoints:
            drag.before.restore(self.state)
            self.drag = None
            return
        drag.run.release()
        self._check_done()

    def step(self, n: int = 1) -> int:
        """Advance the push in progress by up to ``n`` time steps; return the steps taken."""
        taken = 0
        while self.drag is not None and taken < n:
            self.drag.run.step()
            taken += 1
            self._check_done()
        return taken

    def finish(self, limit: int | None = None) -> None:
        """Run a released push to its end (stationary or the step limit)."""
        drag = self.drag
        if drag is None:
            return
        if not drag.run.released:
            self.release()
        steps = 0
        while self.drag is not None and (limit is None or steps < limit):
            self.drag.run.step()
            steps += 1
            self._check_done()

    def cancel(self) -> None:
        """Abandon the push in progress; the state before it comes back exactly."""
        if self.drag is not None:
            self.drag.before.restore(self.state)
            self.drag = None

    def _check_done(self) -> None:
        drag = self.drag
        if drag is None or not drag.run.done:
            return
        spec = PushSpec(
            stress=(
                StressSpec(
                    robot=drag.robot,
                    path_um=tuple(drag.waypoints),
                    index=drag.local_index,
                    path_steps=tuple(drag.path_steps),
                ),
            ),
            release_step=drag.run.release_step,
            pins=drag.pins,
            label=f"sandbox push {len(self.history) + 1}",
        )
        self._record(spec, drag.before, drag.run)
        self.drag = None
        self.redo_stack.clear()
        if self.on_push is not None:
            self.on_push(self)

    def _record(self, spec: PushSpec, before: Snapshot, run: PushRun) -> None:
        roles, _ = run.roles_now()
        paths = _stress_paths(spec, before, run)
        self.history.append(Entry(spec, before, run.steps, run.reason or "running", roles, paths))

    def record_run(self, spec: PushSpec, before: Snapshot, run: PushRun) -> None:
        """Record a push of the redo stack that the caller stepped to its end.

        For a visible replay (the sandbox's plan playback): ``spec`` must be
        the next push of the redo stack, ``before`` the state it started from
        and ``run`` its finished :class:`PushRun` on :attr:`state`. It then
        counts exactly as :meth:`redo` would have made it.
        """
        if not self.redo_stack or self.redo_stack[-1] is not spec or not run.done:
            raise ValueError("record_run needs the next push of the redo stack, run to its end")
        self.redo_stack.pop()
        self._record(spec, before, run)
        if self.on_push is not None:
            self.on_push(self)

    def _run_spec(self, spec: PushSpec) -> None:
        """Run a recorded push to its end at once (redo, replays)."""
        apply_pins(self.state, spec)  # first: "before" then holds the pins it started with, as live
        before = Snapshot.of(self.state)
        run = PushRun.from_spec(self.state, self.params, spec, engine=self.engine)
        run.run()
        self._record(spec, before, run)

    # -------------------------------------------------------------------- pins
    def toggle_pin(self, index: int) -> bool:
        """Pin or unpin flat point ``index``; return True if it is now pinned.

        The change is recorded on the next push (as that push's ``pins``); a
        push still relaxing is finished first, since pins do not change mid-push.
        """
        self.finish()
        self.state.pinned[index] = not self.state.pinned[index]
        return bool(self.state.pinned[index])

    def _pins_in_replay(self) -> np.ndarray:
        """The pins a replay of the recorded pushes has before the next push."""
        if self.history:
            last = self.history[-1]
            # Pins never change during a push, so they are those set at its start.
            pins = last.before.pinned.copy()
            apply_pins(self.state, last.spec, pins)
            return pins
        return self.initial.pinned

    def _pin_changes(self) -> tuple[tuple[str, tuple[int, ...]], ...]:
        replay = self._pins_in_replay()
        out = []
        for r in self.state.robots:
            now = self.state.pinned[r.start : r.stop]
            if not np.array_equal(now, replay[r.start : r.stop]):
                out.append((r.name, tuple(int(i) for i in np.flatnonzero(now))))
        return tuple(out)

    # ------------------------------------------------------------- undo, redo
    def undo(self) -> bool:
        """Undo the push in progress, or the last recorded one; False if nothing to undo."""
        if self.drag is not None:
            self.cancel()
            return True
        if not self.history:
            if not np.array_equal(self.state.pinned, self.initial.pinned):
                self.state.pinned[:] = self.initial.pinned
                return True
            return False
        entry = self.history.pop()
        entry.before.restore(self.state)
        self.redo_stack.append(entry.spec)
        return True

    def redo(self) -> bool:
        """Make the next undone push again (exactly: same state, same spec); False if none."""
        if not self.redo_stack:
            return False
        self.finish()
        if not self.redo_stack:  # the push in progress ended as a new push, which clears redo
            return False
        self._run_spec(self.redo_stack.pop())
        return True

    def reset(self) -> None:
        """Back to the scene's initial state (positions and pins).

        Nothing is lost: every push, done or undone, goes on the redo stack in
        order, so redo replays them one by one. A push in progress is dropped.
        """
        self.drag = None
        self.initial.restore(self.state)
        sequence = [e.spec for e in self.history] + list(reversed(self.redo_stack))
        self.history.clear()
        self.redo_stack = list(reversed(sequence))

    # ------------------------------------------------------------- parameters
    def set_params(self, params: ModelParams) -> None:
        """Use ``params`` from now on (see the module docstring for what happens to pushes)."""
        self.finish()
        if params.rest_length_um != self.params.rest_length_um:
            self.params = params
            self.scene = self.scene.with_params(params)
            self.state = self.scene.initial_state()
            self.initial = Snapshot.of(self.state)
            self.history.clear()
            self.redo_stack.clear()
            return
        if params == self.params:
            return
        specs = [e.spec for e in self.history]
        self.params = params
        self.scene = self.scene.with_params(params)
        _rerun(self, specs)

    # -------------------------------------------------------------- recording
    def recorded_scene(self) -> Scene:
        """The scene with every finished push, under the parameters in force.

        A push still in progress is not included (it is not finished yet).
        """
        return self.scene.with_pushes([e.spec for e in self.history])

    # ----------------------------------------------------------------- display
    def roles(self) -> np.ndarray:
        """Role codes to draw now: the live push's, else the last push's, else passive."""
        if self.drag is not None:
            return self.drag.run.roles_now()[0]
        if self.history:
            return self.history[-1].roles
        return np.full(len(self.state.positions), PASSIVE, dtype=np.int8)

    def current_paths(self) -> list[np.ndarray]:
        """The paths (um, start first) of every stress point of the push in progress, else of
        the last push; empty before the first."""
        if self.drag is not None:
            start = self.drag.before.positions[self.drag.run.stress[0]]
            return [np.array([start, *self.drag.waypoints], dtype=np.float64)]
        if self.history:
            return list(self.history[-1].paths_um)
        return []

    def ghosts(self) -> list[np.ndarray]:
        """The shapes before each push (and before the one in progress), um."""
        out = [e.before.positions for e in self.history]
        if self.drag is not None:
            out.append(self.drag.before.positions)
        return out

    def status(self) -> str:
        """``stepping``, ``stationary``, ``not converged`` or ``ready``, with the step count."""
        if self.drag is not None:
            run = self.drag.run
            what = "dragging" if not run.released else "stepping"
            return f"{what}, step {run.steps}"
        if self.history:
            last = self.history[-1]
            word = "stationary" if last.reason in STATIONARY_REASONS else "not converged"
            return f"{word} after {last.steps} steps ({last.reason.replace('_', ' ')})"
        return "ready: drag a point"

    def push_steps(self) -> int:
        """Time steps of the push in progress (or of the last one)."""
        if self.drag is not None:
            return self.drag.run.steps
        return self.history[-1].steps if self.history else 0


def _rerun(session: Session, specs: list[PushSpec]) -> None:
    """Re-run ``specs`` from the initial state under the session's parameters.

    Pin changes not yet recorded (they go with the next push) are kept: pins do
    not depend on the parameters.
    """
    pins = session.state.pinned.copy()
    session.initial.restore(session.state)
    session.history.clear()
    for spec in specs:
        session._run_spec(spec)
    session.state.pinned[:] = pins


def _stress_paths(spec: PushSpec, before: Snapshot, run: PushRun) -> tuple[np.ndarray, ...]:
    """Every stress point's path (um) of a push, from where the point was when it started."""
    return tuple(
        np.array([before.positions[k], *stress.path_um], dtype=np.float64)
        for k, stress in zip(run.stress, spec.stress)
    )
