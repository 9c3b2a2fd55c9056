"""Calibrate the model: fit reading, alpha, threshold (and rest length) to observed shapes.

The scene's pushes are run with candidate parameters and the predicted shape
after each push is compared with the observed one by the shape distance
(:mod:`sim_core.studies.metrics`). One observed shape is compared with the shape
after the last push; several are one per push, in order, and are fitted
together (the objective is the mean over the pushes of the robots' combined
mean distance, in um).

Search, for each reading: the scene's own parameters (under its reading),
a coarse grid over alpha and the threshold (and the rest length when asked),
a finer grid around its best point, then
Nelder-Mead from there with a fixed initial simplex and a fixed budget,
values kept in their bounds. It is deterministic. Under the scene's reading
the fit is never worse than the scene's own parameters (when they lie in the
search bounds): if the search ends worse, they are returned.

Identifiability. A shape does not always pin a parameter down: under the
follow reading, for example, a chain dragged until its springs are within the
deadband ends in nearly the same place whatever alpha is. So for every fitted
parameter the distance is profiled over its whole range with the others at
their fitted values, and the range of values that fit within a tolerance of
the best is reported. A parameter whose consistent range covers most of its
bounds is reported as not identifiable from these shapes, and its value
should not be quoted.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from sim_core.errors import InputError
from sim_core.execution.executors import Executor
from sim_core.model.batch_run import run_scene_batch
from sim_core.model.params import ModelParams
from sim_core.model.readings import registry
from sim_core.model.runner import run_scene
from sim_core.model.specs import Scene

from .batch import warm_up_batched
from .metrics import (
    MAX_SAMPLES,
    MeasuredShape,
    ShapeDistance,
    measured_shapes,
    sample_polyline,
    scene_distance,
)

BOUNDS = {"alpha": (0.05, 1.0), "threshold": (0.0, 0.4)}
"""Search bounds of the fitted parameters (rest length: half to twice the scene's)."""

ALPHA_GRID = (0.15, 0.3, 0.45, 0.6, 0.8, 1.0)
THRESHOLD_GRID = (0.02, 0.05, 0.1, 0.15, 0.2, 0.3)
REST_GRID_FACTORS = (0.6, 0.8, 1.0, 1.25, 1.6)
PROFILE_POINTS = 11
PROFILE_LOCAL_POINTS = 9
PROFILE_LOCAL_SHARE = 0.15
"""Profiles re-fit each other parameter over this many values within +- this
share of its range around its fitted value."""
FINE_POINTS = 5
PROFILE_NEAR = (0.005, 0.015, 0.04, 0.1)
"""Profile offsets beside the fitted value, as shares of the range, so the
consistent range is resolved finely where it is narrow."""

SEARCH_MAX_STEPS = 1500
"""Time-step limit per push while searching. Under the two-sided reading a
small alpha with a small threshold creeps toward its fixed point for tens of
thousands of steps. Measured on the scene of ``tests/studies/test_fit_recovers_parameters.py``: for
alpha >= 0.15 the shape after 1500 steps is within 0.001 um of the fixed
point; for alpha = 0.05..0.1 with threshold 0.02 it is still 0.1..1.4 um
away, so there the search compares a not yet stationary shape (such runs fit
badly anyway). The fits reported are run again with the scene's own limit."""

IDENTIFIABLE_SHARE = 0.2
"""A parameter is called identifiable when the values that fit within the
tolerance span less than this share of its search range."""

Shapes = Mapping[str, np.ndarray]
Measured = Mapping[str, np.ndarray] | Mapping[str, MeasuredShape]
"""Observed shapes by robot, as polylines or measured once (:class:`MeasuredShape`)."""
ProgressFn = Callable[[int, float], None]


def tolerance_um(best_um: float) -> float:
    """How much worse than the best a fit may be and still count as consistent, um.

    A small absolute floor (0.05 um, far below any microscope's resolution)
    plus 10 % of the best distance, so a noisy observation widens the range.
    """
    return 0.05 + 0.1 * best_um


@dataclass
class ParamProfile:
    """How well each value of one parameter fits, the others held at their fitted values."""

    name: str
    values: list[float]
    distances_um: list[float]
    consistent: tuple[float, float]
    identifiable: bool


@dataclass
class ReadingFit:
    """The best parameters found under one reading."""

    reading: str
    params: dict[str, float]
    distance_um: float
    per_push: list[ShapeDistance]
    profiles: list[ParamProfile]
    evaluations: int


@dataclass
class FitResult:
    """Fits under every reading tried, the best one, and the scene's own parameters' distance."""

    fits: list[ReadingFit]
    best: ReadingFit
    before_um: float
    before_per_push: list[ShapeDistance]
    seconds: float
    predicted_before: list[dict[str, np.ndarray]] = field(repr=False)
    predicted_after: list[dict[str, np.ndarray]] = field(repr=False)


def shapes_after_pushes(scene: Scene, engine: str = "auto") -> list[dict[str, np.ndarray]]:
    """Predicted shape (robot name -> (n, 2) um) after each push of the scene."""
    result = run_scene(scene, engine=engine)
    robots = result.state.robots
    return [{r.name: p.final[r.start : r.stop].copy() for r in robots} for p in result.pushes]


def evaluate(
    scene: Scene, observed: Sequence[Measured], engine: str, params: ModelParams, search: bool
) -> tuple[float, list[ShapeDistance], list[dict[str, np.ndarray]]]:
    """Distance (um) of the predictions with ``params`` to ``observed``, per push, and the predictions.

    While searching (``search``) the step limit is :data:`SEARCH_MAX_STEPS`.
    A parameter set the model cannot run (a rest length that moves a stress
    index off the robot) is not a candidate: distance infinity.
    """
    if search:
        params = params.with_changes(max_steps=min(params.max_steps, SEARCH_MAX_STEPS))
    scene = scene.with_params(params)
    try:
        predicted = shapes_after_pushes(scene, engine)
    except (InputError, ValueError, IndexError):
        return math.inf, [], []
    lengths = scene.initial_state().robot_lengths_um()
    compared = predicted[-1:] if len(observed) == 1 else predicted
    per = [scene_distance(pred, obs, lengths)[0] for pred, obs in zip(compared, observed)]
    return float(np.mean([d.mean_um for d in per])), per, predicted


def evaluate_batch(
    scene: Scene, observed: Sequence[Measured], engine: str, batch: Sequence[ModelParams]
) -> list[tuple[float, list[ShapeDistance]]]:
    """:func:`evaluate` (searching) for each parameter set of ``batch``, in order (a worker's task).

    Candidates that share the reading and the rest length differ only in model numbers, so where
    the engine has a batched push they run together, one compiled call per push
    (:func:`sim_core.model.batch_run.run_scene_batch`), each bit-identical to running it alone;
    the rest (a group of one, a reading with no batched push for the engine, the rod) run one at a
    time through :func:`evaluate`.
    """
    groups: dict[tuple[str, float], list[int]] = {}
    for k, p in enumerate(batch):
        groups.setdefault((p.reading, p.rest_length_um), []).append(k)
    out: list[tuple[float, list[ShapeDistance]]] = [(math.inf, [])] * len(batch)
    for members in groups.values():
        got = _evaluate_together(scene, observed, engine, [batch[k] for k in members])
        if got is None:
            got = [evaluate(scene, observed, engine, batch[k], True)[:2] for k in members]
        for k, value in zip(members, got):
            out[k] = value
    return out


def _evaluate_together(
    scene: Scene, observed: Sequence[Measured], engine: str, batch: Sequence[ModelParams]
) -> list[tuple[float, list[ShapeDistance]]] | None:
    """:func:`evaluate` (searching) of candidates sharing the reading and the rest length, batched;
    None where they cannot run batched (fewer than two, no batched push, a push that fails for
    them all), so the caller runs them one at a time and each gets :func:`evaluate`'s own answer."""
    if len(batch) < 2:
        return None
    params = [p.with_changes(max_steps=min(p.max_steps, SEARCH_MAX_STEPS)) for p in batch]
    scenes = [scene.with_params(p) for p in params]  # as evaluate builds each (and would raise)
    try:
        state = scenes[0].initial_state()
        outcomes = run_scene_batch(scenes[0], params, engine, keep_pushes=len(observed) != 1)
    except (InputError, ValueError, IndexError):
        return None
    if outcomes is None:
        return None
    lengths = state.robot_lengths_um()
    out: list[tuple[float, list[ShapeDistance]]] = []
    for got in outcomes:
        if isinstance(got, InputError):
            out.append((math.inf, []))
            continue
        positions = got.after_pushes if len(observed) != 1 else (got.final,)
        compared = [{r.name: xy[r.start : r.stop].copy() for r in state.robots} for xy in positions]
        per = [scene_distance(pred, obs, lengths)[0] for pred, obs in zip(compared, observed)]
        out.append((float(np.mean([d.mean_um for d in per])), per))
    return out


BATCHES_PER_WORKER = 2
"""Independent candidates go out in this many batches per worker (fewer: less overhead per task)."""


class _Model:
    """Distance of the scene's predictions to the observations, per parameter set.

    Candidates that do not depend on each other's results (grids, profiles)
    go through :meth:`run_many`, which spreads them over the executor's
    workers when there is one; results come back in input order, so the fit
    is the same wherever it ran.
    """

    def __init__(
        self,
        scene: Scene,
        observed: Sequence[Measured],
        engine: str,
        executor: Executor | None = None,
        progress: ProgressFn | None = None,
    ) -> None:
        self.scene = scene
        self.observed = observed
        self.engine = engine
        self.executor = executor
        self.progress = progress
        self.count = 0
        self.lengths = scene.initial_state().robot_lengths_um()
        # Every run: (reading, parameter values, mean distance um), for the consistent ranges.
        self.log: list[tuple[str, dict[str, float], float]] = []
        # Answers already worked out, by (parameters, searching): a grid's clipped points, the
        # simplex's first vertex (the grid's best), a profile's own point and the best reading's
        # final run come again, and a run is deterministic, so each is run once.
        self.known: dict[
            tuple[ModelParams, bool], tuple[float, list[ShapeDistance], list[dict[str, np.ndarray]]]
        ] = {}

    def pushes_compared(self, predicted: list[dict[str, np.ndarray]]) -> list[dict[str, np.ndarray]]:
        return predicted[-1:] if len(self.observed) == 1 else predicted

    def _note(self, params: ModelParams, value: float) -> None:
        self.count += 1
        values = {
            "alpha": params.alpha,
            "threshold": params.threshold,
            "rest_length_um": params.rest_length_um,
        }
        self.log.append((params.reading, values, value))

    def run(
        self, params: ModelParams, search: bool = True
    ) -> tuple[float, list[ShapeDistance], list[dict[str, np.ndarray]]]:
        key = (params, search)
        hit = self.known.get(key)
        if hit is None:
            hit = evaluate(self.scene, self.observed, self.engine, params, search)
            self._note(params, hit[0])
            self.known[key] = hit
        return hit[0], list(hit[1]), hit[2]

    def run_many(self, batch: Sequence[ModelParams]) -> list[float]:
        """Searching distances of independent candidates, in order; progress after each new run
        (a candidate already run, or twice in ``batch``, is run once)."""
        fresh = list(dict.fromkeys(p for p in batch if (p, True) not in self.known))
        ex = self.executor
        if ex is None or len(fresh) < 2:
            got = evaluate_batch(self.scene, self.observed, self.engine, fresh)
        else:
            size = max(1, math.ceil(len(fresh) / (ex.parallel_workers() * BATCHES_PER_WORKER)))
            tasks = [
                (self.scene, self.observed, self.engine, tuple(fresh[i : i + size]))
                for i in range(0, len(fresh), size)
            ]
            got = [one for part in ex.run_ordered(evaluate_batch, tasks) for one in part]
        values = {p: v for p, v in ((p, self.known[(p, True)][0]) for p in batch if (p, True) in self.known)}
        for p, (v, per) in zip(fresh, got):
            self.known[(p, True)] = (v, per, [])
            values[p] = v
            self._note(p, v)
            if self.progress is not None:
                self.progress(self.count, v)
        return [values[p] for p in batch]


def observed_at_resolution(observed: Sequence[Shapes]) -> list[Shapes]:
    """The observed shapes with every polyline of more than :data:`MAX_SAMPLES` rows resampled once
    by the shape distance's own sampling (equal arc-length steps of at most 1 um, at most
    :data:`MAX_SAMPLES` of them), so no distance of the fit walks a 10^5-row curve; shorter
    polylines are kept as they are (their fits are unchanged to the bit)."""
    return [
        {name: sample_polyline(poly) if len(poly) > MAX_SAMPLES else poly for name, poly in shapes.items()}
        for shapes in observed
    ]


def measured_rows(observed: Sequence[Shapes]) -> tuple[int, int]:
    """(rows each model run of the fit measures, rows read once): a polyline of more than
    :data:`MAX_SAMPLES` rows is resampled once (:func:`observed_at_resolution`), so a run
    measures at most that many of it; for the budget (:func:`sim_core.studies.budget.fit_cost`)."""
    rows = [len(poly) for shapes in observed for poly in shapes.values()]
    return sum(min(r, MAX_SAMPLES) for r in rows), sum(rows)


def fit(
    scene: Scene,
    observed: Sequence[Shapes],
    *,
    fit_rest_length: bool = False,
    readings: Sequence[str] | None = None,
    evaluations: int = 120,
    engine: str = "auto",
    progress: ProgressFn | None = None,
    executor: Executor | None = None,
) -> FitResult:
    """Fit the model to ``observed`` shapes (see the module docstring).

    ``observed`` holds one shape (after the last push) or one per push; each
    maps robot names of the scene to (n, 2) polylines in um. ``evaluations``
    is the Nelder-Mead budget per reading (the grid and profiles come on top).
    With an ``executor`` the grids and profiles run on its workers (the
    result is the same to the last bit; the simplex runs here).
    """
    if len(observed) != 1 and len(observed) != len(scene.pushes):
        raise ValueError(
            f"expected 1 observed shape or one per push ({len(scene.pushes)}), got {len(observed)}"
        )
    t0 = time.perf_counter()
    # Resampled once, then sampled and cut into segments once: not in each of the hundreds of runs.
    measured = [measured_shapes(shapes) for shapes in observed_at_resolution(observed)]
    model = _Model(scene, measured, engine, executor, progress)
    before_um, before_per, predicted_before = model.run(scene.params, search=False)
    if executor is not None and executor.parallel_workers() > 1:
        # Local workers fork at the first grid: load each reading's batched push here first, so
        # they inherit it instead of each loading it again.
        for reading in registry.chain_names() if readings is None else readings:
            warm_up_batched(ModelParams(reading=reading), engine)
    names = ["alpha", "threshold"] + (["rest_length_um"] if fit_rest_length else [])
    rest0 = scene.params.rest_length_um
    bounds = dict(BOUNDS)
    bounds["rest_length_um"] = (0.5 * rest0, 2.0 * rest0)
    lo = np.array([bounds[n][0] for n in names])
    hi_all = np.array([bounds[n][1] for n in names])
    fits = []
    for reading in registry.chain_names() if readings is None else readings:
        # A reading may limit alpha below 1 (net: unstable above 0.5), so its search stops there.
        hi = hi_all.copy()
        hi[0] = min(hi[0], registry.get(reading).alpha_max)
        space = _Space(scene.params, names, lo, hi)
        fits.append(_fit_reading(model, space, reading, before_um, evaluations, progress))
    best = min(fits, key=lambda f: f.distance_um)
    after_params = scene.params.with_changes(reading=best.reading, **best.params)
    _, _, predicted_after = model.run(after_params, search=False)
    return FitResult(
        fits=fits,
        best=best,
        before_um=before_um,
        before_per_push=before_per,
        seconds=time.perf_counter() - t0,
        predicted_before=model.pushes_compared(predicted_before),
        predicted_after=model.pushes_compared(predicted_after),
    )


@dataclass
class _Space:
    """The parameters searched for one reading: their names, the scene's own values and the
    box ``lo`` .. ``hi`` (alpha, threshold as a fraction, rest length in um)."""

    base: ModelParams
    names: list[str]
    lo: np.ndarray
    hi: np.ndarray

    def params_of(self, x: np.ndarray, reading: str) -> ModelParams:
        """The scene's parameters with ``x`` (clipped to the box) under ``reading``."""
        x = np.clip(x, self.lo, self.hi)
        values = dict(zip(self.names, (float(v) for v in x)))
        return self.base.with_changes(reading=reading, **values)

    def own_point(self) -> np.ndarray:
        """The scene's own values of the searched parameters."""
        return np.array([getattr(self.base, n) for n in self.names], dtype=np.float64)


def _fit_reading(
    model: _Model,
    space: _Space,
    reading: str,
    before_um: float,
    evaluations: int,
    progress: ProgressFn | None,
) -> ReadingFit:
    """The best parameters of one reading: grids, then the simplex, then the profiles."""
    start_count = model.count
    own_x = space.own_point()
    start_x = np.clip(own_x, space.lo, space.hi)
    own = reading == space.base.reading and np.array_equal(start_x, own_x)
    best_x, best_v = _grid_search(model, space, reading, start_x if own else None)

    def objective(x: np.ndarray, reading: str = reading) -> float:
        count = model.count
        value = model.run(space.params_of(np.asarray(x), reading))[0]
        if progress is not None and model.count > count:  # a point already run is no new run
            progress(model.count, value)
        return value

    x = _simplex(objective, best_x, best_v, space, evaluations)
    value, per, _ = model.run(space.params_of(x, reading), search=False)
    if own and before_um <= value and not np.array_equal(x, start_x):
        # The search compares shortened runs (SEARCH_MAX_STEPS), so a point
        # it preferred can be worse than the scene's own parameters in the
        # full run: then the scene's parameters are the fit.
        x = start_x
        value, per, _ = model.run(space.params_of(x, reading), search=False)
    names, lo, hi = space.names, space.lo, space.hi
    profiles = [_profile(model, space.params_of, x, i, names[i], lo, hi, reading) for i in range(len(names))]
    _consistent_ranges(model, profiles, x, value, reading, lo, hi)
    return ReadingFit(
        reading=reading,
        params=dict(zip(names, (float(v) for v in x))),
        distance_um=value,
        per_push=per,
        profiles=profiles,
        evaluations=model.count - start_count,
    )


def _grid_search(
    model: _Model, space: _Space, reading: str, own: np.ndarray | None
) -> tuple[np.ndarray, float]:
    """The best point of a coarse grid (and of the scene's own parameters ``own``, tried
    first, so the fit never starts from a point worse than them), then of a finer grid
    around it, and its searching distance (um)."""
    rest0 = space.base.rest_length_um
    grids = [tuple(a for a in ALPHA_GRID if a <= space.hi[0]), THRESHOLD_GRID] + (
        [tuple(f * rest0 for f in REST_GRID_FACTORS)] if "rest_length_um" in space.names else []
    )
    best_x, best_v = None, math.inf
    candidates = ([tuple(own)] if own is not None else []) + _product(grids)
    coarse = model.run_many([space.params_of(np.array(p), reading) for p in candidates])
    for point, v in zip(candidates, coarse):
        if v < best_v:
            best_x, best_v = np.array(point, dtype=np.float64), v
    assert best_x is not None
    # The shape often changes in steps (how many points a push moved), so a
    # finer grid around the best coarse point goes before the simplex.
    spacing = [max(np.diff(g)) for g in grids]
    fine = [
        tuple(np.clip(np.linspace(c - h, c + h, FINE_POINTS), space.lo[i], space.hi[i]))
        for i, (c, h) in enumerate(zip(best_x, spacing))
    ]
    fine_points = _product(fine)
    fine_values = model.run_many([space.params_of(np.array(p), reading) for p in fine_points])
    for point, v in zip(fine_points, fine_values):
        if v < best_v:
            best_x, best_v = np.array(point, dtype=np.float64), v
    return best_x, best_v


def _simplex(
    objective: Callable[[np.ndarray], float],
    best_x: np.ndarray,
    best_v: float,
    space: _Space,
    evaluations: int,
) -> np.ndarray:
    """Nelder-Mead from the grid's best point, inside the box; the grid's point if the
    simplex found nothing better."""
    from scipy.optimize import minimize  # heavy (about 0.4 s): imported by the fit only

    lo, hi = space.lo, space.hi
    step = 0.08 * (hi - lo)
    n = len(space.names)
    simplex = np.vstack([best_x] + [best_x + np.where(np.arange(n) == i, step, 0.0) for i in range(n)])
    # Keep the simplex inside the bounds (move a vertex the other way if needed).
    for i in range(1, len(simplex)):
        over = simplex[i] > hi
        simplex[i][over] = best_x[over] - step[over]
    res = minimize(
        objective,
        best_x,
        method="Nelder-Mead",
        bounds=list(zip(lo, hi)),
        options={"initial_simplex": simplex, "maxfev": evaluations, "xatol": 1e-4, "fatol": 1e-5},
    )
    return np.clip(res.x, lo, hi) if res.fun <= best_v else best_x


def _product(grids: Sequence[Sequence[float]]) -> list[tuple[float, ...]]:
    out: list[tuple[float, ...]] = [()]
    for grid in grids:
        out = [(*p, v) for p in out for v in grid]
    return out


def _profile(
    model: _Model,
    params_of: Callable[[np.ndarray, str], ModelParams],
    x: np.ndarray,
    i: int,
    name: str,
    lo: np.ndarray,
    hi: np.ndarray,
    reading: str,
) -> ParamProfile:
    """Best distance over the whole range of parameter ``i``.

    At each value the other parameters are re-fitted, one at a time, over a
    local grid around their fitted values (parameters that trade off, such as
    alpha and the threshold under the two-sided reading, show up as a long
    flat profile instead of a false sharp one).
    """
    width = hi[i] - lo[i]
    near = [float(x[i]) + sign * f * width for f in PROFILE_NEAR for sign in (-1, 1)]
    values = sorted(
        {*np.linspace(lo[i], hi[i], PROFILE_POINTS).tolist(), float(x[i])}
        | {v for v in near if lo[i] <= v <= hi[i]}
    )
    # Every trial is independent of the others: one batch, reduced in the same order.
    groups: list[int] = []
    trials: list[ModelParams] = []
    for v in values:
        trial = x.copy()
        trial[i] = v
        group = [params_of(trial, reading)]
        for j in range(len(x)):
            if j == i:
                continue
            half = PROFILE_LOCAL_SHARE * (hi[j] - lo[j])
            for w in np.linspace(x[j] - half, x[j] + half, PROFILE_LOCAL_POINTS):
                if lo[j] <= w <= hi[j] and w != x[j]:
                    other = trial.copy()
                    other[j] = w
                    group.append(params_of(other, reading))
        groups.append(len(group))
        trials += group
    results = model.run_many(trials)
    distances = []
    at = 0
    for n in groups:
        distances.append(min(results[at : at + n]))
        at += n
    return ParamProfile(
        name=name,
        values=[float(v) for v in values],
        distances_um=[float(d) for d in distances],
        consistent=(float(x[i]), float(x[i])),
        identifiable=True,
    )


def _consistent_ranges(
    model: _Model,
    profiles: Sequence[ParamProfile],
    x: np.ndarray,
    best_um: float,
    reading: str,
    lo: np.ndarray,
    hi: np.ndarray,
) -> None:
    """Set each profile's consistent range and identifiability from every run of ``reading``.

    The range spans the values of all runs made (grids, simplex, profiles)
    that fit within :func:`tolerance_um` of the best, so parameters that
    trade off against each other widen each other's ranges. It is a sampled
    range: the true one is at least this wide.
    """
    tol = tolerance_um(best_um)
    good = [values for r, values, d in model.log if r == reading and d <= best_um + tol]
    for i, profile in enumerate(profiles):
        seen = [v[profile.name] for v in good] + [float(x[i])]
        profile.consistent = (float(min(seen)), float(max(seen)))
        span = (profile.consistent[1] - profile.consistent[0]) / (hi[i] - lo[i])
        profile.identifiable = bool(span < IDENTIFIABLE_SHARE)
