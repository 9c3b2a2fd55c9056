"""Spring lengths and the deadband excess of a hand-built state, checked by hand: NaN where no
spring starts (a robot's last point), and a one-point robot (no spring) among the robots asked
about does not hide the stretched springs of the robots after it."""

from __future__ import annotations

import math

import numpy as np

from sim_core.model.chain import ChainState, RobotSlice


def state() -> ChainState:
    """Robot "dot": one point at the origin. Robot "b": (0, 10), (12, 10), (15, 14) um with
    rest lengths 10 and 5 um, so its springs are 12 um (2 um over) and 5 um (at rest) long."""
    positions = np.array([[0.0, 0.0], [0.0, 10.0], [12.0, 10.0], [15.0, 14.0]])
    rest_um = np.array([math.nan, 10.0, 5.0, math.nan])
    robots = [RobotSlice("dot", 0, 1), RobotSlice("b", 1, 3)]
    return ChainState(positions, rest_um, np.zeros(4, dtype=bool), robots)


def test_spring_lengths_nan_at_robot_ends() -> None:
    """Points 0 and 1 are 10 um apart, but they belong to different robots: no spring, NaN."""
    lengths = state().spring_lengths()
    assert np.isnan(lengths).tolist() == [True, False, False, True]
    assert lengths[1:3].tolist() == [12.0, 5.0]


def test_one_point_robot_first_does_not_hide_the_rest() -> None:
    """Threshold 0.1: spring (1, 2) is 12 - 10 - 1 = 1 um beyond its deadband, (2, 3) is
    5 - 5 - 0.5 = -0.5 um; the one-point robot, listed first, has no spring to count."""
    s = state()
    assert s.max_stretch_excess(0.1, s.robots) == 1.0
    assert s.max_stretch_excess(0.1, [s.robot("dot")]) == -math.inf
    assert s.robot_lengths_um() == {"dot": 0.0, "b": 15.0}
