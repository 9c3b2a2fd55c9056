"""The scene file format: what is accepted, what is rejected and how, round trips, resampling."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from sim_core.errors import InputError
from sim_core.files.scene import load_scene, save_scene
from sim_core.model.chain import ChainState, resample_polyline
from sim_core.model.params import ModelParams, material_alpha
from sim_core.model.push import PushRun
from sim_core.model.runner import run_scene
from tests.builders import scene_dict
from tests.conftest import ROOT, SCENES

# Copied from issue 2 exactly as written there.
ISSUE_EXAMPLE = """\
{"format": "mfcr-scene", "version": 1,
 "model": {"reading": "follow", "rest_length_um": 5.0, "alpha": 0.5, "threshold": 0.05,
           "substeps": 10, "dt_s": 0.1, "speed_um_per_s": 25.0,
           "max_steps": 100000, "tolerance_um": 1e-9},
 "robots": [{"name": "robot", "polyline_um": [[10, 10], [150, 10]], "pinned": []}],
 "pushes": [{"stress": [{"robot": "robot", "index": 28, "path_um": [[150, 60]]}]},
            {"stress": [{"robot": "robot", "near_um": [80, 10], "path_um": [[80, 30], [90, 40]]}]}]}
"""


def write(tmp_path, data, name="scene.json"):
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else json.dumps(data), encoding="utf-8")
    return path


def example():
    return json.loads(ISSUE_EXAMPLE)


def test_issue_example_is_accepted_as_written(tmp_path):
    scene = load_scene(write(tmp_path, ISSUE_EXAMPLE))
    # every value shown is the default, except the reading: the example names follow, the default is net
    assert scene.params == ModelParams(reading="follow")
    assert [r.name for r in scene.robots] == ["robot"]
    assert scene.robots[0].polyline_um == ((10.0, 10.0), (150.0, 10.0))
    first, second = scene.pushes
    assert first.stress[0].index == 28 and first.stress[0].path_um == ((150.0, 60.0),)
    assert second.stress[0].near_um == (80.0, 10.0)
    assert second.stress[0].path_um == ((80.0, 30.0), (90.0, 40.0))
    result = run_scene(scene)
    assert result.converged
    assert tuple(result.pushes[0].final[28]) == (150.0, 60.0)
    assert tuple(result.pushes[1].final[result.pushes[1].stress[0]]) == (90.0, 40.0)


def test_every_model_field_is_optional(tmp_path):
    data = example()
    del data["model"]
    assert load_scene(write(tmp_path, data)).params == ModelParams()
    data["model"] = {}
    assert load_scene(write(tmp_path, data)).params == ModelParams()


def _set(data, keys, value):
    target = data
    for k in keys[:-1]:
        target = target[k]
    if value is _DELETE:
        del target[keys[-1]]
    else:
        target[keys[-1]] = value


_DELETE = object()
MAT = ("model", "material")
REJECTIONS = [
    # (case id, path of keys to change, new value, field the message must name)
    ("unknown-top", ("colour",), "red", "colour"),
    ("unknown-model", ("model", "speed"), 3.0, "model.speed"),
    ("unknown-robot", ("robots", 0, "mass"), 1.0, "robots[0].mass"),
    ("unknown-push", ("pushes", 0, "when"), 1, "pushes[0].when"),
    ("unknown-stress", ("pushes", 0, "stress", 0, "force"), 1, "pushes[0].stress[0].force"),
    ("format", ("format",), "mfcr", "format"),
    ("format-missing", ("format",), _DELETE, "format"),
    ("version", ("version",), 2, "version"),
    ("version-string", ("version",), "1", "version"),
    ("reading", ("model", "reading"), "both", "model.reading"),
    ("type-alpha", ("model", "alpha"), "0.5", "model.alpha"),
    ("type-bool", ("model", "rest_length_um"), True, "model.rest_length_um"),
    ("type-substeps", ("model", "substeps"), 2.5, "model.substeps"),
    ("type-polyline", ("robots", 0, "polyline_um"), "line", "robots[0].polyline_um"),
    ("type-point", ("robots", 0, "polyline_um", 1), [150], "robots[0].polyline_um[1]"),
    ("type-robots", ("robots",), {}, "robots"),
    ("type-pushes", ("pushes",), {}, "pushes"),
    ("type-name", ("robots", 0, "name"), 7, "robots[0].name"),
    ("rest-zero", ("model", "rest_length_um"), 0, "model.rest_length_um"),
    ("rest-negative", ("model", "rest_length_um"), -5, "model.rest_length_um"),
    ("dt-zero", ("model", "dt_s"), 0.0, "model.dt_s"),
    ("speed-zero", ("model", "speed_um_per_s"), 0, "model.speed_um_per_s"),
    ("threshold-negative", ("model", "threshold"), -0.01, "model.threshold"),
    ("max-steps-zero", ("model", "max_steps"), 0, "model.max_steps"),
    ("view-span-zero", ("view",), {"span_um": 0}, "view.span_um"),
    ("alpha-zero", ("model", "alpha"), 0, "model.alpha"),
    ("alpha-above-one", ("model", "alpha"), 1.5, "model.alpha"),
    ("alpha-negative", ("model", "alpha"), -0.1, "model.alpha"),
    ("robot-one-point", ("robots", 0, "polyline_um"), [[10, 10]], "robots[0].polyline_um"),
    ("robot-zero-length", ("robots", 0, "polyline_um"), [[10, 10], [10, 10]], "robots[0].polyline_um"),
    (
        "robot-duplicate-name",
        ("robots", 1),
        {"name": "robot", "polyline_um": [[0, 0], [9, 0]]},
        "robots[1].name",
    ),
    ("pinned-out-of-range", ("robots", 0, "pinned"), [29], "robots[0].pinned[0]"),
    ("push-missing-robot", ("pushes", 0, "stress", 0, "robot"), "arm", "pushes[0].stress[0].robot"),
    ("index-out-of-range", ("pushes", 0, "stress", 0, "index"), 29, "pushes[0].stress[0].index"),
    ("index-negative", ("pushes", 0, "stress", 0, "index"), -1, "pushes[0].stress[0].index"),
    ("index-and-near", ("pushes", 0, "stress", 0, "near_um"), [1, 1], "pushes[0].stress[0]"),
    ("path-empty", ("pushes", 0, "stress", 0, "path_um"), [], "pushes[0].stress[0].path_um"),
    ("stress-pinned", ("robots", 0, "pinned"), [28], "pushes[0].stress[0].index"),
    ("path-steps-length", ("pushes", 0, "stress", 0, "path_steps"), [0, 1], "pushes[0].stress[0].path_steps"),
    (
        "path-steps-decreasing",
        ("pushes", 1, "stress", 0, "path_steps"),
        [5, 2],
        "pushes[1].stress[0].path_steps",
    ),
    (
        "pins-missing-robot",
        ("pushes", 0, "pins"),
        [{"robot": "arm", "pinned": []}],
        "pushes[0].pins[0].robot",
    ),
    ("material-incomplete", MAT, {"youngs_modulus_pa": 1.0}, "model.material.poisson_ratio"),
    (
        "material-and-alpha",
        ("model", "material_with_alpha"),
        {"youngs_modulus_pa": 1.0, "poisson_ratio": 0.3, "density_kg_per_m3": 1.0, "area_um2": 1.0},
        "model.material",
    ),
    (
        "material-area-zero",
        MAT,
        {"youngs_modulus_pa": 1.0, "poisson_ratio": 0.3, "density_kg_per_m3": 1.0, "area_um2": 0},
        "model.material.area_um2",
    ),
    # Upper bounds: a mistyped huge number must not overflow, exhaust memory or never end.
    ("huge-coordinate", ("robots", 0, "polyline_um", 1, 0), 1e300, "robots[0].polyline_um[1][0]"),
    ("huge-near", ("pushes", 1, "stress", 0, "near_um", 0), 1e308, "pushes[1].stress[0].near_um[0]"),
    ("huge-path", ("pushes", 0, "stress", 0, "path_um", 0, 1), -2e9, "pushes[0].stress[0].path_um[0][1]"),
    ("too-many-points", ("model", "rest_length_um"), 1e-6, "robots[0].polyline_um"),
    ("huge-substeps", ("model", "substeps"), 10**12, "model.substeps"),
    ("huge-max-steps", ("model", "max_steps"), 10**20, "model.max_steps"),
    ("huge-threshold", ("model", "threshold"), 1e300, "model.threshold"),
    ("huge-speed", ("model", "speed_um_per_s"), 1e300, "model.speed_um_per_s"),
    ("tiny-view-span", ("view",), {"span_um": 1e-300}, "view.span_um"),
]


@pytest.mark.parametrize(
    ("keys", "value", "field"), [r[1:] for r in REJECTIONS], ids=[r[0] for r in REJECTIONS]
)
def test_bad_scene_is_rejected_naming_file_and_field(tmp_path, keys, value, field):
    data = example()
    if keys[:2] == ("robots", 1):
        data["robots"].append(None)
    if keys == MAT:  # the material route replaces alpha
        del data["model"]["alpha"]
    if keys[-1] == "material_with_alpha":
        keys = MAT
    _set(data, keys, value)
    path = write(tmp_path, data)
    with pytest.raises(InputError) as err:
        load_scene(path)
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: {field}:"), message


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [
        ('"alpha": 0.5', '"alpha": NaN', "model.alpha"),
        ('"alpha": 0.5', '"alpha": Infinity', "model.alpha"),
        ('"alpha": 0.5', '"alpha": 1e400', "model.alpha"),
        ('"threshold": 0.05', '"threshold": -Infinity', "model.threshold"),
        ("[[150, 60]]", "[[150, NaN]]", "pushes[0].stress[0].path_um[0][1]"),
    ],
    ids=["nan", "infinity", "overflow", "minus-infinity", "nan-in-path"],
)
def test_non_finite_numbers_are_rejected_naming_the_field(tmp_path, old, new, field):
    assert old in ISSUE_EXAMPLE
    path = write(tmp_path, ISSUE_EXAMPLE.replace(old, new))
    with pytest.raises(InputError) as err:
        load_scene(path)
    assert str(err.value).startswith(f"{path}: {field}: expected a finite number"), str(err.value)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (ISSUE_EXAMPLE[:-40], "line"),
        (ISSUE_EXAMPLE.replace('"alpha": 0.5', '"alpha": 0.5, "alpha": 0.4'), "duplicate key 'alpha'"),
        ("", "line 1"),
        ("[1, 2]", "expected an object"),
        (ISSUE_EXAMPLE.replace('"substeps": 10', '"substeps": 1' + "0" * 5000), "too long to read"),
    ],
    ids=["truncated", "duplicate-key", "empty", "not-an-object", "5000-digit-integer"],
)
def test_unreadable_json_is_rejected_on_one_line(tmp_path, text, expected):
    path = write(tmp_path, text)
    with pytest.raises(InputError) as err:
        load_scene(path)
    message = str(err.value)
    assert "\n" not in message and message.startswith(f"{path}: ") and expected in message, message


def test_missing_file_and_folder_are_input_errors(tmp_path):
    for path in (tmp_path / "nope.json", tmp_path):
        with pytest.raises(InputError) as err:
            load_scene(path)
        assert str(err.value).startswith(str(path))


def test_material_route_out_of_range_states_the_computed_alpha(tmp_path):
    material = {
        "youngs_modulus_pa": 60e9,
        "poisson_ratio": 0.3,
        "density_kg_per_m3": 1000.0,
        "area_um2": 100.0,
    }
    data = example()
    del data["model"]["alpha"]
    data["model"]["material"] = material
    path = write(tmp_path, data)
    with pytest.raises(InputError) as err:
        load_scene(path)
    alpha = material_alpha(60e9, 0.3, 1000.0, 100.0, 5.0, 0.1)
    assert alpha > 1
    message = str(err.value)
    assert message.startswith(f"{path}: model.material:") and f"alpha = {alpha:.6g}" in message, message


def test_material_route_in_range_gives_the_papers_alpha(tmp_path):
    # k = E / (2 (1 + nu)) = 1e-10 Pa / 2.6; c = k / (A L rho); alpha = c dt^2 / 2, A and L in m.
    material = {
        "youngs_modulus_pa": 1e-10,
        "poisson_ratio": 0.3,
        "density_kg_per_m3": 1000.0,
        "area_um2": 100.0,
    }
    data = example()
    del data["model"]["alpha"]
    data["model"]["material"] = material
    scene = load_scene(write(tmp_path, data))
    expected = (1e-10 / 2.6) / (100e-12 * 5e-6 * 1000.0) * 0.1**2 / 2
    assert scene.params.alpha == pytest.approx(expected, rel=1e-12)
    assert 0 < scene.params.alpha <= 1
    assert scene.material == material


def _rich_scene_dict():
    """A scene using every optional field: material, view, pins, labels, recorded drag."""
    return scene_dict(
        [
            {"name": "a", "polyline_um": [[0, 0], [30, 0], [30, 21.5]], "pinned": [0]},
            {"name": "b", "polyline_um": [[0, 40], [50, 40]]},
        ],
        [
            {
                "label": "recorded drag",
                "pins": [{"robot": "a", "pinned": [0, 1]}],
                "stress": [{"robot": "a", "index": 5, "path_um": [[35, 5], [40, 10]], "path_steps": [0, 3]}],
                "release_step": 6,
            },
            {
                "stress": [
                    {"robot": "b", "near_um": [50, 40], "path_um": [[55, 45]]},
                    {"robot": "a", "index": 3, "path_um": [[10, -5]]},
                ]
            },
        ],
        name="rich",
        model={
            "reading": "two-sided",
            "rest_length_um": 4.0,
            "threshold": 0.1,
            "substeps": 7,
            "dt_s": 0.05,
            "speed_um_per_s": 12.5,
            "max_steps": 500,
            "tolerance_um": 1e-7,
            "material": {
                "youngs_modulus_pa": 1e-10,
                "poisson_ratio": 0.3,
                "density_kg_per_m3": 1000.0,
                "area_um2": 100.0,
            },
        },
        description="every optional field",
        view={"center_um": [25, 20], "span_um": 120},
    )


@pytest.mark.parametrize(
    "source", [*sorted(SCENES.glob("*.json")), "rich"], ids=lambda p: getattr(p, "stem", p)
)
def test_save_then_load_gives_an_equal_scene(tmp_path, source):
    scene = load_scene(write(tmp_path, _rich_scene_dict(), "rich.json") if source == "rich" else source)
    out = tmp_path / "saved.json"
    save_scene(scene, out)
    again = load_scene(out)
    assert again == scene
    assert again.source == str(out)
    # And the saved scene predicts the same shapes, bit for bit.
    a, b = run_scene(scene), run_scene(again)
    assert all(p.final.tobytes() == q.final.tobytes() for p, q in zip(a.pushes, b.pushes))
    assert not list(tmp_path.glob("*.tmp*")), "no temporary file is left behind"


def test_rich_scene_fields_reach_the_engine(tmp_path):
    scene = load_scene(write(tmp_path, _rich_scene_dict()))
    first = scene.pushes[0]
    assert first.label == "recorded drag" and first.release_step == 6
    assert first.pins == (("a", (0, 1)),)
    assert first.stress[0].path_steps == (0, 3)
    assert scene.view == {"center_um": [25.0, 20.0], "span_um": 120.0}
    state = scene.initial_state()
    assert state.pinned.tolist().count(True) == 1
    result = run_scene(scene)
    assert result.pushes[0].steps > 6  # not released before the recorded release step
    start, final = result.pushes[0].start, result.pushes[0].final
    assert np.array_equal(start[:2], final[:2])  # pins of push 0: points 0 and 1 of robot a


def test_resampling_keeps_a_shorter_last_spring():
    points, rest = resample_polyline([(0, 0), (12, 0)], 5.0)
    assert points.tolist() == [[0, 0], [5, 0], [10, 0], [12, 0]]
    assert rest.tolist() == [5.0, 5.0, 2.0]
    # Resampling follows the arc through corners; zero-length segments are skipped.
    points, rest = resample_polyline([(0, 0), (3, 0), (3, 0), (3, 4)], 5.0)
    assert points.tolist() == [[0, 0], [3, 2], [3, 4]] and rest.tolist() == [5.0, 2.0]
    # Float noise at the end does not create a near-zero spring.
    points, rest = resample_polyline([(0, 0), (10 + 1e-9, 0)], 5.0)
    assert len(points) == 3 and rest.tolist() == [5.0, 5.0]
    assert points[-1].tolist() == [10 + 1e-9, 0.0]  # the robot's end stays exactly where it was given


@pytest.mark.slow  # a long relaxation
def test_shorter_last_spring_relaxes_to_its_own_rest_length():
    state = ChainState.from_polylines([("r", [(0, 0), (12, 0)], [])], 5.0)
    assert state.rest_um[2] == 2.0
    push = PushRun(state, ModelParams(), [0])
    push.add_waypoint(0, (-20.0, 0.0))
    result = push.run()
    assert result.reason == "within_threshold"
    last = float(np.hypot(*(state.positions[3] - state.positions[2])))
    assert 2.0 <= last <= 2.0 * 1.05  # pulled to its own 2 um, not to 5 um
    assert state.positions[3, 0] < 12.0 - 19.0  # and it was pulled: the end followed the 20 um drag


def _replay(args, tmp_path):
    env = dict(os.environ, SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy")
    return subprocess.run(
        [sys.executable, str(ROOT / "main.py"), "replay", *args, "--out", str(tmp_path / "out")],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
        cwd=tmp_path,
    )


def test_cli_replay_of_a_bad_scene_exits_2_with_one_line(tmp_path):
    data = example()
    data["model"]["alpha"] = 1.5
    path = write(tmp_path, data)
    proc = _replay([str(path)], tmp_path)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "model.alpha" in lines[0], proc.stderr
    assert str(path) in lines[0]
    assert "Traceback" not in proc.stderr


def test_cli_replay_of_the_issue_example_succeeds(tmp_path):
    proc = _replay([str(write(tmp_path, ISSUE_EXAMPLE))], tmp_path)
    assert proc.returncode == 0, proc.stderr


def test_scene_file_cannot_run_code(tmp_path):
    # A pickle or a Python expression is not JSON: rejected as such, never evaluated.
    marker = tmp_path / "ran"
    path = write(tmp_path, f"__import__('pathlib').Path({str(marker)!r}).touch()")
    with pytest.raises(InputError):
        load_scene(path)
    path.write_bytes(b"\x80\x04\x95" + bytes(range(256)))
    with pytest.raises(InputError):
        load_scene(path)
    assert not marker.exists()
