"""The net reading's plan on two robots, worked out by hand: which robots a push drives, each free
point's two springs (none across the boundary between robots, rest 0 where there is none), one
sub-step of the update from those rows, and no floating-point warnings from the masked pulls."""

from __future__ import annotations

import math
import warnings

import numpy as np

from sim_core.model.chain import ChainState, RobotSlice
from sim_core.model.readings.net import build_net_plan, relax_net_plain

NAN = math.nan


def two_robots() -> ChainState:
    """Robot "a": points 0-2 on the x axis 10 um apart. Robot "b": points 3-6 at y = 100 um,
    x = 0, 10, 20, 25 um (a polyline of 25 um at rest 10: the last spring is 5 um long)."""
    positions = np.array(
        [[0.0, 0.0], [10.0, 0.0], [20.0, 0.0], [0.0, 100.0], [10.0, 100.0], [20.0, 100.0], [25.0, 100.0]]
    )
    rest_um = np.array([10.0, 10.0, NAN, 10.0, 10.0, 5.0, NAN])
    pinned = np.zeros(7, dtype=bool)
    return ChainState(positions, rest_um, pinned, [RobotSlice("a", 0, 3), RobotSlice("b", 3, 4)])


def rows(state: ChainState, stress: list[int], threshold: float) -> tuple[dict[str, list[float]], list[str]]:
    plan, robots = build_net_plan(state, stress, threshold)
    fields = ("point", "left", "right", "rest_left", "rest_right", "limit_left", "limit_right")
    return {f: getattr(plan, f).tolist() for f in fields}, [r.name for r in robots]


def test_stress_inside_second_robot() -> None:
    """Stress at b's second point: b's first point (flat 3) has only its right spring, even
    though flat 2 (a's last point) sits just before it; b's last spring keeps its 5 um rest."""
    got, robots = rows(two_robots(), [4], 0.1)
    assert robots == ["b"]
    assert got == {
        "point": [3, 5, 6],
        "left": [-1, 4, 5],
        "right": [4, 6, -1],
        "rest_left": [0.0, 10.0, 5.0],
        "rest_right": [10.0, 5.0, 0.0],
        "limit_left": [0.0, 1.0, 0.5],
        "limit_right": [1.0, 0.5, 0.0],
    }


def test_stress_on_first_point_of_second_robot() -> None:
    """Stress at b's first point (flat 3, where robot a stops): a is not driven (it holds no
    stress point), so it is neither in the rows nor among the robots whose springs end the push."""
    got, robots = rows(two_robots(), [3], 0.1)
    assert robots == ["b"]
    assert got["point"] == [4, 5, 6]
    assert got["left"] == [3, 4, 5]
    assert got["right"] == [5, 6, -1]
    assert got["rest_left"] == [10.0, 10.0, 5.0]
    assert got["rest_right"] == [10.0, 5.0, 0.0]


def test_stress_on_last_point_of_first_robot() -> None:
    """Stress at a's last point (flat 2): a's first two points are driven, b is not."""
    got, robots = rows(two_robots(), [2], 0.0)
    assert robots == ["a"]
    assert got["point"] == [0, 1]
    assert got["left"] == [-1, 0]
    assert got["right"] == [1, 2]
    assert got["rest_left"] == [0.0, 10.0]
    assert got["limit_right"] == [0.0, 0.0]


def test_one_substep_by_hand() -> None:
    """Stress point 4 moved to (12, 116): b's first point is 20 um from it (a 3-4-5 triangle),
    so it moves alpha * (20 - 10) / 20 * (12, 16) = (3, 4) um at alpha 0.5. Point 5 is pulled
    toward 4 by 0.5 * (1 - 10 / sqrt(320)) * (-8, 16); point 6's 5 um spring is at rest.
    Robot a does not move. No NumPy warning: the missing springs are masked, not divided by 0."""
    state = two_robots()
    plan, _ = build_net_plan(state, [4], 0.1)
    state.positions[4] = (12.0, 116.0)
    before_a = state.positions[:3].copy()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        relax_net_plain(state.positions, plan, 0.5, 1)
    assert state.positions[3].tolist() == [3.0, 104.0]
    k = 0.5 * (1.0 - 10.0 / math.sqrt(320.0))
    np.testing.assert_allclose(state.positions[5], [20.0 - 8.0 * k, 100.0 + 16.0 * k], rtol=0, atol=1e-12)
    assert state.positions[6].tolist() == [25.0, 100.0]
    assert state.positions[4].tolist() == [12.0, 116.0]
    assert np.array_equal(state.positions[:3], before_a)
