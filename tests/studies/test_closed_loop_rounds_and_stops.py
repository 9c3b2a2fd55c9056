"""The closed loop: exact on its own model, prediction error against the observed shape, the
stopping rules at their edges, the executed pushes, path cuts and resampling by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_core.model.runner import run_scene
from sim_core.model.specs import PushSpec, StressSpec
from sim_core.studies.closed_loop import (
    STOP_NO_GAIN,
    STOP_ROUNDS,
    STOP_TOLERANCE,
    LoopSettings,
    Plant,
    StartedScene,
    first_segment,
    observe_exact,
    observed_state,
    path_length,
    run_loop,
)
from sim_core.studies.metrics import scene_distance
from sim_core.studies.plan import PlanOptions, default_driven, robot_lengths
from tests.builders import robot, scene

MODEL = {"reading": "follow", "speed_um_per_s": 25.0, "dt_s": 0.1}
STRAIGHT = scene([robot([[0, 0], [0, 40]], "r")], model=MODEL)
"""A 40 um robot along x = 0 (9 points at 5 um)."""
BEND = PushSpec(stress=(StressSpec("r", ((10.0, 38.0), (20.0, 30.0)), index=8),))
TARGET = run_scene(STRAIGHT.with_pushes([BEND])).final_points()
"""A shape the model itself makes: the free end dragged to (20, 30)."""
EVALUATIONS = 30

# every test closes a loop (plans, plant runs): seconds each
pytestmark = pytest.mark.slow


def settings(tolerance: float, rounds: int, segment: float | None = None) -> LoopSettings:
    options = PlanOptions(driven=default_driven(STRAIGHT, TARGET), evaluations=EVALUATIONS, engine="plain")
    return LoopSettings(options, tolerance_pct=tolerance, rounds=rounds, segment_um=segment)


@pytest.fixture(scope="module")
def own_model_loop():
    """The loop against a plant that is the model itself, stopping within 2.5 %."""
    return run_loop(STRAIGHT, TARGET, Plant(STRAIGHT, engine="plain"), observe_exact, settings(2.5, 6))


def test_against_its_own_model_the_loop_lands_where_it_planned_in_one_round(own_model_loop):
    res = own_model_loop
    assert [r.round for r in res.rounds] == [0, 1]
    assert res.stopped == STOP_TOLERANCE
    one = res.rounds[1]
    # The plan is exact for its own model: what it promised is what the plant did.
    assert one.prediction_error is not None and one.prediction_error.mean_um < 1e-9
    assert one.observed.mean_um == pytest.approx(one.planned_distance.mean_um, abs=1e-9)
    assert one.observed.mean_pct <= 2.5 < res.rounds[0].observed.mean_pct
    # The open loop is the same first plan carried out whole: the same end.
    assert res.open_loop.true.mean_um == pytest.approx(one.true.mean_um, abs=1e-9)


def test_the_executed_pushes_replay_to_the_plants_final_shape(own_model_loop):
    res = own_model_loop
    replayed = run_scene(STRAIGHT.with_pushes(res.executed), engine="plain").final_points()
    np.testing.assert_array_equal(replayed["r"], res.final["r"])


def shifted(dx: float):
    """An observation that sees every point ``dx`` um to the right of where it is."""

    def observe(state):
        return {r.name: state.points(r.name) + np.array([dx, 0.0]) for r in state.robots}

    return observe


def test_prediction_error_is_measured_against_the_observed_not_the_true_shape():
    plant = Plant(STRAIGHT, engine="plain")
    res = run_loop(STRAIGHT, TARGET, plant, shifted(3.0), settings(0.0, 1))
    one = res.rounds[1]
    # The model planned from what it saw (the robot 3 um to the right) and predicts from there.
    start = observed_state(STRAIGHT.initial_state(), shifted(3.0)(STRAIGHT.initial_state()))
    predicted = run_scene(
        StartedScene.of(STRAIGHT, start).with_pushes([one.executed]), engine="plain"
    ).final_points()
    lengths = robot_lengths(STRAIGHT)
    seen = {"r": res.final["r"] + np.array([3.0, 0.0])}
    against_seen = scene_distance(predicted, seen, lengths)[0].mean_um
    against_truth = scene_distance(predicted, res.final, lengths)[0].mean_um
    assert one.prediction_error.mean_um == pytest.approx(against_seen, rel=1e-12)
    assert abs(against_seen - against_truth) > 0.5  # the two differ: the test can tell them apart
    # The distances the loop steers by are the observed ones; the plant's own are kept beside.
    assert one.observed.mean_um != pytest.approx(one.true.mean_um)


def test_tolerance_stops_at_its_exact_edge():
    first = run_loop(STRAIGHT, TARGET, Plant(STRAIGHT, engine="plain"), observe_exact, settings(0.0, 1))
    reached = first.rounds[1].observed.mean_pct
    at = run_loop(STRAIGHT, TARGET, Plant(STRAIGHT, engine="plain"), observe_exact, settings(reached, 1))
    assert at.stopped == STOP_TOLERANCE and len(at.rounds) == 2
    below = math.nextafter(reached, 0.0)
    short = run_loop(STRAIGHT, TARGET, Plant(STRAIGHT, engine="plain"), observe_exact, settings(below, 1))
    assert short.stopped == STOP_ROUNDS and len(short.rounds) == 2


def test_a_start_within_tolerance_pushes_nothing():
    start = run_loop(STRAIGHT, TARGET, Plant(STRAIGHT, engine="plain"), observe_exact, settings(100.0, 3))
    assert start.stopped == STOP_TOLERANCE
    assert [r.round for r in start.rounds] == [0] and start.executed == ()
    assert start.open_loop.pushes == ()


def test_a_plan_that_promises_no_gain_is_not_carried_out(own_model_loop):
    # From the shape the first round reached, the model has nothing better: round 2 is refused.
    res = run_loop(STRAIGHT, TARGET, Plant(STRAIGHT, engine="plain"), observe_exact, settings(0.0, 4))
    assert res.stopped == STOP_NO_GAIN
    assert res.rounds[-1].pushes == len(res.executed) == len(res.rounds) - 1


def test_rounds_never_exceed_the_limit_and_segments_cut_each_push():
    res = run_loop(STRAIGHT, TARGET, Plant(STRAIGHT, engine="plain"), observe_exact, settings(0.0, 2, 6.0))
    assert len(res.rounds) <= 3
    for r in res.rounds[1:]:
        # Each executed stress path is at most 6 um long (one point per driven end).
        assert r.executed is not None
        assert r.path_um - (res.rounds[r.round - 1].path_um) <= 6.0 * len(r.executed.stress) + 1e-9


def test_first_segment_by_hand():
    state = STRAIGHT.initial_state()  # point 8 at (0, 40)
    push = PushSpec(stress=(StressSpec("r", ((3.0, 44.0), (3.0, 50.0)), index=8),))
    assert path_length(push, state) == pytest.approx(11.0)
    five = first_segment(push, state, 5.0).stress[0].path_um
    assert five == ((3.0, 44.0),)
    seven = first_segment(push, state, 7.0).stress[0].path_um
    np.testing.assert_allclose(seven, [[3.0, 44.0], [3.0, 46.0]], atol=1e-12)
    assert first_segment(push, state, 11.0) == push  # the whole path fits: kept as it is


def test_observed_polyline_resampled_at_the_robots_arc_fractions_and_turned_round():
    template = STRAIGHT.initial_state()
    # A traced line of two points, listed from the far end and 1 um to the right.
    state = observed_state(template, {"r": np.array([[1.0, 40.0], [1.0, 0.0]])})
    expected = np.column_stack((np.ones(9), np.arange(9) * 5.0))
    np.testing.assert_allclose(state.points("r"), expected, atol=1e-12)
    np.testing.assert_array_equal(state.rest_um, template.rest_um)


def test_loop_cost_prices_the_rods_steps_by_hand():
    from sim_core.studies.budget import ROD_STEP_COST, loop_cost, plan_cost

    # 40 um at 2.5 um per step (25 um/s x 0.1 s): 16 steps + 1 per push; 3 rounds and the
    # open loop's 1 push: 4 plant pushes, 68 steps, each a rod solve.
    rod = loop_cost(STRAIGHT, 3, 50, 9, rod=True).work()
    chain = loop_cost(STRAIGHT, 3, 50, 9, rod=False).work()
    assert rod - chain == 68 * ROD_STEP_COST
    # The planning is three plans of 50 runs each.
    assert chain > 3 * plan_cost(STRAIGHT, 1, 50, 9).work()


@pytest.mark.parametrize(("segment", "plant_pushes"), [(None, 1), (40.0, 1), (6.0, 2)])
def test_open_loop_reuses_round_one_only_when_it_carried_out_the_whole_plan(
    monkeypatch: pytest.MonkeyPatch, segment: float | None, plant_pushes: int
) -> None:
    """One round: a whole push (no segment, or a segment as long as the 40 um robot's path
    can be: nothing cut) leaves the plant where the open loop would, so the baseline pushes
    nothing again; a 6 um segment cuts the push and the baseline runs the whole plan on a
    fresh plant. Either way the baseline is the plan replayed from the start."""
    calls = []
    carry_out = Plant.carry_out

    def counted(self, push, **kw):
        calls.append(push)
        return carry_out(self, push)

    monkeypatch.setattr(Plant, "carry_out", counted)
    plant = Plant(STRAIGHT, engine="plain")
    res = run_loop(STRAIGHT, TARGET, plant, observe_exact, settings(0.0, 1, segment))
    assert len(calls) == plant_pushes
    replayed = run_scene(STRAIGHT.with_pushes(res.open_loop.pushes), engine="plain").final_points()
    np.testing.assert_array_equal(res.open_loop.final["r"], replayed["r"])
    assert res.open_loop.true == scene_distance(replayed, res.targets, robot_lengths(STRAIGHT))[0]
