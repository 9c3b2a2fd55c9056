"""The net reading (sim_core/model/readings/net.py): its update worked out by hand, its deadband at the exact
edge, its refusal of unstable alphas, divergence reported as such, the compiled kernel equal to
the plain one bit for bit, and its invariants over random pushes (hypothesis, derandomized)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sim_core.errors import InputError
from sim_core.files.scene import load_scene
from sim_core.model.chain import ChainState, RobotSlice
from sim_core.model.params import ModelParams
from sim_core.model.push import PushRun
from sim_core.model.readings.net import NET_ALPHA_MAX, build_net_plan, relax_net_plain
from sim_core.model.readings.registry import get_engine
from sim_core.model.runner import run_scene
from tests.conftest import SCENES
from tests.model.test_engine_invariants_on_random_pushes import Case, cases

NET_SETTINGS = settings(
    max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)


def line_state(xs: list[float], rest: float, pinned: tuple[int, ...] = ()) -> ChainState:
    """One robot of points on the x axis at ``xs`` (um), every spring of rest length ``rest``."""
    n = len(xs)
    positions = np.column_stack([np.asarray(xs, dtype=np.float64), np.zeros(n)])
    rest_um = np.append(np.full(n - 1, rest), np.nan)
    pins = np.zeros(n, dtype=bool)
    pins[list(pinned)] = True
    return ChainState(positions, rest_um, pins, [RobotSlice("r", 0, n)])


def relax_once(state: ChainState, stress: list[int], alpha: float, threshold: float, engine: str) -> None:
    plan, _ = build_net_plan(state, stress, threshold)
    get_engine(engine, "net")(state.positions, plan, alpha, 1)


ENGINES = ["plain", "compiled"]


# ---- one sub-step, by hand


@pytest.mark.parametrize("engine", ENGINES)
def test_one_pull_moves_by_alpha_times_the_stretch(engine):
    """Point 1 at x = 10, its only spring (rest 5) to the stress point at 0: stretch 5 um, so
    one sub-step at alpha 0.37 moves it 0.37 * 5 = 1.85 um toward the stress point."""
    state = line_state([0.0, 10.0], 5.0)
    relax_once(state, [0], 0.37, 0.05, engine)
    assert state.positions[1, 0] == 10.0 - 0.37 * (10.0 - 5.0)
    assert state.positions[1, 0] == pytest.approx(8.15, abs=1e-12)
    assert state.positions[1, 1] == 0.0 and tuple(state.positions[0]) == (0.0, 0.0)


@pytest.mark.parametrize("engine", ENGINES)
def test_all_points_move_from_the_substeps_starting_positions(engine):
    """Points at 0 (stress), 10, 20, rest 5, alpha 0.2. Point 1 is pulled 5 um each way: it stays.
    Point 2 is pulled 5 um toward point 1's *starting* position: 20 - 0.2 * 5 = 19. (Updated in
    order, as Gauss-Seidel, point 2 would see point 1 unmoved too here, so a second sub-step tells
    them apart: point 1 is then pulled 5 toward 0 and 4 toward 19, so it moves -0.2 to 9.8, and
    point 2 moves 0.2 * 4 toward 10 to 18.2.)"""
    state = line_state([0.0, 10.0, 20.0], 5.0)
    relax_once(state, [0], 0.2, 0.05, engine)
    assert state.positions[:, 0].tolist() == [0.0, 10.0, 20.0 - 0.2 * 5.0]
    relax_once(state, [0], 0.2, 0.05, engine)
    assert state.positions[:, 0] == pytest.approx([0.0, 9.8, 18.2], abs=1e-12)


@pytest.mark.parametrize("engine", ENGINES)
def test_deadband_edge_exactly_at_the_limit_does_not_pull(engine):
    """Rest 4 um, threshold 0.25: the deadband is exactly 1 um. A spring 5 um long (stretch
    exactly 1 um) does not pull; one ulp longer does, by alpha times its stretch."""
    at = line_state([0.0, 5.0], 4.0)
    relax_once(at, [0], 0.37, 0.25, engine)
    assert at.positions[1, 0] == 5.0
    above_x = math.nextafter(5.0, math.inf)
    above = line_state([0.0, above_x], 4.0)
    relax_once(above, [0], 0.37, 0.25, engine)
    assert above.positions[1, 0] == above_x - 0.37 * (above_x - 4.0)
    assert above.positions[1, 0] < above_x


@pytest.mark.parametrize("engine", ENGINES)
def test_compressed_spring_never_pushes(engine):
    state = line_state([0.0, 2.0], 5.0)
    relax_once(state, [0], 0.5, 0.0, engine)
    assert state.positions[1, 0] == 2.0


@pytest.mark.parametrize("engine", ENGINES)
def test_pins_and_stress_points_never_move_but_pull(engine):
    """Pin at point 2 of 0, 10, 20, 30 (stress 0): point 1 is pulled by 0 and by the pin at 20,
    equally, so stays; point 3 is pulled toward the pin, 30 - 0.5 * 5 = 27.5."""
    state = line_state([0.0, 10.0, 20.0, 30.0], 5.0, pinned=(2,))
    plan, _ = build_net_plan(state, [0], 0.05)
    assert plan.point.tolist() == [1, 3]
    relax_once(state, [0], 0.5, 0.05, engine)
    assert state.positions[:, 0].tolist() == [0.0, 10.0, 20.0, 27.5]


# ---- stability


def test_alpha_above_half_refused_with_reason_and_remedy():
    ModelParams(reading="net", alpha=NET_ALPHA_MAX)
    with pytest.raises(ValueError, match=r"alpha: expected alpha <= 0.5 under reading net") as err:
        ModelParams(reading="net", alpha=math.nextafter(0.5, 1.0))
    text = str(err.value)
    assert "1 - 4*alpha" in text and "substeps" in text and "\n" not in text
    ModelParams(reading="follow", alpha=0.9)  # the other readings keep 0 < alpha <= 1


def test_scene_with_net_and_alpha_09_refused_at_load(tmp_path):
    raw = json.loads((SCENES / "fig2b-alpha-0.9.json").read_text())
    raw["model"].update(reading="net", alpha=0.9, substeps=10)  # the paper's Fig. 2B numbers
    path = tmp_path / "net-0.9.json"
    path.write_text(json.dumps(raw))
    with pytest.raises(InputError) as err:
        load_scene(path)
    message = str(err.value)
    assert "model.alpha" in message and "zig-zag" in message and "\n" not in message


def test_zigzag_mode_grows_by_one_minus_four_alpha():
    """The reason for the limit, checked on the linear chain: interior points of a long straight
    chain with threshold 0, stretched to 10 um springs (rest 5) and given a small zig-zag; one
    sub-step multiplies the zig-zag's amplitude by 1 - 4 alpha (the uniform stretch pulls
    every interior point equally both ways)."""
    for alpha in (0.2, 0.37, 0.5, 0.6):
        xs = np.arange(0.0, 210.0, 10.0)
        state = line_state(xs.tolist(), 5.0, pinned=(0, len(xs) - 1))
        zig = 1e-6 * (-1.0) ** np.arange(len(xs))
        zig[[0, -1]] = 0.0
        state.positions[:, 1] = zig
        plan, _ = build_net_plan(state, [0], 0.0)  # the stress point is pinned too: any index works
        before = state.positions[10, 1]
        relax_net_plain(state.positions, plan, alpha, 1)
        ratio = state.positions[10, 1] / before
        # Transverse stiffness of a spring stretched to twice its rest length is (d - l) / d = 1/2.
        assert ratio == pytest.approx(1 - 4 * alpha * 0.5, abs=1e-6), alpha
        # Along the chain the stiffness is 1: an axial zig-zag grows by 1 - 4 alpha.
        axial = line_state(xs.tolist(), 5.0, pinned=(0, len(xs) - 1))
        axial.positions[:, 0] += zig
        relax_net_plain(axial.positions, plan, alpha, 1)
        assert (axial.positions[10, 0] - xs[10]) / zig[10] == pytest.approx(1 - 4 * alpha, abs=1e-6)


def unstable_net_engine(positions, plan, alpha, substeps):
    """The real net kernel at alpha 0.9, which the parameters refuse: injects a true divergence."""
    relax_net_plain(positions, plan, 0.9, substeps)


def test_divergence_is_a_stop_reason_and_never_nan():
    """A taut chain (springs 15 um, rest 5) between a still stress point and a pin, with a 1e-6 um
    kink across it: at alpha 0.9 the kink grows by |1 - 4 * 0.9 * 10 / 15| = 1.4 per sub-step
    (more as it lengthens the springs) until the coordinates leave any sane range."""
    xs = [15.0 * k for k in range(12)]
    state = line_state(xs, 5.0, pinned=(len(xs) - 1,))
    state.positions[1:-1, 1] = 1e-6 * (-1.0) ** np.arange(1, len(xs) - 1)
    params = ModelParams(reading="net", alpha=0.5, max_steps=1000)
    run = PushRun(state, params, [0], engine=unstable_net_engine, keep_frames=True)
    run.add_waypoint(0, (0.0, 0.0))
    result = run.run()
    assert result.reason == "diverged" and not result.stationary
    assert np.isfinite(result.final).all() and np.isfinite(state.positions).all()
    assert all(np.isfinite(f).all() for f in result.frames)
    assert np.abs(result.final).max() > 1e3  # it did run away before it was stopped
    assert result.steps < 100
    # At the accepted alpha 0.5 the same chain settles.
    calm = line_state(xs, 5.0, pinned=(len(xs) - 1,))
    calm.positions[1:-1, 1] = 1e-6 * (-1.0) ** np.arange(1, len(xs) - 1)
    settled = PushRun(calm, params, [0])
    settled.add_waypoint(0, (0.0, 0.0))
    assert settled.run().reason in ("within_threshold", "fixed_point")


def test_nan_from_an_engine_is_reported_as_divergence():
    scene = load_scene(SCENES / "fig2a.json").with_params(ModelParams(reading="net"))

    def nan_engine(positions, plan, alpha, substeps):
        positions[5, 1] = math.nan

    result = run_scene(scene, engine=nan_engine)
    assert result.pushes[0].reason == "diverged" and result.pushes[0].steps == 1
    assert not result.converged
    assert np.array_equal(result.state.positions, result.initial)  # as before the step


def test_equivalence_n_substeps_vs_2n_at_half_alpha():
    """The remedy the refusal names, measured on Fig. 2A: 10 sub-steps at alpha 0.5 and 20 at
    0.25 end within 0.19 um of each other at every point, less than the deadband (0.25 um)."""
    scene = load_scene(SCENES / "fig2a.json")
    a = run_scene(scene.with_params(scene.params.with_changes(reading="net", alpha=0.5, substeps=10)))
    b = run_scene(scene.with_params(scene.params.with_changes(reading="net", alpha=0.25, substeps=20)))
    gap = np.hypot(*(a.state.positions - b.state.positions).T).max()
    assert gap == pytest.approx(0.185, abs=0.002)
    assert gap < 0.25


# ---- compiled equals plain, bit for bit

kernel = pytest.importorskip("sim_core.model.readings.kernel")  # numba, for every compiled kernel
needs_numba = pytest.mark.skipif(kernel.compile_status() == "unavailable", reason="numba not installed")


@needs_numba
@pytest.mark.parametrize("name", ["fig2a", "fig3c", "fig4b-U", "fig4b-K", "fig4b-P"])
@pytest.mark.parametrize("alpha", [0.2, 0.37, 0.5])
def test_compiled_equals_plain_on_the_paper_scenes(name, alpha):
    """Several pushes (3C), two stress points (U), two robots (K), at alphas that are not powers of 2."""
    scene = load_scene(SCENES / f"{name}.json")
    scene = scene.with_params(scene.params.with_changes(reading="net", alpha=alpha))
    plain = run_scene(scene, engine="plain", keep_frames=True)
    fast = run_scene(scene, engine="compiled", keep_frames=True)
    assert [p.steps for p in plain.pushes] == [p.steps for p in fast.pushes]
    for p, f in zip(plain.pushes, fast.pushes):
        assert all(a.tobytes() == b.tobytes() for a, b in zip(p.frames, f.frames))


@pytest.mark.slow  # many random pushes run to rest
@needs_numba
@NET_SETTINGS
@given(case=cases(reading="net", n_robots=(1, 3), n_stress=(1, 4)), alpha=st.sampled_from([0.2, 0.37, 0.45]))
def test_compiled_equals_plain_with_pins_robots_and_stress_points(case, alpha):
    params = case.params.with_changes(alpha=alpha)
    results = []
    for engine in ENGINES:
        state = case.state()
        run = PushRun(state, params, case.stress, engine=engine, keep_frames=True)
        for k, path in enumerate(case.paths):
            for point in path:
                run.add_waypoint(k, point)
        results.append(run.run())
    plain, fast = results
    assert (plain.steps, plain.reason) == (fast.steps, fast.reason)
    assert all(a.tobytes() == b.tobytes() for a, b in zip(plain.frames, fast.frames))


# ---- invariants under net


@NET_SETTINGS
@given(cases(reading="net", n_stress=(1, 3)))
def test_net_results_finite_and_pins_hold(case):
    state, result = case.run()
    pinned = state.pinned
    for frame in [*result.frames, result.final]:
        assert np.isfinite(frame).all()
        assert np.array_equal(frame[pinned], result.start[pinned])


@pytest.mark.slow  # many random pushes run to rest
@NET_SETTINGS
@given(cases(reading="net", n_stress=(1, 3)))
def test_net_stationary_end_has_every_spring_within_the_deadband(case):
    params = case.params.with_changes(max_steps=5000)
    state, result = Case(params, case.robots, case.stress, case.paths).run(keep_frames=False)
    if result.reason == "within_threshold":
        lengths = state.spring_lengths()
        for robot in state.robots:
            if any(robot.start <= s < robot.stop for s in result.stress) and robot.count > 1:
                sl = slice(robot.start, robot.stop - 1)
                rest = state.rest_um[sl]
                assert (lengths[sl] - rest <= params.threshold * rest).all()
    else:
        # Pins and several stress points can hold a spring stretched forever (a fixed point), and
        # a small alpha with a zero threshold can need more than 5000 steps to settle (the slowest
        # mode of a 7-point chain at alpha 1/16 decays by about 0.997 a step); what must never
        # happen at alpha <= 0.5 is a divergence or a non-finite position.
        assert result.reason in ("fixed_point", "step_limit"), result.reason
        assert np.isfinite(state.positions).all()


@NET_SETTINGS
@given(cases(reading="net", n_stress=(1, 3)))
def test_net_points_stay_inside_the_box_of_start_and_paths(case):
    """alpha <= 0.5 makes every move a convex combination of a point and its neighbours, so no
    point leaves the bounding box of the start positions and the stress points' waypoints."""
    _, result = case.run()
    corners = np.vstack([result.start, *(np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in case.paths)])
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    for frame in [*result.frames, result.final]:
        assert (frame >= lo).all() and (frame <= hi).all()


@NET_SETTINGS
@given(st.floats(min_value=0.5, max_value=1.0, exclude_min=True))
def test_net_alpha_above_half_always_refused(alpha):
    with pytest.raises(ValueError, match="zig-zag"):
        ModelParams(reading="net", alpha=alpha)
    ModelParams(reading="follow", alpha=alpha)
