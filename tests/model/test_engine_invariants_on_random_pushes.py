"""Property tests of the engine over random robots, pushes and parameters (both readings).

Each example builds one or two robots from random polylines (coincident
points allowed), pins some points, pushes one or several stress points along
random paths (zero-length paths allowed) and runs the push to its end with a
small step limit, so every example ends quickly whatever it does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from sim_core.model.chain import ChainState, resample_polyline
from sim_core.model.params import READINGS, ModelParams
from sim_core.model.push import STOP_REASONS, PushRun
from sim_core.model.specs import PushSpec, StressSpec
from tests.conftest import examples
from tests.readings import SPRING_READINGS

SETTINGS = settings(max_examples=examples(60), deadline=None, suppress_health_check=[HealthCheck.too_slow])

coord = st.floats(min_value=-60.0, max_value=60.0, allow_nan=False, allow_infinity=False)
xy = st.tuples(coord, coord)


@st.composite
def polylines(draw, max_vertices: int = 5) -> list[tuple[float, float]]:
    """2..max_vertices vertices; some repeat the previous one (coincident points)."""
    first = draw(xy)
    out = [first]
    for _ in range(draw(st.integers(1, max_vertices - 1))):
        out.append(out[-1] if draw(st.booleans()) and len(out) > 1 else draw(xy))
    return out


@st.composite
def model_params(draw, reading=None, threshold=None) -> ModelParams:
    reading = draw(st.sampled_from(READINGS)) if reading is None else reading
    return ModelParams(
        reading=reading,
        rest_length_um=draw(st.floats(2.0, 15.0)),
        # net refuses alpha > 0.5 (its zig-zag mode grows;
        # tests/model/readings/test_net_reading_update_and_deadband.py)
        alpha=draw(st.floats(0.05, 0.5 if reading == "net" else 1.0)),
        threshold=draw(st.sampled_from([0.0, 0.01, 0.05, 0.3])) if threshold is None else threshold,
        substeps=draw(st.integers(1, 12)),
        speed_um_per_s=draw(st.floats(1.0, 100.0)),
        max_steps=draw(st.integers(1, 60)),
    )


@dataclass
class Case:
    params: ModelParams
    robots: list[tuple[str, list[tuple[float, float]], list[int]]]
    stress: list[int]
    paths: list[list[tuple[float, float]]]

    def state(self) -> ChainState:
        return ChainState.from_polylines(self.robots, self.params.rest_length_um)

    def run(self, keep_frames: bool = True):
        state = self.state()
        push = PushRun(state, self.params, self.stress, keep_frames=keep_frames)
        for k, path in enumerate(self.paths):
            for point in path:
                push.add_waypoint(k, point)
        return state, push.run()


@st.composite
def cases(draw, *, reading=None, threshold=None, n_robots=(1, 2), n_stress=(1, 3), pins=True) -> Case:
    params = draw(model_params(reading=reading, threshold=threshold))
    robots = []
    counts = []
    for r in range(draw(st.integers(*n_robots))):
        poly = draw(polylines())
        try:
            count = len(resample_polyline(poly, params.rest_length_um)[0])
        except ValueError:  # (almost) no length: the scene loader rejects such a robot
            assume(False)
        robots.append([f"r{r}", poly, []])
        counts.append(count)
    total = sum(counts)
    stress = draw(
        st.lists(st.integers(0, total - 1), min_size=n_stress[0], max_size=n_stress[1], unique=True)
    )
    if pins:
        free = [i for i in range(total) if i not in stress]
        pinned = draw(st.lists(st.sampled_from(free), max_size=4, unique=True)) if free else []
        start = 0
        for robot, count in zip(robots, counts):
            robot[2] = [p - start for p in pinned if start <= p < start + count]
            start += count
    state = ChainState.from_polylines([tuple(r) for r in robots], params.rest_length_um)
    paths = []
    for s in stress:
        here = tuple(state.positions[s])
        # An empty list of waypoints, the point's own position, or random waypoints.
        kind = draw(st.sampled_from(["none", "here", "random"]))
        if kind == "none":
            paths.append([])
        elif kind == "here":
            paths.append([here, here])
        else:
            paths.append(draw(st.lists(xy, min_size=1, max_size=3)))
    return Case(params, [tuple(r) for r in robots], stress, paths)


@pytest.mark.slow  # many random pushes run to rest
@SETTINGS
@given(cases())
def test_results_are_finite_pins_hold_and_runs_end(case):
    state, result = case.run()
    assert result.reason in STOP_REASONS
    assert 1 <= result.steps <= case.params.max_steps
    pinned = state.pinned
    for frame in [*result.frames, result.final]:
        assert np.isfinite(frame).all()
        assert np.array_equal(frame[pinned], result.start[pinned])
    assert np.isfinite(result.displacement_um).all()
    assert set(result.roles.tolist()) <= {0, 1, 2, 3}


@pytest.mark.slow  # many random pushes run to rest
@SETTINGS
@given(cases(n_robots=(1, 1)), polylines())
def test_a_robot_the_push_does_not_touch_changes_nothing(case, other):
    """Adding a second robot that holds no stress point changes nothing: the pushed robot's
    frames are bit-identical to a run without it, and the other robot never moves."""
    try:
        resample_polyline(other, case.params.rest_length_um)
    except ValueError:
        assume(False)
    _, alone = case.run()
    both = Case(case.params, [*case.robots, ("bystander", other, [])], case.stress, case.paths)
    state, together = both.run()
    n = len(alone.final)
    assert (together.steps, together.reason) == (alone.steps, alone.reason)
    for a, b in zip(alone.frames, together.frames):
        assert np.array_equal(a, b[:n])
        assert np.array_equal(b[n:], together.start[n:])
    assert np.array_equal(together.roles[n:], np.zeros(len(state.positions) - n, dtype=np.int8))


@SETTINGS
@given(
    cases(reading="follow", n_robots=(1, 2), n_stress=(1, 1), pins=False),
    st.sampled_from([0.01, 0.05, 0.3]),
)
def test_follow_single_stress_point_ends_within_threshold(case, threshold):
    """Under follow, one stress point and no pins, a push ends with every spring within the deadband."""
    params = case.params.with_changes(threshold=threshold, max_steps=100_000)
    case = Case(params, case.robots, case.stress, case.paths)
    state, result = case.run(keep_frames=False)
    assert result.reason == "within_threshold", (result.steps, result.reason)
    lengths = state.spring_lengths()
    for robot in state.robots:
        if robot.start <= case.stress[0] < robot.stop:
            sl = slice(robot.start, robot.stop - 1)
            rest = state.rest_um[sl]
            assert (lengths[sl] - rest <= threshold * rest).all()


@SETTINGS
@given(cases(threshold=0.0), st.integers(1, 5))
def test_threshold_zero_coincident_points_and_zero_paths_end(case, max_steps):
    """Threshold 0, coincident polyline points and zero-length paths: a chain at rest whose
    stress points are held still stays where it is (to rounding) and is stationary at once."""
    params = case.params.with_changes(max_steps=max_steps)
    _, result = Case(params, case.robots, case.stress, [[] for _ in case.stress]).run()
    assert result.reason in ("within_threshold", "fixed_point") and result.steps == 1
    assert np.abs(result.final - result.start).max() <= 1e-9
    assert np.array_equal(result.final[list(case.stress)], result.start[list(case.stress)])


@pytest.mark.parametrize("reading", SPRING_READINGS)
def test_coincident_robot_points_do_not_divide_by_zero(reading):
    """Two mass points on top of each other (a folded robot) relax without NaN, and a
    compressed (here zero-length) spring never pushes its points apart."""
    params = ModelParams(reading=reading, threshold=0.0, max_steps=50)
    state = ChainState.from_polylines([("r", [(0.0, 0.0), (10.0, 0.0), (0.0, 0.0)], [])], 5.0)
    # The fold puts points 1 and 3 on each other; also put point 2 on point 1,
    # so that a spring has zero length (the distance the pull divides by).
    assert np.array_equal(state.positions[1], state.positions[3])
    state.positions[2] = state.positions[1]
    before = state.positions.copy()
    push = PushRun(state, params, [3])
    push.add_waypoint(0, (5.0, 5.0))
    result = push.run()
    assert np.isfinite(result.final).all() and result.stationary
    # By hand: the stress point ends at its waypoint; spring (2, 3) is then exactly at rest
    # (5 um straight up), so points 0..2 feel no stretched spring and stay, spring (1, 2)
    # keeps length 0; point 4 is pulled until its spring to (5, 5) is at rest (threshold 0).
    assert np.array_equal(result.final[3], [5.0, 5.0])
    assert np.array_equal(result.final[:3], before[:3])
    assert math.hypot(*(result.final[4] - result.final[3])) == pytest.approx(5.0, abs=1e-8)


@pytest.mark.slow  # many random pushes run to rest
@SETTINGS
@given(
    model_params(),
    st.lists(st.one_of(st.none(), xy), min_size=1, max_size=12),
    st.integers(0, 12),
)
def test_recorded_live_drag_replays_bit_identically(params, schedule, release_at):
    """A live drag (waypoints arriving between time steps, then a release) saved as
    ``path_steps``/``release_step`` replays to the same frames, bit for bit.

    Both sides run through PushRun: this checks the recording (waypoint times, release
    step), not the model, which tests/model/test_model_rules_against_hand_answers.py checks
    against hand answers."""
    assume(any(w is not None for w in schedule))
    polyline = [(0.0, 0.0), (40.0, 0.0), (40.0, 25.0)]
    live_state = ChainState.from_polylines([("r", polyline, [0])], params.rest_length_um)
    stress = len(live_state.positions) - 1
    live = PushRun(live_state, params, [stress], released=False, keep_frames=True)
    waypoints, steps = [], []
    for k, waypoint in enumerate(schedule):
        if waypoint is not None and not live.done:
            waypoints.append(waypoint)
            steps.append(live.steps)
            live.add_waypoint(0, waypoint)
        if k == release_at:
            live.release()
        live.step()
    live.release()
    live_result = live.run()

    spec = PushSpec(
        stress=(StressSpec(robot="r", index=stress, path_um=tuple(waypoints), path_steps=tuple(steps)),),
        release_step=live.release_step,
    )
    replay_state = ChainState.from_polylines([("r", polyline, [0])], params.rest_length_um)
    replay = PushRun.from_spec(replay_state, params, spec, keep_frames=True).run()
    assert (replay.steps, replay.reason) == (live_result.steps, live_result.reason)
    assert all(a.tobytes() == b.tobytes() for a, b in zip(live_result.frames, replay.frames))


def test_the_default_profile_is_derandomized():
    """CI's verdicts must not depend on a seed: the "ci" profile (the default) draws the same
    examples every run, and every property test here inherits it."""
    import os

    from hypothesis import settings as current

    if os.environ.get("HYPOTHESIS_PROFILE", "ci") != "ci":
        pytest.skip("another Hypothesis profile was chosen")
    assert current.default.derandomize and SETTINGS.derandomize


def test_a_drag_held_still_before_release_replays_to_the_same_step():
    """The user stops moving but keeps the button down until step 30: the live push goes on
    relaxing until then, and its replay must too (``release_step``), not stop at the first
    stationary step after the last waypoint."""
    params = ModelParams(reading="follow", max_steps=200)
    polyline = [(0.0, 0.0), (40.0, 0.0)]
    live_state = ChainState.from_polylines([("r", polyline, [])], params.rest_length_um)
    live = PushRun(live_state, params, [8], released=False)
    live.add_waypoint(0, (40.0, 5.0))
    for _ in range(30):
        live.step()
    live.release()
    result = live.run()
    assert live.release_step == 30 and result.steps == 31  # stationary long before, ends after release
    spec = PushSpec(
        stress=(StressSpec(robot="r", index=8, path_um=((40.0, 5.0),), path_steps=(0,)),), release_step=30
    )
    replay_state = ChainState.from_polylines([("r", polyline, [])], params.rest_length_um)
    replay = PushRun.from_spec(replay_state, params, spec).run()
    assert replay.steps == result.steps and np.array_equal(replay.final, result.final)
