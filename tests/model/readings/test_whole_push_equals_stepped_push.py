"""The compiled whole push (many time steps per numba call) ends where the plain loop ends, to the bit.

Per reading at alpha 0.2, 0.37 and 0.5 (0.37 is no power of two, so a changed rounding
shows), on a robot with a pin and two stress points beside a second, undriven robot:
every frame, the stop reason, the step count and the paths' walked arc equal the plain
engine's one-call-per-step loop. The whole push must really run (``step`` is never
called), in one call or, with the call budget shrunk to one step, in as many calls
as steps; waypoints that arrive late and a late release make the kernel wait where
the plain loop waits; a push started step by step finishes in the kernel; a diverging
net push (alpha forced to 0.9, past the refused limit) ends at the same step with
the positions of the step before.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim_core.model import push as push_module
from sim_core.model.chain import ChainState
from sim_core.model.params import ModelParams
from sim_core.model.push import PushResult, PushRun
from sim_core.model.readings import loop_kernel
from tests.readings import SPRING_READINGS, compiled_engine_or_skip

ALPHAS = (0.2, 0.37, 0.5)


def two_robots() -> ChainState:
    """Robot ``a``: 101.2 um, bent (22 points, 5 um apart), pinned at index 3; robot ``b``
    undriven, 40 um along y beside it."""
    state = ChainState.from_polylines(
        [("a", [[0.0, 0.0], [60.0, 0.0], [100.0, 10.0]], [3]), ("b", [[0.0, 30.0], [0.0, 70.0]], [])], 5.0
    )
    return state


def start(engine: str, reading: str, alpha: float, **params: object) -> PushRun:
    """Stress points a:10 and a:20 driven along two- and three-waypoint paths; the first
    waypoint of a:20 known after step 4, the release at step 6."""
    numbers: dict[str, object] = {"threshold": 0.03, "max_steps": 400, **params}
    model = ModelParams(reading=reading, alpha=alpha, **numbers)  # type: ignore[arg-type]
    state = two_robots()
    run = PushRun(state, model, [10, 20], release_step=6, keep_frames=True, engine=engine)
    run.paths[0].add((50.0, 12.0))
    run.paths[0].add((55.0, 20.0), 2)
    run.paths[1].add((90.0, 35.0), 4)
    run.paths[1].add((80.0, 45.0), 4)
    run.paths[1].add((70.0, 40.0), 9)
    return run


def whole(run: PushRun) -> PushResult:
    """Run to the end through the compiled whole push, failing if a Python step is taken."""

    def no_step() -> None:
        raise AssertionError("PushRun.step was called: the whole push did not run")

    run.step = no_step  # type: ignore[method-assign]
    return run.run()


def assert_same(plain: PushRun, fast: PushRun) -> None:
    a, b = plain.result(), fast.result()
    assert (b.reason, b.steps) == (a.reason, a.steps)
    assert a.frames is not None and b.frames is not None
    assert len(a.frames) == len(b.frames) == a.steps - (a.reason == "diverged")
    for step, (x, y) in enumerate(zip(a.frames, b.frames), start=1):
        assert np.array_equal(x, y), f"frames differ after time step {step}"
    assert np.array_equal(a.final, b.final) and a.threshold_points == b.threshold_points
    assert [p.arc_um for p in fast.paths] == [p.arc_um for p in plain.paths]
    assert [p.position for p in fast.paths] == [p.position for p in plain.paths]
    assert fast.last_move_um == plain.last_move_um


@pytest.mark.parametrize("alpha", ALPHAS)
@pytest.mark.parametrize("reading", SPRING_READINGS)
def test_whole_push_equals_the_plain_loop(reading: str, alpha: float) -> None:
    compiled = compiled_engine_or_skip()
    plain = start("plain", reading, alpha)
    plain.run()
    fast = start(compiled, reading, alpha)
    whole(fast)
    assert_same(plain, fast)
    # The case waits for late waypoints and moves the chain, so it tests something.
    assert plain.steps > 9 and not np.array_equal(plain.start, plain.state.positions)
    b = plain.state.robot("b").start
    assert np.array_equal(plain.state.positions[b:], plain.start[b:])  # robot b undriven


@pytest.mark.parametrize("reading", SPRING_READINGS)
def test_one_step_per_call_and_few_frames_per_call_change_nothing(
    reading: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The call budget cut to one step (and the frame budget to one frame) gives as many
    calls as steps and the same result: a call boundary loses no state."""
    compiled = compiled_engine_or_skip()
    plain = start("plain", reading, 0.37)
    plain.run()
    monkeypatch.setattr(push_module, "WHOLE_PUSH_VISITS", 1)
    monkeypatch.setattr(push_module, "WHOLE_PUSH_FRAME_VALUES", 1)
    fast = start(compiled, reading, 0.37)
    assert fast.whole is not None
    calls = []
    kernel = fast.whole

    def counted(*args: object) -> tuple[int, int, float]:
        calls.append(1)
        return kernel(*args)  # type: ignore[arg-type]

    fast.whole = counted
    whole(fast)
    assert len(calls) == plain.steps
    assert_same(plain, fast)


@pytest.mark.parametrize("reading", SPRING_READINGS)
def test_a_push_stepped_a_while_finishes_in_the_kernel(reading: str) -> None:
    compiled = compiled_engine_or_skip()
    plain = start("plain", reading, 0.2)
    plain.run()
    fast = start(compiled, reading, 0.2)
    for _ in range(7):
        fast.step()
    whole(fast)
    assert_same(plain, fast)


def test_frames_are_reported_per_step_when_only_a_callback_asks() -> None:
    compiled = compiled_engine_or_skip()
    plain = start("plain", "net", 0.37)
    plain.run()
    assert plain.frames is not None
    fast = start(compiled, "net", 0.37)
    fast.frames = None  # no kept frames: only the callback asks for them
    seen: list[tuple[int, np.ndarray]] = []
    fast.on_frame = lambda n, pos: seen.append((n, pos.copy()))
    whole(fast)
    assert [n for n, _ in seen] == list(range(1, plain.steps + 1))
    assert all(np.array_equal(pos, frame) for (_, pos), frame in zip(seen, plain.frames))


def test_every_stop_reason_is_reached_the_same_way() -> None:
    """Step limit at exactly ``max_steps``; a tolerance so large that the first finished step
    is a fixed point; a deadband so wide (0.6) that follow and net end within it."""
    compiled = compiled_engine_or_skip()
    reasons = set()
    for reading in SPRING_READINGS:
        for params in ({"max_steps": 12}, {"tolerance_um": 1e5}, {"threshold": 0.6}):
            plain = start("plain", reading, 0.37, **params)
            plain.run()
            fast = start(compiled, reading, 0.37, **params)
            whole(fast)
            assert_same(plain, fast)
            reasons.add(plain.reason)
            if "max_steps" in params:
                assert (plain.reason, plain.steps) == ("step_limit", 12)
    assert reasons == {"step_limit", "fixed_point", "within_threshold"}


def test_a_diverging_net_push_stops_at_the_same_step_with_the_step_before() -> None:
    """Net at alpha 0.9 across a taut chain grows its zig-zag without bound (net.py's
    docstring): both engines end "diverged" at the same step, keeping the last finite state."""
    compiled = compiled_engine_or_skip()
    runs = []
    for engine in ("plain", compiled):
        model = ModelParams(reading="net", alpha=0.5, threshold=0.0, max_steps=5000)
        object.__setattr__(model, "alpha", 0.9)  # past the refused limit, on purpose
        zigzag = [[5.0 * i, 0.3 * (-1) ** i] for i in range(40)]
        state = ChainState.from_polylines([("a", zigzag, [0])], 1.0)
        last = len(state.positions) - 1
        run = PushRun(state, model, [last], keep_frames=True, engine=engine)
        run.add_waypoint(0, (float(state.positions[last, 0]) + 150.0, 0.0))
        if engine == "plain":
            run.run()
        else:
            whole(run)
        runs.append(run)
    assert runs[0].reason == "diverged"
    assert_same(runs[0], runs[1])
    assert np.isfinite(runs[1].state.positions).all()


def test_the_kernels_divergence_limit_is_the_push_modules() -> None:
    assert loop_kernel.DIVERGED_UM == push_module.DIVERGED_UM
    assert math.isfinite(loop_kernel.DIVERGED_UM)


def test_an_edit_of_the_shared_step_compiles_the_whole_pushes_again() -> None:
    """numba's cache stamps only a function's own file: the whole pushes also carry the stamp
    of loop_kernel.py, whose compiled helpers they call (a stale cache would hide an edit)."""
    compiled_engine_or_skip()
    import os

    from sim_core.model.readings import net_kernel, sweep_kernel

    stat = os.stat(loop_kernel.__file__)
    for fn in (sweep_kernel._sweep_push, net_kernel._net_push):
        stamp = fn._cache._cache_file._source_stamp
        assert stamp[1:] == ((stat.st_mtime, stat.st_size),)
