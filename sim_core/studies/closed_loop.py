"""Shape a robot in closed loop: plan on the model, push the plant, observe, plan again.

Each round plans the remaining pushes under the model from the shape observed
now (:func:`sim_core.studies.plan.plan`), carries out the first planned push
(or its first ``segment_um`` of path) on the *plant* (any reading, or the rod
reference, stepped on one persistent state, so a rod keeps its natural shape
across rounds), and observes the result through ``observe`` (the plant's own
shape, or what a microscope and a tracer make of it: the front end passes that
function in, so this room needs no images). The loop stops when the observed
shape is within ``tolerance_pct`` of the robot's length (mean distance) or
after ``rounds`` rounds. With ``refit`` the model's alpha and threshold are
re-calibrated on every observation so far before each re-plan
(:mod:`sim_core.studies.loop_refit`). The open-loop baseline is the first plan carried out
whole on a fresh plant. Units: um.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from sim_core.errors import InputError
from sim_core.model.chain import ChainState, arc_lengths
from sim_core.model.push import PushResult
from sim_core.model.runner import push_starter, run_scene
from sim_core.model.specs import PushSpec, Scene, StressSpec

from .loop_refit import Refit, refit_model
from .metrics import ShapeDistance, scene_distance
from .plan import PlanOptions, PlanResult, default_region, orient_targets, plan, robot_lengths

Shapes = dict[str, np.ndarray]
"""Robot name -> (n, 2) polyline, um."""
ObserveFn = Callable[[ChainState], Mapping[str, np.ndarray]]
"""What the loop sees of the plant's state: robot name -> observed polyline (any count of points), um."""
STOP_TOLERANCE = "tolerance"
STOP_ROUNDS = "rounds"
STOP_NO_GAIN = "no_gain"
NO_GAIN_FRACTION = 0.01
"""A plan that promises less gain (mean distance) than this share (1 %) of the present distance,
or than the last round's prediction error, is not carried out: the loop stops there
(``no_gain``). A gain within the model's shown error is as likely a loss on the plant (measured
on the rod: the follow reading's second round, promising 3.9 % after a 4.2 % error, took the
plant from 5.9 % to 24 % of the robot's length)."""


@dataclass(frozen=True)
class StartedScene(Scene):
    """A scene whose pushes start from a given state (an observed shape) instead of its polylines.

    The planner asks every scene for ``initial_state()``; this one hands out a copy of
    ``start``, which keeps the original rest lengths, so a plan from a bent shape
    measures distances against the robot's true length.
    """

    start: ChainState | None = field(default=None, compare=False, repr=False)

    @classmethod
    def of(cls, scene: Scene, start: ChainState) -> StartedScene:
        """``scene`` with its pushes starting from ``start``."""
        from dataclasses import fields

        return cls(**{f.name: getattr(scene, f.name) for f in fields(Scene)}, start=start)

    def initial_state(self) -> ChainState:
        """A fresh copy of ``start`` (each model run moves its own)."""
        if self.start is None:
            return super().initial_state()
        s = self.start
        return ChainState(s.positions.copy(), s.rest_um.copy(), s.pinned.copy(), s.robots)


def _copy(state: ChainState) -> ChainState:
    return ChainState(state.positions.copy(), state.rest_um.copy(), state.pinned.copy(), state.robots)


def observe_exact(state: ChainState) -> Shapes:
    """The plant's shape as it is (a copy of every robot's points)."""
    return {r.name: state.points(r.name).copy() for r in state.robots}


def observed_state(template: ChainState, observed: Mapping[str, np.ndarray]) -> ChainState:
    """``template`` (rest lengths, pins) with every observed robot's points put on its shape.

    An observed polyline with another count of points (a traced centreline) is
    resampled at the template's arc-length fractions, in the direction that
    matches the template's first point.
    """
    positions = template.positions.copy()
    for r in template.robots:
        if r.name not in observed:
            continue
        line = np.asarray(observed[r.name], dtype=np.float64).reshape(-1, 2)
        mine = template.points(r.name)
        if len(line) != r.count:
            line = _resampled_like(line, mine)
        positions[r.start : r.stop] = line
    return ChainState(positions, template.rest_um.copy(), template.pinned.copy(), template.robots)


def _resampled_like(line: np.ndarray, like: np.ndarray) -> np.ndarray:
    """``line`` at ``like``'s arc-length fractions, oriented so its start is nearer ``like[0]``."""
    if np.hypot(*(line[-1] - like[0])) < np.hypot(*(line[0] - like[0])):
        line = line[::-1]
    cum, ref = arc_lengths(line), arc_lengths(like)
    frac = ref / ref[-1] if ref[-1] > 0 else np.zeros(len(like))
    s = frac * cum[-1]
    return np.column_stack((np.interp(s, cum, line[:, 0]), np.interp(s, cum, line[:, 1])))


def path_length(push: PushSpec, state: ChainState) -> float:
    """Summed path length of the push's stress points from their places in ``state``, um."""
    total = 0.0
    for s in push.stress:
        pts = np.vstack([_start_of(s, state), np.asarray(s.path_um, dtype=np.float64).reshape(-1, 2)])
        total += float(arc_lengths(pts)[-1])
    return total


def _start_of(s: StressSpec, state: ChainState) -> np.ndarray:
    robot = state.robot(s.robot)
    if s.index is None:  # planned pushes name their points by index; near_um only from files
        return np.asarray(s.near_um, dtype=np.float64)
    return state.positions[robot.start + s.index]


def first_segment(push: PushSpec, state: ChainState, segment_um: float) -> PushSpec:
    """The push cut after ``segment_um`` of every stress point's path (from its place in ``state``).

    A path no longer than ``segment_um`` is kept whole; the cut point is on the path.
    """
    stress = []
    for s in push.stress:
        pts = np.vstack([_start_of(s, state), np.asarray(s.path_um, dtype=np.float64).reshape(-1, 2)])
        cum = arc_lengths(pts)
        if cum[-1] <= segment_um:
            stress.append(s)
            continue
        k = int(np.searchsorted(cum, segment_um, side="left"))
        frac = (segment_um - cum[k - 1]) / (cum[k] - cum[k - 1])
        cut = pts[k - 1] + frac * (pts[k] - pts[k - 1])
        kept = [*pts[1:k], cut]
        stress.append(replace(s, path_um=tuple((float(x), float(y)) for x, y in kept), path_steps=None))
    return replace(push, stress=tuple(stress))


class Plant:
    """The thing pushed: a scene under the plant's reading, stepped on one persistent state."""

    def __init__(self, scene: Scene, engine: str = "auto") -> None:
        self.scene = scene
        self.state = scene.initial_state()
        self._start = push_starter(scene, self.state, engine=engine)
        self.pushes: list[PushSpec] = []

    def carry_out(
        self, push: PushSpec, on_frame: Callable[[int, np.ndarray], None] | None = None
    ) -> PushResult:
        """Run one push on the plant's state (moved in place); ``on_frame(step, positions)`` per step."""
        try:
            run = self._start(push, keep_frames=False, on_frame=on_frame)
        except ValueError as err:
            where = self.scene.source or self.scene.name
            raise InputError(where, f"pushes[{len(self.pushes)}].stress", str(err)) from None
        self.pushes.append(push)
        return run.run()


@dataclass(frozen=True)
class LoopSettings:
    """The loop's rules: the planner's options (``pushes`` is the whole plan's count),
    the tolerance (% of the robot's length, mean distance), the most rounds, and the
    length of path carried out per round (None: the first planned push whole), um; ``refit``:
    re-calibrate the model on every observation so far before each re-plan."""

    plan: PlanOptions
    tolerance_pct: float = 2.0
    rounds: int = 6
    segment_um: float | None = None
    refit: bool = False


@dataclass
class LoopRound:
    """One round: what was planned, carried out, predicted and observed.

    Round 0 is the start (no push). ``pushes`` and ``path_um`` count what the
    plant was given so far; ``observed`` and ``true`` are the distances of the
    observed and the plant's own shape to the target; ``prediction_error`` is
    the model's predicted shape after the round's push against the *observed*
    one (None in round 0); ``planned_distance`` what the round's plan promised.
    """

    round: int
    pushes: int
    path_um: float
    observed: ShapeDistance
    true: ShapeDistance
    prediction_error: ShapeDistance | None = None
    planned_distance: ShapeDistance | None = None
    planned: tuple[PushSpec, ...] = ()
    executed: PushSpec | None = None
    starts: tuple[tuple[float, float], ...] = ()
    """Where the executed push's stress points were on the plant when it began, um."""
    seconds: float = 0.0
    observed_shapes: Shapes = field(default_factory=dict, repr=False)
    model_params: tuple[float, float] | None = None
    """The model's (alpha, threshold) the round planned with (None in round 0)."""
    refit: Refit | None = None
    """The re-calibration made before the round's plan (``refit``; none before the first push)."""


@dataclass
class OpenLoop:
    """The first plan carried out whole on a fresh plant."""

    pushes: tuple[PushSpec, ...]
    observed: ShapeDistance
    true: ShapeDistance
    final: Shapes = field(repr=False)


@dataclass
class LoopResult:
    """Every round, why the loop stopped, the open-loop baseline and the plant's final shape."""

    rounds: list[LoopRound]
    stopped: str
    open_loop: OpenLoop
    final: Shapes = field(repr=False)
    targets: Shapes = field(repr=False)

    @property
    def executed(self) -> tuple[PushSpec, ...]:
        """The pushes the plant was given, in order."""
        return tuple(r.executed for r in self.rounds if r.executed is not None)


RoundFn = Callable[[LoopRound], None]
"""Called after every round (round 0 included), for progress."""


@dataclass
class _Loop:
    """What one run of the loop carries from round to round."""

    model: Scene
    targets: Shapes
    lengths: dict[str, float]
    plant: Plant
    observe: ObserveFn
    template: ChainState
    observed: ChainState
    path_um: float = 0.0
    observations: list[Shapes] = field(default_factory=list)
    """The observed shapes after each push carried out so far (what a refit is fitted to)."""
    last_error_um: float = 0.0
    """The last round's prediction error (mean, um): a smaller promised gain is within the model's error."""
    first_end: ChainState | None = None
    """The plant's state after round 1 when that round carried out the whole first plan (one
    push, not cut): the open-loop baseline's end, so the baseline need not push it again."""

    def distances(self, shapes: Mapping[str, np.ndarray]) -> ShapeDistance:
        return scene_distance(shapes, self.targets, self.lengths)[0]

    def look(self) -> tuple[Shapes, ShapeDistance, ShapeDistance]:
        """Observe the plant: the observed shapes, their distance and the true distance."""
        seen = {k: np.asarray(v, dtype=np.float64) for k, v in self.observe(self.plant.state).items()}
        self.observed = observed_state(self.template, seen)
        shapes = observe_exact(self.observed)
        return shapes, self.distances(shapes), self.distances(observe_exact(self.plant.state))


def run_loop(
    model: Scene,
    targets: Mapping[str, np.ndarray],
    plant: Plant,
    observe: ObserveFn,
    settings: LoopSettings,
    on_round: RoundFn | None = None,
) -> LoopResult:
    """Close the loop on ``plant`` (fresh) toward ``targets`` under ``model``'s reading.

    ``model`` and ``plant.scene`` must hold the same robots. The open-loop
    baseline runs ``settings``' first plan whole on a fresh copy of the plant.
    """
    template = model.initial_state()
    oriented = orient_targets(model, targets)
    if settings.plan.region is None:  # one box for every round: the one around the start
        settings = replace(settings, plan=replace(settings.plan, region=default_region(model, oriented)))
    loop = _Loop(model, oriented, robot_lengths(model), plant, observe, template, template)
    shapes, seen, true = loop.look()
    rounds = [LoopRound(0, 0, 0.0, seen, true, observed_shapes=shapes)]
    if on_round is not None:
        on_round(rounds[0])
    first: PlanResult | None = None
    stopped = STOP_ROUNDS
    while True:
        if rounds[-1].observed.mean_pct <= settings.tolerance_pct:
            stopped = STOP_TOLERANCE
            break
        if len(rounds) > settings.rounds:
            break
        record, result = _one_round(loop, settings, len(rounds), rounds[-1].observed)
        first = first or result
        if record is None:
            stopped = STOP_NO_GAIN
            break
        rounds.append(record)
        if on_round is not None:
            on_round(record)
    return LoopResult(
        rounds=rounds,
        stopped=stopped,
        open_loop=_open_loop(loop, first, settings),
        final=observe_exact(plant.state),
        targets=oriented,
    )


def _one_round(
    loop: _Loop, settings: LoopSettings, number: int, now: ShapeDistance
) -> tuple[LoopRound | None, PlanResult]:
    """Plan from the observed shape (at ``now`` from the target), carry out the first push (or
    segment), observe; None (and the plan) when the plan promises no gain."""
    t0 = time.perf_counter()
    refit = None
    if settings.refit and loop.plant.pushes:
        loop.model, refit = refit_model(
            loop.model, loop.plant.pushes, loop.observations, engine=settings.plan.engine
        )
    planning = StartedScene.of(loop.model, loop.observed)
    left = max(1, settings.plan.pushes - len(loop.plant.pushes))
    result = plan(planning, loop.targets, replace(settings.plan, pushes=left))
    if now.mean_um - result.distance.mean_um < max(NO_GAIN_FRACTION * now.mean_um, loop.last_error_um):
        return None, result
    planned = result.scene.pushes
    push = planned[0]
    if settings.segment_um is not None:
        push = first_segment(push, loop.observed, settings.segment_um)
    push = replace(push, label=f"round {number}")
    predicted = run_scene(planning.with_pushes([push]), engine=settings.plan.engine).final_points()
    loop.path_um += path_length(push, loop.plant.state)
    starts = tuple((float(x), float(y)) for x, y in (_start_of(s, loop.plant.state) for s in push.stress))
    loop.plant.carry_out(push)
    if number == 1 and len(planned) == 1 and push.stress == planned[0].stress:
        loop.first_end = _copy(loop.plant.state)
    shapes, seen, true = loop.look()
    loop.observations.append(shapes)
    error = scene_distance(predicted, shapes, loop.lengths)[0]
    loop.last_error_um = error.mean_um
    record = LoopRound(
        round=number,
        pushes=len(loop.plant.pushes),
        path_um=loop.path_um,
        observed=seen,
        true=true,
        prediction_error=error,
        planned_distance=result.distance,
        planned=planned,
        executed=push,
        starts=starts,
        seconds=time.perf_counter() - t0,
        observed_shapes=shapes,
        model_params=(loop.model.params.alpha, loop.model.params.threshold),
        refit=refit,
    )
    return record, result


def _open_loop(loop: _Loop, first: PlanResult | None, settings: LoopSettings) -> OpenLoop:
    """The first plan carried out whole on a fresh plant (no plan at all: nothing pushed).

    When round 1 carried out that whole plan, the plant's state after it is the baseline's
    end (the plant is deterministic: the same push from the same start), and the push is
    not run again: half the plant's time on a one-push loop (measured on Fig. 4B P)."""
    pushes = first.scene.pushes if first is not None else ()
    if loop.first_end is not None:
        end = _copy(loop.first_end)
    else:
        fresh = Plant(loop.plant.scene, engine=settings.plan.engine)
        for push in pushes:
            fresh.carry_out(push)
        end = fresh.state
    seen = {k: np.asarray(v, dtype=np.float64) for k, v in loop.observe(end).items()}
    shapes = observe_exact(observed_state(loop.template, seen))
    final = observe_exact(end)
    return OpenLoop(pushes, loop.distances(shapes), loop.distances(final), final)


__all__ = [
    "LoopResult",
    "LoopRound",
    "LoopSettings",
    "ObserveFn",
    "OpenLoop",
    "Plant",
    "StartedScene",
    "first_segment",
    "observe_exact",
    "observed_state",
    "path_length",
    "run_loop",
]
