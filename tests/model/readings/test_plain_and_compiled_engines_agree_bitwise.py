"""Plain and compiled engines agree to the last bit, on random pushes in every reading.

The compiled kernel documents results equal to the plain path's "to the last
bit". Alpha 0.5 (a power of two) would hide a changed rounding, so alpha,
the threshold and the rest length are drawn at random, with pins, several
robots and several stress points; sub-steps include 1 and more than 1 (the
kernel's wavefront order is used only for > 1 and one stress point without
pins, which every third seed gives). Each case is built from
``numpy.random.default_rng(seed)``: a failure names its seed, and
``pytest -k 'seed7'`` reruns it alone. No tolerance: ``np.array_equal``.
"""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.model.chain import ChainState
from sim_core.model.params import ModelParams
from sim_core.model.push import PushRun
from tests.readings import SPRING_READINGS, compiled_engine_or_skip

SEEDS = range(16)


def random_params(rng: np.random.Generator, reading: str) -> ModelParams:
    common = {
        "reading": reading,
        "rest_length_um": float(rng.uniform(2.0, 9.0)),
        "threshold": float(rng.choice([0.0, rng.uniform(0.0, 0.02), rng.uniform(0.02, 0.3)])),
        "substeps": int(rng.choice([1, int(rng.integers(2, 13))])),
        "speed_um_per_s": float(rng.uniform(5.0, 60.0)),
        "max_steps": int(rng.integers(5, 40)),
    }
    alpha = float(rng.uniform(0.05, 1.0))
    try:
        return ModelParams(alpha=alpha, **common)
    except ValueError:  # a reading that limits alpha (net: at most 0.5)
        return ModelParams(alpha=float(rng.uniform(0.05, 0.5)), **common)


def random_case(seed: int, reading: str) -> tuple[ChainState, ModelParams, list[int], list[np.ndarray]]:
    """Robots, parameters, stress points and their paths, all from ``seed``."""
    rng = np.random.default_rng(seed)
    params = random_params(rng, reading)
    simple = seed % 3 == 0  # one stress point, no pins: the kernel's wavefront order
    robots = []
    for r in range(1 if simple else int(rng.integers(1, 3))):
        steps = rng.normal(0.0, 1.0, (int(rng.integers(1, 5)), 2))
        steps *= rng.uniform(10.0, 40.0) / np.hypot(steps[:, 0], steps[:, 1]).clip(1e-9)[:, None]
        poly = np.vstack([rng.uniform(-50, 50, 2), steps]).cumsum(axis=0)
        robots.append((f"r{r}", poly.tolist(), []))
    state = ChainState.from_polylines(robots, params.rest_length_um)
    n = len(state.positions)
    if not simple:
        state.pinned[rng.random(n) < 0.15] = True
    free = np.flatnonzero(~state.pinned)
    k = 1 if simple else int(rng.integers(1, min(3, len(free)) + 1))
    stress = sorted(int(i) for i in rng.choice(free, size=k, replace=False))
    paths = [
        state.positions[s] + rng.normal(0.0, 8.0, (int(rng.integers(1, 4)), 2)).cumsum(axis=0) for s in stress
    ]
    return state, params, stress, paths


def run_with(engine: str, seed: int, reading: str) -> tuple[list[np.ndarray], str, int]:
    state, params, stress, paths = random_case(seed, reading)
    run = PushRun(state, params, stress, keep_frames=True, engine=engine)
    for k, path in enumerate(paths):
        for xy in path:
            run.add_waypoint(k, xy)
    result = run.run()
    assert result.frames is not None
    return result.frames, result.reason, result.steps


@pytest.mark.parametrize("seed", SEEDS, ids=lambda s: f"seed{s}")
@pytest.mark.parametrize("reading", SPRING_READINGS)
def test_compiled_equals_plain_bit_for_bit_on_random_pushes(reading: str, seed: int) -> None:
    compiled = compiled_engine_or_skip()
    plain_frames, plain_reason, plain_steps = run_with("plain", seed, reading)
    fast_frames, fast_reason, fast_steps = run_with(compiled, seed, reading)
    assert (fast_reason, fast_steps) == (plain_reason, plain_steps)
    for step, (a, b) in enumerate(zip(plain_frames, fast_frames), start=1):
        assert np.array_equal(a, b), f"seed {seed}: engines differ after time step {step}"
    # The case really moved something (a case where nothing moves proves nothing).
    assert not np.array_equal(plain_frames[0], plain_frames[-1]) or plain_steps == 1


def test_random_cases_cover_the_kernel_paths() -> None:
    """The seeds give both sub-step regimes, pins, several stress points and robots."""
    cases = [random_case(seed, "follow") for seed in SEEDS]
    assert any(p.substeps == 1 for _, p, _, _ in cases) and any(p.substeps > 1 for _, p, _, _ in cases)
    assert any(s.pinned.any() for s, _, _, _ in cases)
    assert any(len(stress) > 1 for _, _, stress, _ in cases)
    assert any(len(s.robots) > 1 for s, _, _, _ in cases)
    assert any(p.threshold == 0.0 for _, p, _, _ in cases)
    assert all(abs(np.log2(p.alpha) - round(np.log2(p.alpha))) > 1e-6 for _, p, _, _ in cases)


def test_engines_by_name() -> None:
    """"auto" is the compiled kernel where numba is, "plain" the reference; an unknown name
    is refused naming the known ones; the registry loads the compiled kernel again once forgotten."""
    compiled_engine_or_skip()
    from sim_core.model.readings import kernel, net_kernel, sweep_kernel
    from sim_core.model.readings import registry as engines
    from sim_core.model.readings.net import relax_net_plain
    from sim_core.model.readings.sweeps import relax_plain

    expected = {
        "follow": (relax_plain, sweep_kernel.relax_compiled),
        "two-sided": (relax_plain, sweep_kernel.relax_compiled),
        "net": (relax_net_plain, net_kernel.relax_net_compiled),
    }
    for name, (plain, compiled) in expected.items():
        reading = engines.get_chain(name)
        reading.forget_compiled()
        assert reading.kernel("plain") is plain
        assert reading.kernel("compiled") is compiled
        assert reading.kernel("auto") is compiled
        assert reading.kernel() is compiled
        reading.forget_compiled()
        assert reading.kernel("auto") is compiled  # auto loads it too
        with pytest.raises(ValueError, match=r"unknown engine 'fast'; known: compiled, plain"):
            reading.kernel("fast")
    assert engines.compile_status() == kernel.compile_status(engines.compiled_modules())
    assert engines.compile_status() in ("cached", "needs-compile")
    engines.warm_up()
    assert engines.compile_status() == "cached"
