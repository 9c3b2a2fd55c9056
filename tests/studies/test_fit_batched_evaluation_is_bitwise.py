"""The fit's batched candidate evaluation gives what evaluating each candidate alone gives, to the bit.

``fit`` evaluates its grids and profiles through :func:`sim_core.studies.fit.evaluate_batch`:
candidates that share the reading and the rest length run together in one compiled call per
push (:func:`sim_core.model.batch_run.run_scene_batch`). On a robot with a pin and two stress
points (one by index, one nearest a point), two pushes, and a grid over alpha and the threshold,
every candidate's distance (the float's bits) and per-push distances equal
:func:`sim_core.studies.fit.evaluate` run on it alone, for one observed shape and for one per
push. Candidates the batch cannot take together fall back: another rest length is its own
group, a rest length that moves the stress index off the robot is infinity as alone, the
plain engine runs one at a time. Bugs caught: comparing the last push
with every observed shape, the wrong robot slices, a shortened step limit lost, a group keyed
without the rest length, a failed group raising instead of falling back.
"""

from __future__ import annotations

import importlib
from typing import Any

import numpy as np
import pytest

from sim_core.model.params import ModelParams
from sim_core.model.specs import PushSpec, RobotSpec, Scene, StressSpec
from sim_core.studies.fit import SEARCH_MAX_STEPS, _Model, evaluate, evaluate_batch, shapes_after_pushes
from sim_core.studies.metrics import measured_shapes
from tests.readings import compiled_engine_or_skip

fit_module = importlib.import_module("sim_core.studies.fit")  # the face's name ``fit`` is the function

GRID = [(a, t) for a in (0.2, 0.35, 0.5) for t in (0.01, 0.05, 0.12)]


def pinned_two_stress_scene(**numbers: Any) -> Scene:
    """Robot ``a`` (bent, pinned at 3) driven at index 10 and nearest (100, 10); then driven
    nearest (60, 5); robot ``b`` undriven beside it."""
    params = ModelParams(reading="net", **{"threshold": 0.05, "max_steps": 3000, **numbers})
    first = PushSpec(
        stress=(
            StressSpec("a", ((50.0, 12.0), (55.0, 20.0)), index=10),
            StressSpec("a", ((90.0, 35.0), (80.0, 45.0)), near_um=(100.0, 10.0)),
        )
    )
    second = PushSpec(stress=(StressSpec("a", ((70.0, -20.0),), near_um=(60.0, 5.0)),))
    robots = (
        RobotSpec("a", ((0.0, 0.0), (60.0, 0.0), (100.0, 10.0)), (3,)),
        RobotSpec("b", ((0.0, 30.0), (0.0, 70.0))),
    )
    return Scene(params=params, robots=robots, pushes=(first, second), name="fit-batch")


def observed_of(scene: Scene, per_push: bool) -> list[Any]:
    """The scene's own shapes under other numbers (alpha 0.3, threshold 0.08), measured once."""
    shapes = shapes_after_pushes(scene.with_params(scene.params.with_changes(alpha=0.3, threshold=0.08)))
    return [measured_shapes(s) for s in (shapes if per_push else shapes[-1:])]


def alone(scene: Scene, observed: list[Any], engine: str, batch: list[ModelParams]) -> list[Any]:
    return [evaluate(scene, observed, engine, p, True)[:2] for p in batch]


def assert_bitwise(got: list[Any], want: list[Any]) -> None:
    assert len(got) == len(want)
    for (value, per), (value_alone, per_alone) in zip(got, want):
        assert value.hex() == value_alone.hex()
        assert [(d.mean_um.hex(), d.max_um.hex(), d.length_um) for d in per] == [
            (d.mean_um.hex(), d.max_um.hex(), d.length_um) for d in per_alone
        ]


def batched_sizes(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Records the size of every group that ran batched."""
    sizes: list[int] = []
    real = fit_module.run_scene_batch

    def counted(scene: Scene, params: list[ModelParams], engine: str = "auto", **kw: Any) -> Any:
        got = real(scene, params, engine, **kw)
        if got is not None:
            sizes.append(len(params))
        return got

    monkeypatch.setattr(fit_module, "run_scene_batch", counted)
    return sizes


@pytest.mark.parametrize("per_push", [False, True], ids=["last-push", "every-push"])
def test_batched_grid_equals_each_candidate_alone(per_push: bool, monkeypatch: pytest.MonkeyPatch) -> None:
    engine = compiled_engine_or_skip()
    scene = pinned_two_stress_scene()
    observed = observed_of(scene, per_push)
    batch = [scene.params.with_changes(alpha=a, threshold=t) for a, t in GRID]
    sizes = batched_sizes(monkeypatch)
    got = evaluate_batch(scene, observed, engine, batch)
    assert sizes == [len(GRID)]
    want = alone(scene, observed, engine, batch)
    assert_bitwise(got, want)
    assert all(len(per) == (2 if per_push else 1) for _, per in got)
    # The candidates really differ (a grid that all ends alike could not tell a mix-up).
    assert len({v for v, _ in got}) == len(GRID)


def test_search_step_limit_applies_in_the_batch(monkeypatch: pytest.MonkeyPatch) -> None:
    """A step limit above SEARCH_MAX_STEPS is cut to it batched as alone: a candidate that needs
    more steps is compared where the cut stopped it."""
    engine = compiled_engine_or_skip()
    scene = pinned_two_stress_scene(max_steps=10 * SEARCH_MAX_STEPS, alpha=0.05, threshold=0.0)
    observed = observed_of(scene, False)
    batch = [scene.params.with_changes(alpha=a, threshold=0.0) for a in (0.05, 0.06)]
    assert_bitwise(evaluate_batch(scene, observed, engine, batch), alone(scene, observed, engine, batch))


def test_other_rest_lengths_fall_back_to_their_own_groups(monkeypatch: pytest.MonkeyPatch) -> None:
    """Rest 5 um (three candidates) and 4 um (two) run as two batches; 3.5 um alone runs one at a
    time; 40 um leaves robot ``a`` 4 points, so index 10 is off it: infinity, as alone."""
    engine = compiled_engine_or_skip()
    scene = pinned_two_stress_scene()
    observed = observed_of(scene, False)
    rests = (5.0, 4.0, 5.0, 3.5, 40.0, 4.0, 5.0, 40.0)
    batch = [scene.params.with_changes(rest_length_um=r, alpha=0.2 + 0.03 * k) for k, r in enumerate(rests)]
    sizes = batched_sizes(monkeypatch)
    got = evaluate_batch(scene, observed, engine, batch)
    assert sorted(sizes) == [2, 3]
    assert_bitwise(got, alone(scene, observed, engine, batch))
    assert [v == np.inf for v, _ in got] == [r == 40.0 for r in rests]


@pytest.mark.parametrize(("reading", "batched"), [("net", [2]), ("follow", [])])
def test_plain_engine_batches_only_readings_with_a_numpy_batch(
    monkeypatch: pytest.MonkeyPatch, reading: str, batched: list[int]
) -> None:
    # Under the plain engine net has a NumPy batched push (net_batch_plain), follow none: net's two
    # candidates run together, follow's one at a time, and both give evaluate's answer to the bit.
    scene = pinned_two_stress_scene(max_steps=400)
    observed = observed_of(pinned_two_stress_scene(), False)
    batch = [scene.params.with_changes(reading=reading, alpha=a) for a in (0.2, 0.4)]
    sizes = batched_sizes(monkeypatch)
    got = evaluate_batch(scene, observed, "plain", batch)
    assert sizes == batched
    assert_bitwise(got, alone(scene, observed, "plain", batch))
    assert all(np.isfinite(v) for v, _ in got)


def test_model_run_many_logs_batched_values_in_order() -> None:
    """The fit's own entry (no executor): the values, the log and the count are those of alone."""
    engine = compiled_engine_or_skip()
    scene = pinned_two_stress_scene()
    observed = observed_of(scene, True)
    batch = [scene.params.with_changes(alpha=a, threshold=t) for a, t in GRID]
    model = _Model(scene, observed, engine)
    values = model.run_many(batch)
    want = [v for v, _ in alone(scene, observed, engine, batch)]
    assert [v.hex() for v in values] == [v.hex() for v in want]
    assert model.count == len(GRID)
    assert [(r, d["alpha"], d["threshold"], v) for r, d, v in model.log] == [
        ("net", p.alpha, p.threshold, v) for p, v in zip(batch, want)
    ]
