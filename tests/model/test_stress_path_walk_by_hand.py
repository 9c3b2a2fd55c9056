"""A stress point's path walked by hand: it starts where the point is (both coordinates), runs
``step_length`` of arc per time step, and has reached its end only at the last waypoint once
every waypoint was usable, including a repeated last waypoint that arrives later (a live drag
that stops and clicks again)."""

from __future__ import annotations

import pytest

from sim_core.model.path import StressPath


def test_walk_from_an_off_axis_start() -> None:
    """From (3, 4) to (3, 10) at 1 um per step: 6 um long; step 1 ends at (3, 5)."""
    path = StressPath((3.0, 4.0), 1.0)
    assert path.position == (3.0, 4.0)
    path.add((3.0, 10.0))
    assert path.length_um == 6.0
    assert path.advance(1) == (3.0, 5.0)
    assert not path.reached_end(1)
    assert [path.advance(n) for n in range(2, 7)][-1] == (3.0, 10.0)
    assert path.reached_end(6)


def test_end_is_the_last_waypoint_not_the_first() -> None:
    """(0, 0) -> (2, 0) -> (2, 2): after 2 steps the point is on the first waypoint only."""
    path = StressPath((0.0, 0.0), 1.0)
    path.add((2.0, 0.0))
    path.add((2.0, 2.0))
    assert path.advance(1) == (1.0, 0.0) and path.advance(2) == (2.0, 0.0)
    assert not path.reached_end(2)
    assert path.advance(3) == (2.0, 1.0) and path.advance(4) == (2.0, 2.0)
    assert path.reached_end(4)


def test_a_repeated_waypoint_still_pending_is_not_the_end() -> None:
    """(2, 0) known from the start, then (2, 0) again known after step 5: the point sits on
    it from step 2 on, but the path ends only in step 6, the first that may use it."""
    path = StressPath((0.0, 0.0), 1.0)
    path.add((2.0, 0.0))
    path.add((2.0, 0.0), 5)
    for n in range(1, 6):
        path.advance(n)
        assert not path.reached_end(n), n
    path.advance(6)
    assert path.position == (2.0, 0.0) and path.reached_end(6)


def test_waypoint_times_must_not_decrease() -> None:
    path = StressPath((0.0, 0.0), 1.0)
    path.add((1.0, 0.0), 3)
    with pytest.raises(ValueError, match=r"^waypoint times must not decrease$"):
        path.add((2.0, 0.0), 2)
