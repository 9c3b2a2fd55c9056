"""Plan pushes that bring the predicted final shape close to a target shape.

The unknowns are the waypoints of the driven points' paths: every push
drives all driven points at once, each along its own path of ``waypoints``
points (um); ``pushes`` pushes run one after the other. The objective is the
shape distance (:mod:`sim_core.studies.metrics`) between the predicted final shape
and the target, over the robots that have a target.

1. First guesses. Under the follow reading a chain dragged by one point
   trails along the path that point took, so a good path for a driven point
   runs *along the target* to the place the target assigns that point (by
   arc-length fraction). Four kinds are tried: ``direct`` (a straight line
   to that place), ``along`` (along the target from the target point
   nearest the driven point), ``lay`` (straight to the far end of the part
   of the chain the point drags, then along the target, which lays that
   part down behind it) and ``trail`` (the same, arriving along the
   target's extension beyond the far end so the dragged part cannot fold
   back). All points get the same kind first, then each point in turn keeps
   the kind that predicts best.
2. Refinement: scipy's Powell method over all waypoint coordinates, bounded
   to the region, with a fixed budget of model evaluations. Powell and the
   model are deterministic, so the same input gives the same plan.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from sim_core.errors import InputError
from sim_core.model.chain import ChainState, arc_lengths
from sim_core.model.readings.sweeps import stress_regions
from sim_core.model.runner import push_starter
from sim_core.model.specs import PushSpec, Scene, StressSpec

from .metrics import ShapeDistance, measured_shapes, sample_polyline, scene_distance, shape_distance

Region = tuple[float, float, float, float]
"""Axis-aligned box (xmin, ymin, xmax, ymax), um."""

MAX_WEIGHT = 0.1
"""Weight of the maximum distance beside the mean in the objective, so the
optimiser also removes local spikes that the mean alone hardly sees."""


@dataclass(frozen=True)
class Driven:
    """A point the plan may drive: robot name and point index (0-based)."""

    robot: str
    index: int


@dataclass(frozen=True)
class PlanOptions:
    """The user's constraints and the optimiser's budget.

    Attributes:
        driven: points that may be driven (all are driven in every push).
        pushes: number of pushes, run in order.
        waypoints: waypoints per path per push.
        region: box the waypoints stay in, um; None picks
            :func:`default_region`.
        evaluations: model runs allowed for the refinement (0: first guess only).
        engine: relaxation engine used for the model runs.
    """

    driven: tuple[Driven, ...]
    pushes: int = 1
    waypoints: int = 6
    region: Region | None = None
    evaluations: int = 400
    engine: str = "auto"


@dataclass
class PlanResult:
    """A plan and how close it gets.

    Attributes:
        scene: the input scene with the planned pushes (replayable).
        distance: combined distance of the final shape to the target.
        per_robot: distance per robot that has a target.
        first_guess: name of the first guess refined, and its distance.
        evaluations: model runs made (first guesses included).
        seconds: wall time taken (for the report only).
        region: the box the waypoints were kept in, um.
        final_points: predicted final shape per robot, um.
    """

    scene: Scene
    distance: ShapeDistance
    per_robot: dict[str, ShapeDistance]
    first_guess: tuple[str, ShapeDistance]
    evaluations: int
    seconds: float
    region: Region
    final_points: dict[str, np.ndarray] = field(repr=False)


ProgressFn = Callable[[int, int, float], None]
"""``progress(evaluations, budget, best_mean_um)``, called after every model run."""


def robot_lengths(scene: Scene) -> dict[str, float]:
    """Rest length of every robot of the scene (sum of its springs), um."""
    return scene.initial_state().robot_lengths_um()


def live_distance(
    state: ChainState, targets: Mapping[str, np.ndarray], lengths: Mapping[str, float] | None = None
) -> tuple[ShapeDistance, dict[str, ShapeDistance]]:
    """Distance of a state's present shape to the targets (combined, per robot), for a live readout.

    ``lengths`` (robot name -> rest length, um) defaults to the state's own.
    """
    if lengths is None:
        lengths = state.robot_lengths_um()
    final = {name: state.points(name) for name in targets}
    return scene_distance(final, targets, lengths)


def orient_targets(scene: Scene, targets: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Each target listed from the end nearer the robot's first point to the one nearer its last.

    The distance ignores direction, but the first guesses assign robot
    points to target places by arc-length fraction, which needs the order.
    """
    state = scene.initial_state()
    out = {}
    for name, target in targets.items():
        pts = state.points(name)
        t = np.asarray(target, dtype=np.float64)
        keep = np.hypot(*(pts[0] - t[0])) + np.hypot(*(pts[-1] - t[-1]))
        flip = np.hypot(*(pts[0] - t[-1])) + np.hypot(*(pts[-1] - t[0]))
        out[name] = t[::-1].copy() if flip < keep else t.copy()
    return out


def default_driven(scene: Scene, targets: Mapping[str, np.ndarray]) -> tuple[Driven, ...]:
    """Both ends of every robot whose target differs from its current shape (by > 1 %)."""
    state = scene.initial_state()
    lengths = robot_lengths(scene)
    out = []
    for name, target in targets.items():
        pts = state.points(name)
        if shape_distance(pts, target, lengths[name]).mean_pct > 1.0:
            out += [Driven(name, 0), Driven(name, len(pts) - 1)]
    return tuple(out)


def default_region(scene: Scene, targets: Mapping[str, np.ndarray]) -> Region:
    """The box around the robots and the targets, widened by half the longest robot."""
    state = scene.initial_state()
    pts = np.concatenate([state.positions, *[np.asarray(t) for t in targets.values()]])
    pad = 0.5 * max(robot_lengths(scene).values())
    lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
    return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))


def _along(target: np.ndarray, s0: float, s1: float, count: int) -> np.ndarray:
    """``count`` points along the target from arc length s0 to s1 (um), s1 included."""
    cum = arc_lengths(target)
    arc = np.linspace(s0, s1, count + 1)[1:]
    return np.column_stack((np.interp(arc, cum, target[:, 0]), np.interp(arc, cum, target[:, 1])))


def _resample_path(points: np.ndarray, count: int) -> np.ndarray:
    """``count`` waypoints at equal arc-length steps along a path (its start excluded)."""
    dense = sample_polyline(points, step_um=0.25)
    cum = arc_lengths(dense)
    if cum[-1] <= 0:
        return np.repeat(points[-1:], count, axis=0)
    arc = np.linspace(0.0, cum[-1], count + 1)[1:]
    return np.column_stack((np.interp(arc, cum, dense[:, 0]), np.interp(arc, cum, dense[:, 1])))


GUESS_NAMES = ("direct", "along", "lay", "trail")


def first_guesses(
    scene: Scene, targets: Mapping[str, np.ndarray], driven: Sequence[Driven], total_waypoints: int
) -> list[dict[str, np.ndarray]]:
    """Candidate paths, one dict per driven point: guess name -> (total_waypoints, 2), um.

    The keys are :data:`GUESS_NAMES`; the module docstring says what each is.
    """
    state = scene.initial_state()
    out = []
    w = total_waypoints
    for d in driven:
        target = targets.get(d.robot)
        pts = state.points(d.robot)
        start = pts[d.index]
        if target is None:
            # A driven robot without a target: keep the point where it is.
            still = np.repeat(start[None, :], w, axis=0)
            out.append(dict.fromkeys(GUESS_NAMES, still))
            continue
        cum = arc_lengths(target)
        total = float(cum[-1])
        n = len(pts)

        def place(i: int, total: float = total, n: int = n) -> float:
            # A point's place on the target: the same arc-length fraction.
            return total * i / (n - 1) if n > 1 else 0.0

        goal_s = place(d.index)
        goal = _along(target, goal_s, goal_s, 1)[0]
        guesses = {"direct": _resample_path(np.array([start, goal]), w)}
        dense = sample_polyline(target, step_um=0.5)
        dense_s = np.linspace(0.0, total, len(dense))
        near_s = float(dense_s[int(np.argmin(np.hypot(*(dense - start).T)))])
        guesses["along"] = _resample_path(np.vstack([start, _along(target, near_s, goal_s, 200)]), w)
        regions = stress_regions(0, n, [o.index for o in driven if o.robot == d.robot])
        lo, hi = next((lo, hi) for s, lo, hi in regions if s == d.index)
        far = hi if d.index == lo and hi > d.index else lo if d.index == hi and lo < d.index else None
        if far is None or w < 3:
            # It drags points on both sides (or too few waypoints): no single far end.
            guesses["lay"] = guesses["trail"] = guesses["along"]
        else:
            far_s = place(far)
            section = _along(target, far_s, goal_s, w - 1)
            far_pt = _along(target, far_s, far_s, 1)[0]
            # Straight to the far end, then along the target to the point's own place.
            guesses["lay"] = np.vstack([far_pt, section])
            # The same, but coming in along the target's extension beyond the far end,
            # so the dragged part trails straight behind instead of folding back.
            ahead = section[0] - far_pt
            unit = ahead / max(float(np.hypot(*ahead)), 1e-12)
            approach = far_pt - unit * abs(goal_s - far_s)
            guesses["trail"] = np.vstack([approach, far_pt, section[1:]]) if w > 2 else guesses["lay"]
        out.append(guesses)
    return out


def pushes_from_paths(driven: Sequence[Driven], paths: np.ndarray, pushes: int) -> tuple[PushSpec, ...]:
    """Split (driven, pushes * waypoints, 2) paths into ``pushes`` pushes of all driven points."""
    per = paths.shape[1] // pushes
    out = []
    for k in range(pushes):
        stress = tuple(
            StressSpec(
                robot=d.robot,
                index=d.index,
                path_um=tuple((float(x), float(y)) for x, y in paths[j, k * per : (k + 1) * per]),
            )
            for j, d in enumerate(driven)
        )
        out.append(PushSpec(stress=stress, label=f"planned push {k + 1}" if pushes > 1 else "planned push"))
    return tuple(out)


class _Objective:
    """Runs the model for a vector of waypoint coordinates; remembers the best run."""

    def __init__(
        self,
        scene: Scene,
        targets: Mapping[str, np.ndarray],
        options: PlanOptions,
        region: Region,
        progress: ProgressFn | None,
        budget: int,
    ) -> None:
        self.scene = scene
        self.targets = measured_shapes(targets)  # sampled once, not in every run
        self.options = options
        self.lo = np.array(region[:2])
        self.hi = np.array(region[2:])
        self.initial = scene.initial_state()  # resampled once; each run starts from a copy
        self.lengths = self.initial.robot_lengths_um()
        self.progress = progress
        self.budget = budget
        self.count = 0
        self.best_value = math.inf
        self.best_x: np.ndarray | None = None
        # Runs by their clipped paths: the optimiser asks for some points twice (a bound
        # clips two vectors to one path; the start and the best are asked again at the end).
        self.runs: dict[bytes, tuple[float, ShapeDistance, dict[str, ShapeDistance], dict]] = {}

    def paths(self, x: np.ndarray) -> np.ndarray:
        return np.clip(
            np.asarray(x, dtype=np.float64).reshape(len(self.options.driven), -1, 2), self.lo, self.hi
        )

    def evaluate(self, x: np.ndarray) -> tuple[float, ShapeDistance, dict[str, ShapeDistance], dict]:
        paths = self.paths(x)
        key = paths.tobytes()
        if key not in self.runs:
            final = self.final_points(pushes_from_paths(self.options.driven, paths, self.options.pushes))
            total, per = scene_distance(final, self.targets, self.lengths)
            self.runs[key] = (total.mean_um + MAX_WEIGHT * total.max_um, total, per, final)
        return self.runs[key]

    def final_points(self, pushes: Sequence[PushSpec]) -> dict[str, np.ndarray]:
        """The final shape per robot after ``pushes`` from the initial state: what
        :func:`sim_core.model.runner.run_scene` gives, without building a scene and
        resampling its robots per run."""
        start = self.initial
        state = ChainState(start.positions.copy(), start.rest_um, start.pinned.copy(), start.robots)
        begin = push_starter(self.scene, state, engine=self.options.engine)
        for i, spec in enumerate(pushes):
            try:
                run = begin(spec, keep_frames=False, on_frame=None)
            except ValueError as err:  # as run_scene says it
                where = self.scene.source or self.scene.name
                raise InputError(where, f"pushes[{i}].stress", str(err)) from None
            run.run()
        return {r.name: state.points(r.name).copy() for r in state.robots}

    def __call__(self, x: np.ndarray) -> float:
        value = self.evaluate(x)[0]
        self.count += 1
        if value < self.best_value:
            self.best_value = value
            self.best_x = np.array(x, dtype=np.float64)
        if self.progress is not None:
            self.progress(self.count, self.budget, self.best_value)
        return value


def plan(
    scene: Scene,
    targets: Mapping[str, np.ndarray],
    options: PlanOptions,
    progress: ProgressFn | None = None,
) -> PlanResult:
    """Plan pushes for ``scene`` toward ``targets`` (robot name -> (n, 2) um polyline).

    ``targets`` must name robots of the scene; robots without a target are
    left out of the distance (they still move if pushed).
    """
    t0 = time.perf_counter()
    targets = orient_targets(scene, targets)
    region = options.region if options.region is not None else default_region(scene, targets)
    total_wp = options.pushes * options.waypoints
    guesses = first_guesses(scene, targets, options.driven, total_wp)
    budget = options.evaluations + len(GUESS_NAMES) + 2 * (len(GUESS_NAMES) - 1) * len(guesses)
    objective = _Objective(scene, targets, options, region, progress, budget)

    x0, guess_name = _best_first_guess(objective, guesses)
    guess_distance = objective.evaluate(x0)[1]
    if options.evaluations > 0:
        _refine(objective, x0, options.evaluations)
    assert objective.best_x is not None
    best_paths = objective.paths(objective.best_x)
    planned = scene.with_pushes(pushes_from_paths(options.driven, best_paths, options.pushes))
    _, total, per, final = objective.evaluate(objective.best_x)
    return PlanResult(
        scene=planned,
        distance=total,
        per_robot=per,
        first_guess=(guess_name, guess_distance),
        evaluations=objective.count,
        seconds=time.perf_counter() - t0,
        region=region,
        final_points=final,
    )


def _best_first_guess(
    objective: _Objective, guesses: Sequence[Mapping[str, np.ndarray]]
) -> tuple[np.ndarray, str]:
    """The start vector of the refinement and the name of its kind of guess.

    The same kind of guess for every driven point first, then each point's own
    best kind in turn (the parts of a chain dragged by different points meet
    only at their ends, so choosing point by point comes close to trying all
    combinations, at a fraction of the model runs)."""

    def vector(choice: Sequence[str]) -> np.ndarray:
        return objective.paths(np.stack([g[c] for g, c in zip(guesses, choice)])).ravel()

    scored = [(objective(vector([name] * len(guesses))), name) for name in GUESS_NAMES]
    value0, name0 = min(scored)
    choice = [name0] * len(guesses)
    for j in range(len(guesses)):
        for name in GUESS_NAMES:
            if name == choice[j]:
                continue
            trial = [*choice[:j], name, *choice[j + 1 :]]
            value = objective(vector(trial))
            if value < value0:
                value0, choice = value, trial
    return vector(choice), name0 if len(set(choice)) == 1 else "+".join(choice)


def _refine(objective: _Objective, x0: np.ndarray, evaluations: int) -> None:
    """Powell's method from ``x0`` within the region, at most ``evaluations`` model runs
    (the objective keeps the best point it saw)."""
    from scipy.optimize import minimize  # heavy (about 0.4 s): only when refining

    bounds = [(lo, hi) for _ in range(len(x0) // 2) for lo, hi in zip(objective.lo, objective.hi)]
    minimize(
        objective,
        x0,
        method="Powell",
        bounds=bounds,
        options={"maxfev": evaluations, "xtol": 1e-3, "ftol": 1e-6},
    )
