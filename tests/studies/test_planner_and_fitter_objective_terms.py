"""Every term of the planner's and the fitter's objectives, on cases where it changes the answer.

The cases are built so that the predicted shapes are known by hand, and the
targets or observations are placed at closed-form distances from them:

- a straight robot whose end is dragged along its own axis under the follow
  reading with alpha = 1 translates rigidly (each pull restores a spring's
  rest length exactly), so after a drag by D every point has moved by D;
- a robot that no push drives stays exactly where it is;
- a segment and a parallel copy of it at offset h are h apart (mean and
  max); a segment of length L and its copy rotated 45 degrees about a shared
  end: a point at arc s of either is s / sqrt 2 from the other (its
  projection falls on it), so the mean is L / (2 sqrt 2) and the max L / sqrt 2.

Each test states the value a wrong objective (a term dropped, the wrong
push, unweighted robots) would give instead.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_core.files.scene import scene_from_dict
from sim_core.studies.fit import fit
from sim_core.studies.plan import MAX_WEIGHT, Driven, PlanOptions, plan
from tests.builders import scene_dict

L = 50.0


def rotated_mean(length: float) -> float:
    """Mean distance of a segment and its copy rotated 45 degrees about one end, um."""
    return length / (2.0 * math.sqrt(2.0))


def planning_scene() -> dict:
    """Robot 'driven' (no target) and two robots 'a' (50 um) and 'b' (100 um) with targets."""
    return scene_dict(
        [
            {"name": "driven", "polyline_um": [[0, -200], [50, -200]]},
            {"name": "a", "polyline_um": [[0, 0], [L, 0]]},
            {"name": "b", "polyline_um": [[0, 100], [2 * L, 100]]},
        ],
        name="objective",
        model={"reading": "follow"},
    )


def planned_objective(targets: dict[str, np.ndarray]) -> tuple[float, object]:
    """The objective the planner reports (its progress value) when nothing can move a or b.

    The driven point sits on the robot without a target, so every first guess keeps it
    still and every candidate predicts the initial shape: the objective is then the
    distance of the initial a and b to their targets, which the tests know by hand.
    """
    scene = scene_from_dict(planning_scene())
    seen: list[float] = []
    result = plan(
        scene,
        targets,
        PlanOptions(driven=(Driven("driven", 10),), waypoints=2, evaluations=0, engine="plain"),
        progress=lambda count, budget, best: seen.append(best),
    )
    assert seen and len(set(seen)) == 1  # every candidate predicted the same shape
    return seen[-1], result


def test_planner_objective_is_mean_plus_a_tenth_of_the_max() -> None:
    # Target of a: its segment rotated 45 degrees about (0, 0): mean 17.68, max 35.36.
    targets = {"a": np.array([[0.0, 0.0], [L / math.sqrt(2), L / math.sqrt(2)]])}
    value, result = planned_objective(targets)
    mean, worst = rotated_mean(L), L / math.sqrt(2)
    assert result.distance.mean_um == pytest.approx(mean, abs=1e-9)
    assert result.distance.max_um == pytest.approx(worst, abs=1e-9)
    assert MAX_WEIGHT == 0.1
    # Without the max term 17.68; the max alone 35.36; the objective is 21.21.
    assert value == pytest.approx(mean + 0.1 * worst, abs=1e-9)


def test_planner_objective_weights_robots_by_length_and_takes_the_largest_max() -> None:
    # a (50 um) 1 um below its target, b (100 um) 4 um: weighted mean (50 + 400) / 150 = 3
    # (unweighted: 2.5); the max is b's 4 (a's alone: 1).
    targets = {
        "a": np.array([[0.0, 1.0], [L, 1.0]]),
        "b": np.array([[0.0, 104.0], [2 * L, 104.0]]),
    }
    value, result = planned_objective(targets)
    assert result.distance.mean_um == pytest.approx(3.0, abs=1e-9)
    assert result.distance.max_um == pytest.approx(4.0, abs=1e-9)
    assert value == pytest.approx(3.0 + 0.1 * 4.0, abs=1e-9)
    assert result.per_robot["a"].mean_um == pytest.approx(1.0)
    assert result.per_robot["b"].mean_um == pytest.approx(4.0)


def test_planner_ignores_robots_without_a_target() -> None:
    # The driven robot is 200 um from everything: counted, it would dominate the distance.
    value, result = planned_objective({"a": np.array([[0.0, 2.0], [L, 2.0]])})
    assert set(result.per_robot) == {"a"}
    assert value == pytest.approx(2.0 + 0.1 * 2.0, abs=1e-9)


# --- the fitter ------------------------------------------------------------------------------


def fitting_scene(pushes: list[float]) -> dict:
    """Robots a (50 um) and b (100 um), each end dragged along its axis by ``pushes`` um in turn."""
    scene = scene_dict(
        [
            {"name": "a", "polyline_um": [[0, 0], [L, 0]]},
            {"name": "b", "polyline_um": [[0, 100], [2 * L, 100]]},
        ],
        name="fit-objective",
        model={"reading": "follow", "alpha": 1.0, "threshold": 0.05},
    )
    x_a, x_b = L, 2 * L
    for d in pushes:
        x_a, x_b = x_a + d, x_b + d
        scene["pushes"].append(
            {
                "stress": [
                    {"robot": "a", "index": 10, "path_um": [[x_a, 0]]},
                    {"robot": "b", "index": 20, "path_um": [[x_b, 100]]},
                ]
            }
        )
    return scene


def translated(offset_x: float, lift_a: float, lift_b: float) -> dict[str, np.ndarray]:
    """Both robots moved by ``offset_x`` along their axes, then lifted (um)."""
    return {
        "a": np.array([[offset_x, lift_a], [offset_x + L, lift_a]]),
        "b": np.array([[offset_x, 100.0 + lift_b], [offset_x + 2 * L, 100.0 + lift_b]]),
    }


def before_fit(scene: dict, observed: list[dict[str, np.ndarray]]):
    # Only the distance of the scene's own parameters is checked; a tiny budget keeps it short.
    return fit(scene_from_dict(scene), observed, readings=("follow",), evaluations=1, engine="plain")


@pytest.mark.slow  # a whole calibration search
def test_fit_objective_compares_each_push_with_its_own_observation() -> None:
    # Two pushes: 3 um then 2 um along the axes (rigid translations by hand). Observed after
    # push 1: 1 um above the prediction; after push 2: 3 um above. The objective is the mean
    # over the pushes: (1 + 3) / 2 = 2 (the last push alone: 3, the first alone: 1).
    scene = fitting_scene([3.0, 2.0])
    result = before_fit(scene, [translated(3.0, 1.0, 1.0), translated(5.0, 3.0, 3.0)])
    assert [d.mean_um for d in result.before_per_push] == pytest.approx([1.0, 3.0], abs=1e-9)
    assert result.before_um == pytest.approx(2.0, abs=1e-9)


def test_fit_objective_with_one_observation_compares_the_last_push() -> None:
    scene = fitting_scene([3.0, 2.0])
    # Observed = the prediction after the last push, 3 um above: 3 (compared with push 1, the
    # shape 2 um off along the axis would give a different, larger-than-3 value).
    result = before_fit(scene, [translated(5.0, 3.0, 3.0)])
    assert len(result.before_per_push) == 1
    assert result.before_um == pytest.approx(3.0, abs=1e-9)


def test_fit_objective_weights_robots_by_length() -> None:
    # a 1 um off (50 um long), b 4 um off (100 um): (50 * 1 + 100 * 4) / 150 = 3 (unweighted 2.5).
    scene = fitting_scene([3.0])
    result = before_fit(scene, [translated(3.0, 1.0, 4.0)])
    assert result.before_um == pytest.approx(3.0, abs=1e-9)
    # The fitter's objective is the mean only: the max (4) does not enter it.
    assert result.before_per_push[0].max_um == pytest.approx(4.0, abs=1e-9)


def test_fit_never_reports_worse_than_the_scenes_own_parameters() -> None:
    # The scene's own parameters predict the observation exactly: the fit is exact too.
    scene = fitting_scene([3.0])
    result = before_fit(scene, [translated(3.0, 0.0, 0.0)])
    assert result.before_um == pytest.approx(0.0, abs=1e-9)
    assert result.best.distance_um <= result.before_um + 1e-12


def test_planner_progress_counts_every_model_run_against_a_budget() -> None:
    scene = scene_from_dict(planning_scene())
    calls: list[tuple[int, int]] = []
    result = plan(
        scene,
        {"a": np.array([[0.0, 2.0], [L, 2.0]])},
        PlanOptions(driven=(Driven("driven", 10),), waypoints=2, evaluations=0, engine="plain"),
        progress=lambda count, budget, best: calls.append((count, budget)),
    )
    counts = [c for c, _ in calls]
    assert counts == list(range(1, len(calls) + 1)) and counts[-1] == result.evaluations
    budgets = {b for _, b in calls}
    assert len(budgets) == 1 and budgets.pop() >= result.evaluations  # a progress bar never passes 100 %


@pytest.mark.parametrize(
    ("region", "x"), [((-100.0, -300.0, 40.0, 0.0), 40.0), ((60.0, -300.0, 100.0, 0.0), 60.0)]
)
def test_planned_waypoints_are_clipped_to_both_sides_of_the_region(region, x) -> None:
    # The driven point starts at (50, -200); every first guess keeps it there, so a region
    # that ends at x = 40 (or starts at x = 60) moves every waypoint onto its edge.
    scene = scene_from_dict(planning_scene())
    result = plan(
        scene,
        {"a": np.array([[0.0, 2.0], [L, 2.0]])},
        PlanOptions(
            driven=(Driven("driven", 10),), waypoints=2, region=region, evaluations=0, engine="plain"
        ),
    )
    path = np.array(result.scene.pushes[0].stress[0].path_um)
    assert np.array_equal(path, [[x, -200.0], [x, -200.0]])
