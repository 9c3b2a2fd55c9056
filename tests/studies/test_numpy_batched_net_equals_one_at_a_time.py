"""The NumPy batched net push ends where each variant run alone under the plain engine ends, to the bit.

:mod:`sim_core.model.readings.net_batch_plain` runs many variants of one push vectorised across
them, without numba. On the two-push scene of test_batched_variants_equal_one_at_a_time.py (a
pin, two stress points, late waypoints and release, a second push resolved from each variant's
own positions) at alpha 0.2, 0.37 and 0.5 with sub-step counts 1 to 10 in one batch, every
variant's final positions (bytes), steps and stop reasons equal ``run_scene`` under "plain";
a diverging variant and one at its step limit among converging ones keep their own ends;
two driven robots side by side do not pull each other across their gap (no spring there);
hypothesis draws random parameter sets.
"""

from __future__ import annotations

import sys
import types
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim_core.model import batch_run, push
from sim_core.model.params import ModelParams
from sim_core.model.readings import net_batch_plain
from sim_core.model.readings.registry import get_chain
from sim_core.model.specs import PushSpec, RobotSpec, Scene, StressSpec
from sim_core.studies.batch import param_variants, run_scene_variants, run_variant
from sim_core.studies.engine_choice import BATCHED_COMPILED_FROM_VISITS, choose_batch_engine
from tests.studies.test_batched_variants_equal_one_at_a_time import (
    ALPHAS,
    NUMBERS,
    assert_same,
    batch_sizes,
    two_push_scene,
)


def test_the_plain_engine_gives_the_numpy_batched_push_for_net_only() -> None:
    assert get_chain("net").batch_push("plain") is net_batch_plain.net_push_batch_plain
    assert get_chain("follow").batch_push("plain") is None  # not written yet: one at a time
    assert net_batch_plain.DIVERGED_UM == push.DIVERGED_UM


@pytest.mark.slow
def test_numpy_batch_equals_each_variant_run_alone(monkeypatch: pytest.MonkeyPatch) -> None:
    scene = two_push_scene("net")
    grid = [
        {"alpha": a, "threshold": t, "substeps": n, "speed_um_per_s": v}
        for a in ALPHAS
        for t, n, v in ((0.01, 10, 25.0), (0.08, 3, 40.0), (0.0, 1, 5.0))
    ]
    variants = param_variants(scene, grid)
    sizes = batch_sizes(monkeypatch)
    batched = run_scene_variants(variants, engine="plain")
    assert sizes == [len(grid)]  # one group through the NumPy batched call
    for k, variant in enumerate(variants):
        assert_same(batched[k], run_variant(variant, k, "plain"))
    # Variants end at different steps, some by the step limit, others before it.
    steps = [r.steps for r in batched]  # type: ignore[union-attr]
    assert len(set(steps)) > 4
    reasons = {x for r in batched for x in r.reasons}  # type: ignore[union-attr]
    assert "step_limit" in reasons and reasons - {"step_limit"}


def test_two_driven_robots_do_not_pull_each_other_across_their_gap(monkeypatch: pytest.MonkeyPatch) -> None:
    """The NumPy batch computes spring (i, i + 1) for every flat i: between robot ``a``'s last point
    and robot ``b``'s first (45 um apart, rest 5) there is no spring. Both robots are driven in
    one push, so both ends are free points of one plan; each variant ends as alone (a pull across
    the gap would draw b's first point toward a and change its bytes)."""
    push = PushSpec(
        stress=(
            StressSpec("a", ((12.0, 15.0),), index=2),
            StressSpec("b", ((95.0, -20.0),), near_um=(90.0, 0.0)),
        ),
    )
    base = Scene(
        params=ModelParams(reading="net", rest_length_um=5.0, threshold=0.02, max_steps=300),
        robots=(RobotSpec("a", ((0.0, 0.0), (20.0, 0.0))), RobotSpec("b", ((65.0, 0.0), (90.0, 0.0)))),
        pushes=(push,),
    )
    variants = param_variants(base, [{"alpha": 0.2, "substeps": 3}, {"alpha": 0.5, "substeps": 10}])
    sizes = batch_sizes(monkeypatch)
    batched = run_scene_variants(variants, engine="plain")
    assert sizes == [len(variants)]
    for k, variant in enumerate(variants):
        alone = run_variant(variant, k, "plain")
        assert_same(batched[k], alone)
        assert alone.final["b"][0, 0] > 60.0  # b's near end is pulled toward b's driven end only


def test_a_variant_without_free_points_only_walks_its_stress_point() -> None:
    """A two-point robot pinned at 0 and driven at 1 has an empty plan: the batch moves only the
    stress point, and each variant ends as alone."""
    push = PushSpec(stress=(StressSpec("a", ((9.0, 3.0),), index=1),))
    base = Scene(
        params=ModelParams(reading="net", rest_length_um=5.0),
        robots=(RobotSpec("a", ((0.0, 0.0), (5.0, 0.0)), (0,)),),
        pushes=(push,),
    )
    variants = param_variants(base, [{"speed_um_per_s": 5.0}, {"speed_um_per_s": 40.0}])
    got = batch_run.run_scene_batch(base, [v.params for v in variants], "plain")
    assert got is not None
    for k, variant in enumerate(variants):
        assert_same(run_scene_variants([variant], engine="plain")[0], run_variant(variant, k, "plain"))
        assert got[k].final.tobytes() == run_variant(variant, k, "plain").final["a"].tobytes()  # type: ignore[union-attr]


@pytest.mark.slow
@settings(max_examples=25, deadline=None)
@given(grid=st.lists(NUMBERS, min_size=2, max_size=5))
def test_random_parameter_sets_numpy_batched_equal_alone(grid: list[dict[str, Any]]) -> None:
    scene = two_push_scene("net")
    variants = param_variants(scene, grid)
    batched = run_scene_variants(variants, engine="plain")
    for k, variant in enumerate(variants):
        assert_same(batched[k], run_variant(variant, k, "plain"))


def test_auto_batches_in_numpy_below_the_crossover_where_it_can(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delitem(sys.modules, "sim_core.model.readings.kernel", raising=False)
    edge = BATCHED_COMPILED_FROM_VISITS
    assert choose_batch_engine("auto", edge - 1, ["net"]) == "plain"
    assert choose_batch_engine("auto", edge, ["net"]) == "auto"  # the exact edge compiles
    assert choose_batch_engine("auto", 0, ["net", "follow"]) == "auto"  # follow has no NumPy batch
    assert choose_batch_engine("auto", 0, []) == "auto"
    assert choose_batch_engine("compiled", 0, ["net"]) == "compiled"
    assert choose_batch_engine("plain", 10**12, ["follow"]) == "plain"
    name = "sim_core.model.readings.kernel"
    monkeypatch.setitem(sys.modules, name, types.ModuleType(name))
    monkeypatch.setitem(sys.modules, "numba", types.ModuleType("numba"))
    assert choose_batch_engine("auto", 0, ["net"]) == "auto"  # numba's start-up is paid already
