"""The planner's first guesses, worked out by hand, and what it tells the user about a target.

Robot: a straight 50 um chain from (0, 0) to (50, 0) (11 points, 5 um apart).
Target: the segment from (0, 0) up to (0, 50). A driven point goes to the
target place at its own arc-length fraction, so the last point (10 of 10)
goes to (0, 50). Dragging only the last point, it drags every point down to
point 0 (its far end), whose place is (0, 0); so with 6 waypoints

- ``direct``: straight from (50, 0) to (0, 50) in 6 equal steps;
- ``lay``: to (0, 0), then up the target in 5 equal steps of 10 um;
- ``trail``: first to (0, -50) (on the target's extension below (0, 0), as
  far below as the point's place is above), then (0, 0), then (0, 20) up to
  (0, 50);
- a point dragging both sides (the middle one), or one that drags only
  itself, has no far end: its ``lay`` and ``trail`` are its ``along``.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from sim_core.errors import InputError
from sim_core.files.scene import scene_from_dict
from sim_core.files.targets import match_targets
from sim_core.studies.plan import (
    Driven,
    PlanOptions,
    first_guesses,
    orient_targets,
    plan,
    pushes_from_paths,
)
from tests.builders import scene_dict

L = 50.0
TARGET = {"arm": np.array([[0.0, 0.0], [0.0, L]])}


def scene(robots: list[dict] | None = None):
    return scene_from_dict(
        scene_dict(
            robots or [{"name": "arm", "polyline_um": [[0, 0], [L, 0]]}],
            name="guesses",
            model={"reading": "follow"},
        )
    )


def test_guesses_for_the_end_point_that_drags_the_whole_chain() -> None:
    (g,) = first_guesses(scene(), TARGET, [Driven("arm", 10)], 6)
    k = np.arange(1, 7)[:, None] / 6
    assert np.allclose(g["direct"], np.array([L, 0.0]) + k * np.array([-L, L]), atol=1e-9)
    up = [[0.0, y] for y in (10.0, 20.0, 30.0, 40.0, 50.0)]
    assert np.allclose(g["lay"], [[0.0, 0.0], *up], atol=1e-9)
    assert np.allclose(g["trail"], [[0.0, -L], [0.0, 0.0], *up[1:]], atol=1e-9)
    # along: back along the robot's line to the target's nearest point (0, 0), then up it:
    # about 100 um in 6 steps; the third waypoint is at the corner (which the path cuts by
    # its first step along the target, 50 / 200 um).
    assert g["along"].shape == (6, 2)
    assert np.hypot(*g["along"][2]) < 0.5
    assert np.allclose(g["along"][-1], [0.0, L], atol=1e-9)


@pytest.mark.parametrize("driven", [[5], [9, 10]])
def test_a_point_without_a_single_far_end_lays_along_the_target(driven: list[int]) -> None:
    # Point 5 drags both sides; point 10 beside a driven 9 drags only itself.
    guesses = first_guesses(scene(), TARGET, [Driven("arm", i) for i in driven], 6)
    g = guesses[-1]
    assert np.array_equal(g["lay"], g["along"]) and np.array_equal(g["trail"], g["along"])
    assert not np.allclose(g["lay"], g["direct"])


def test_a_target_listed_from_the_far_end_is_turned_round() -> None:
    # Robot from (100, 0) to (150, 0). Listed as given, the ends are 30 + 28.28 = 58.28 um
    # from the robot's ends; turned round 36.06 + 20 = 56.06 um: it is turned round.
    far = scene([{"name": "arm", "polyline_um": [[100, 0], [150, 0]]}])
    backwards = np.array([[130.0, 0.0], [130.0, 10.0], [130.0, 20.0]])
    assert orient_targets(far, {"arm": backwards})["arm"].tolist() == backwards[::-1].tolist()
    # A parallel copy 5 um above, listed the robot's way, is kept (5 + 5 against 2 x 50.25).
    along = np.array([[100.0, 5.0], [125.0, 5.0], [150.0, 5.0]])
    assert orient_targets(far, {"arm": along})["arm"].tolist() == along.tolist()


def test_target_files_that_do_not_fit_the_scene_say_which_robot_column() -> None:
    two = scene(
        [
            {"name": "a", "polyline_um": [[0, 0], [L, 0]]},
            {"name": "b", "polyline_um": [[0, 100], [L, 100]]},
        ]
    )
    line = np.array([[0.0, 0.0], [0.0, L]])
    with pytest.raises(InputError) as info:
        match_targets({"": line}, two, "t.csv")
    assert str(info.value) == (
        "t.csv: robot: the scene has 2 robots (a, b); expected a robot column naming the robot of each row"
    )
    with pytest.raises(InputError) as info:
        match_targets({"a": line, "c": line}, two, "t.csv")
    assert str(info.value) == "t.csv: robot: expected the name of a robot of the scene (a, b), got 'c'"
    assert list(match_targets({"": line}, scene(), "t.csv")) == ["arm"]


def test_planned_pushes_are_labelled_for_the_user() -> None:
    paths = np.zeros((1, 4, 2))
    one = pushes_from_paths([Driven("arm", 10)], paths, 1)
    assert [p.label for p in one] == ["planned push"] and len(one[0].stress[0].path_um) == 4
    two = pushes_from_paths([Driven("arm", 10)], paths, 2)
    assert [p.label for p in two] == ["planned push 1", "planned push 2"]


def test_a_refined_plan_prints_no_warning() -> None:
    # An option the optimiser does not know would print an OptimizeWarning on every plan.
    options = PlanOptions(driven=(Driven("arm", 10),), waypoints=2, evaluations=8, engine="plain")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = plan(scene(), TARGET, options)
    assert result.evaluations > 8 - 1


def test_without_refinement_the_plan_is_the_best_first_guess_for_both_ends() -> None:
    # Two driven points, 3 waypoints each: 4 guesses for both at once, then 3 other kinds
    # for each point in turn: 4 + 2 * 3 = 10 model runs.
    options = PlanOptions(driven=(Driven("arm", 0), Driven("arm", 10)), waypoints=3, evaluations=0)
    result = plan(scene(), TARGET, options)
    assert result.evaluations == 10
    assert [len(s.path_um) for s in result.scene.pushes[0].stress] == [3, 3]
    name, distance = result.first_guess
    assert all(part in ("direct", "along", "lay", "trail") for part in name.split("+"))
    assert result.distance == distance
