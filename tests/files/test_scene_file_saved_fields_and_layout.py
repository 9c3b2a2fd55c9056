"""What a saved scene file holds: the fields written, the ones left out, and its layout.

The expected dicts are written out by hand from docs/scene-format.md: optional
fields appear only when they carry something, so that a saved file reads like one
a user would write.
"""

from __future__ import annotations

import json

from sim_core.files.scene import save_scene, scene_from_dict, scene_to_json
from sim_core.model.params import ModelParams
from sim_core.model.specs import PushSpec, RobotSpec, Scene, StressSpec
from sim_core.rod.params import rod_from_dict
from tests.builders import scene_dict

DEFAULT_MODEL = {
    "reading": "net",
    "rest_length_um": 5.0,
    "alpha": 0.5,
    "threshold": 0.05,
    "substeps": 10,
    "dt_s": 0.1,
    "speed_um_per_s": ModelParams().speed_um_per_s,
    "max_steps": 100_000,
    "tolerance_um": 1e-9,
}
ROBOT = RobotSpec("r", ((0.0, 0.0), (20.0, 0.0)), (0,))


def test_a_plain_scene_writes_only_the_required_and_given_fields() -> None:
    scene = Scene(params=ModelParams(), robots=(ROBOT,), name="plain")
    assert scene.to_dict() == {
        "format": "mfcr-scene",
        "version": 1,
        "name": "plain",
        "model": DEFAULT_MODEL,
        "robots": [{"name": "r", "polyline_um": [[0.0, 0.0], [20.0, 0.0]], "pinned": [0]}],
        "pushes": [],
    }


def test_every_optional_field_is_written_when_set() -> None:
    drag = PushSpec(
        stress=(
            StressSpec("r", ((5.0, 5.0), (6.0, 6.0)), index=2, path_steps=(0, 4)),
            StressSpec("r", ((1.0, 1.0),), near_um=(9.0, 0.0)),
        ),
        release_step=7,
        pins=(("r", (0, 1)),),
        label="drag",
    )
    scene = Scene(
        params=ModelParams(),
        robots=(ROBOT,),
        pushes=(drag,),
        name="full",
        description="all of it",
        view={"center_um": [1.0, 2.0], "span_um": 30.0},
        image={"path": "m.png", "um_per_px": 0.5, "origin_um": [0.0, 0.0]},
    )
    out = scene.to_dict()
    assert list(out) == [
        "format",
        "version",
        "name",
        "description",
        "model",
        "robots",
        "pushes",
        "view",
        "image",
    ]
    assert out["description"] == "all of it"
    assert out["pushes"] == [
        {
            "label": "drag",
            "pins": [{"robot": "r", "pinned": [0, 1]}],
            "stress": [
                {"robot": "r", "index": 2, "path_um": [[5.0, 5.0], [6.0, 6.0]], "path_steps": [0, 4]},
                {"robot": "r", "near_um": [9.0, 0.0], "path_um": [[1.0, 1.0]]},
            ],
            "release_step": 7,
        }
    ]
    assert out["view"] == {"center_um": [1.0, 2.0], "span_um": 30.0}
    assert out["image"] == {"path": "m.png", "um_per_px": 0.5, "origin_um": [0.0, 0.0]}
    assert scene_from_dict(json.loads(scene_to_json(scene))) == scene


def test_a_push_without_label_pins_or_release_writes_only_its_stress() -> None:
    plain = PushSpec(stress=(StressSpec("r", ((1.0, 1.0),), index=0),))
    scene = Scene(params=ModelParams(), robots=(RobotSpec("r", ((0.0, 0.0), (20.0, 0.0))),), pushes=(plain,))
    assert scene.to_dict()["pushes"] == [{"stress": [{"robot": "r", "index": 0, "path_um": [[1.0, 1.0]]}]}]


def test_index_zero_is_written_as_an_index() -> None:
    # 0 is a valid index, not "no index": it must not turn into a near_um
    scene = Scene(
        params=ModelParams(),
        robots=(RobotSpec("r", ((0.0, 0.0), (20.0, 0.0))),),
        pushes=(PushSpec(stress=(StressSpec("r", ((1.0, 1.0),), index=0, path_steps=(0,)),)),),
    )
    assert scene.to_dict()["pushes"][0]["stress"][0] == {
        "robot": "r",
        "index": 0,
        "path_um": [[1.0, 1.0]],
        "path_steps": [0],
    }


def test_a_material_scene_writes_the_material_instead_of_alpha() -> None:
    material = {
        "youngs_modulus_pa": 2.6e-11,
        "poisson_ratio": 0.3,
        "density_kg_per_m3": 1000.0,
        "area_um2": 100.0,
    }
    data = scene_dict([{"polyline_um": [[0, 0], [20, 0]]}], pushes=None, model={"material": material})
    model = scene_from_dict(data).to_dict()["model"]
    assert "alpha" not in model and model["material"] == material
    assert set(model) == (set(DEFAULT_MODEL) - {"alpha"}) | {"material"}


def test_a_rod_scene_writes_its_rod_block_and_keeps_it_only_under_the_rod_reading() -> None:
    block = {"bending_stiffness_nN_um2": 2.0}
    data = scene_dict(
        [{"polyline_um": [[0, 0], [20, 0]]}],
        pushes=None,
        model={"reading": "rod", "rod": block},
    )
    scene = scene_from_dict(data)
    saved = json.loads(scene_to_json(scene))
    assert saved["model"]["reading"] == "rod" and saved["model"]["rod"] == scene.rod.to_dict()
    assert scene_from_dict(saved) == scene
    assert scene.with_params(scene.params.with_changes(max_steps=5)).rod == scene.rod
    follow = scene.with_params(scene.params.with_changes(reading="follow"))
    assert follow.rod is None and "rod" not in follow.to_dict()["model"]


def test_with_rod_switches_to_the_rod_reading_and_drops_the_material() -> None:
    material = {
        "youngs_modulus_pa": 2.6e-11,
        "poisson_ratio": 0.3,
        "density_kg_per_m3": 1000.0,
        "area_um2": 100.0,
    }
    scene = scene_from_dict(
        scene_dict(
            [{"polyline_um": [[0, 0], [20, 0]]}],
            pushes=None,
            model={"material": material, "threshold": 0.1},
        )
    )
    rod = rod_from_dict({"bending_stiffness_nN_um2": 3.0})
    changed = scene.with_rod(rod)
    assert changed.rod == rod and changed.material is None
    assert changed.params == scene.params.with_changes(reading="rod")
    assert scene.with_params(scene.params).material is None  # new parameters: the material route is gone


def test_large_scenes_are_written_compact_and_others_indented() -> None:
    # 9_999 polyline points + 1 waypoint = 10_000 points: still indented; one more point: one line.
    def scene(n_points: int) -> Scene:
        poly = tuple((float(i), 0.0) for i in range(n_points))
        push = PushSpec(stress=(StressSpec("r", ((1.0, 1.0),), index=1),))
        return Scene(params=ModelParams(), robots=(RobotSpec("r", poly),), pushes=(push,))

    at_limit = scene_to_json(scene(9_999))
    assert at_limit.startswith('{\n  "format": "mfcr-scene",') and at_limit.endswith("\n}\n")
    above = scene_to_json(scene(10_000))
    assert above.startswith('{"format":"mfcr-scene","version":1,') and above.count("\n") == 1
    assert above.endswith("}\n")
    assert json.loads(above) == json.loads(at_limit) | {"robots": json.loads(above)["robots"]}


def test_the_waypoints_count_toward_the_compact_limit() -> None:
    # 2 polyline points + 9_999 waypoints = 10_001 > 10_000: compact
    path = tuple((float(i), 1.0) for i in range(9_999))
    push = PushSpec(stress=(StressSpec("r", path, index=1),))
    scene = Scene(params=ModelParams(), robots=(ROBOT,), pushes=(push,))
    assert scene_to_json(scene).count("\n") == 1
    fewer = Scene(
        params=ModelParams(),
        robots=(ROBOT,),
        pushes=(PushSpec(stress=(StressSpec("r", path[:-1], index=1),)),),
    )
    assert scene_to_json(fewer).count("\n") > 1


def test_save_scene_writes_the_json_text(tmp_path) -> None:
    scene = Scene(params=ModelParams(), robots=(ROBOT,), name="saved")
    target = tmp_path / "s.json"
    save_scene(scene, target)
    assert target.read_text(encoding="utf-8") == scene_to_json(scene)
    assert scene_to_json(scene) == json.dumps(scene.to_dict(), indent=2) + "\n"
    assert [p.name for p in tmp_path.iterdir()] == ["s.json"]


def test_initial_state_resamples_at_the_rest_length_and_pins() -> None:
    scene = Scene(
        params=ModelParams(rest_length_um=4.0), robots=(RobotSpec("r", ((0.0, 0.0), (10.0, 0.0)), (1,)),)
    )
    state = scene.initial_state()
    assert state.positions.tolist() == [[0.0, 0.0], [4.0, 0.0], [8.0, 0.0], [10.0, 0.0]]
    assert state.pinned.tolist() == [False, True, False, False]
