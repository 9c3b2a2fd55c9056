"""Which points the planner drives: ``--driven ROBOT:INDEX`` as a user types it, and the default.

parse_driven's messages are checked whole (where, the option, what was
expected), each rule at its edge: index -count and count - 1 are accepted,
-count - 1 and count are not. default_driven drives both ends of a robot
whose target is more than 1 % of its length away: a straight 50 um robot
and a parallel copy of its target 0.75 um off is 1.5 % away (driven), 0.25
um off 0.5 % (not driven); the distance of parallel segments of equal span
is their offset at every sample.
"""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.errors import InputError
from sim_core.files.scene import scene_from_dict
from sim_core.studies.plan import Driven, default_driven
from sim_core.studies.plan_setup import parse_driven
from tests.builders import scene_dict

L = 50.0


def scene(robots: list[dict]):
    return scene_from_dict(
        scene_dict(robots, name="driven")
    )


def one_robot():
    # 50 um at the default 5 um rest length: 11 points, 0..10; point 3 pinned.
    return scene([{"name": "arm", "polyline_um": [[0, 0], [L, 0]], "pinned": [3]}])


def two_robots():
    return scene(
        [
            {"name": "a", "polyline_um": [[0, 0], [L, 0]]},
            {"name": "b", "polyline_um": [[0, 100], [L, 100]]},
        ]
    )


def message(values: list[str], sc, where: str = "command line") -> str:
    with pytest.raises(InputError) as info:
        parse_driven(values, sc, where)
    assert info.value.field == "--driven"
    return str(info.value)


def test_indices_from_the_end_and_at_both_edges_are_accepted() -> None:
    sc = one_robot()
    assert parse_driven(["arm:-11", "arm:10"], sc) == (Driven("arm", 0), Driven("arm", 10))
    # A one-robot scene takes a bare index.
    assert parse_driven(["-2"], sc) == (Driven("arm", 9),)


@pytest.mark.parametrize("value", ["arm:11", "arm:-12"])
def test_an_index_off_the_robot_names_its_range(value: str) -> None:
    assert message([value], one_robot()) == (
        f"command line: --driven: robot 'arm' has points 0..10, got {value!r}"
    )


def test_a_bare_index_needs_a_one_robot_scene() -> None:
    assert message(["3"], two_robots(), "plan.json") == (
        "plan.json: --driven: expected ROBOT:INDEX (the scene has several robots), got '3'"
    )


def test_an_unknown_robot_lists_the_scenes_robots() -> None:
    assert message(["c:3"], two_robots()) == (
        "command line: --driven: expected ROBOT:INDEX with a robot of the scene (a, b), got 'c:3'"
    )


def test_an_index_that_is_not_an_integer() -> None:
    assert message(["a:x"], two_robots()) == (
        "command line: --driven: expected ROBOT:INDEX with an integer index, got 'a:x'"
    )


def test_a_pinned_point_cannot_be_driven() -> None:
    assert message(["arm:3"], one_robot()) == (
        "command line: --driven: point 3 of robot 'arm' is pinned; a driven point must be free"
    )
    # -8 is point 3 too: the message names the point, not the spelling.
    assert "point 3 of robot 'arm' is pinned" in message(["arm:-8"], one_robot())


def test_a_point_given_twice_even_spelled_differently() -> None:
    assert message(["a:10", "a:-1"], two_robots()) == "command line: --driven: point 'a:-1' is given twice"


@pytest.mark.parametrize(("offset", "driven"), [(0.75, True), (0.25, False)])
def test_default_driven_takes_both_ends_of_a_robot_over_1_percent_off(offset: float, driven: bool) -> None:
    sc = two_robots()
    targets = {
        "a": np.array([[0.0, offset], [L, offset]]),
        "b": np.array([[0.0, 100.0], [L, 100.0]]),  # on its target: never driven
    }
    assert default_driven(sc, targets) == ((Driven("a", 0), Driven("a", 10)) if driven else ())
