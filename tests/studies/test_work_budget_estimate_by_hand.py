"""The work budget's estimate worked out by hand, its environment variable, and its message.

Rule (sim_core/studies/budget.py): a push takes at least max(1, release step), its last
recorded waypoint step + 1, and ceil(path length / step length) time steps, at
most max_steps; each step costs points x substeps + STEP_OVERHEAD visits, each model run
RUN_OVERHEAD; a replay adds FILE_COST per file written (4 per scene, 2 per push) and a
command COMMAND_OVERHEAD. Defaults: 10 sub-steps, 25 um/s x 0.1 s = 2.5 um per step.
"""

from __future__ import annotations

import pytest

from sim_core.errors import InputError
from sim_core.files.scene import scene_from_dict
from sim_core.studies.budget import (
    COMMAND_OVERHEAD,
    DEFAULT_MAX_WORK,
    FILE_COST,
    RUN_OVERHEAD,
    STEP_OVERHEAD,
    check_budget,
    push_steps,
    refuse_over_budget,
    scene_work,
)
from tests.builders import scene_dict
from tests.builders import two_robots as robots_a_and_b


def scene(pushes, **model):
    # a: 20 um, points 0..4 at x = 0, 5, .., 20; b: 10 um, 3 points
    return scene_from_dict(
        scene_dict(
            robots_a_and_b(),
            pushes,
            model=model,
        )
    )


PUSHES = [
    # 10 um from point 4 (20, 0): 4 steps
    {"stress": [{"robot": "a", "index": 4, "path_um": [[20, 10]]}]},
    # b: 5 um from near_um (0, 10): 2 steps; a: 7.5 + 5 um from point 0 (0, 0): 5 steps
    {
        "stress": [
            {"robot": "b", "near_um": [0, 10], "path_um": [[3, 14]]},
            {"robot": "a", "index": 0, "path_um": [[0, -7.5], [0, -12.5]]},
        ]
    },
    # no path length; released at step 9: 9 steps
    {"stress": [{"robot": "a", "index": 2, "path_um": [[10, 0]]}], "release_step": 9},
    # 2.5 um (1 step) but the waypoint was recorded at step 30: 31 steps
    {"stress": [{"robot": "b", "index": 1, "path_um": [[5, 12.5]], "path_steps": [30]}]},
    # nothing to walk, no release: still 1 step
    {"stress": [{"robot": "b", "index": 2, "path_um": [[10, 10]]}]},
]


def test_the_steps_of_each_push_by_hand() -> None:
    s = scene(PUSHES)
    assert [push_steps(s, k) for k in range(len(PUSHES))] == [4, 5, 9, 31, 1]


def test_max_steps_caps_every_rule() -> None:
    s = scene(PUSHES, max_steps=3)
    assert [push_steps(s, k) for k in range(len(PUSHES))] == [3, 3, 3, 3, 1]


def test_a_path_too_long_for_the_step_length_counts_max_steps() -> None:
    # 1e-300 um/s x 1e-9 s = 1e-309 um per step: 10 um / 1e-309 overflows to inf
    s = scene(PUSHES[:1], speed_um_per_s=1e-300, dt_s=1e-9, max_steps=1000)
    assert push_steps(s, 0) == 1000


def test_scene_work_by_hand() -> None:
    # 8 points x 10 sub-steps + overhead per step; 4 + 5 + 9 + 31 + 1 = 50 steps; one run
    assert scene_work(scene(PUSHES)) == 50 * (8 * 10 + STEP_OVERHEAD) + RUN_OVERHEAD
    assert scene_work(scene(PUSHES, substeps=3)) == 50 * (8 * 3 + STEP_OVERHEAD) + RUN_OVERHEAD
    assert scene_work(scene([])) == RUN_OVERHEAD


def test_the_budget_adds_the_scenes_and_their_files_and_refuses_one_visit_over() -> None:
    one = scene(PUSHES[:1])  # 4 steps x 3080 visits, one run, 4 + 2 files
    replay = 4 * 3080 + RUN_OVERHEAD + 6 * FILE_COST
    two = COMMAND_OVERHEAD + 2 * replay
    assert check_budget([one, one], "s.json", budget=two) == two
    with pytest.raises(InputError) as info:
        check_budget([one, one], "s.json", budget=two - 1)
    assert str(info.value) == (
        f"s.json: the estimated work is over {two:.3g} visits (steps x points x substeps, runs, files "
        f"and frames; about {two / 3e8:.3g} s), beyond the budget of {two - 1:.3g}; expected a smaller "
        "run, or raise the budget with --max-work N"
    )
    assert check_budget([one], "s.json", COMMAND_OVERHEAD + replay) == COMMAND_OVERHEAD + replay
    with pytest.raises(InputError, match=r"^s\.json: the estimated work is over "):
        check_budget([one, one], "s.json", COMMAND_OVERHEAD + replay)


def test_frames_cost_two_files_per_time_step() -> None:
    one = scene(PUSHES[:1])
    assert check_budget([one], "s", budget=1e30, frames=True) - check_budget([one], "s", budget=1e30) == (
        4 * 2 * FILE_COST
    )


def test_refuse_over_budget_at_its_edge() -> None:
    refuse_over_budget(10.0, 10.0, "x")
    with pytest.raises(InputError, match=r"^x: the estimated work is over 10 visits .* budget of 9\.99;"):
        refuse_over_budget(10.0, 9.99, "x")


def test_the_default_budget_is_used_when_none_is_passed() -> None:
    # A replay of one push released at step S costs the command's start, S steps x 3080
    # visits, one model run and 6 files (4 per scene, 2 per push); the default budget is 2e10.
    assert DEFAULT_MAX_WORK == 2e10
    fixed = COMMAND_OVERHEAD + RUN_OVERHEAD + 6 * FILE_COST
    last = int((DEFAULT_MAX_WORK - fixed) // 3080)  # the longest push within the budget

    def released_at(step: int) -> list:
        push = {"stress": [{"robot": "a", "index": 4, "path_um": [[20, 0]]}], "release_step": step}
        return [scene([push], substeps=10, max_steps=10_000_000)]

    assert check_budget(released_at(last), "x") == fixed + last * 3080
    with pytest.raises(InputError, match=r"budget of 2e\+10;"):
        check_budget(released_at(last + 1), "x")


def test_a_stress_point_by_index_on_the_second_robot_starts_at_its_own_point() -> None:
    # b's point 1 is (5, 10) (flat index 6); to (5, 30) is 20 um: 8 steps. (Flat index 4, robot a's
    # last point (20, 0), would be 25 um away: 10 steps.)
    s = scene([{"stress": [{"robot": "b", "index": 1, "path_um": [[5, 30]]}]}])
    assert push_steps(s, 0) == 8


def test_the_path_is_measured_from_the_state_given() -> None:
    s = scene(PUSHES[:1])  # point 4 of a, to (20, 10)
    state = s.initial_state()
    state.positions[4] = (20.0, -15.0)  # where an earlier push left it: 25 um away, 10 steps
    assert push_steps(s, 0, state) == 10
    assert push_steps(s, 0) == 4


def test_a_path_shorter_than_a_step_length_of_one_um_still_counts() -> None:
    # 5 um/s x 0.1 s = 0.5 um per step: a 1 um path takes 2 steps
    s = scene([{"stress": [{"robot": "a", "index": 4, "path_um": [[21, 0]]}]}], speed_um_per_s=5.0)
    assert push_steps(s, 0) == 2


def test_a_stress_point_without_index_or_near_starts_at_its_first_waypoint() -> None:
    from sim_core.model.specs import PushSpec, StressSpec

    s = scene([]).with_pushes([PushSpec(stress=(StressSpec("a", ((0.0, 0.0), (0.0, 10.0), (0.0, 15.0))),))])
    assert push_steps(s, 0) == 6  # 10 + 5 um from (0, 0) at 2.5 um per step


def test_a_stress_point_near_a_place_starts_there() -> None:
    # from near_um (0, 10) to (3, 14): 5 um, 2 steps (from the waypoint itself it would be 1)
    s = scene([{"stress": [{"robot": "b", "near_um": [0, 10], "path_um": [[3, 14]]}]}])
    assert push_steps(s, 0) == 2


def test_the_refusal_is_about_the_whole_run_not_a_field() -> None:
    with pytest.raises(InputError) as info:
        refuse_over_budget(2.0, 1.0, "s.json")
    assert (info.value.where, info.value.field) == ("s.json", "")
