"""The model's rules against answers worked out by hand, in every reading and both engines.

Every expected number below is derived in the comment next to it from the
rules in docs/model.md (one pull moves a point by ``alpha * (d - l)`` along
the spring, only when ``d - l > threshold * l``), never measured from the
code. Coordinates are chosen so that the arithmetic is exact or nearly so in
binary floating point; where it is not, the tolerance is a few ulp.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_core.model.chain import ChainState, RobotSlice, resample_polyline
from sim_core.model.params import ModelParams
from sim_core.model.push import PushRun
from sim_core.model.roles import ACTIVE, PASSIVE, STRESS, THRESHOLD, classify
from sim_core.studies.metrics import shape_distance
from tests.readings import SPRING_READINGS, compiled_engine_or_skip, hand_answer

ENGINES = ["plain", "compiled"]


def engine_named(name: str) -> str:
    return compiled_engine_or_skip() if name == "compiled" else name


def chain(points: list[tuple[float, float]], rest: list[float], pinned: tuple[int, ...] = ()) -> ChainState:
    """One robot with exactly these points and spring rest lengths (no resampling), um."""
    pos = np.array(points, dtype=np.float64)
    pins = np.zeros(len(pos), dtype=bool)
    pins[list(pinned)] = True
    return ChainState(pos, np.array([*rest, np.nan]), pins, [RobotSlice("robot", 0, len(pos))])


def one_step(state: ChainState, params: ModelParams, stress: int, engine: str, to=None) -> PushRun:
    """Start a push on ``stress`` (towards ``to`` if given) and take one time step."""
    run = PushRun(state, params, [stress], engine=engine)
    if to is not None:
        run.add_waypoint(0, to)
    run.step()
    return run


# --- one pull ----------------------------------------------------------------------------


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("reading", SPRING_READINGS)
def test_one_pull_moves_the_point_by_alpha_times_the_excess_along_the_spring(reading, engine) -> None:
    # Stress point (0, 0), free point (6, 8): d = 10, l = 5, excess 5. alpha = 0.3, one
    # sub-step: the point moves 0.3 * 5 = 1.5 toward (0, 0), along (-0.6, -0.8):
    # (6 - 0.9, 8 - 1.2) = (5.1, 6.8), at distance 8.5 from the stress point.
    state = chain([(0.0, 0.0), (6.0, 8.0)], [5.0])
    params = ModelParams(reading=reading, alpha=0.3, substeps=1)
    one_step(state, params, 0, engine_named(engine))
    x, y = state.positions[1]
    assert x == pytest.approx(5.1, abs=1e-14) and y == pytest.approx(6.8, abs=1e-14)
    assert math.hypot(x, y) == pytest.approx(8.5, abs=1e-14)
    assert np.array_equal(state.positions[0], [0.0, 0.0])


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("reading", SPRING_READINGS)
def test_n_pulls_shrink_the_excess_by_one_minus_alpha_each(reading, engine) -> None:
    # Each of N pulls removes the fraction alpha of the excess: after N = 7 sub-steps
    # at alpha = 0.3 the excess 5 um is 5 * 0.7^7 = 0.41 um, still above the deadband
    # of 0.05 * 5 = 0.25 um, so all seven pulls happen.
    state = chain([(0.0, 0.0), (0.0, 10.0)], [5.0])
    one_step(state, ModelParams(reading=reading, alpha=0.3, substeps=7), 0, engine_named(engine))
    assert state.positions[1, 0] == 0.0
    assert state.positions[1, 1] == pytest.approx(5.0 + 5.0 * 0.7**7, abs=1e-13)


# --- the deadband's exact edge -------------------------------------------------------------


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("reading", SPRING_READINGS)
def test_a_spring_exactly_at_the_deadband_does_not_move(reading, engine) -> None:
    # 5.25 - 5 == 0.25 and 0.05 * 5 == 0.25 exactly in binary floating point (both are
    # checked below), so the excess equals the deadband to the last bit: no pull.
    assert 5.25 - 5.0 == 0.25 and 0.05 * 5.0 == 0.25
    state = chain([(0.0, 0.0), (5.25, 0.0)], [5.0])
    before = state.positions.copy()
    params = ModelParams(reading=reading, alpha=0.3, threshold=0.05)
    run = PushRun(state, params, [0], engine=engine_named(engine))
    result = run.run()
    assert np.array_equal(state.positions, before)
    assert result.reason == "within_threshold" and result.steps == 1


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("reading", SPRING_READINGS)
def test_one_ulp_beyond_the_deadband_the_spring_pulls(reading, engine) -> None:
    x1 = math.nextafter(5.25, math.inf)
    excess = x1 - 5.0  # exact (Sterbenz): 0.25 + one ulp of 5.25
    assert excess > 0.25
    state = chain([(0.0, 0.0), (x1, 0.0)], [5.0])
    one_step(state, ModelParams(reading=reading, alpha=0.3, substeps=1), 0, engine_named(engine))
    # Moved by alpha * excess = 0.075 um toward the stress point.
    assert state.positions[1, 0] < x1
    assert state.positions[1, 0] == pytest.approx(x1 - 0.3 * excess, abs=4e-15)
    assert state.positions[1, 1] == 0.0


# --- a straight chain pulled along its axis ------------------------------------------------
#
# The polyline (0, 0)-(12, 0) at rest length 5 is resampled to x = 0, 5, 10, 12: the last
# spring is 2 um long and keeps that rest length. The last point is pulled 3 um along the
# axis to (15, 0) in one time step (speed 30 um/s, dt 0.1 s); threshold 0.05, so the
# deadbands are 0.25 um (rest 5) and 0.1 um (rest 2).

STRAIGHT = [(0.0, 0.0), (12.0, 0.0)]


def straight(reading: str, alpha: float, substeps: int = 1) -> tuple[ChainState, ModelParams]:
    params = ModelParams(reading=reading, alpha=alpha, substeps=substeps, speed_um_per_s=30.0, max_steps=50)
    return ChainState.from_polylines([("robot", STRAIGHT, [])], params.rest_length_um), params


def test_the_last_shorter_spring_keeps_its_own_rest_length() -> None:
    points, rest = resample_polyline(STRAIGHT, 5.0)
    assert np.array_equal(points, [[0, 0], [5, 0], [10, 0], [12, 0]])
    assert np.array_equal(rest, [5.0, 5.0, 2.0])
    # A remainder of a millionth of the rest length or less is dropped, just above it kept.
    points, rest = resample_polyline([(0.0, 0.0), (10.0 + 4e-6, 0.0)], 5.0)
    assert len(points) == 3 and rest[-1] == pytest.approx(5.0 + 4e-6)
    points, rest = resample_polyline([(0.0, 0.0), (10.0 + 6e-6, 0.0)], 5.0)
    assert len(points) == 4 and rest[-1] == pytest.approx(6e-6, rel=1e-6)


# After the first sub-step (alpha = 0.5, one sub-step), worked out point by point:
# follow:    p2 -> p3: d 5, rest 2, excess 3 -> +1.5 = 11.5; p1 -> p2: d 6.5, excess 1.5
#            -> +0.75 = 5.75; p0 -> p1: d 5.75, excess 0.75 -> +0.375 = 0.375.
# two-sided: p2 -> p3 gives 11.5, then back toward p1 (x 5): d 6.5, excess 1.5 -> -0.75 =
#            10.75; p1 -> p2: d 5.75 -> +0.375 = 5.375, back toward p0: d 5.375, excess
#            0.375 > 0.25 -> -0.1875 = 5.1875; p0 -> p1: d 5.1875, excess 0.1875 <= 0.25: stays.
# net:       every free point from the same positions (0, 5, 10, 15): only spring (2, 3) is
#            stretched (by 3), so p2 moves alpha * 3 = 1.5 to 11.5 (p3 is the stress point);
#            p0 and p1 have no stretched spring: they stay.
FIRST_STEP = {
    "follow": [0.375, 5.75, 11.5, 15.0],
    "two-sided": [0.0, 5.1875, 10.75, 15.0],
    "net": [0.0, 5.0, 11.5, 15.0],
}


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("reading", SPRING_READINGS)
def test_straight_chain_first_time_step_by_hand(reading, engine) -> None:
    expected = hand_answer(FIRST_STEP, reading)
    state, params = straight(reading, alpha=0.5)
    one_step(state, params, 3, engine_named(engine), to=(15.0, 0.0))
    assert state.positions[:, 0] == pytest.approx(expected, abs=1e-14)
    assert np.array_equal(state.positions[:, 1], np.zeros(4))


# The whole push at alpha = 1 (each pull removes the whole excess), one sub-step per step:
# follow:    step 1: p2 -> 13 (d 5, rest 2), p1 -> 8 (d 8, rest 5), p0 -> 3: every spring at
#            its rest length, so the push ends within the threshold after 1 step.
# two-sided: step 1: p2 -> 13, then back toward p1 (d 8, excess 3) -> 10; p1 and p0 see
#            springs at rest: the chain is back at (0, 5, 10) with the stress point at 15.
#            Step 2 repeats it exactly: nothing moved, the fixed point, after 2 steps.
FULL_PUSH = {
    "follow": ([3.0, 8.0, 13.0, 15.0], "within_threshold", 1),
    "two-sided": ([0.0, 5.0, 10.0, 15.0], "fixed_point", 2),
}
NO_CLOSED_FORM = {"net": "alpha = 1 is refused under net (unstable above 0.5); the first step covers it"}


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("reading", SPRING_READINGS)
def test_straight_chain_every_final_position_by_hand(reading, engine) -> None:
    if reading in NO_CLOSED_FORM:
        pytest.skip(NO_CLOSED_FORM[reading])
    expected, reason, steps = hand_answer(FULL_PUSH, reading)
    state, params = straight(reading, alpha=1.0)
    run = PushRun(state, params, [3], engine=engine_named(engine))
    run.add_waypoint(0, (15.0, 0.0))
    result = run.run()
    assert result.final[:, 0] == pytest.approx(expected, abs=1e-13)
    assert np.array_equal(result.final[:, 1], np.zeros(4))
    assert (result.reason, result.steps) == (reason, steps)
    # The last spring relaxes to its own 2 um under follow (it would be 5 if it took the
    # regular rest length), and the stop rule measured it against 2 (+ 0.1 deadband).
    assert result.final[3, 0] - result.final[2, 0] == pytest.approx(2.0 if reading == "follow" else 5.0)


# --- roles on a hand-drawn case -------------------------------------------------------------


def test_roles_of_a_hand_drawn_push() -> None:
    # Seven points 5 um apart, stress point 3. Displacements along x (um):
    #   u = 0, 0, 0.25, 1, 3, 3.2, 3.2
    # relative motion per spring: 0, 0.25, 0.75, 2, 0.2, 0: the deadband is 0.25, and
    # "more than" excludes the spring (1, 2) at exactly 0.25. Toward -x the outermost
    # exceeding spring is (2, 3): point 2 is the threshold point. Toward +x (3, 4) moved
    # 2 > 0.25 and (4, 5), (5, 6) did not: point 4. So: P P T S T P P, no active point.
    state = chain([(5.0 * i, 0.0) for i in range(7)], [5.0] * 6)
    u = np.array([0, 0, 0.25, 1, 3, 3.2, 3.2])
    start = state.positions.copy()
    current = start + np.column_stack((u, np.zeros(7)))
    roles, thresholds = classify(state, start, current, [3], 0.05)
    assert roles.tolist() == [PASSIVE, PASSIVE, THRESHOLD, STRESS, THRESHOLD, PASSIVE, PASSIVE]
    assert thresholds == [2, 4]
    # Points between the stress point and the threshold point are active: stress point 0.
    roles, thresholds = classify(state, start, current, [0], 0.05)
    # Springs toward +x: 0, 0.25 (not more), 0.75, 2, 0.2, 0: the outermost exceeding is
    # (3, 4), so 4 is the threshold point and 1..3 are active (1's own spring did not exceed).
    assert roles.tolist() == [STRESS, ACTIVE, ACTIVE, ACTIVE, THRESHOLD, PASSIVE, PASSIVE]
    assert thresholds == [4]


def test_roles_with_two_stress_points_split_the_chain_at_the_midpoint() -> None:
    # Stress points 0 and 6 of seven: 0 owns 0..3 (the midway point 3 goes to the lower
    # one), 6 owns 4..6. Every spring moved far beyond its deadband, so each side runs to
    # the end of its region: 0's threshold point is 3, 6's is 4.
    state = chain([(5.0 * i, 0.0) for i in range(7)], [5.0] * 6)
    start = state.positions.copy()
    current = start + np.column_stack((np.zeros(7), np.array([9.0, 7, 5, 3, 1, -1, -3])))
    roles, thresholds = classify(state, start, current, [0, 6], 0.05)
    assert roles.tolist() == [STRESS, ACTIVE, ACTIVE, THRESHOLD, THRESHOLD, ACTIVE, STRESS]
    assert thresholds == [3, 4]


# --- shape distance in closed form ----------------------------------------------------------


def test_shape_distance_of_a_segment_and_its_diagonal() -> None:
    # A: (0, 0)-(10, 0); B: (0, 0)-(10, 10). A's point (x, 0) is x / sqrt(2) from B (its
    # projection lies on B), B's point (t, t) is t from A. Samples are equally spaced in
    # arc length and symmetric about the middle, so the sample means equal the continuous
    # ones: mean over A = 5 / sqrt(2), over B = 5; max: 10 / sqrt(2) and 10.
    a = np.array([[0.0, 0.0], [10.0, 0.0]])
    b = np.array([[0.0, 0.0], [10.0, 10.0]])
    d = shape_distance(a, b, 10.0)
    assert d.mean_um == pytest.approx(0.5 * (5.0 / math.sqrt(2.0) + 5.0), abs=1e-12)
    assert d.max_um == pytest.approx(10.0, abs=1e-12)
    assert d.mean_pct == pytest.approx(10.0 * d.mean_um)


def test_shape_distance_of_an_arc_from_its_chord_sampled_both_ways() -> None:
    # B: a half circle of radius 10 about the origin (densely given), A: the point at its
    # centre repeated along a zero-length polyline would be degenerate, so A is the circle
    # itself scaled to radius 7: every point of either is exactly 3 from the other
    # (closest points lie on the same ray). Mean and max are both 3.
    t = np.linspace(0.0, math.pi, 2001)
    b = np.column_stack((10.0 * np.cos(t), 10.0 * np.sin(t)))
    a = 0.7 * b
    d = shape_distance(a, b, 31.4)
    # The polylines are chords of the circles: within 10 * (1 - cos(pi / 4000)) of them.
    assert d.mean_um == pytest.approx(3.0, abs=1e-5)
    assert d.max_um == pytest.approx(3.0, abs=1e-5)


def test_combined_distance_of_two_robots_by_hand() -> None:
    # Robot a (50 um) 1 um from its target, b (100 um) 4 um: the mean is weighted by
    # length, (50 * 1 + 100 * 4) / 150 = 3; the max is the larger, 4; the percentages
    # refer to the robots' mean length, 75 um: 3 / 75 = 4 %.
    from sim_core.studies.metrics import combine

    a = shape_distance(np.array([[0.0, 0.0], [50.0, 0.0]]), np.array([[0.0, 1.0], [50.0, 1.0]]), 50.0)
    b = shape_distance(np.array([[0.0, 0.0], [100.0, 0.0]]), np.array([[0.0, 4.0], [100.0, 4.0]]), 100.0)
    both = combine({"a": a, "b": b})
    assert (both.mean_um, both.max_um, both.length_um) == pytest.approx((3.0, 4.0, 75.0), abs=1e-12)
    assert both.mean_pct == pytest.approx(4.0)


# --- pins and stress points given by position -------------------------------------------------


def test_pin_changes_replace_a_robots_pins_and_leave_the_others() -> None:
    from sim_core.model.push import apply_pins
    from sim_core.model.specs import PushSpec

    state = ChainState.from_polylines([("a", [(0, 0), (20, 0)], [0, 1]), ("b", [(0, 9), (20, 9)], [4])], 5.0)
    spec = PushSpec(stress=(), pins=(("a", (2, 4)),))
    apply_pins(state, spec)
    assert np.flatnonzero(state.pinned).tolist() == [2, 4, 9]  # a: exactly 2 and 4; b keeps its 4
    other = np.zeros(len(state.positions), dtype=bool)
    apply_pins(state, PushSpec(stress=(), pins=(("b", (0, 1)),)), other)
    assert np.flatnonzero(other).tolist() == [5, 6]  # into the given array, the state untouched
    assert np.flatnonzero(state.pinned).tolist() == [2, 4, 9]


def test_a_stress_point_given_by_position_is_the_nearest_free_point() -> None:
    from sim_core.model.push import resolve_stress
    from sim_core.model.specs import StressSpec

    # a: x = 0, 5, 10 (pinned), 15, 20 on y = 0 (flat 0..4); b: an L through (0, 9), (5, 9),
    # (10, 9), (10, 14), (10, 19) (flat 5..9).
    state = ChainState.from_polylines(
        [("a", [(0, 0), (20, 0)], [2]), ("b", [(0, 9), (10, 9), (10, 19)], [])], 5.0
    )

    def near(robot, x, y):
        return resolve_stress(state, StressSpec(robot=robot, path_um=(), near_um=(x, y)))

    assert near("a", 9.0, -1.0) == 1  # (10, 0) is pinned: (5, 0) at 4.1 beats (15, 0) at 6.1
    assert near("a", 17.5, 0.0) == 3  # a tie between (15, 0) and (20, 0) goes to the lower index
    assert near("b", 7.0, 13.0) == 8  # (10, 14): squared distance 10 (vs 20 for (5, 9))
    assert near("b", 7.0, 9.5) == 6  # (5, 9): 4.25 (vs 9.25 for (10, 9))
    assert resolve_stress(state, StressSpec(robot="b", path_um=(), index=3)) == 8


OUTER_EDGE = {"follow": 5.0, "two-sided": "moves", "net": "moves"}


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("reading", SPRING_READINGS)
def test_the_outer_spring_at_exactly_the_deadband_does_not_pull_either(reading, engine) -> None:
    # Points 0, 5, 10.25: spring (0, 1) at rest, spring (1, 2) stretched by exactly 0.25, the
    # deadband. Stress point 0 held still: nothing moves in any reading. One ulp further,
    # the readings that pull a point toward its outer neighbour (two-sided, net) move point 1
    # by alpha times the excess toward point 2; follow pulls only toward the inner one.
    state = chain([(0.0, 0.0), (5.0, 0.0), (10.25, 0.0)], [5.0, 5.0])
    before = state.positions.copy()
    one_step(state, ModelParams(reading=reading, alpha=0.3, substeps=1), 0, engine_named(engine))
    assert np.array_equal(state.positions, before)
    x2 = math.nextafter(10.25, math.inf)
    excess = (x2 - 5.0) - 5.0  # exact: 0.25 + one ulp of 10.25
    state = chain([(0.0, 0.0), (5.0, 0.0), (x2, 0.0)], [5.0, 5.0])
    one_step(state, ModelParams(reading=reading, alpha=0.3, substeps=1), 0, engine_named(engine))
    expected = hand_answer(OUTER_EDGE, reading)
    if expected == "moves":
        assert state.positions[1, 0] == pytest.approx(5.0 + 0.3 * excess, abs=2e-15)
        assert state.positions[1, 0] > 5.0
    else:
        assert state.positions[1, 0] == expected


def test_resampling_keeps_short_segments_and_lays_robots_end_to_end() -> None:
    # A 0.5 um first segment is part of the arc: samples every 5 um of it, from (0, 0).
    points, rest = resample_polyline([(0.0, 0.0), (0.5, 0.0), (10.5, 0.0)], 5.0)
    assert np.allclose(points, [[0, 0], [5, 0], [10, 0], [10.5, 0]]) and np.allclose(rest, [5, 5, 0.5])
    state = ChainState.from_polylines(
        [("a", [(0, 0), (10, 0)], []), ("b", [(0, 5), (5, 5)], []), ("c", [(0, 9), (15, 9)], [1])], 5.0
    )
    assert [(r.name, r.start, r.count) for r in state.robots] == [("a", 0, 3), ("b", 3, 2), ("c", 5, 4)]
    assert np.flatnonzero(state.pinned).tolist() == [6]
    assert np.array_equal(state.points("c")[:, 0], [0, 5, 10, 15])


def test_a_stress_path_walks_its_waypoints_at_the_step_length() -> None:
    from sim_core.model.path import StressPath

    path = StressPath((0.0, 0.0), 2.0)
    path.add((3.0, 0.0))  # known from the start: usable in step 1
    path.add((3.0, 4.0), 2)  # known after step 2: usable from step 3
    assert path.length_um == 7.0
    assert path.advance(1) == (2.0, 0.0)
    assert path.advance(2) == (3.0, 0.0)  # waits at the last known waypoint
    assert not path.reached_end(2)
    assert path.advance(3) == (3.0, 2.0) and path.advance(4) == (3.0, 4.0) and path.reached_end(4)
    with pytest.raises(ValueError, match="waypoint times must not decrease"):
        path.add((0.0, 0.0), 1)


def test_an_unfinished_push_reports_running() -> None:
    state = chain([(0.0, 0.0), (5.0, 0.0)], [5.0])
    run = PushRun(state, ModelParams(), [0], released=False)
    run.add_waypoint(0, (0.0, 9.0))
    run.step()
    assert not run.done and run.result().reason == "running" and not run.result().stationary


def test_the_stop_rule_sees_every_spring_of_the_pushed_robots_only() -> None:
    # Robot a (two points) stretched to 7 um (rest 5): 7 - 5 - 0.25 = 1.75 beyond the deadband.
    # Robot b (three points) at rest: 0 - 0.25 = -0.25. Each robot is judged on its own springs.
    pos = np.array([[0.0, 0.0], [7.0, 0.0], [0.0, 9.0], [5.0, 9.0], [10.0, 9.0]])
    robots = [RobotSlice("a", 0, 2), RobotSlice("b", 2, 3)]
    state = ChainState(pos, np.array([5.0, np.nan, 5.0, 5.0, np.nan]), np.zeros(5, dtype=bool), robots)
    assert state.max_stretch_excess(0.05, robots[:1]) == pytest.approx(1.75)
    assert state.max_stretch_excess(0.05, robots[1:]) == pytest.approx(-0.25)
    assert state.max_stretch_excess(0.05, robots) == pytest.approx(1.75)
    # So a two-point robot pulled 5 um in one step with alpha = 0.1 is not stationary yet.
    two = chain([(0.0, 0.0), (5.0, 0.0)], [5.0])
    run = PushRun(two, ModelParams(reading="follow", alpha=0.1, speed_um_per_s=50.0), [0], engine="plain")
    run.add_waypoint(0, (-5.0, 0.0))
    result = run.run()
    assert result.steps > 1 and result.reason == "within_threshold"
    assert two.positions[1, 0] - two.positions[0, 0] <= 5.25
