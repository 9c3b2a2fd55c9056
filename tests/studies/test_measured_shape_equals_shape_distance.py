"""A shape measured many times (:class:`MeasuredShape`, sampled once) gives :func:`shape_distance`'s
answer to the last bit, on both of its paths (all pairs, and the KD-tree past BRUTE_FORCE_PAIRS),
for a one-point shape and through :func:`scene_distance`.

Which bug fails it: samples or segments taken of the wrong polyline (the prediction's instead of
the target's), the all-pairs / tree choice made on other sizes than
``point_to_polyline`` makes it (then the tree path's chunks differ), a stale sample after a copy.
"""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.studies import metrics
from sim_core.studies.metrics import MeasuredShape, measured_shapes, scene_distance, shape_distance


def zigzag(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = np.linspace(0.0, 120.0, n)
    return np.column_stack((x, rng.uniform(-8.0, 8.0, n)))


@pytest.mark.parametrize("limit", [metrics.BRUTE_FORCE_PAIRS, 50])
def test_measured_shape_is_shape_distance_to_the_bit(monkeypatch: pytest.MonkeyPatch, limit: int) -> None:
    monkeypatch.setattr(metrics, "BRUTE_FORCE_PAIRS", limit)  # 50: every distance takes the tree
    monkeypatch.setattr(metrics, "_TREES", {})
    target = zigzag(37, 3)
    shape = MeasuredShape(target)
    for seed in range(4):
        predicted = zigzag(29, 10 + seed) + np.array([0.0, 3.0])
        assert shape.distance(predicted, 140.0) == shape_distance(predicted, target, 140.0)


def test_a_one_point_target_is_a_point() -> None:
    shape = MeasuredShape(np.array([[3.0, 4.0]]))
    predicted = np.array([[0.0, 0.0], [6.0, 0.0]])
    d = shape.distance(predicted, 6.0)
    assert d == shape_distance(predicted, np.array([[3.0, 4.0]]), 6.0)
    # By hand: the point is 4 um above the segment's middle, 5 um from its ends.
    assert d.max_um == pytest.approx(5.0)


def test_scene_distance_takes_measured_and_plain_targets_alike() -> None:
    targets = {"a": zigzag(12, 1), "b": zigzag(30, 2)}
    final = {"a": zigzag(20, 5), "b": zigzag(25, 6)}
    lengths = {"a": 120.0, "b": 150.0}
    assert scene_distance(final, measured_shapes(targets), lengths) == scene_distance(final, targets, lengths)
