"""The shape distance's KD-tree path (long polylines) gives the all-pairs answer to the last bit.

The tree path normally starts above BRUTE_FORCE_PAIRS (10^6) point-segment
pairs; the limit is lowered here so a small case takes it, with chunks of a
few pairs at a time. The polyline mixes 200 short segments (0.1 um, in the
tree) with long ones (30 um and more, measured directly), and points lie
nearest to each kind; so a long segment skipped, a chunk lost or a
candidate missed changes some distance.
"""

from __future__ import annotations

import numpy as np
import pytest

from sim_core.studies import metrics
from sim_core.studies.metrics import ShapeDistance, point_to_polyline, sample_polyline


def polyline() -> np.ndarray:
    short = np.column_stack((np.linspace(0.0, 20.0, 201), np.zeros(201)))
    # Then up 30 um, back 20 um, and down 40 um: three long segments.
    return np.vstack([short, [[20.0, 30.0], [0.0, 30.0], [0.0, -10.0]]])


def points() -> np.ndarray:
    rng = np.random.default_rng(16)
    scattered = rng.uniform([-5.0, -12.0], [25.0, 35.0], size=(60, 2))
    # Nearest to the first long segment (x = 20), to the last (x = 0, below the axis), on a vertex.
    chosen = np.array([[23.0, 15.0], [-2.0, -8.0], [10.0, 0.0], [10.05, 0.3]])
    return np.vstack([chosen, scattered])


@pytest.mark.parametrize("limit", [64, 7])
def test_tree_path_equals_all_pairs(monkeypatch, limit: int) -> None:
    line, p = polyline(), points()
    expected = point_to_polyline(p, line)  # 64 x 203 pairs: all at once
    # By hand: 3 um from x = 20, 2 um from x = 0, on the line, 0.3 um above it.
    assert expected[:4].tolist() == pytest.approx([3.0, 2.0, 0.0, 0.3], abs=1e-12)
    monkeypatch.setattr(metrics, "BRUTE_FORCE_PAIRS", limit)
    monkeypatch.setattr(metrics, "_TREES", {})
    assert np.array_equal(point_to_polyline(p, line), expected)
    # Again from the cached tree.
    assert np.array_equal(point_to_polyline(p[::-1], line), expected[::-1])


def test_tree_path_finds_a_segment_nearer_than_the_nearest_midpoints(monkeypatch) -> None:
    # A seeded random walk of 0.5..2 um steps: for many points the segment of the nearest
    # midpoint is not the nearest segment, so the ball search must improve on it.
    rng = np.random.default_rng(9)
    steps = rng.uniform(0.5, 2.0, 80)[:, None]
    angles = rng.uniform(0.0, 2.0 * np.pi, 80)
    walk = np.cumsum(np.column_stack((np.cos(angles), np.sin(angles))) * steps, axis=0)
    line = np.vstack([[0.0, 0.0], walk])
    p = rng.uniform(line.min(axis=0), line.max(axis=0), size=(200, 2))
    expected = point_to_polyline(p, line)
    mid = line[:-1] + 0.5 * np.diff(line, axis=0)
    nearest_mid = np.argmin(np.hypot(*(p[:, None, :] - mid[None]).transpose(2, 0, 1)), axis=1)
    by_mid = metrics._pair_d2(p, metrics._Segments(line), nearest_mid)
    assert np.sum(np.sqrt(by_mid) > expected + 1e-9) > 10
    monkeypatch.setattr(metrics, "BRUTE_FORCE_PAIRS", 64)
    monkeypatch.setattr(metrics, "_TREES", {})
    assert np.array_equal(point_to_polyline(p, line), expected)


def test_a_zero_length_polyline_samples_to_its_one_point() -> None:
    assert sample_polyline(np.array([[3.0, 4.0], [3.0, 4.0], [3.0, 4.0]])).tolist() == [[3.0, 4.0]]


def test_distance_as_written_to_a_report() -> None:
    d = ShapeDistance(mean_um=1.5, max_um=4.0, length_um=50.0)
    assert d.to_dict() == {
        "mean_um": 1.5,
        "max_um": 4.0,
        "mean_pct": 3.0,
        "max_pct": 8.0,
        "robot_length_um": 50.0,
    }
