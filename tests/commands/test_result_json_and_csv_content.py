"""What result.json and the CSVs say, written out by hand for a scene whose answer is known.

Two straight robots under follow with alpha = 1 and one sub-step per time
step: every pull restores a spring's rest length exactly, so a robot dragged
along its own axis translates rigidly (tests/model/test_model_rules_against_hand_answers.py derives
it). Push 1 drags robot a (x = 0, 5, 10, 12) by its end from 12 to 15: a ends
at 3, 8, 13, 15. Push 2 drags robot b (x = 0, 5, 10 at y = 50) by its first
point to -3: b ends at -3, 2, 7. Rigid motion moves no spring relative to
another, so there is no threshold point and every point but the stress point
is passive. The files are compared with their whole expected text.
"""

from __future__ import annotations

import json
import math

import pytest

from headless.reports.export import (
    final_csv_text,
    push_csv_text,
    push_file_stem,
    result_json_text,
    result_to_dict,
)
from sim_core.files.scene import scene_from_dict
from sim_core.model.chain import ChainState
from sim_core.model.runner import SceneResult, run_scene
from tests.builders import scene_dict

SCENE = scene_dict(
    [
        {"name": "a", "polyline_um": [[0, 0], [12, 0]]},
        {"name": "b", "polyline_um": [[0, 50], [10, 50]]},
    ],
    [
        {"label": "first", "stress": [{"robot": "a", "index": 3, "path_um": [[15, 0]]}]},
        {"stress": [{"robot": "b", "index": 0, "path_um": [[-3, 50]]}]},
    ],
    name="export",
    model={"reading": "follow", "alpha": 1.0, "substeps": 1, "speed_um_per_s": 30.0},
)
MODEL = {
    "reading": "follow",
    "rest_length_um": 5.0,
    "alpha": 1.0,
    "threshold": 0.05,
    "substeps": 1,
    "dt_s": 0.1,
    "speed_um_per_s": 30.0,
    "max_steps": 100000,
    "tolerance_um": 1e-9,
}
PASSIVE3 = ["passive"] * 3


@pytest.fixture(scope="module")
def result() -> SceneResult:
    return run_scene(scene_from_dict(SCENE), engine="plain")


def test_result_json_by_hand(result: SceneResult) -> None:
    expected = {
        "format": "mfcr-result",
        "version": 1,
        "scene": "export",
        "scene_file": "<scene>",
        "model": MODEL,
        "converged": True,
        "final_um": {
            "a": [[3.0, 0.0], [8.0, 0.0], [13.0, 0.0], [15.0, 0.0]],
            "b": [[-3.0, 50.0], [2.0, 50.0], [7.0, 50.0]],
        },
        "pushes": [
            {
                "label": "first",
                "steps": 1,
                "stationary": True,
                "reason": "within_threshold",
                "stress": [{"robot": "a", "index": 3}],
                "threshold_points": [],
                "roles": {"a": [*PASSIVE3, "stress"], "b": PASSIVE3},
            },
            {
                "label": "",
                "steps": 1,
                "stationary": True,
                "reason": "within_threshold",
                "stress": [{"robot": "b", "index": 0}],  # the robot's own index, not the flat 4
                "threshold_points": [],
                "roles": {"a": [*PASSIVE3, "passive"], "b": ["stress", "passive", "passive"]},
            },
        ],
    }
    text = result_json_text(result)
    assert json.loads(text) == expected
    assert result_to_dict(result) == expected
    # Two-space indent, one trailing newline.
    assert text.startswith('{\n  "format": "mfcr-result",\n  "version": 1,\n') and text.endswith("}\n")


def test_result_json_refuses_a_nan_rather_than_writing_invalid_json(result: SceneResult) -> None:
    s = result.state
    state = ChainState(s.positions.copy(), s.rest_um, s.pinned.copy(), s.robots)
    state.positions[0, 0] = math.nan
    broken = SceneResult(result.scene, result.initial, result.pushes, state)
    with pytest.raises(ValueError):
        result_json_text(broken)


def test_final_csv_by_hand(result: SceneResult) -> None:
    assert final_csv_text(result) == (
        "robot,index,x_um,y_um\n"
        "a,0,3.0,0.0\na,1,8.0,0.0\na,2,13.0,0.0\na,3,15.0,0.0\n"
        "b,0,-3.0,50.0\nb,1,2.0,50.0\nb,2,7.0,50.0\n"
    )


def test_push_csvs_by_hand(result: SceneResult) -> None:
    header = "robot,index,x_um,y_um,displacement_um,role\n"
    assert push_csv_text(result, 0) == header + (
        "a,0,3.0,0.0,3.0,passive\na,1,8.0,0.0,3.0,passive\na,2,13.0,0.0,3.0,passive\n"
        "a,3,15.0,0.0,3.0,stress\n"
        "b,0,0.0,50.0,0.0,passive\nb,1,5.0,50.0,0.0,passive\nb,2,10.0,50.0,0.0,passive\n"
    )
    # Displacement is during this push only: a does not move in push 2.
    assert push_csv_text(result, 1) == header + (
        "a,0,3.0,0.0,0.0,passive\na,1,8.0,0.0,0.0,passive\na,2,13.0,0.0,0.0,passive\n"
        "a,3,15.0,0.0,0.0,passive\n"
        "b,0,-3.0,50.0,3.0,stress\nb,1,2.0,50.0,3.0,passive\nb,2,7.0,50.0,3.0,passive\n"
    )


def test_push_file_names_sort_in_push_order() -> None:
    stems = [push_file_stem(k) for k in (0, 1, 8, 9, 98)]
    assert stems == ["push-01", "push-02", "push-09", "push-10", "push-99"]


def test_run_scene_reports_every_step_and_push_as_it_goes() -> None:
    frames: list[tuple[int, int, list[float]]] = []
    pushes: list[tuple[int, str]] = []
    result = run_scene(
        scene_from_dict(SCENE),
        keep_frames=True,
        on_frame=lambda k, step, pos: frames.append((k, step, pos[:, 0].tolist())),
        on_push=lambda k, push: pushes.append((k, push.reason)),
        engine="plain",
    )
    # One time step per push (see the module docstring), positions as worked out there.
    assert frames == [
        (0, 1, [3.0, 8.0, 13.0, 15.0, 0.0, 5.0, 10.0]),
        (1, 1, [3.0, 8.0, 13.0, 15.0, -3.0, 2.0, 7.0]),
    ]
    assert pushes == [(0, "within_threshold"), (1, "within_threshold")]
    assert [len(p.frames) for p in result.pushes] == [1, 1]
    assert run_scene(scene_from_dict(SCENE), engine="plain").pushes[0].frames is None


def test_a_push_that_cannot_start_names_its_scene_and_push() -> None:
    from sim_core.errors import InputError

    # Two stress points given by position that resolve to the same point when the push starts.
    twice = [{"robot": "b", "near_um": [x, 50], "path_um": [[5, 60]]} for x in (5.0, 5.2)]
    bad = {**SCENE, "pushes": [SCENE["pushes"][0], {"stress": twice}]}
    with pytest.raises(InputError) as info:
        run_scene(scene_from_dict(bad), engine="plain")
    assert str(info.value) == "<scene>: pushes[1].stress: a push needs one or more distinct stress points"
