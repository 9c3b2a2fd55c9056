"""A push's stop rules after a step, at their exact edges, with the relaxation injected.

Divergence: a step that moves a point by exactly ``DIVERGED_UM`` (1e12 um) onto the coordinate
1e12 um is still a step; one float beyond either limit, the move or the coordinate, each on its
own, ends the push as "diverged" with the positions of the step before (no accepted scene gets
near). Fixed point: once the path is done, a step whose largest move is exactly
``tolerance_um`` ends the push as "fixed_point" even with a spring beyond its deadband; one
float more does not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_core.model.chain import ChainState, RobotSlice
from sim_core.model.params import ModelParams
from sim_core.model.push import DIVERGED_UM, PushRun


def one_step(start_x: float, end_x: float, params: ModelParams | None = None) -> tuple[PushRun, np.ndarray]:
    """Stress point 0 held at (0, 10) um; an injected kernel puts point 1 from (start_x, 0)
    at (end_x, 0). Returns the run after one time step and the positions before it."""
    positions = np.array([[0.0, 10.0], [start_x, 0.0]])
    rest_um = np.array([10.0, math.nan])
    state = ChainState(positions, rest_um, np.zeros(2, dtype=bool), [RobotSlice("r", 0, 2)])

    def jump(pos: np.ndarray, plan: object, alpha: float, substeps: int) -> None:
        pos[1, 0] = end_x

    before = state.positions.copy()
    run = PushRun(state, params or ModelParams(), [0], engine=jump)
    run.step()
    return run, before


def test_move_and_coordinate_exactly_at_the_limit_is_a_step() -> None:
    assert DIVERGED_UM == 1e12
    run, _ = one_step(0.0, 1e12)
    assert run.reason is None  # not diverged; the chain is far from settled, so it runs on
    assert run.state.positions[1].tolist() == [1e12, 0.0]
    assert run.last_move_um == 1e12


@pytest.mark.parametrize(
    ("start_x", "end_x"),
    [
        (0.0, math.nextafter(1e12, math.inf)),  # both one float beyond
        (1e6, 1e12 + 1e6),  # moved exactly 1e12 um, but the coordinate is beyond
        (-1e6, 1e12),  # the coordinate is at the limit, but it moved 1e12 + 1e6 um
    ],
)
def test_one_float_beyond_either_limit_diverges(start_x: float, end_x: float) -> None:
    run, before = one_step(start_x, end_x)
    assert run.reason == "diverged"
    assert np.array_equal(run.state.positions, before)
    assert run.result().reason == "diverged" and not run.result().stationary


@pytest.mark.parametrize(
    ("tolerance", "reason"), [(0.25, "fixed_point"), (math.nextafter(0.25, 0.0), None)]
)
def test_fixed_point_at_exactly_the_tolerance(tolerance: float, reason: str | None) -> None:
    """Point 1 moves from x = 20 to 20.25 um (exactly 0.25 um); its spring (rest 10 um) is
    about 22 um long, far beyond the deadband, so only the fixed-point rule can end the push."""
    run, _ = one_step(20.0, 20.25, ModelParams(tolerance_um=tolerance))
    assert run.last_move_um == 0.25
    assert run.state.max_stretch_excess(run.params.threshold, run.robots) > 0
    assert run.reason == reason
