"""Batched variants end where each variant run on its own ends, to the bit.

Variants of one scene that differ only in model numbers run each push in one compiled call
(:mod:`sim_core.model.batch_run`). Per reading at alpha 0.2, 0.37 and 0.5, on a robot with a
pin and two stress points (one by index, one nearest a point) beside an undriven robot, with
late waypoints, a late release and a second push that re-pins the robot and resolves its
stress point from each variant's own positions: every variant's final positions (bytes),
step counts and stop reasons equal ``run_scene``'s, plain and compiled. Variants stop at
different steps; a diverging variant and one at its step limit among converging ones keep
their own ends; variants that change the shape (rest length, reading) fall back to separate
groups; the plain engine runs one at a time; a push that cannot start gives each variant
the error ``run_scene`` gives. Hypothesis draws random parameter sets for the same identity.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim_core.errors import InputError
from sim_core.model import batch_run
from sim_core.model.params import ModelParams
from sim_core.model.runner import run_scene
from sim_core.model.specs import PushSpec, RobotSpec, Scene, StressSpec
from sim_core.studies import batch as studies_batch
from sim_core.studies.batch import (
    VariantError,
    VariantResult,
    param_variants,
    run_param_variants,
    run_scene_variants,
    run_variant,
)
from tests.readings import SPRING_READINGS, compiled_engine_or_skip

ALPHAS = (0.2, 0.37, 0.5)


def two_push_scene(reading: str, **numbers: Any) -> Scene:
    """Robot ``a`` (22 points, bent, pinned at 3) driven at index 10 and nearest (100, 10) with late
    waypoints and a release at step 6; then re-pinned at 0 and driven nearest (60, 5); robot
    ``b`` undriven beside it."""
    params = ModelParams(reading=reading, **{"threshold": 0.03, "max_steps": 400, **numbers})
    first = PushSpec(
        stress=(
            StressSpec("a", ((50.0, 12.0), (55.0, 20.0)), index=10, path_steps=(0, 2)),
            StressSpec("a", ((90.0, 35.0), (80.0, 45.0), (70.0, 40.0)), near_um=(100.0, 10.0),
                       path_steps=(4, 4, 9)),
        ),
        release_step=6,
    )
    second = PushSpec(
        stress=(StressSpec("a", ((70.0, -20.0),), near_um=(60.0, 5.0)),),
        pins=(("a", (0,)),),
    )
    robots = (
        RobotSpec("a", ((0.0, 0.0), (60.0, 0.0), (100.0, 10.0)), (3,)),
        RobotSpec("b", ((0.0, 30.0), (0.0, 70.0))),
    )
    return Scene(params=params, robots=robots, pushes=(first, second), name="two-push")


def assert_same(batched: VariantResult | VariantError, alone: VariantResult) -> None:
    assert isinstance(batched, VariantResult)
    assert (batched.steps, batched.reasons) == (alone.steps, alone.reasons)
    assert batched.final.keys() == alone.final.keys()
    for name in alone.final:
        assert batched.final[name].tobytes() == alone.final[name].tobytes(), name


def batch_sizes(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Records the size of every group that reaches the batched path."""
    sizes: list[int] = []
    real = studies_batch.run_scene_batch

    def counted(scene: Scene, params: list[ModelParams], engine: str = "auto") -> Any:
        got = real(scene, params, engine)
        if got is not None:
            sizes.append(len(params))
        return got

    monkeypatch.setattr(studies_batch, "run_scene_batch", counted)
    return sizes


@pytest.mark.parametrize("reading", SPRING_READINGS)
def test_batched_variants_equal_each_variant_run_alone(reading: str, monkeypatch: pytest.MonkeyPatch) -> None:
    compiled = compiled_engine_or_skip()
    scene = two_push_scene(reading)
    grid = [
        {"alpha": a, "threshold": t, "substeps": n, "speed_um_per_s": v}
        for a in ALPHAS
        for t, n, v in ((0.01, 10, 25.0), (0.08, 3, 40.0))
    ]
    variants = param_variants(scene, grid)
    sizes = batch_sizes(monkeypatch)
    batched = run_scene_variants(variants, engine=compiled)
    assert sizes == [len(grid)]  # one group: every variant went through the batched call
    for k, variant in enumerate(variants):
        plain = run_variant(variant, k, "plain")
        assert_same(batched[k], plain)
        assert_same(batched[k], run_variant(variant, k, compiled))
    # The case moves the chain, stops variants at different steps and keeps robot b still.
    assert len({r.steps for r in batched if isinstance(r, VariantResult)}) > 3
    first = batched[0]
    assert isinstance(first, VariantResult)
    start = scene.initial_state()
    assert not np.array_equal(first.final["a"], start.points("a"))
    assert np.array_equal(first.final["b"], start.points("b"))


def test_the_second_push_starts_from_each_variants_own_positions() -> None:
    """The second push's stress point is the one nearest (60, 5) on each variant's shape after
    the first push, so its path starts where that variant left it: not the same for all."""
    compiled = compiled_engine_or_skip()
    scene = two_push_scene("net")
    grid = [{"threshold": t} for t in (0.0, 0.05, 0.3)]
    got = run_param_variants(scene, grid, engine=compiled)
    alone = [run_scene(v, engine="plain") for v in param_variants(scene, grid)]
    for k, (res, ref) in enumerate(zip(got, alone)):
        assert res.steps == tuple(p.steps for p in ref.pushes)
        assert res.final["a"].tobytes() == ref.state.points("a").tobytes(), k
    starts = {tuple(ref.pushes[1].start[ref.pushes[1].stress[0]]) for ref in alone}
    assert len(starts) == 3


@pytest.mark.parametrize("engine", ["compiled", "plain"])
def test_a_diverging_variant_and_one_at_its_step_limit_keep_their_own_ends(engine: str) -> None:
    """A pinned zig-zag chain pulled taut: at net alpha 0.9 (past the refused limit, forced) it
    diverges, with max_steps 7 it stops at its limit, the others settle to a fixed point at
    their own steps; each as it ends alone (one at a time through the same engine's whole push;
    compiled and plain are bit-identical: test_whole_push_equals_stepped_push.py). The plain
    engine batches net in NumPy (net_batch_plain), the compiled one in numba."""
    compiled = compiled_engine_or_skip() if engine == "compiled" else "plain"
    zigzag = tuple((5.0 * i, 0.3 * (-1) ** i) for i in range(40))
    push = PushSpec(stress=(StressSpec("a", ((345.0, 0.0),), near_um=(195.0, 0.3)),))
    numbers = {"reading": "net", "threshold": 0.0, "max_steps": 600, "tolerance_um": 1e-3}
    base = Scene(params=ModelParams(**numbers), robots=(RobotSpec("a", zigzag, (0,)),), pushes=(push,))
    grid = [{"threshold": 0.05}, {"alpha": 0.3}, {"max_steps": 7}, {"alpha": 0.4, "threshold": 0.1}]
    variants = param_variants(base, grid)
    object.__setattr__(variants[1].params, "alpha", 0.9)
    batched = run_scene_variants(variants, engine=compiled)
    alone = [run_variant(v, k, compiled) for k, v in enumerate(variants)]
    for b, a in zip(batched, alone):
        assert_same(b, a)
    ends = [(a.steps[0], a.reasons[0]) for a in alone]
    assert [r for _, r in ends] == ["fixed_point", "diverged", "step_limit", "fixed_point"]
    assert ends[2][0] == 7 and ends[0][0] != ends[3][0]
    assert np.isfinite(batched[1].final["a"]).all()  # type: ignore[union-attr]


def test_shape_changing_variants_run_in_groups_of_their_own(monkeypatch: pytest.MonkeyPatch) -> None:
    """A new rest length (another resampling) or reading is another chain: those variants are
    batched only with variants of the same rest length and reading."""
    compiled = compiled_engine_or_skip()
    scene = two_push_scene("net")
    grid = [
        {"rest_length_um": r, "reading": name, "threshold": t}
        for r in (4.0, 5.0)
        for name in ("net", "follow")
        for t in (0.02, 0.06)
    ]
    sizes = batch_sizes(monkeypatch)
    variants = param_variants(scene, grid)
    batched = run_scene_variants(variants, engine=compiled)
    assert sizes == [2, 2, 2, 2]
    for k, variant in enumerate(variants):
        assert_same(batched[k], run_variant(variant, k, "plain"))
    assert len(batched[0].final["a"]) != len(batched[2 * 2].final["a"])  # type: ignore[union-attr]


def test_the_plain_engine_runs_one_at_a_time_with_the_same_results(monkeypatch: pytest.MonkeyPatch) -> None:
    scene = two_push_scene("follow")
    grid = [{"threshold": t} for t in (0.02, 0.1)]
    sizes = batch_sizes(monkeypatch)
    plain = run_param_variants(scene, grid, engine="plain")
    assert sizes == []
    assert batch_run.run_scene_batch(scene, [scene.params], "plain") is None
    for k, variant in enumerate(param_variants(scene, grid)):
        assert_same(plain[k], run_variant(variant, k, "plain"))


def test_a_push_that_cannot_start_gives_every_variant_run_scenes_error() -> None:
    """Both stress points nearest the same place resolve to one point: each variant gets the
    one-line error run_scene raises (file, field, words), the batched path as the single run."""
    compiled = compiled_engine_or_skip()
    same = PushSpec(
        stress=(
            StressSpec("a", ((10.0, 10.0),), near_um=(20.0, 0.0)),
            StressSpec("a", ((30.0, 10.0),), near_um=(20.0, 0.5)),
        )
    )
    scene = Scene(
        params=ModelParams(reading="net"), robots=(RobotSpec("a", ((0.0, 0.0), (40.0, 0.0))),),
        pushes=(same,), name="same-point",
    )
    with pytest.raises(InputError) as alone:
        run_scene(scene, engine="plain")
    batched = run_scene_variants(param_variants(scene, [{"alpha": 0.2}, {"alpha": 0.3}]), engine=compiled)
    assert all(isinstance(b, VariantError) and str(b.error) == str(alone.value) for b in batched)
    with pytest.raises(InputError, match="distinct stress points"):
        run_param_variants(scene, [{"alpha": 0.2}, {"alpha": 0.3}], engine=compiled)


def test_batched_variants_must_share_the_chain() -> None:
    scene = two_push_scene("net")
    params = [scene.params, scene.params.with_changes(rest_length_um=4.0)]
    with pytest.raises(ValueError, match="share the reading and the rest length"):
        batch_run.run_scene_batch(scene, params)


NUMBERS = st.fixed_dictionaries(
    {
        "alpha": st.floats(0.05, 0.5),
        "threshold": st.floats(0.0, 0.3),
        "substeps": st.integers(1, 12),
        "speed_um_per_s": st.floats(5.0, 60.0),
        "dt_s": st.sampled_from([0.05, 0.1, 0.137]),
        "max_steps": st.integers(5, 300),
        "tolerance_um": st.sampled_from([1e-9, 1e-3, 0.05]),
    }
)


@settings(max_examples=25, deadline=None)
@given(reading=st.sampled_from(SPRING_READINGS), grid=st.lists(NUMBERS, min_size=2, max_size=5))
def test_random_parameter_sets_batched_equal_alone(reading: str, grid: list[dict[str, Any]]) -> None:
    compiled = compiled_engine_or_skip()
    scene = two_push_scene(reading)
    variants = param_variants(scene, grid)
    batched = run_scene_variants(variants, engine=compiled)
    for k, variant in enumerate(variants):
        assert_same(batched[k], run_variant(variant, k, compiled))
