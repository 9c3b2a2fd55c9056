"""Every rejection of the scene loader, as the one line a user reads: file, field, expected value.

Each case changes one field of a small valid scene and states the whole message,
written out by hand from the format's rules (docs/scene-format.md). The base scene's
robot ``r`` is a 20 um line at the default rest length 5 um: points 0..4. Edges are
tested on both sides (the last accepted value and the first refused one).
"""

from __future__ import annotations

import copy
import math

import pytest

from sim_core.errors import InputError
from sim_core.files.scene import scene_from_dict, scene_from_text
from tests.builders import scene_dict

ONE = scene_dict([{"name": "r", "polyline_um": [[0, 0], [20, 0]]}], pushes=None)
TWO = scene_dict(
    [
        {"name": "r", "polyline_um": [[0, 0], [20, 0]]},
        {"name": "s", "polyline_um": [[0, 9], [10, 9]]},
    ],
    pushes=None,
)
MATERIAL = {"youngs_modulus_pa": 1e-10, "poisson_ratio": 0.3, "density_kg_per_m3": 1000.0, "area_um2": 100.0}


def push(**stress):
    """A scene-file push with one stress point (path [[1, 1]] unless given)."""
    return {"stress": [{"path_um": [[1, 1]], **stress}]}


def build(base, **changes):
    data = copy.deepcopy(base)
    for key, value in changes.items():
        target = data
        *parents, last = key.split("__")
        for k in parents:
            target = target[int(k)] if k.isdigit() else target[k]
        target[int(last) if last.isdigit() else last] = value
    return data


def rejection(data) -> str:
    with pytest.raises(InputError) as info:
        scene_from_dict(data, "s.json")
    return str(info.value)


CASES = [
    # --- the top level
    ("not-an-object", [], "s.json: expected an object, got a list of 0"),
    (
        "unknown-top-field",
        build(ONE, colour="red"),
        "s.json: colour: unknown field; expected one of "
        "format, version, name, description, model, robots, pushes, view, image",
    ),
    ("format-missing", {"version": 1, "robots": []}, "s.json: format: required field is missing"),
    ("version-missing", {"format": "mfcr-scene", "robots": []}, "s.json: version: required field is missing"),
    ("robots-missing", {"format": "mfcr-scene", "version": 1}, "s.json: robots: required field is missing"),
    ("format-wrong", build(ONE, format="mfcr"), "s.json: format: expected 'mfcr-scene', got 'mfcr'"),
    ("version-2", build(ONE, version=2), "s.json: version: expected 1, got 2"),
    ("version-true", build(ONE, version=True), "s.json: version: expected 1, got True"),
    ("version-string", build(ONE, version="1"), "s.json: version: expected 1, got '1'"),
    ("name-number", build(ONE, name=7), "s.json: name: expected a string, got int 7"),
    ("name-nul", build(ONE, name="a\x00b"), "s.json: name: expected text without NUL characters"),
    (
        "name-surrogate",
        build(ONE, name="a\ud800"),
        "s.json: name: expected text (found a lone UTF-16 surrogate such as \\ud800)",
    ),
    (
        "name-tab",
        build(ONE, name="a\tb"),
        r"s.json: name: expected a name without control characters, got 'a\tb'",
    ),
    (
        "name-char-31",
        build(ONE, name="a\x1f"),
        r"s.json: name: expected a name without control characters, got 'a\x1f'",
    ),
    (
        "name-delete",
        build(ONE, name="a\x7f"),
        r"s.json: name: expected a name without control characters, got 'a\x7f'",
    ),
    (
        "name-c1-last",
        build(ONE, name="a\x9f"),
        r"s.json: name: expected a name without control characters, got 'a\x9f'",
    ),
    (
        "name-201-chars",
        build(ONE, name="n" * 201),
        "s.json: name: expected a name of at most 200 characters, got 201",
    ),
    ("description-number", build(ONE, description=5), "s.json: description: expected a string, got int 5"),
    # --- model
    ("model-list", build(ONE, model=[]), "s.json: model: expected an object, got a list of 0"),
    (
        "model-unknown",
        build(ONE, model={"speed": 3}),
        "s.json: model.speed: unknown field; expected one of reading, rest_length_um, alpha, threshold, "
        "substeps, dt_s, speed_um_per_s, max_steps, tolerance_um, material, rod",
    ),
    (
        "reading-number",
        build(ONE, model={"reading": 5}),
        "s.json: model.reading: expected a string, got int 5",
    ),
    (
        "reading-unknown",
        build(ONE, model={"reading": "both"}),
        "s.json: model.reading: expected one of follow, two-sided, net, rod, got 'both'",
    ),
    (
        "alpha-string",
        build(ONE, model={"alpha": "0.5"}),
        "s.json: model.alpha: expected a number, got a string ('0.5')",
    ),
    (
        "alpha-nan",
        build(ONE, model={"alpha": math.nan}),
        "s.json: model.alpha: expected a finite number, got nan",
    ),
    (
        "alpha-inf",
        build(ONE, model={"alpha": -math.inf}),
        "s.json: model.alpha: expected a finite number, got -inf",
    ),
    ("alpha-zero", build(ONE, model={"alpha": 0}), "s.json: model.alpha: expected a number > 0, got 0"),
    (
        "alpha-negative",
        build(ONE, model={"alpha": -0.5}),
        "s.json: model.alpha: expected a number > 0, got -0.5",
    ),
    (
        "alpha-1001-bit-integer",
        build(ONE, model={"alpha": 2**1000}),
        "s.json: model.alpha: expected a finite number, got an integer of about 302 digits",
    ),
    (
        "rest-zero",
        build(ONE, model={"rest_length_um": 0}),
        "s.json: model.rest_length_um: expected a number > 0, got 0",
    ),
    ("dt-zero", build(ONE, model={"dt_s": 0.0}), "s.json: model.dt_s: expected a number > 0, got 0.0"),
    (
        "speed-negative",
        build(ONE, model={"speed_um_per_s": -1}),
        "s.json: model.speed_um_per_s: expected a number > 0, got -1",
    ),
    (
        "threshold-negative",
        build(ONE, model={"threshold": -0.01}),
        "s.json: model.threshold: expected a number >= 0, got -0.01",
    ),
    (
        "tolerance-negative",
        build(ONE, model={"tolerance_um": -1}),
        "s.json: model.tolerance_um: expected a number >= 0, got -1",
    ),
    (
        "substeps-float",
        build(ONE, model={"substeps": 2.5}),
        "s.json: model.substeps: expected an integer, got float 2.5",
    ),
    (
        "substeps-bool",
        build(ONE, model={"substeps": True}),
        "s.json: model.substeps: expected an integer, got a boolean (true)",
    ),
    (
        "substeps-zero",
        build(ONE, model={"substeps": 0}),
        "s.json: model.substeps: expected an integer >= 1, got 0",
    ),
    (
        "max-steps-negative",
        build(ONE, model={"max_steps": -1}),
        "s.json: model.max_steps: expected an integer >= 1, got -1",
    ),
    (
        "max-steps-zero",
        build(ONE, model={"max_steps": 0}),
        "s.json: model.max_steps: expected an integer >= 1, got 0",
    ),
    (
        "max-steps-2**62",
        build(ONE, model={"max_steps": 2**62}),
        "s.json: model.max_steps: expected an integer below 2**62, got 4611686018427387904",
    ),
    (
        "substeps-above-limit",
        build(ONE, model={"substeps": 100_001}),
        "s.json: model.substeps: expected at most 100000, got 100001",
    ),
    # --- model.material
    (
        "material-and-alpha",
        build(ONE, model={"alpha": 0.5, "material": MATERIAL}),
        "s.json: model.material: give either model.alpha or model.material, not both",
    ),
    (
        "material-not-object",
        build(ONE, model={"material": 1}),
        "s.json: model.material: expected an object, got int 1",
    ),
    (
        "material-unknown",
        build(ONE, model={"material": {**MATERIAL, "colour": 1}}),
        "s.json: model.material.colour: unknown field; expected one of "
        "youngs_modulus_pa, poisson_ratio, density_kg_per_m3, area_um2",
    ),
    (
        "material-incomplete",
        build(ONE, model={"material": {"youngs_modulus_pa": 1.0}}),
        "s.json: model.material.poisson_ratio: required field is missing",
    ),
    (
        "material-modulus-zero",
        build(ONE, model={"material": {**MATERIAL, "youngs_modulus_pa": 0}}),
        "s.json: model.material.youngs_modulus_pa: expected a number > 0, got 0",
    ),
    (
        "material-density-zero",
        build(ONE, model={"material": {**MATERIAL, "density_kg_per_m3": 0}}),
        "s.json: model.material.density_kg_per_m3: expected a number > 0, got 0",
    ),
    (
        "material-area-negative",
        build(ONE, model={"material": {**MATERIAL, "area_um2": -1}}),
        "s.json: model.material.area_um2: expected a number > 0, got -1",
    ),
    (
        "poisson-below-minimum",
        build(ONE, model={"material": {**MATERIAL, "poisson_ratio": -1}}),
        "s.json: model.material.poisson_ratio: expected a number >= -0.999, got -1",
    ),
    (
        # alpha = E/(2(1+nu)) * dt^2 / (2 A l rho) = 2e-15/2 * 0.01 / (2 * 1e-12 * 5e-6 * 1) m: 1 + 1 ulp
        "material-alpha-one-ulp-above-1",
        build(
            ONE,
            model={
                "reading": "follow",
                "material": {
                    **MATERIAL,
                    "youngs_modulus_pa": 2e-15,
                    "poisson_ratio": 0.0,
                    "density_kg_per_m3": 1.0,
                    "area_um2": 1.0,
                },
            },
        ),
        "s.json: model.material: the paper's formula alpha = E/(2(1+nu)) * dt^2 / (2 A l rho) gives "
        "alpha = 1; expected 0 < alpha <= 1 (change dt_s, area or density, or give model.alpha)",
    ),
    (
        # E = 1e-300 Pa over A l rho = 1e-12 m^2 * 5e-6 m * 1e300: alpha underflows to 0
        "material-alpha-zero",
        build(
            ONE,
            model={
                "material": {
                    **MATERIAL,
                    "youngs_modulus_pa": 1e-300,
                    "density_kg_per_m3": 1e300,
                    "area_um2": 1.0,
                }
            },
        ),
        "s.json: model.material: the paper's formula alpha = E/(2(1+nu)) * dt^2 / (2 A l rho) gives "
        "alpha = 0; expected 0 < alpha <= 1 (change dt_s, area or density, or give model.alpha)",
    ),
    (
        # A l rho = 1e-312 m^2 * 5e-6 m * 1e-300 underflows to 0: no ZeroDivisionError traceback
        "material-denominator-underflows",
        build(ONE, model={"material": {**MATERIAL, "density_kg_per_m3": 1e-300, "area_um2": 1e-300}}),
        "s.json: model.material: the paper's formula alpha = E/(2(1+nu)) * dt^2 / (2 A l rho) gives "
        "alpha = inf; expected 0 < alpha <= 1 (change dt_s, area or density, or give model.alpha)",
    ),
    # --- model.rod
    (
        "rod-block-without-rod-reading",
        build(ONE, model={"rod": {"bending_stiffness_nN_um2": 1.0}}),
        "s.json: model.rod: a rod block needs model.reading \"rod\", got 'net' "
        "(remove the block or change the reading)",
    ),
    (
        "rod-reading-without-block",
        build(ONE, model={"reading": "rod"}),
        's.json: model.rod: required with model.reading "rod" (bending stiffness, friction)',
    ),
    (
        "rod-not-object",
        build(ONE, model={"reading": "rod", "rod": 1}),
        "s.json: model.rod: expected an object, got int",
    ),
    (
        "rod-neither-stiffness",
        build(ONE, model={"reading": "rod", "rod": {}}),
        "s.json: model.rod.bending_stiffness_nN_um2: expected exactly one of bending_stiffness_nN_um2 "
        "or youngs_modulus_pa (with cross_section)",
    ),
    # --- robots
    (
        "robots-empty",
        build(ONE, robots=[]),
        "s.json: robots: expected a non-empty list of robots, got a list of 0",
    ),
    (
        "robots-object",
        build(ONE, robots={}),
        "s.json: robots: expected a non-empty list of robots, got an object",
    ),
    ("robot-not-object", build(ONE, robots=[5]), "s.json: robots[0]: expected an object, got int 5"),
    (
        "robot-unknown-field",
        build(ONE, robots__0__mass=1),
        "s.json: robots[0].mass: unknown field; expected one of name, polyline_um, pinned",
    ),
    (
        "robot-no-polyline",
        build(ONE, robots=[{"name": "r"}]),
        "s.json: robots[0].polyline_um: required field is missing",
    ),
    (
        "robot-name-number",
        build(ONE, robots__0__name=7),
        "s.json: robots[0].name: expected a string, got int 7",
    ),
    ("robot-name-empty", build(ONE, robots__0__name=""), "s.json: robots[0].name: expected a non-empty name"),
    (
        "robot-name-twice",
        build(TWO, robots__1__name="r"),
        "s.json: robots[1].name: expected a unique name, 'r' is used twice",
    ),
    (
        "polyline-string",
        build(ONE, robots__0__polyline_um="line"),
        "s.json: robots[0].polyline_um: expected a list of points [[x_um, y_um], ...], got a string ('line')",
    ),
    (
        "polyline-one-point",
        build(ONE, robots__0__polyline_um=[[0, 0]]),
        "s.json: robots[0].polyline_um: expected at least 2 point(s), got 1",
    ),
    (
        "point-short",
        build(ONE, robots__0__polyline_um=[[0, 0], [1]]),
        "s.json: robots[0].polyline_um[1]: expected a point [x_um, y_um], got a list of 1",
    ),
    (
        "point-long",
        build(ONE, robots__0__polyline_um=[[0, 0], [1, 2, 3]]),
        "s.json: robots[0].polyline_um[1]: expected a point [x_um, y_um], got a list of 3",
    ),
    (
        "point-y-bool",
        build(ONE, robots__0__polyline_um=[[0, 0], [1, False]]),
        "s.json: robots[0].polyline_um[1][1]: expected a number, got a boolean (false)",
    ),
    (
        "coordinate-one-ulp-beyond",
        build(ONE, robots__0__polyline_um=[[0, 0], [0, -math.nextafter(1e9, math.inf)]]),
        "s.json: robots[0].polyline_um[1][1]: expected a coordinate within +-1e+09 um, "
        "got -1000000000.0000001",
    ),
    (
        "coordinate-1000-bit-integer",
        build(ONE, robots__0__polyline_um=[[0, 0], [2**999, 0]]),
        "s.json: robots[0].polyline_um[1][0]: expected a coordinate within +-1e+09 um, "
        "got 5.357543035931337e+300",
    ),
    (
        "polyline-zero-length",
        build(ONE, robots__0__polyline_um=[[1, 1], [1, 1]]),
        "s.json: robots[0].polyline_um: expected a polyline at least 5e-06 um long "
        "(a millionth of the rest length)",
    ),
    (
        # 1e7 um / 5 um = 2,000,000 springs: 2,000,001 points, one over the limit
        "polyline-2e6-and-1-points",
        build(ONE, robots__0__polyline_um=[[0, 0], [10_000_000, 0]]),
        "s.json: robots[0].polyline_um: a 1e+07 um robot at rest length 5 um would have 2,000,001 points; "
        "expected at most 2,000,000 (give a larger model.rest_length_um)",
    ),
    (
        # half a rest length over the edge: the end point makes 2,000,001
        "polyline-2e6-points-and-a-half-spring",
        build(ONE, robots__0__polyline_um=[[0, 0], [9_999_997.5, 0]]),
        "s.json: robots[0].polyline_um: a 1e+07 um robot at rest length 5 um would have 2,000,001 points; "
        "expected at most 2,000,000 (give a larger model.rest_length_um)",
    ),
    (
        # 10_000_010 um / 5 um = 2_000_002 rest lengths: 2_000_003 points
        "polyline-too-many-points",
        build(ONE, robots__0__polyline_um=[[0, 0], [10_000_010, 0]]),
        "s.json: robots[0].polyline_um: a 1e+07 um robot at rest length 5 um would have 2,000,003 points; "
        "expected at most 2,000,000 (give a larger model.rest_length_um)",
    ),
    (
        "pinned-number",
        build(ONE, robots__0__pinned=3),
        "s.json: robots[0].pinned: expected a list of point indices, got int 3",
    ),
    (
        "pinned-past-the-end",
        build(ONE, robots__0__pinned=[0, 5]),
        "s.json: robots[0].pinned[1]: expected an index 0..4 (the robot has 5 points), got 5",
    ),
    (
        "pinned-negative",
        build(ONE, robots__0__pinned=[-1]),
        "s.json: robots[0].pinned[0]: expected an integer >= 0, got -1",
    ),
    # --- pushes
    ("pushes-object", build(ONE, pushes={}), "s.json: pushes: expected a list of pushes, got an object"),
    ("push-not-object", build(ONE, pushes=[3]), "s.json: pushes[0]: expected an object, got int 3"),
    (
        "push-unknown-field",
        build(ONE, pushes=[{**push(index=1), "when": 1}]),
        "s.json: pushes[0].when: unknown field; expected one of label, pins, stress, release_step",
    ),
    ("push-no-stress", build(ONE, pushes=[{}]), "s.json: pushes[0].stress: required field is missing"),
    (
        "push-label-number",
        build(ONE, pushes=[{**push(index=1), "label": 2}]),
        "s.json: pushes[0].label: expected a string, got int 2",
    ),
    (
        "pins-object",
        build(ONE, pushes=[{**push(index=1), "pins": {}}]),
        "s.json: pushes[0].pins: expected a list of {robot, pinned} objects, got an object",
    ),
    (
        "pins-entry-unknown",
        build(ONE, pushes=[{**push(index=1), "pins": [{"robot": "r", "pinned": [], "x": 1}]}]),
        "s.json: pushes[0].pins[0].x: unknown field; expected one of robot, pinned",
    ),
    (
        "pins-entry-no-pinned",
        build(ONE, pushes=[{**push(index=1), "pins": [{"robot": "r"}]}]),
        "s.json: pushes[0].pins[0].pinned: required field is missing",
    ),
    (
        "pins-unknown-robot",
        build(TWO, pushes=[{**push(robot="r", index=1), "pins": [{"robot": "q", "pinned": []}]}]),
        "s.json: pushes[0].pins[0].robot: expected the name of a robot of this scene (r, s), got 'q'",
    ),
    (
        "pins-index-past-the-end",
        build(TWO, pushes=[{**push(robot="r", index=1), "pins": [{"robot": "s", "pinned": [3]}]}]),
        "s.json: pushes[0].pins[0].pinned[0]: expected an index 0..2 (the robot has 3 points), got 3",
    ),
    (
        "stress-empty",
        build(ONE, pushes=[{"stress": []}]),
        "s.json: pushes[0].stress: expected a non-empty list of stress points, got a list of 0",
    ),
    (
        "stress-object",
        build(ONE, pushes=[{"stress": {}}]),
        "s.json: pushes[0].stress: expected a non-empty list of stress points, got an object",
    ),
    (
        "stress-unknown-field",
        build(ONE, pushes=[push(index=1, force=1)]),
        "s.json: pushes[0].stress[0].force: unknown field; expected one of "
        "robot, index, near_um, path_um, path_steps",
    ),
    (
        "stress-no-path",
        build(ONE, pushes=[{"stress": [{"index": 1}]}]),
        "s.json: pushes[0].stress[0].path_um: required field is missing",
    ),
    (
        "stress-robot-needed-with-two-robots",
        build(TWO, pushes=[push(index=1)]),
        "s.json: pushes[0].stress[0].robot: required field is missing (the scene has several robots)",
    ),
    (
        "stress-neither-index-nor-near",
        build(ONE, pushes=[push()]),
        "s.json: pushes[0].stress[0]: expected exactly one of index or near_um",
    ),
    (
        "stress-both-index-and-near",
        build(ONE, pushes=[push(index=1, near_um=[1, 1])]),
        "s.json: pushes[0].stress[0]: expected exactly one of index or near_um",
    ),
    (
        "stress-index-past-the-end",
        build(TWO, pushes=[push(robot="s", index=3)]),
        "s.json: pushes[0].stress[0].index: expected an index 0..2 (robot 's' has 3 points), got 3",
    ),
    (
        "stress-index-negative",
        build(ONE, pushes=[push(index=-1)]),
        "s.json: pushes[0].stress[0].index: expected an integer >= 0, got -1",
    ),
    (
        "stress-index-pinned-by-robot",
        build(ONE, robots__0__pinned=[2], pushes=[push(index=2)]),
        "s.json: pushes[0].stress[0].index: point 2 of robot 'r' is pinned; a stress point must be free",
    ),
    (
        "stress-index-pinned-by-this-push",
        build(ONE, pushes=[{**push(index=3), "pins": [{"robot": "r", "pinned": [3]}]}]),
        "s.json: pushes[0].stress[0].index: point 3 of robot 'r' is pinned; a stress point must be free",
    ),
    (
        "stress-index-pinned-by-an-earlier-push",
        build(ONE, pushes=[{**push(index=1), "pins": [{"robot": "r", "pinned": [3]}]}, push(index=3)]),
        "s.json: pushes[1].stress[0].index: point 3 of robot 'r' is pinned; a stress point must be free",
    ),
    (
        "stress-index-twice",
        build(
            ONE, pushes=[{"stress": [{"index": 2, "path_um": [[1, 1]]}, {"index": 2, "path_um": [[2, 2]]}]}]
        ),
        "s.json: pushes[0].stress[1].index: point 2 of robot 'r' is already a stress point of this push",
    ),
    (
        "near-short",
        build(ONE, pushes=[push(near_um=[1])]),
        "s.json: pushes[0].stress[0].near_um: expected a point [x_um, y_um], got a list of 1",
    ),
    (
        "near-every-point-pinned",
        build(ONE, robots__0__pinned=[0, 1, 2, 3, 4], pushes=[push(near_um=[1, 1])]),
        "s.json: pushes[0].stress[0].near_um: every point of robot 'r' is pinned; no free point to push",
    ),
    (
        "path-empty",
        build(ONE, pushes=[{"stress": [{"index": 1, "path_um": []}]}]),
        "s.json: pushes[0].stress[0].path_um: expected at least 1 point(s), got 0",
    ),
    (
        "path-steps-number",
        build(ONE, pushes=[push(index=1, path_steps=3)]),
        "s.json: pushes[0].stress[0].path_steps: expected a list of 1 step numbers, one per waypoint",
    ),
    (
        "path-steps-one-too-many",
        build(ONE, pushes=[push(index=1, path_steps=[0, 1])]),
        "s.json: pushes[0].stress[0].path_steps: expected a list of 1 step numbers, one per waypoint",
    ),
    (
        "path-steps-negative",
        build(ONE, pushes=[push(index=1, path_um=[[1, 1], [2, 2]], path_steps=[0, -1])]),
        "s.json: pushes[0].stress[0].path_steps[1]: expected an integer >= 0, got -1",
    ),
    (
        "path-steps-bool",
        build(ONE, pushes=[push(index=1, path_um=[[1, 1], [2, 2]], path_steps=[0, True])]),
        "s.json: pushes[0].stress[0].path_steps[1]: expected an integer, got a boolean (true)",
    ),
    (
        "path-steps-string",
        build(ONE, pushes=[push(index=1, path_steps=["0"])]),
        "s.json: pushes[0].stress[0].path_steps[0]: expected an integer, got a string ('0')",
    ),
    (
        "path-steps-2**62",
        build(ONE, pushes=[push(index=1, path_steps=[2**62])]),
        "s.json: pushes[0].stress[0].path_steps[0]: expected an integer below 2**62, got 4611686018427387904",
    ),
    (
        "path-steps-decreasing",
        build(ONE, pushes=[push(index=1, path_um=[[1, 1], [2, 2]], path_steps=[5, 4])]),
        "s.json: pushes[0].stress[0].path_steps: expected non-decreasing step numbers",
    ),
    (
        "path-steps-decreasing-slow-path",
        build(ONE, pushes=[push(index=1, path_um=[[1, 1], [2, 2]], path_steps=[5.0, 4])]),
        "s.json: pushes[0].stress[0].path_steps: expected non-decreasing step numbers",
    ),
    (
        "release-step-negative",
        build(ONE, pushes=[{**push(index=1), "release_step": -1}]),
        "s.json: pushes[0].release_step: expected an integer >= 0, got -1",
    ),
    # --- view
    ("view-number", build(ONE, view=1), "s.json: view: expected an object, got int 1"),
    (
        "view-unknown",
        build(ONE, view={"zoom": 2}),
        "s.json: view.zoom: unknown field; expected one of center_um, span_um",
    ),
    (
        "view-center-short",
        build(ONE, view={"center_um": [1]}),
        "s.json: view.center_um: expected a point [x_um, y_um], got a list of 1",
    ),
    ("view-span-zero", build(ONE, view={"span_um": 0}), "s.json: view.span_um: expected a number > 0, got 0"),
    (
        "view-span-below-1e-6",
        build(ONE, view={"span_um": math.nextafter(1e-6, 0)}),
        "s.json: view.span_um: expected 1e-06 .. 2e+09 um, got 9.999999999999997e-07",
    ),
    (
        "view-span-above-2e9",
        build(ONE, view={"span_um": math.nextafter(2e9, math.inf)}),
        "s.json: view.span_um: expected 1e-06 .. 2e+09 um, got 2000000000.0000002",
    ),
    # --- image
    ("image-number", build(ONE, image=1), "s.json: image: expected an object, got int 1"),
    (
        "image-unknown",
        build(ONE, image={"path": "a.png", "um_per_px": 1, "dpi": 3}),
        "s.json: image.dpi: unknown field; expected one of path, um_per_px, origin_um, size_px",
    ),
    ("image-no-path", build(ONE, image={"um_per_px": 1}), "s.json: image.path: required field is missing"),
    (
        "image-no-scale",
        build(ONE, image={"path": "a.png"}),
        "s.json: image.um_per_px: required field is missing",
    ),
    (
        "image-path-number",
        build(ONE, image={"path": 1, "um_per_px": 1}),
        "s.json: image.path: expected a string, got int 1",
    ),
    (
        "image-path-empty",
        build(ONE, image={"path": "", "um_per_px": 1}),
        "s.json: image.path: expected a non-empty file path",
    ),
    (
        "image-scale-zero",
        build(ONE, image={"path": "a.png", "um_per_px": 0}),
        "s.json: image.um_per_px: expected a number > 0, got 0",
    ),
    (
        "image-scale-above-1e9",
        build(ONE, image={"path": "a.png", "um_per_px": math.nextafter(1e9, math.inf)}),
        "s.json: image.um_per_px: expected at most 1e+09 um per px, got 1000000000.0000001",
    ),
    (
        "image-origin-short",
        build(ONE, image={"path": "a.png", "um_per_px": 1, "origin_um": [0]}),
        "s.json: image.origin_um: expected a point [x_um, y_um], got a list of 1",
    ),
    (
        "image-size-one-number",
        build(ONE, image={"path": "a.png", "um_per_px": 1, "size_px": 640}),
        "s.json: image.size_px: expected [width_px, height_px], got int 640",
    ),
    (
        "image-size-three",
        build(ONE, image={"path": "a.png", "um_per_px": 1, "size_px": [1, 2, 3]}),
        "s.json: image.size_px: expected [width_px, height_px], got a list of 3",
    ),
    (
        "image-width-zero",
        build(ONE, image={"path": "a.png", "um_per_px": 1, "size_px": [0, 5]}),
        "s.json: image.size_px[0]: expected an integer >= 1, got 0",
    ),
    (
        "image-height-zero",
        build(ONE, image={"path": "a.png", "um_per_px": 1, "size_px": [5, 0]}),
        "s.json: image.size_px[1]: expected an integer >= 1, got 0",
    ),
]


@pytest.mark.parametrize(("data", "expected"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_each_bad_field_gives_its_one_line(data, expected) -> None:
    assert rejection(data) == expected


ACCEPTED = [
    # The last value each rule lets through.
    ("version-1.0", build(ONE, version=1.0)),
    ("name-200-chars", build(ONE, name="n" * 200)),
    ("name-space-tilde-nbsp", build(ONE, name=" ~\xa0")),
    ("threshold-zero", build(ONE, model={"threshold": 0})),
    ("tolerance-zero", build(ONE, model={"tolerance_um": 0})),
    ("substeps-one", build(ONE, model={"substeps": 1, "max_steps": 1})),
    (
        "poisson-minimum",
        build(ONE, model={"material": {**MATERIAL, "youngs_modulus_pa": 1e-13, "poisson_ratio": -0.999}}),
    ),
    (
        "coordinate-1e9",
        build(ONE, robots__0__polyline_um=[[-1e9, 0], [1e9, 1e9]], model={"rest_length_um": 1e6}),
    ),
    # 1e7 - 5 um at 5 um: 1,999,999 springs, 2,000,000 points (one more spring is refused below)
    ("polyline-2e6-points", build(ONE, robots__0__polyline_um=[[0, 0], [9_999_995, 0]])),
    ("pinned-last-point", build(ONE, robots__0__pinned=[4])),
    ("stress-last-point", build(ONE, pushes=[push(index=4)])),
    ("near-one-point-free", build(ONE, robots__0__pinned=[0, 1, 2, 3], pushes=[push(near_um=[1, 1])])),
    ("same-index-two-pushes", build(ONE, pushes=[push(index=2), push(index=2)])),
    (
        "same-index-two-robots",
        build(
            TWO,
            pushes=[
                {
                    "stress": [
                        {"robot": "r", "index": 1, "path_um": [[1, 1]]},
                        {"robot": "s", "index": 1, "path_um": [[1, 1]]},
                    ]
                }
            ],
        ),
    ),
    ("path-steps-equal", build(ONE, pushes=[push(index=1, path_um=[[1, 1], [2, 2]], path_steps=[3, 3])])),
    ("path-steps-below-2**62", build(ONE, pushes=[push(index=1, path_steps=[2**62 - 1])])),
    ("release-step-below-2**62", build(ONE, pushes=[{**push(index=1), "release_step": 2**62 - 1}])),
    ("view-span-1e-6", build(ONE, view={"span_um": 1e-6})),
    ("view-span-2e9", build(ONE, view={"span_um": 2e9})),
    ("image-scale-1e9", build(ONE, image={"path": "a.png", "um_per_px": 1e9})),
    ("image-size-1x1", build(ONE, image={"path": "a.png", "um_per_px": 1, "size_px": [1, 1]})),
]


@pytest.mark.parametrize("data", [c[1] for c in ACCEPTED], ids=[c[0] for c in ACCEPTED])
def test_the_edge_values_are_accepted(data) -> None:
    scene_from_dict(data, "s.json")


def test_a_stress_point_may_be_a_point_a_later_pin_set_frees() -> None:
    # Robot pins [0]; push 0 pins only [1], so point 0 is free in push 0 and in push 1 (pins carry on).
    data = build(
        ONE,
        robots__0__pinned=[0],
        pushes=[{**push(index=0), "pins": [{"robot": "r", "pinned": [1]}]}, push(index=0)],
    )
    scene = scene_from_dict(data)
    assert scene.pushes[0].pins == (("r", (1,)),)
    assert [p.stress[0].index for p in scene.pushes] == [0, 0]


def test_material_alpha_of_exactly_one_is_accepted() -> None:
    # E/(2(1+nu)) * dt^2 / (2 A l rho) with E one ulp below 2e-15 Pa, nu 0, rho 1, A 1 um^2, l 5 um, dt 0.1 s
    data = build(
        ONE,
        model={
            "reading": "follow",
            "material": {
                "youngs_modulus_pa": 1.9999999999999998e-15,
                "poisson_ratio": 0.0,
                "density_kg_per_m3": 1.0,
                "area_um2": 1.0,
            },
        },
    )
    assert scene_from_dict(data).params.alpha == 1.0


def test_material_alpha_goes_through_the_readings_own_limit() -> None:
    # alpha = 1 passes the material's 0 < alpha <= 1; net allows at most 0.5 and the model's check names alpha
    data = build(
        ONE,
        model={
            "material": {
                "youngs_modulus_pa": 1.9999999999999998e-15,
                "poisson_ratio": 0.0,
                "density_kg_per_m3": 1.0,
                "area_um2": 1.0,
            }
        },
    )
    assert rejection(data).startswith(
        "s.json: model.alpha: expected alpha <= 0.5 under reading net, got 1.0: "
    )


def test_material_alpha_uses_the_scenes_rest_length_and_time_step() -> None:
    # alpha = E/(2(1+nu)) * dt^2 / (2 A l rho), A and l in m: proportional to dt^2 / l.
    material = {**MATERIAL, "youngs_modulus_pa": 2.6e-11}
    expected = (2.6e-11 / 2.6) / (100e-12 * 5e-6 * 1000.0) * 0.1**2 / 2  # 0.1 at the defaults
    base = scene_from_dict(build(ONE, model={"material": material})).params.alpha
    assert base == pytest.approx(expected, rel=1e-12) and expected == pytest.approx(0.1)
    both = scene_from_dict(build(ONE, model={"material": material, "dt_s": 0.2, "rest_length_um": 10.0}))
    assert both.params.alpha == pytest.approx(2 * expected, rel=1e-12)
    dt_only = scene_from_dict(build(ONE, model={"material": material, "dt_s": 0.2}))
    assert dt_only.params.alpha == pytest.approx(4 * expected, rel=1e-12)


def test_defaults_for_names_and_pins() -> None:
    one = scene_from_dict(build(ONE, robots=[{"polyline_um": [[0, 0], [20, 0]]}]), "/data/my-arm.json")
    assert one.name == "my-arm" and [r.name for r in one.robots] == ["robot"]
    two = scene_from_dict(build(TWO, robots=[{"polyline_um": [[0, 0], [20, 0]]}] * 2), "")
    assert two.name == "scene" and [r.name for r in two.robots] == ["robot1", "robot2"]
    pinned = scene_from_dict(build(ONE, robots__0__pinned=[3, 1, 3, 1.0]))
    assert pinned.robots[0].pinned == (1, 3)  # sorted, each once (1.0 is the integer 1)
    assert scene_from_dict(ONE).robots[0].pinned == ()
    assert scene_from_dict(ONE).source == "<scene>"


def test_a_stress_point_of_the_only_robot_needs_no_robot_name() -> None:
    scene = scene_from_dict(build(ONE, pushes=[push(index=2)]))
    assert scene.pushes[0].stress[0].robot == "r"


def test_optional_push_fields_default_to_nothing() -> None:
    (p,) = scene_from_dict(build(ONE, pushes=[push(index=2)])).pushes
    assert (p.label, p.pins, p.release_step, p.stress[0].path_steps, p.stress[0].near_um) == (
        "",
        (),
        0,
        None,
        None,
    )


def test_path_steps_as_whole_floats_are_read_as_integers() -> None:
    for given in ([0, 3.0], [0.0, 3.0]):
        data = build(ONE, pushes=[push(index=1, path_um=[[1, 1], [2, 2]], path_steps=given)])
        (p,) = scene_from_dict(data).pushes
        assert p.stress[0].path_steps == (0, 3) and all(type(v) is int for v in p.stress[0].path_steps)


def test_view_and_image_are_kept_as_checked() -> None:
    scene = scene_from_dict(
        build(
            ONE,
            view={"center_um": [1, 2], "span_um": 30},
            image={"path": "m.png", "um_per_px": 0.5, "size_px": [640, 480]},
        )
    )
    assert scene.view == {"center_um": [1.0, 2.0], "span_um": 30.0}
    assert scene.image == {"path": "m.png", "um_per_px": 0.5, "origin_um": [0.0, 0.0], "size_px": [640, 480]}
    assert scene_from_dict(build(ONE, view={})).view == {}
    assert scene_from_dict(ONE).view is None and scene_from_dict(ONE).image is None


LONG = [[float(i), 0.0] for i in range(70)]  # 70 points: the one-pass reading of long lists


def _long_with(index, point):
    poly = copy.deepcopy(LONG)
    poly[index] = point
    return build(ONE, robots__0__polyline_um=poly)


@pytest.mark.parametrize(
    ("index", "point", "expected"),
    [
        (
            65,
            [2e9, 0.0],
            "robots[0].polyline_um[65][0]: expected a coordinate within +-1e+09 um, got 2000000000.0",
        ),
        (66, [1.0, math.inf], "robots[0].polyline_um[66][1]: expected a finite number, got inf"),
        (67, [1.0, math.nan], "robots[0].polyline_um[67][1]: expected a finite number, got nan"),
        (68, [True, 1.0], "robots[0].polyline_um[68][0]: expected a number, got a boolean (true)"),
        (69, [1.0, "2"], "robots[0].polyline_um[69][1]: expected a number, got a string ('2')"),
        (64, [1.0], "robots[0].polyline_um[64]: expected a point [x_um, y_um], got a list of 1"),
        (63, (1.0, 2.0), "robots[0].polyline_um[63]: expected a point [x_um, y_um], got tuple (1.0, 2.0)"),
        (
            0,
            [2**1100, 0],
            "robots[0].polyline_um[0][0]: expected a finite number, got an integer of about 332 digits",
        ),
    ],
)
def test_a_bad_point_in_a_long_polyline_is_named(index, point, expected) -> None:
    assert rejection(_long_with(index, point)) == f"s.json: {expected}"


def test_a_long_polyline_is_read_exactly() -> None:
    poly = [[i * 0.1, (-1) ** i * 1e9] for i in range(64)]
    poly[3] = [3, 7]  # integers are read as floats
    scene = scene_from_dict(build(ONE, robots__0__polyline_um=poly, model={"rest_length_um": 1e6}))
    assert scene.robots[0].polyline_um == tuple((float(x), float(y)) for x, y in poly)
    assert all(type(v) is float for p in scene.robots[0].polyline_um for v in p)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ('{"a": 1, "a": 2}', "s.json: invalid JSON: duplicate key 'a'"),
        ('{"a": 1', "s.json: line 1: truncated JSON: Expecting ',' delimiter"),
        ('{"a": 1\n  \n', "s.json: line 1: truncated JSON: missing ',' at the end of this line"),
        ('{"a": x}', "s.json: line 1: invalid JSON: Expecting value"),
        ('{"a": 1,\n}', "s.json: line 1: invalid JSON: trailing comma before '}' (remove the last ',')"),
        ("[" * 100_000, "s.json: invalid JSON: nested too deeply"),
        (
            '{"a": 1' + "0" * 5000 + "}",
            "s.json: invalid JSON: a number too long to read (thousands of digits)",
        ),
        ("[1]", "s.json: expected an object, got a list of 1"),
    ],
    ids=[
        "duplicate",
        "truncated",
        "truncated-blank-tail",
        "invalid",
        "trailing-comma",
        "deep",
        "long-number",
        "list",
    ],
)
def test_unreadable_text_gives_one_line(text, expected) -> None:
    with pytest.raises(InputError) as info:
        scene_from_text(text, "s.json")
    assert str(info.value) == expected


def test_non_finite_constants_reach_the_fields_check() -> None:
    text = (
        '{"format": "mfcr-scene", "version": 1, "model": {"alpha": NaN},'
        ' "robots": [{"polyline_um": [[0, 0], [Infinity, 0]]}]}'
    )
    with pytest.raises(InputError) as info:
        scene_from_text(text, "s.json")
    assert str(info.value) == "s.json: model.alpha: expected a finite number, got nan"
    with pytest.raises(InputError) as info:
        scene_from_text(text.replace("NaN", "0.5"), "s.json")
    assert str(info.value) == "s.json: robots[0].polyline_um[1][0]: expected a finite number, got inf"


def test_text_without_a_file_name_is_called_scene() -> None:
    with pytest.raises(InputError) as info:
        scene_from_text('{"format": "mfcr-scene", "version": 2, "robots": []}')
    assert str(info.value) == "<scene>: version: expected 1, got 2"


@pytest.mark.parametrize(
    "text",
    ['{"a": 1, "a": 2}', "[" * 100_000, '{"a": 1' + "0" * 5000 + "}"],
    ids=["duplicate", "deep", "long"],
)
def test_unreadable_json_is_about_the_whole_file(text) -> None:
    with pytest.raises(InputError) as info:
        scene_from_text(text, "s.json")
    assert (info.value.where, info.value.field) == ("s.json", "")


def test_a_folder_given_as_a_scene_says_a_scene_file_was_expected(tmp_path) -> None:
    from sim_core.files.scene import load_scene

    with pytest.raises(InputError) as info:
        load_scene(tmp_path)
    assert str(info.value) == f"{tmp_path}: expected a scene file (JSON), found a folder"


def test_the_too_many_points_message_states_the_robots_length() -> None:
    # from x = 1000 to 13,000,000 um: 12,999,000 um, at 5 um 2,599,800 springs, 2,599,801 points
    for poly in ([[1000, 0], [13_000_000, 0]], [[0, 1000], [0, 13_000_000]]):
        assert rejection(build(ONE, robots__0__polyline_um=poly)) == (
            "s.json: robots[0].polyline_um: a 1.2999e+07 um robot at rest length 5 um would have "
            "2,599,801 points; expected at most 2,000,000 (give a larger model.rest_length_um)"
        )


@pytest.mark.parametrize(
    ("point", "expected"),
    [
        (["1", 2], "expected a number, got a string ('1')"),
        ([1, "2"], "expected a number, got a string ('2')"),
        ([1, 2, 3], "expected a point [x_um, y_um], got a list of 3"),
        ((1, 2), "expected a point [x_um, y_um], got tuple (1, 2)"),
    ],
    ids=["string-x", "string-y", "three-numbers", "tuples"],
)
@pytest.mark.parametrize("count", [3, 70])
def test_a_polyline_of_only_bad_points_is_refused_whatever_its_length(point, expected, count) -> None:
    message = rejection(
        build(ONE, robots__0__polyline_um=[list(point) if isinstance(point, list) else point] * count)
    )
    assert message.startswith("s.json: robots[0].polyline_um[0]") and message.endswith(expected)


def test_a_scene_without_a_description_has_none_and_a_non_object_is_about_the_whole_file() -> None:
    assert scene_from_dict(ONE).description == ""
    with pytest.raises(InputError) as info:
        scene_from_dict([1], "s.json")
    assert (info.value.where, info.value.field) == ("s.json", "")
