"""``--engine auto``'s estimate and rule, ``--target`` names, and where the assets are found.

The visit counts are worked out by hand from the rule in sim_core/studies/engine_choice.py:
per push, the points of the robots it touches x sub-steps x time steps, where the
time steps are ceil(longest path / step length) + 1 (at least the release step + 1,
at most max_steps). Defaults: 10 sub-steps, 25 um/s x 0.1 s = 2.5 um per step.
"""

from __future__ import annotations

import sys
import types

import numpy as np
import pytest

from sim_core.errors import InputError
from sim_core.files import assets
from sim_core.files.scene import scene_from_dict
from sim_core.files.targets import load_targets, resolve_target_path
from sim_core.model.specs import PushSpec, StressSpec
from sim_core.studies.engine_choice import (
    COMPILED_FROM_VISITS,
    choose_engine,
    estimated_plan_visits,
    estimated_visits,
    kernel_loaded,
)
from tests.builders import scene_dict
from tests.builders import two_robots as robots_a_and_b


def two_robots(**model):
    # a: 20 um, points 0..4 at x = 0, 5, .., 20; b: 10 um, 3 points
    return scene_from_dict(
        scene_dict(
            robots_a_and_b(),
            [
                # 10 um from (20, 0)
                {"stress": [{"robot": "a", "index": 4, "path_um": [[20, 10]]}]},
                # b: 5 um from (0, 10); a: 7.5 + 5 um from point 0 (0, 0)
                {
                    "stress": [
                        {"robot": "b", "near_um": [0, 10], "path_um": [[3, 14]]},
                        {"robot": "a", "index": 0, "path_um": [[0, -7.5], [0, -12.5]]},
                    ]
                },
                # no path length, released at step 9
                {"stress": [{"robot": "a", "index": 2, "path_um": [[10, 0]]}], "release_step": 9},
            ],
            model=model,
        )
    )


def test_estimated_visits_by_hand() -> None:
    # The budget's count (one estimate for both): all 8 points x 10 sub-steps x the fewest
    # steps of each push, 4 (10 um at 2.5 um per step), 5 (12.5 um), 9 (released at step 9).
    assert estimated_visits(two_robots()) == (4 + 5 + 9) * 8 * 10


def test_estimated_visits_stop_at_max_steps() -> None:
    assert estimated_visits(two_robots(max_steps=4)) == (4 + 4 + 4) * 8 * 10
    # at 6 steps the cap only cuts the released push
    assert estimated_visits(two_robots(max_steps=6)) == (4 + 5 + 6) * 8 * 10


def test_estimated_visits_use_the_step_length() -> None:
    # 5 um per step: 2 steps, 3 steps (12.5 um), still 9
    assert estimated_visits(two_robots(speed_um_per_s=50.0)) == (2 + 3 + 9) * 8 * 10
    assert estimated_visits(two_robots(substeps=3)) == (4 + 5 + 9) * 8 * 3


def test_a_stress_point_without_index_or_near_is_measured_from_its_first_waypoint() -> None:
    scene = two_robots()
    spec = PushSpec(stress=(StressSpec("b", ((1.0, 1.0), (4.0, 5.0))),))  # 5 um: 2 steps x 8 points x 10
    assert estimated_visits(scene.with_pushes([spec])) == 160
    assert estimated_visits(scene.with_pushes([])) == 0


def test_estimated_plan_visits_by_hand() -> None:
    # longest robot 20 um: ceil(8) + 1 = 9 steps x 8 points x 10 sub-steps x 3 pushes
    assert estimated_plan_visits(two_robots(), 3) == 2160
    assert estimated_plan_visits(two_robots(max_steps=2), 3) == 2 * 8 * 10 * 3


def test_auto_is_plain_below_the_threshold_unless_the_kernel_is_loaded(monkeypatch) -> None:
    monkeypatch.delitem(sys.modules, "sim_core.model.readings.kernel", raising=False)
    monkeypatch.setitem(sys.modules, "numba", types.ModuleType("numba"))
    assert not kernel_loaded()
    assert choose_engine("auto", COMPILED_FROM_VISITS - 1) == "plain"
    assert choose_engine("auto", COMPILED_FROM_VISITS) == "auto"
    assert choose_engine("plain", 10**12) == "plain" and choose_engine("compiled", 0) == "compiled"
    name = "sim_core.model.readings.kernel"
    monkeypatch.setitem(sys.modules, name, types.ModuleType(name))
    assert kernel_loaded()
    assert choose_engine("auto", 0) == "auto"  # its start-up is paid already
    monkeypatch.delitem(sys.modules, "numba")
    assert not kernel_loaded()
    assert choose_engine("auto", 0) == "plain"


def test_a_target_is_a_file_or_a_name_of_the_assets(tmp_path, monkeypatch) -> None:
    assert resolve_target_path("P") == assets.TARGETS_DIR / "P.csv"
    own = tmp_path / "P"
    own.write_text("x_um,y_um\n0,0\n1,0\n")
    assert resolve_target_path(str(own)) == own
    monkeypatch.chdir(tmp_path)  # a file called P in the working folder wins over the asset
    assert resolve_target_path("P") == own.relative_to(tmp_path)


@pytest.mark.parametrize("value", ["nope", "sub/P", "sub\\P"])
def test_an_unknown_target_lists_the_names(value: str) -> None:
    with pytest.raises(InputError) as info:
        resolve_target_path(value)
    expected = f"command line: --target: {value!r}: file not found; expected a CSV file or one of K, P, U"
    assert str(info.value) == expected


def test_load_targets_gives_the_shape_to_the_scenes_robot(tmp_path) -> None:
    one = scene_from_dict(
        scene_dict([{"polyline_um": [[0, 0], [9, 0]]}], pushes=None)
    )
    path = tmp_path / "t.csv"
    path.write_text("x_um,y_um\n0,0\n3,4\n")
    shapes = load_targets(str(path), one)
    assert list(shapes) == ["robot"] and np.array_equal(shapes["robot"], [[0.0, 0.0], [3.0, 4.0]])
    with pytest.raises(InputError) as info:
        load_targets(str(path), two_robots())
    assert str(info.value) == (
        f"{path}: robot: the scene has 2 robots (a, b); expected a robot column naming the robot of each row"
    )


def test_the_assets_are_the_checkouts_else_the_installed_package(tmp_path, monkeypatch) -> None:
    assert assets.ASSETS_DIR == assets.ROOT / "assets" and (assets.SCENES_DIR / "fig2a.json").is_file()
    monkeypatch.setattr(assets, "ROOT", tmp_path / "site")
    # nothing found: the checkout's path, so that errors name the missing folder
    assert assets._find_assets() == tmp_path / "site" / "assets"
    installed = tmp_path / "lib" / "mfcr_assets"
    (installed / "scenes").mkdir(parents=True)
    (installed / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(tmp_path / "lib"))
    assert assets._find_assets() == installed
    (tmp_path / "site" / "assets" / "scenes").mkdir(parents=True)
    assert assets._find_assets() == tmp_path / "site" / "assets"  # a checkout's own folder first


def test_an_installed_package_without_scenes_is_not_taken(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr(assets, "ROOT", tmp_path / "site")
    (tmp_path / "lib" / "mfcr_assets").mkdir(parents=True)
    (tmp_path / "lib" / "mfcr_assets" / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(tmp_path / "lib"))
    assert assets._find_assets() == tmp_path / "site" / "assets"


def test_estimated_visits_of_pushes_built_in_code() -> None:
    scene = two_robots()
    # b's point 0 (0, 10) to (-10, 10): 10 um along x, 4 steps x 8 points x 10
    along_x = PushSpec(stress=(StressSpec("b", ((-10.0, 10.0),), index=0),))
    # a stress point standing still (its only waypoint where it is): 1 step x 8 points x 10
    still = PushSpec(stress=(StressSpec("a", ((20.0, 0.0),), index=4),))
    # an index past the robot's end (not validated): measured from the first waypoint, 5 um
    past = PushSpec(stress=(StressSpec("b", ((0.0, 0.0), (3.0, 4.0)), index=3),))
    # no waypoint at all: nothing to walk, 1 step
    empty = PushSpec(stress=(StressSpec("a", ()),))
    assert [estimated_visits(scene.with_pushes([p])) for p in (along_x, still, past, empty)] == [
        320,
        80,
        160,
        80,
    ]
