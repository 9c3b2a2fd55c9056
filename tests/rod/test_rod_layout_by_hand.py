"""The discrete rod the solver is given (RodModel.layout), worked out by hand for two
robots at 5 um spacing: robot a (0,0)-(15,0), 4 points, its first two pinned (a clamp);
robot b (0,10)-(10,10)-(10,20), 5 points, bent left by 90 degrees at (10,10).

EI = 1000 nN um^2, f = mu q = 0.5 * 2 = 1 nN/um. The longest robot is b (20 um), so the
default EA = 1e5 * max(f L, EI / L^2) = 1e5 * max(20, 2.5) = 2e6 nN and every 5 um spring
has k = EA / l = 4e5 nN/um. A joint's bending length is half of each adjacent spring,
except that the spring between two pins is held and counts 0: joint at a's point 1 has
lb = 2.5 um (k = EI / lb = 400 nN um), the others 5 um (200 nN um). Each point's friction
force is f times its share of the length: 2.5 um at the ends, 5 um inside.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_core.files.scene import scene_from_dict
from sim_core.rod.solver import RodModel
from tests.builders import scene_dict

ROD = {"bending_stiffness_nN_um2": 1000.0, "mu": 0.5, "normal_load_nN_per_um": 2.0}


def two_robots():
    scene = scene_from_dict(
        scene_dict(
            [
                {"name": "a", "polyline_um": [[0, 0], [15, 0]], "pinned": [0, 1]},
                {"name": "b", "polyline_um": [[0, 10], [10, 10], [10, 20]]},
            ],
            [{"stress": [{"robot": "a", "index": 3, "path_um": [[15, 5]]}]}],
            model={"reading": "rod", "rest_length_um": 5.0, "rod": ROD},
        )
    )
    state = scene.initial_state()
    return RodModel(state, scene.rod), state


def test_model_takes_the_longest_robot_for_the_default_stretching_stiffness():
    model, _ = two_robots()
    assert model.longest_um == 20.0
    assert model.stretch_nN == pytest.approx(2e6, rel=1e-12)


def test_only_the_robot_holding_a_stress_point_is_solved():
    model, state = two_robots()
    lay, moved = model.layout(state, [3])
    assert [r.name for r in moved] == ["a"]
    assert lay.points.tolist() == [0, 1, 2, 3]
    assert lay.fixed.tolist() == [True, True, False, True]  # two pins and the stress point
    assert lay.s0.tolist() == [0, 1, 2]
    assert lay.rest_um.tolist() == [5.0, 5.0, 5.0]
    assert lay.k_stretch == pytest.approx([4e5] * 3, rel=1e-12)
    assert lay.j0.tolist() == [0, 1]
    assert lay.theta0 == pytest.approx([0.0, 0.0], abs=1e-15)
    assert lay.k_bend == pytest.approx([400.0, 200.0], rel=1e-12)
    assert lay.friction_force == pytest.approx([2.5, 5.0, 5.0, 2.5], rel=1e-12)
    assert lay.eps_um == 1e-3


def test_two_pushed_robots_are_solved_together_without_a_spring_between_them():
    """Stress points on both robots (a's end, b's end = flat 8): b's points follow a's
    (local 4..8); no spring joins a's last point to b's first and no joint spans them; b's
    natural turning angle pi/2 sits at its middle point."""
    model, state = two_robots()
    lay, moved = model.layout(state, [3, 8])
    assert [r.name for r in moved] == ["a", "b"]
    assert lay.points.tolist() == list(range(9))
    assert lay.fixed.tolist() == [True, True, False, True, False, False, False, False, True]
    assert lay.s0.tolist() == [0, 1, 2, 4, 5, 6, 7]
    assert lay.j0.tolist() == [0, 1, 4, 5, 6]
    assert lay.theta0 == pytest.approx([0.0, 0.0, 0.0, math.pi / 2, 0.0], abs=1e-15)
    assert lay.k_bend == pytest.approx([400.0, 200.0, 200.0, 200.0, 200.0], rel=1e-12)
    assert lay.friction_force == pytest.approx([2.5, 5, 5, 2.5, 2.5, 5, 5, 5, 2.5], rel=1e-12)


def test_a_robot_held_whole_by_pins_has_no_bending_stiffness():
    """All three springs of a held between pins: no elastic length at any joint, k_bend 0."""
    scene = scene_from_dict(
        scene_dict(
            [{"polyline_um": [[0, 0], [20, 0]], "pinned": [0, 1, 2, 3]}],
            [{"stress": [{"index": 4, "path_um": [[20, 5]]}]}],
            model={"reading": "rod", "rest_length_um": 5.0, "rod": ROD},
        )
    )
    state = scene.initial_state()
    lay, _ = RodModel(state, scene.rod).layout(state, [4])
    # Joints at points 1, 2 join two held springs (lb 0); the joint at 3 joins held 2-3 and elastic 3-4.
    assert lay.k_bend == pytest.approx([0.0, 0.0, 400.0], rel=1e-12)
    assert np.isfinite(lay.k_bend).all()


def test_longest_robot_counts_only_its_own_springs():
    """A 15 um robot followed by a 10 um one: the longest is 15 um (not 15 + the next
    robot's first spring), so EA = 1e5 * max(1 * 15, 1000 / 225) = 1.5e6 nN."""
    scene = scene_from_dict(
        scene_dict(
            [
                {"name": "a", "polyline_um": [[0, 0], [15, 0]]},
                {"name": "b", "polyline_um": [[0, 10], [10, 10]]},
            ],
            [{"stress": [{"robot": "a", "index": 3, "path_um": [[15, 5]]}]}],
            model={"reading": "rod", "rest_length_um": 5.0, "rod": ROD},
        )
    )
    model = RodModel(scene.initial_state(), scene.rod)
    assert model.longest_um == 15.0
    assert model.stretch_nN == pytest.approx(1.5e6, rel=1e-12)


def test_a_stress_point_at_a_robots_first_point_moves_that_robot_only():
    """Flat index 4 is b's first point and follows a's last (3): only b is solved."""
    model, state = two_robots()
    lay, moved = model.layout(state, [4])
    assert [r.name for r in moved] == ["b"]
    assert lay.points.tolist() == [4, 5, 6, 7, 8]
    assert lay.fixed.tolist() == [True, False, False, False, False]
    assert lay.s0.tolist() == [0, 1, 2, 3]
    assert lay.j0.tolist() == [0, 1, 2]


def test_a_robot_shorter_than_a_micrometre_keeps_its_own_length():
    """A 0.5 um robot at 0.1 um spacing, EI = 1e-3 nN um^2, no friction: EA = 1e5 EI / L^2 =
    1e5 * 1e-3 / 0.25 = 400 nN (the length is floored only against zero, at 1e-12 um)."""
    scene = scene_from_dict(
        scene_dict(
            [{"polyline_um": [[0, 0], [0.5, 0]]}],
            [{"stress": [{"index": 5, "path_um": [[0.5, 0.1]]}]}],
            model={"reading": "rod", "rest_length_um": 0.1, "rod": {"bending_stiffness_nN_um2": 1e-3}},
        )
    )
    model = RodModel(scene.initial_state(), scene.rod)
    assert model.longest_um == pytest.approx(0.5, rel=1e-12)
    assert model.stretch_nN == pytest.approx(400.0, rel=1e-9)
