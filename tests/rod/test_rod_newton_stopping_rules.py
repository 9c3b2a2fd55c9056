"""The rod's Newton solver and push, at the edges of their stopping rules, on rods small
enough to solve by hand.

The hand case: a spring from a held point at the origin to a free point at (6, 0), rest
length 5 um, k = EA/l = 2 nN/um, no bending, no friction. Along the spring the energy
k (x - 5)^2 / 2 is exactly quadratic, so the first Newton step moves the free point by
exactly -1 um to (5, 0), and the second step is zero.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sim_core.files.scene import scene_from_dict
from sim_core.model.runner import run_scene
from sim_core.rod.energy import RodLayout, energy
from sim_core.rod.solver import (
    DECREMENT_FLOOR,
    newton_direction,
    reactions,
    solve_smoothed,
    solve_step,
    tensions,
)
from tests.builders import scene_dict


def chain(points, fixed, rest, k, friction=None, eps: float = 1e-3) -> tuple[np.ndarray, RodLayout]:
    """Points in a row with springs (i, i+1), no joints."""
    m = len(points)
    lay = RodLayout(
        points=np.arange(m),
        fixed=np.asarray(fixed, bool),
        s0=np.arange(m - 1, dtype=np.int64),
        rest_um=np.asarray(rest, float),
        k_stretch=np.asarray(k, float),
        j0=np.zeros(0, np.int64),
        theta0=np.zeros(0),
        k_bend=np.zeros(0),
        friction_force=np.zeros(m) if friction is None else np.asarray(friction, float),
        eps_um=eps,
    )
    return np.array(points, float), lay


def spring():
    return chain([[0.0, 0.0], [6.0, 0.0]], [True, False], [5.0], [2.0])


# ---- solve_step


def test_two_newton_steps_reach_the_rest_length_and_stop():
    x, lay = spring()
    sol = solve_step(x, x.copy(), lay, max_iterations=2, tolerance_um=1e-8)
    assert (sol.converged, sol.iterations, sol.residual_force, sol.last_step_um) == (True, 2, 0.0, 0.0)
    assert x.tolist() == [[0.0, 0.0], [5.0, 0.0]]


def test_one_iteration_allowed_is_not_converged_though_the_point_arrived():
    """The first step moves 1 um (> tolerance): the limit of 1 iteration ends the step
    unconverged, at the first step's result."""
    x, lay = spring()
    sol = solve_step(x, x.copy(), lay, max_iterations=1, tolerance_um=1e-8)
    assert (sol.converged, sol.iterations) == (False, 1)
    assert sol.last_step_um == pytest.approx(1.0, rel=1e-15)
    assert x.tolist() == [[0.0, 0.0], [5.0, 0.0]]


def test_a_newton_step_equal_to_the_tolerance_is_converged():
    """A tolerance equal to the first step (1 um, to rounding): converged in 1 iteration
    (the step is still taken); a tolerance one float below it: not."""
    x, lay = spring()
    first = solve_step(x, x.copy(), lay, max_iterations=1, tolerance_um=1e-8).last_step_um
    x, lay = spring()
    sol = solve_step(x, x.copy(), lay, max_iterations=1, tolerance_um=first)
    assert (sol.converged, sol.iterations, sol.residual_force, sol.last_step_um) == (True, 1, 0.0, first)
    assert x.tolist() == [[0.0, 0.0], [5.0, 0.0]]
    x, lay = spring()
    below = float(np.nextafter(first, 0.0))
    assert not solve_step(x, x.copy(), lay, max_iterations=1, tolerance_um=below).converged


def test_a_step_whose_energy_gain_is_below_the_rounding_of_the_energy_is_converged():
    """The held point carries a large friction work (slipped 1e6 um from its start): the
    first Newton step would gain k s^2 = 2 nN um. Converged at once when that is below
    1e-13 of the energy, not when it is above (factor 2 either side)."""
    for work, converged in ((4.0 / DECREMENT_FLOOR, True), (1.0 / DECREMENT_FLOOR, False)):
        x, lay = chain([[0.0, 0.0], [6.0, 0.0]], [True, False], [5.0], [2.0], friction=[work / 1e6, 0.0])
        x0 = x.copy()
        x0[0] = [-1e6, 0.0]
        value = energy(x, x0, lay)[0]
        assert value == pytest.approx(work + 1.0, rel=1e-9)
        sol = solve_step(x, x0, lay, max_iterations=1, tolerance_um=1e-8)
        assert sol.converged is converged
        assert x[1].tolist() == [5.0, 0.0]


def test_nothing_free_is_solved_at_once():
    x, lay = chain([[0.0, 0.0], [6.0, 0.0]], [True, True], [5.0], [2.0])
    sol = solve_step(x, x.copy(), lay, max_iterations=5, tolerance_um=1e-8)
    assert (sol.converged, sol.iterations, sol.residual_force, sol.last_step_um) == (True, 0, 0.0, 0.0)
    assert x.tolist() == [[0.0, 0.0], [6.0, 0.0]]


def test_a_compressed_spring_falls_back_to_a_shifted_convex_hessian():
    """(0,0) held, (3,0) free, rest 4, k = 3: the full Hessian diag(3, -1) is indefinite and
    its convex part diag(3, 0) singular, so the step comes from the shifted one: (1, 0) to
    1e-9, the rest length; the solve ends there."""
    x, lay = chain([[0.0, 0.0], [3.0, 0.0]], [True, False], [4.0], [3.0])
    grad = energy(x, x, lay, order=1)[1]
    grad[:2] = 0.0
    step = newton_direction(x, x, lay, grad, np.array([True, True, False, False]))
    assert step[2:] == pytest.approx([1.0, 0.0], abs=1e-9)
    sol = solve_step(x, x.copy(), lay, max_iterations=10, tolerance_um=1e-8)
    assert sol.converged
    assert x[1] == pytest.approx([4.0, 0.0], abs=1e-9)


# ---- solve_smoothed: the continuation's stages


@pytest.mark.parametrize(
    ("eps", "iterations"),
    [(1e-3, 4), (1e-4, 5), (0.0095, 4), (0.01 / (1 + 1e-12), 3), (0.1, 2), (0.5, 2)],
)
def test_iterations_counted_over_every_continuation_stage(eps, iterations):
    """One iteration allowed, the hand spring (never converges in one): the direct try (1),
    one per stage of slip scale 0.1, 0.01, ... down to above eps, and the final solve at eps
    (1): eps 1e-3 has stages 0.1, 0.01 (4 in all), 1e-4 adds 0.001 (5), 0.0095 has 0.1 and
    0.01 (4); a stage within the 1e-12 margin of eps is the final solve itself (0.01 at
    eps = 0.01 / (1 + 1e-12): 3); eps >= 0.1 has none (2)."""
    x, lay = chain([[0.0, 0.0], [6.0, 0.0]], [True, False], [5.0], [2.0], eps=eps)
    sol = solve_smoothed(x, x.copy(), lay, max_iterations=1, tolerance_um=1e-8)
    assert (sol.converged, sol.iterations) == (False, iterations)


def test_smoothed_solve_that_converges_directly_is_the_direct_solve():
    x, lay = spring()
    sol = solve_smoothed(x, x.copy(), lay, max_iterations=2, tolerance_um=1e-8)
    assert (sol.converged, sol.iterations) == (True, 2)
    assert x.tolist() == [[0.0, 0.0], [5.0, 0.0]]


# ---- reactions and tensions


def test_reactions_and_tensions_of_a_stretched_diagonal_spring():
    """(0,0) and (3,4) held, (3,9) free: spring 0 is 5 um long at rest 4 (k = 2: tension
    2 nN along n = (0.6, 0.8)), spring 1 at its rest length 5. The holders pull the ends
    apart: (-1.2, -1.6) at the first, (1.2, 1.6) at the second; nothing on the free point."""
    x, lay = chain([[0.0, 0.0], [3.0, 4.0], [3.0, 9.0]], [True, True, False], [4.0, 5.0], [2.0, 7.0])
    assert tensions(x, lay) == pytest.approx([2.0, 0.0], abs=1e-14)
    r = reactions(x, x, lay)
    assert r == pytest.approx(np.array([[-1.2, -1.6], [1.2, 1.6], [0.0, 0.0]]), abs=1e-14)


def test_compressed_spring_has_negative_tension():
    x, lay = chain([[0.0, 0.0], [0.0, 3.0]], [True, True], [4.0], [3.0])
    assert tensions(x, lay) == pytest.approx([-3.0])


# ---- the push: frames, release, step limit


def rod_push_scene(release_step: int = 0, max_steps: int | None = None):
    """A 20 um rod pushed at its end 5 um sideways: 2 steps of 2.5 um (25 um/s, 0.1 s)."""
    model = {"reading": "rod", "rest_length_um": 5.0, "speed_um_per_s": 25.0, "dt_s": 0.1}
    model["rod"] = {"bending_stiffness_nN_um2": 1000.0, "mu": 0.5, "normal_load_nN_per_um": 2.0}
    if max_steps is not None:
        model["max_steps"] = max_steps
    push = {"stress": [{"index": 4, "path_um": [[20, 5]]}], "release_step": release_step}
    return scene_from_dict(
        json.loads(
            json.dumps(
                scene_dict([{"polyline_um": [[0, 0], [20, 0]]}], [push], model=model)
            )
        )
    )


def test_rod_push_ends_at_the_step_that_finishes_the_path():
    push = run_scene(rod_push_scene()).pushes[0]
    assert (push.reason, push.steps, push.stationary) == ("equilibrium", 2, True)
    assert push.final[4].tolist() == [20.0, 5.0]
    assert len(push.newton_iterations) == 2 and push.failed_step == 0


def test_rod_push_waits_for_the_recorded_release():
    """release_step 6: the push cannot end before step 7, though the path ends at step 2."""
    push = run_scene(rod_push_scene(release_step=6)).pushes[0]
    assert (push.reason, push.steps) == ("equilibrium", 7)


def test_rod_push_step_limit_at_its_edge():
    """max_steps 1 stops the 2-step push at step 1; max_steps 2 lets it finish."""
    push = run_scene(rod_push_scene(max_steps=1)).pushes[0]
    assert (push.reason, push.steps, push.stationary) == ("step_limit", 1, False)
    assert run_scene(rod_push_scene(max_steps=2)).pushes[0].reason == "equilibrium"


def test_rod_push_keeps_and_streams_its_frames():
    seen = []
    result = run_scene(rod_push_scene(), keep_frames=True, on_frame=lambda i, n, pos: seen.append((i, n)))
    push = result.pushes[0]
    assert len(push.frames) == 2 and push.frames[-1].tolist() == push.final.tolist()
    assert seen == [(0, 1), (0, 2)]
    assert run_scene(rod_push_scene()).pushes[0].frames is None


def test_a_push_started_in_code_ends_after_its_one_step_path_and_keeps_no_frames():
    """RodPushRun with its defaults (released, no recorded release step, no frames): a
    waypoint one step (2.5 um) away ends the push at step 1, converged, with no residual."""
    from sim_core.rod.push import RodPushRun
    from sim_core.rod.solver import RodModel

    scene = rod_push_scene()
    state = scene.initial_state()
    run = RodPushRun(state, scene.params, RodModel(scene.initial_state(), scene.rod), [4])
    run.add_waypoint(0, (20.0, 2.5))
    push = run.run()
    assert (push.reason, push.steps, push.failed_step, push.residual_force) == ("equilibrium", 1, 0, 0.0)
    assert push.frames is None
    assert push.final[4].tolist() == [20.0, 2.5]


def straight_rod_scene(rod: dict, stress: list, end: tuple[float, float] = (100.0, 0.0)) -> object:
    """A 100 um straight rod from the origin to ``end`` at 5 um spacing (21 points), 2.5 um
    per time step."""
    return scene_from_dict(
        scene_dict(
            [{"polyline_um": [[0, 0], list(end)]}],
            [{"stress": stress}],
            model={
                "reading": "rod",
                "rest_length_um": 5.0,
                "speed_um_per_s": 25.0,
                "dt_s": 0.1,
                "rod": rod,
            },
        )
    )


SLIDING = {"bending_stiffness_nN_um2": 1000.0, "mu": 0.4, "normal_load_nN_per_um": 2.5}


@pytest.mark.parametrize("direction", [(1.0, 0.0), (0.6, 0.8)])
def test_steady_sliding_needs_one_newton_iteration_per_step(direction):
    """Pulled 20 um along its axis (8 steps; along x, and along a diagonal where both
    coordinates move): from step 3 on the rod slides as a whole with its tension already
    built up, so the predictor (the previous step's motion repeated) is the equilibrium
    and Newton's first step is below the tolerance."""
    ux, uy = direction
    end = (100 * ux, 100 * uy)
    pull = [[120 * ux, 120 * uy]]
    push = run_scene(straight_rod_scene(SLIDING, [{"index": 20, "path_um": pull}], end)).pushes[0]
    assert (push.reason, push.steps) == ("equilibrium", 8)
    assert push.newton_iterations[2:] == [1] * 6
    assert all(isinstance(k, int) and k >= 1 for k in push.newton_iterations)


def test_a_step_that_never_converges_is_halved_four_times_then_reported():
    """One Newton iteration allowed: each try costs 4 iterations (direct, two continuation
    stages, final; see above); the step and its first halves down to 1/16 are tried (5
    tries, 20 iterations), then the push stops at step 1, not converged, with the force
    left on a free point."""
    push = run_scene(
        straight_rod_scene({**SLIDING, "max_iterations": 1}, [{"index": 20, "path_um": [[100, 5]]}])
    ).pushes[0]
    assert (push.reason, push.steps, push.failed_step, push.stationary) == ("not_converged", 1, 1, False)
    assert push.newton_iterations == [20]
    assert 0 < push.residual_force < np.inf


def test_two_stress_points_each_reach_their_own_target():
    push = run_scene(
        straight_rod_scene(SLIDING, [{"index": 0, "path_um": [[0, 5]]}, {"index": 20, "path_um": [[100, 5]]}])
    ).pushes[0]
    assert (push.reason, push.steps) == ("equilibrium", 2)
    assert push.final[0].tolist() == [0.0, 5.0]
    assert push.final[20].tolist() == [100.0, 5.0]


def test_frames_streamed_are_the_positions_after_each_step():
    seen = []
    result = run_scene(rod_push_scene(), keep_frames=True, on_frame=lambda i, n, pos: seen.append(pos.copy()))
    push = result.pushes[0]
    assert [s.tolist() for s in seen] == [f.tolist() for f in push.frames]
    assert seen[0][4].tolist() == [20.0, 2.5]


def test_a_free_first_point_is_solved_as_exactly():
    """The hand spring the other way round: free point at the origin, held point at (6, 0).
    The held point's row and column are cut out of the Hessian (down to DOF 0), so the
    first Newton step is +1 um (to rounding) and the second within the tolerance."""
    x, lay = chain([[0.0, 0.0], [6.0, 0.0]], [False, True], [5.0], [2.0])
    sol = solve_step(x, x.copy(), lay, max_iterations=2, tolerance_um=1e-8)
    assert (sol.converged, sol.iterations) == (True, 2)
    assert sol.last_step_um < 1e-15
    assert x == pytest.approx(np.array([[1.0, 0.0], [6.0, 0.0]]), abs=1e-15)


def test_newton_direction_uses_the_full_hessian_when_it_is_positive_definite():
    """A bent three-point rod near its natural shape (stretched springs, small bending):
    the full Hessian is positive definite, and the direction is -H^-1 g on the free DOFs,
    H including the curvature of the turning angle that the convex fallback drops."""
    lay = RodLayout(
        points=np.arange(3),
        fixed=np.array([True, False, False]),
        s0=np.arange(2, dtype=np.int64),
        rest_um=np.array([5.0, 5.0]),
        k_stretch=np.array([10.0, 10.0]),
        j0=np.zeros(1, np.int64),
        theta0=np.array([0.3]),
        k_bend=np.array([50.0]),
        friction_force=np.zeros(3),
        eps_um=1e-3,
    )
    x = np.array([[0.0, 0.0], [5.2, 0.0], [10.0, 2.5]])
    fixed = np.repeat(lay.fixed, 2)
    grad = energy(x, x, lay, order=1)[1]
    grad[fixed] = 0.0
    ab = energy(x, x, lay, order=2)[2]
    h = np.zeros((6, 6))
    for k in range(ab.shape[0]):
        for c in range(6 - k):
            h[c + k, c] = h[c, c + k] = ab[k, c]
    free = ~fixed
    hf = h[np.ix_(free, free)]
    assert np.linalg.eigvalsh(hf).min() > 0
    expected = np.linalg.solve(hf, -grad[free])
    step = newton_direction(x, x, lay, grad, fixed)
    assert step[free] == pytest.approx(expected, rel=1e-9)
    assert not np.allclose(energy(x, x, lay, order=2, convex=True)[2], ab)  # the fallback differs


def test_no_iteration_allowed_reports_no_step_and_the_force_left():
    """max_iterations 0 (the scene refuses it, a caller may not): nothing moves, not
    converged, no step taken (inf), the spring's 2 nN left on the free point."""
    x, lay = spring()
    sol = solve_step(x, x.copy(), lay, max_iterations=0, tolerance_um=1e-8)
    assert (sol.converged, sol.iterations, sol.residual_force, sol.last_step_um) == (False, 0, 2.0, math.inf)
    assert x.tolist() == [[0.0, 0.0], [6.0, 0.0]]


def test_the_tolerance_bounds_each_points_move_not_the_whole_step():
    """Held (0,0), free (6,0) and (12,0), rests 5: the exact Newton step moves the points by
    1 and 2 um (the whole step is sqrt(5) = 2.24 um long). A tolerance of 2.1 um bounds every
    point's move: converged in one iteration."""
    x, lay = chain([[0.0, 0.0], [6.0, 0.0], [12.0, 0.0]], [True, False, False], [5.0, 5.0], [2.0, 2.0])
    sol = solve_step(x, x.copy(), lay, max_iterations=1, tolerance_um=2.1)
    assert sol.converged and sol.iterations == 1
    assert sol.last_step_um == pytest.approx(2.0, rel=1e-14)
    assert x == pytest.approx(np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]]), abs=1e-14)
