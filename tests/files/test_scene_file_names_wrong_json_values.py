"""Scene files in process: what a wrong JSON value is called in the message, and the scene's copies."""

from __future__ import annotations

import copy
import json

import pytest

from sim_core.files.scene import scene_from_dict, scene_to_json
from tests.builders import message as refusal
from tests.builders import scene_dict

BASE = scene_dict(
    [
        {"name": "r", "polyline_um": [[0, 0], [10, 0]]},
        {"name": "s", "polyline_um": [[0, 9], [10, 9]]},
    ],
    name="k",
    model={},
)


def message(change) -> str:
    data = copy.deepcopy(BASE)
    change(data)
    return refusal(scene_from_dict, data)


@pytest.mark.parametrize(
    ("value", "called"),
    [
        (True, "a boolean (true)"),
        (False, "a boolean (false)"),
        (None, "null"),
        ("x" * 40, f"a string ({'x' * 30!r})"),
        ({}, "an object"),
        ([1], "a list of 1"),
    ],
)
def test_a_wrong_value_is_named_by_its_json_kind(value, called) -> None:
    assert message(lambda d: d["model"].__setitem__("alpha", value)) == (
        f"<scene>: model.alpha: expected a number, got {called}"
    )


def test_a_stress_point_on_an_unknown_robot_lists_the_robots() -> None:
    def push_on(robot):
        return lambda d: d.__setitem__(
            "pushes", [{"stress": [{"robot": robot, "index": 0, "path_um": [[1, 1]]}]}]
        )

    assert message(push_on("q")) == (
        "<scene>: pushes[0].stress[0].robot: expected the name of a robot of this scene (r, s), got 'q'"
    )
    assert message(push_on(5)) == "<scene>: pushes[0].stress[0].robot: expected a string, got int 5"


def test_with_params_and_with_pushes_change_only_that() -> None:
    scene = scene_from_dict(BASE)
    params = scene.params.with_changes(alpha=0.3)
    changed = scene.with_params(params)
    assert changed.params == params and changed.robots == scene.robots and changed.name == scene.name
    assert scene.params.alpha == 0.5  # the original is unchanged
    assert (
        scene_to_json(changed).endswith("}\n") and json.loads(scene_to_json(changed))["model"]["alpha"] == 0.3
    )
