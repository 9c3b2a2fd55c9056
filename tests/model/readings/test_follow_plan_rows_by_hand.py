"""The sweep plan's rows worked out by hand for a robot held by a pin and driven at its tip:
``build_plan`` without ``two_sided`` is the follow reading's plan (outward rows, then the return
sweep from the pin), and ``two_sided=True`` drops the return rows."""

from __future__ import annotations

import math

import numpy as np

from sim_core.model.chain import ChainState, RobotSlice
from sim_core.model.readings.sweeps import build_plan


def pinned_line() -> ChainState:
    """Four points 10 um apart on the x axis, rest 10 um, point 0 pinned."""
    positions = np.column_stack([np.arange(4) * 10.0, np.zeros(4)])
    rest_um = np.array([10.0, 10.0, 10.0, math.nan])
    pinned = np.array([True, False, False, False])
    return ChainState(positions, rest_um, pinned, [RobotSlice("r", 0, 4)])


def rows(plan: object) -> dict[str, list[float]]:
    fields = ("point", "inner", "outer", "rest_inner", "rest_outer", "limit_inner", "limit_outer")
    return {f: getattr(plan, f).tolist() for f in fields}


def test_default_is_the_follow_plan_with_the_return_sweep() -> None:
    """Stress at point 3: outward rows 2 (toward 3) and 1 (toward 2); then the run 1-2 ends
    at the pin 0, so it is swept back from the pin: 1 toward 0, then 2 toward 1 (no outer)."""
    plan, robots = build_plan(pinned_line(), [3], 0.1)
    assert [r.name for r in robots] == ["r"]
    assert rows(plan) == {
        "point": [2, 1, 1, 2],
        "inner": [3, 2, 0, 1],
        "outer": [1, 0, -1, -1],
        "rest_inner": [10.0, 10.0, 10.0, 10.0],
        "rest_outer": [10.0, 10.0, 0.0, 0.0],
        "limit_inner": [1.0, 1.0, 1.0, 1.0],
        "limit_outer": [1.0, 1.0, 0.0, 0.0],
    }
    assert rows(build_plan(pinned_line(), [3], 0.1, two_sided=False)[0]) == rows(plan)


def test_two_sided_has_no_return_rows() -> None:
    plan, _ = build_plan(pinned_line(), [3], 0.1, two_sided=True)
    got = rows(plan)
    assert got["point"] == [2, 1]
    assert got["inner"] == [3, 2]
    assert got["outer"] == [1, 0]
    assert got["rest_outer"] == [10.0, 10.0]
