"""A push: stress points driven along their paths while the chain relaxes.

One push advances time step by time step (:meth:`PushRun.step`), so the
sandbox can run a few steps per frame and a headless replay can run it to
the end; both go through exactly this code, which is what makes a live drag
and its replay bit-identical.

Per time step: each stress point advances at most ``speed * dt`` along its
path, then the chain is relaxed with ``N`` sub-steps of the reading's plan and kernel
(asked of :mod:`sim_core.model.readings.registry`; this module names no reading). Once every path
is finished (and, for a live drag, the mouse released) the push ends at the
first time step after which

1. no spring of the pushed robots is stretched beyond the deadband
   (``"within_threshold"``, the paper's stationary criterion), or
2. no point moved more than ``tolerance_um`` during the step
   (``"fixed_point"``, where the two-sided reading settles), or
3. the push has taken ``max_steps`` time steps (``"step_limit"``:
   reported as not converged).

At any step, a relaxation that leaves a coordinate that is not finite or
beyond :data:`DIVERGED_UM` ends the push at once as ``"diverged"`` (not
converged), with the positions of the step before: a kernel never hands
NaN or inf to a caller. No validated scene reaches it (the net reading's
unstable alphas are refused); it guards against unforeseen cases.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Generic, TypeVar

import numpy as np

from sim_core.model.readings.loop import REASONS, PushLoop, WholePush, push_loop
from sim_core.model.readings.registry import RelaxFn, get_chain

from .chain import ChainState
from .params import ModelParams
from .path import StressPath
from .roles import ROLE_NAMES, classify
from .specs import PushSpec, StressSpec

STOP_REASONS = ("within_threshold", "fixed_point", "step_limit", "diverged", "equilibrium", "not_converged")
STATIONARY_REASONS = ("within_threshold", "fixed_point", "equilibrium")
# "equilibrium" and "not_converged" end pushes of the rod reference (sim_core.rod.push).

DIVERGED_UM = 1e12
"""A coordinate beyond this (1000 x the largest accepted input coordinate) means the
relaxation diverged: the model only ever pulls points toward others."""

WHOLE_PUSH_VISITS = 20_000_000
"""Point visits per compiled whole-push call (about 0.1-0.25 s): a signal (Ctrl+C) waits for the
call to return, so a long push is run in calls of this size."""

WHOLE_PUSH_FRAME_VALUES = 4_000_000
"""Coordinates of kept frames one compiled call may fill (32 MB) before Python takes them."""


@dataclass
class PushResult:
    """What a finished (or stopped) push produced.

    Attributes:
        steps: time steps taken.
        reason: one of :data:`STOP_REASONS`.
        stress: flat indices of the stress points.
        start: (P, 2) positions when the push started, um.
        final: (P, 2) positions when it ended, um.
        frames: positions after each time step if kept, else None.
        roles: role code per point (see :mod:`sim_core.model.roles`).
        threshold_points: flat indices of the threshold points.
    """

    steps: int
    reason: str
    stress: tuple[int, ...]
    start: np.ndarray
    final: np.ndarray
    roles: np.ndarray
    threshold_points: list[int]
    frames: list[np.ndarray] | None = None

    @property
    def stationary(self) -> bool:
        """True if the push ended stationary (not at the step limit)."""
        return self.reason in STATIONARY_REASONS

    @property
    def displacement_um(self) -> np.ndarray:
        """Per point, the distance it moved during the push, um."""
        d = self.final - self.start
        return np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])

    def role_names(self) -> list[str]:
        """Roles per point as names."""
        return [ROLE_NAMES[c] for c in self.roles.tolist()]


FrameCallback = Callable[[int, np.ndarray], None]


ResultT = TypeVar("ResultT")
"""What a push's :meth:`DrivenPush.result` returns (PushResult, RodPushResult)."""


class DrivenPush(Generic[ResultT]):
    """What every push shares, whatever relaxes the chain: stress points driven along
    their paths (:class:`~sim_core.model.path.StressPath`), live waypoints, the release.

    Subclasses (:class:`PushRun`, :class:`sim_core.rod.push.RodPushRun`) set
    :attr:`reason` when they end and implement ``step``.
    """

    start: np.ndarray
    """(P, 2) positions when the push started, um (set by the subclass's ``__init__``)."""
    frames: list[np.ndarray] | None
    """Positions after each time step if kept, else None."""

    def _drive(
        self, state: ChainState, params: ModelParams, stress: Sequence[int], released: bool, release_step: int
    ) -> None:
        """Check the stress points and start their paths (called first by ``__init__``)."""
        if len(set(stress)) != len(stress) or not stress:
            raise ValueError("a push needs one or more distinct stress points")
        for s in stress:
            if state.pinned[s]:
                raise ValueError(f"stress point {s} is pinned")
        self.state = state
        self.params = params
        self.stress = tuple(int(s) for s in stress)
        self.paths = [StressPath(state.positions[s], params.step_length_um) for s in self.stress]
        self.steps = 0
        self.reason: str | None = None
        self.released = released
        self.release_step = release_step

    def _add_spec_paths(self, spec: PushSpec) -> None:
        """The waypoints of a scene's push, each at the time step it names (0: none named)."""
        for k, s in enumerate(spec.stress):
            steps = s.path_steps or (0,) * len(s.path_um)
            for xy, known in zip(s.path_um, steps):
                self.paths[k].add(xy, known)

    @property
    def done(self) -> bool:
        """True once the push has ended (see :attr:`reason`)."""
        return self.reason is not None

    def add_waypoint(self, k: int, xy_um: Sequence[float]) -> None:
        """Live drag: stress point ``k`` should next head for ``xy_um`` (um)."""
        self.paths[k].add(xy_um, self.steps)

    def release(self) -> None:
        """Live drag: the path is complete; relax to stationary from now on."""
        if not self.released:
            self.released = True
            self.release_step = self.steps

    def path_finished(self) -> bool:
        """True after the current step if all paths are done and released."""
        return (
            self.released
            and self.release_step < self.steps
            and all(p.reached_end(self.steps) for p in self.paths)
        )

    def step(self) -> None:
        """Advance one time step (each subclass relaxes the chain its own way)."""
        raise NotImplementedError

    def result(self) -> ResultT:
        """The result so far (each subclass says what it holds)."""
        raise NotImplementedError

    def run(self) -> ResultT:
        """Step until done and return the result."""
        while self.reason is None:
            self.step()
        return self.result()

    def roles_now(self) -> tuple[np.ndarray, list[int]]:
        """Roles of the points now against the push's start (same rule for every reading)."""
        return classify(self.state, self.start, self.state.positions, self.stress, self.params.threshold)

    def _result_fields(self) -> dict[str, Any]:
        """The fields of :class:`PushResult` as they stand now (a subclass's result adds its own)."""
        roles, thresholds = self.roles_now()
        return {
            "steps": self.steps,
            "reason": self.reason or "running",
            "stress": self.stress,
            "start": self.start,
            "final": self.state.positions.copy(),
            "roles": roles,
            "threshold_points": thresholds,
            "frames": self.frames,
        }


class PushRun(DrivenPush[PushResult]):
    """One push in progress on a :class:`ChainState` (which it updates in place).

    Build it with :meth:`from_spec` for a scene's push, or directly with
    resolved stress points for a live drag, then call :meth:`step` until
    :attr:`done`. Live drags add waypoints with :meth:`add_waypoint` and end
    the path with :meth:`release`.
    """

    def __init__(
        self,
        state: ChainState,
        params: ModelParams,
        stress: Sequence[int],
        *,
        released: bool = True,
        release_step: int = 0,
        keep_frames: bool = False,
        on_frame: FrameCallback | None = None,
        engine: str | RelaxFn = "auto",
    ) -> None:
        reading = get_chain(params.reading)  # ValueError for a reading that runs its own push (the rod)
        self._drive(state, params, stress, released, release_step)
        # The reading's own plan and kernel (plan types differ per reading; the kernel matches it).
        self.plan, self.robots = reading.plan(state, self.stress, params.threshold)
        self.relax: RelaxFn = reading.kernel(engine) if isinstance(engine, str) else engine
        # The compiled engine also runs the whole time-step loop in one call (run()).
        self.whole = reading.whole_push(engine) if isinstance(engine, str) else None
        self.start = state.positions.copy()
        self.keep_frames = keep_frames
        self.frames: list[np.ndarray] | None = [] if keep_frames else None
        self.on_frame = on_frame
        self.last_move_um = 0.0

    @classmethod
    def from_spec(
        cls,
        state: ChainState,
        params: ModelParams,
        spec: PushSpec,
        **kwargs: object,
    ) -> PushRun:
        """Start the push ``spec`` (pins applied, stress points resolved)."""
        apply_pins(state, spec)
        stress = [resolve_stress(state, s) for s in spec.stress]
        run = cls(state, params, stress, release_step=spec.release_step, **kwargs)  # type: ignore[arg-type]
        run._add_spec_paths(spec)
        return run

    def step(self) -> None:
        """Advance one time step (no-op once done)."""
        if self.reason is not None:
            return
        pos = self.state.positions
        n = self.steps + 1
        before = pos.copy()
        for s, path in zip(self.stress, self.paths):
            pos[s] = path.advance(n)
        self.relax(pos, self.plan, self.params.alpha, self.params.substeps)
        self.steps = n
        d = pos - before
        dx, dy = d[:, 0], d[:, 1]
        # sqrt of the largest square (sqrt is monotonic: the same value as the largest
        # distance), column by column: 6x faster than a row-wise sum on 10,000 points.
        self.last_move_um = math.sqrt(float((dx * dx + dy * dy).max()))
        if not self.last_move_um <= DIVERGED_UM or not float(np.abs(pos).max()) <= DIVERGED_UM:
            # NaN fails both comparisons. Hand back the last finite state, never NaN or inf.
            pos[...] = before
            self.last_move_um = 0.0
            self.reason = "diverged"
            return
        if self.frames is not None:
            self.frames.append(pos.copy())
        if self.on_frame is not None:
            self.on_frame(n, pos)
        if self.path_finished():
            if self.state.max_stretch_excess(self.params.threshold, self.robots) <= 0:
                self.reason = "within_threshold"
            elif self.last_move_um <= self.params.tolerance_um:
                self.reason = "fixed_point"
        if self.reason is None and n >= self.params.max_steps:
            self.reason = "step_limit"

    def run(self) -> PushResult:
        """Step until done and return the result: with the compiled engine, once the path is
        released, many time steps per compiled call (bit-identical to stepping)."""
        pos = self.state.positions
        own = pos.dtype == np.float64 and pos.flags.c_contiguous and pos.flags.writeable
        if self.whole is not None and self.released and own:
            loop = push_loop(
                self.stress,
                self.paths,
                [(r.start, r.stop) for r in self.robots],
                self.state.rest_um,
                step_length_um=self.params.step_length_um,
                threshold=self.params.threshold,
                tolerance_um=self.params.tolerance_um,
                released=self.released,
                release_step=self.release_step,
                max_steps=self.params.max_steps,
            )
            while self.reason is None:
                self._run_compiled(self.whole, loop)
        return super().run()

    def _run_compiled(self, whole: WholePush, loop: PushLoop) -> None:
        """One compiled call: as many time steps as :data:`WHOLE_PUSH_VISITS` allows (and frames
        for at most :data:`WHOLE_PUSH_FRAME_VALUES` coordinates when they are asked for)."""
        pos = self.state.positions
        cap = max(1, WHOLE_PUSH_VISITS // max(1, len(self.plan) * self.params.substeps))
        cap = min(cap, max(1, self.params.max_steps - self.steps))
        asked = self.frames is not None or self.on_frame is not None
        rows = max(1, min(cap, WHOLE_PUSH_FRAME_VALUES // (2 * len(pos)))) if asked else 0
        frames = np.empty((rows, *pos.shape))
        first = self.steps
        self.steps, code, self.last_move_um = whole(
            pos, self.plan, self.params.alpha, self.params.substeps, loop, first, cap, frames
        )
        for path, arc in zip(self.paths, loop.arc.tolist()):
            path.arc_um = arc
            path.position = path.at(arc)
        if code:
            self.reason = REASONS[code - 1]
        kept = self.steps - first - (self.reason == "diverged")
        for k in range(kept if asked else 0):
            if self.frames is not None:
                self.frames.append(frames[k].copy())
            if self.on_frame is not None:
                self.on_frame(first + k + 1, frames[k])

    def result(self) -> PushResult:
        """The result so far (call when :attr:`done` for a final one)."""
        return PushResult(**self._result_fields())


def apply_pins(state: ChainState, spec: PushSpec, pinned: np.ndarray | None = None) -> None:
    """Apply a push's pin changes (before the push starts) to ``pinned``, by default ``state.pinned``.

    ``pinned`` is a (P,) bool array laid out like ``state``'s points; each robot
    named in ``spec.pins`` gets exactly the pins listed, the others keep theirs.
    """
    target = state.pinned if pinned is None else pinned
    for name, indices in spec.pins:
        robot = state.robot(name)
        target[robot.start : robot.stop] = False
        for i in indices:
            target[robot.start + i] = True


def resolve_stress(state: ChainState, spec: StressSpec) -> int:
    """Flat index of a stress point: by index, or the nearest free point to ``near_um``.

    Ties in distance go to the lower index.
    """
    robot = state.robot(spec.robot)
    if spec.index is not None:
        return robot.start + spec.index
    assert spec.near_um is not None
    pts = state.positions[robot.start : robot.stop]
    d = pts - np.asarray(spec.near_um, dtype=np.float64)
    dist2 = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]
    dist2[state.pinned[robot.start : robot.stop]] = np.inf
    return robot.start + int(np.argmin(dist2))
