"""The fit runs each candidate once: a point its search comes back to (a grid's clipped points,
the grid's best as the simplex's first vertex, a profile's own point, the best reading's final
run) is answered from the runs already made, and the fit is the same to the bit as when every
point is run again.

Bugs caught: a repeated point run again (the evaluations count and the time grow), a cached
answer keyed without the step limit (a searching run standing in for the full one), the progress
line counting a cached answer as a run, a cache that changes the fit.
"""

from __future__ import annotations

import importlib
from collections import Counter
from typing import Any

import numpy as np
import pytest

from sim_core.model.params import ModelParams
from sim_core.model.specs import PushSpec, RobotSpec, Scene, StressSpec
from tests.readings import compiled_engine_or_skip

fit_module = importlib.import_module("sim_core.studies.fit")  # the face's name ``fit`` is the function


def scene() -> Scene:
    """A 60 um robot pinned at its base, its tip dragged sideways (net, alpha 0.5, 5 %; two
    sub-steps and a short drag keep the search's runs short)."""
    params = ModelParams(reading="net", alpha=0.5, threshold=0.05, substeps=2, max_steps=300)
    robot = RobotSpec("a", ((0.0, 0.0), (60.0, 0.0)), (0,))
    push = PushSpec(stress=(StressSpec("a", ((58.0, 8.0),), near_um=(60.0, 0.0)),))
    return Scene(params=params, robots=(robot,), pushes=(push,), name="fit-once")


def observed() -> list[dict[str, np.ndarray]]:
    """The scene's own shape under alpha 0.3 and threshold 0.1."""
    own = scene()
    shapes = fit_module.shapes_after_pushes(
        own.with_params(own.params.with_changes(alpha=0.3, threshold=0.1))
    )
    return shapes[-1:]


class Forgetful(dict):  # type: ignore[type-arg]
    """A cache that keeps nothing: every point is run again (the fit as it was without one)."""

    def __setitem__(self, key: Any, value: Any) -> None:
        pass


def run_fit(monkeypatch: pytest.MonkeyPatch, forget: bool) -> tuple[Any, Counter[Any], list[int]]:
    compiled_engine_or_skip()
    runs: Counter[Any] = Counter()
    evaluate, evaluate_batch = fit_module.evaluate, fit_module.evaluate_batch

    def counted(sc: Scene, obs: Any, engine: str, params: ModelParams, search: bool) -> Any:
        runs[(params, search)] += 1
        return evaluate(sc, obs, engine, params, search)

    def counted_batch(sc: Scene, obs: Any, engine: str, batch: Any) -> Any:
        runs.update((p, True) for p in batch)
        return evaluate_batch(sc, obs, engine, batch)

    monkeypatch.setattr(fit_module, "evaluate", counted)
    monkeypatch.setattr(fit_module, "evaluate_batch", counted_batch)
    if forget:
        init = fit_module._Model.__init__

        def forgetful_init(self: Any, *args: Any, **kwargs: Any) -> None:
            init(self, *args, **kwargs)
            self.known = Forgetful()

        monkeypatch.setattr(fit_module._Model, "__init__", forgetful_init)
    counts: list[int] = []
    result = fit_module.fit(
        scene(),
        observed(),
        readings=("net",),
        evaluations=25,
        engine="plain",
        progress=lambda n, v: counts.append(n),
    )
    monkeypatch.undo()
    return result, runs, counts


@pytest.mark.slow  # two small fits
def test_each_point_runs_once_and_the_fit_is_the_same_as_running_it_again(monkeypatch) -> None:
    once, runs, counts = run_fit(monkeypatch, forget=False)
    again, runs_again, _ = run_fit(monkeypatch, forget=True)
    assert max(runs.values()) == 1  # no point (with its step limit) run twice
    assert max(runs_again.values()) > 1  # ... where the search does come back to points
    # The before run, the reading's final run and its searching runs are each counted once;
    # the progress line counts new runs only (never the same count twice).
    assert once.best.evaluations == len(runs) - 1
    assert counts == sorted(set(counts)) and counts[0] == 2
    assert once.best.evaluations < again.best.evaluations
    # The same fit to the bit: parameters, distances, profiles, consistent ranges.
    assert once.best.params == again.best.params
    assert once.best.distance_um == again.best.distance_um and once.before_um == again.before_um
    for p, q in zip(once.best.profiles, again.best.profiles):
        assert (p.values, p.distances_um, p.consistent, p.identifiable) == (
            q.values,
            q.distances_um,
            q.consistent,
            q.identifiable,
        )
    for a, b in zip(once.predicted_after, again.predicted_after):
        assert all(np.array_equal(a[k], b[k]) for k in a)
