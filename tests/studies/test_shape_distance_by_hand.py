"""The shape distance: values checked by hand, symmetry, invariance to sampling."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim_core.studies.metrics import combine, point_to_polyline, shape_distance
from tests.conftest import examples

LINE = np.array([[0.0, 0.0], [100.0, 0.0]])


def test_identical_shapes_are_at_distance_zero_whatever_their_sampling() -> None:
    resampled = np.array([[0.0, 0.0], [3.0, 0.0], [3.5, 0.0], [100.0, 0.0]])
    d = shape_distance(resampled, LINE, 100.0)
    assert d.mean_um < 1e-12 and d.max_um < 1e-12


def test_parallel_offset_line_is_at_its_offset() -> None:
    d = shape_distance(LINE + np.array([0.0, 5.0]), LINE, 100.0)
    assert abs(d.mean_um - 5.0) < 1e-9
    assert abs(d.max_um - 5.0) < 1e-9
    assert abs(d.mean_pct - 5.0) < 1e-9


def test_distance_is_to_segments_not_vertices() -> None:
    # A point midway along a two-vertex target lies on it.
    assert point_to_polyline(np.array([[50.0, 0.0]]), LINE)[0] == 0.0
    assert abs(point_to_polyline(np.array([[50.0, 3.0], [-4.0, 3.0]]), LINE) - [3.0, 5.0]).max() < 1e-12


def test_a_missing_half_counts_in_the_mean_and_the_max() -> None:
    # Predicted covers x in [0, 50] of a 100 um target: every predicted sample
    # lies on the target, but the target's other half is up to 50 um away.
    # Target samples every 1 um: distances 0 (x <= 50) and x - 50 beyond, so
    # the mean is (0 + sum(1..50) / 101) / 2 = 6.31 um.
    d = shape_distance(np.array([[0.0, 0.0], [50.0, 0.0]]), LINE, 100.0)
    assert abs(d.mean_um - 0.5 * (1275 / 101)) < 1e-9
    assert abs(d.max_um - 50.0) < 1e-9


def test_direction_does_not_matter() -> None:
    a = np.array([[0.0, 0.0], [10.0, 7.0], [30.0, -2.0]])
    b = np.array([[1.0, 1.0], [12.0, 4.0], [28.0, 0.0]])
    d1, d2 = shape_distance(a, b, 40.0), shape_distance(a[::-1], b, 40.0)
    assert abs(d1.mean_um - d2.mean_um) < 1e-9 and abs(d1.max_um - d2.max_um) < 1e-9


def test_combined_distance_weights_robots_by_length() -> None:
    half = LINE * np.array([0.5, 1.0])
    short = shape_distance(half + np.array([0.0, 2.0]), half, 50.0)
    long = shape_distance(LINE + np.array([0.0, 8.0]), LINE, 100.0)
    both = combine({"a": short, "b": long})
    assert abs(both.mean_um - (50 * 2.0 + 100 * 8.0) / 150) < 1e-9
    assert both.max_um == 8.0


coords = st.floats(-100, 100, allow_nan=False)
polylines = st.lists(st.tuples(coords, coords), min_size=2, max_size=6).map(np.array)


@settings(max_examples=examples(40), deadline=None)
@given(polylines, polylines, st.tuples(coords, coords))
def test_symmetric_bounded_by_the_ends_and_translation_invariant(a, b, shift) -> None:
    ab, ba = shape_distance(a, b, 10.0), shape_distance(b, a, 10.0)
    assert ab.max_um >= ab.mean_um - 1e-9
    # Each polyline's ends are among its samples, so the maximum is at least their distances.
    ends = max(point_to_polyline(a[[0, -1]], b).max(), point_to_polyline(b[[0, -1]], a).max())
    assert ab.max_um >= ends - 1e-9
    # A shape whose end lies off the other one is not at mean distance 0 from it.
    if ends > 1e-6:
        assert ab.mean_um > 0
    assert abs(ab.mean_um - ba.mean_um) < 1e-9 and abs(ab.max_um - ba.max_um) < 1e-9
    moved = shape_distance(a + shift, b + shift, 10.0)
    assert abs(moved.mean_um - ab.mean_um) < 1e-6


@settings(max_examples=examples(30), deadline=None)
@given(polylines, st.lists(st.tuples(coords, coords), min_size=1, max_size=5).map(np.array))
def test_point_to_polyline_matches_a_dense_brute_force(line, points) -> None:
    t = np.linspace(0.0, 1.0, 4001)
    dense = np.concatenate([p + t[:, None] * (q - p) for p, q in itertools.pairwise(line)])
    brute = np.sqrt(((points[:, None, :] - dense[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
    exact = point_to_polyline(points, line)
    assert np.all(exact <= brute + 1e-9)
    # The dense samples are at most half a step from the exact closest point.
    steps = np.hypot(*(line[1:] - line[:-1]).T).max() / 4000
    assert np.all(brute - exact <= steps / 2 + 1e-9)


def test_a_vanishingly_short_segment_gives_no_nan() -> None:
    """A segment of 1e-160 um (its squared length is subnormal, its reciprocal inf) once made
    the distance NaN; it counts as a point. Found by the derandomized property test above."""
    tiny = np.array([[0.0, 0.0], [1e-160, 0.0], [5.0, 0.0]])
    assert point_to_polyline(np.array([[0.0, 1.0]]), tiny).tolist() == [1.0]
    d = shape_distance(tiny, np.array([[0.0, 1.0], [5.0, 1.0]]), 5.0)
    assert (d.mean_um, d.max_um) == (1.0, 1.0)


def test_sampling_by_hand() -> None:
    """Samples every step_um of arc (both ends included), at least MIN_SAMPLES = 20."""
    from sim_core.studies.metrics import sample_polyline

    seg = np.array([[0.0, 0.0], [30.0, 0.0]])
    assert np.array_equal(sample_polyline(seg)[:, 0], np.arange(31.0))  # 31 samples 1 um apart
    quarter = sample_polyline(np.array([[0.0, 0.0], [10.0, 0.0]]), step_um=0.25)
    assert len(quarter) == 41 and np.allclose(np.diff(quarter[:, 0]), 0.25)
    assert len(sample_polyline(np.array([[0.0, 0.0], [3.0, 0.0]]))) == 20
    assert sample_polyline(np.array([[2.0, 1.0], [2.0, 1.0]])).tolist() == [[2.0, 1.0]]


def test_point_to_polyline_edge_cases_by_hand() -> None:
    # A one-point polyline is a point: distances 5 and 1 from (0, 0).
    assert point_to_polyline(np.array([[3.0, 4.0], [0.0, 1.0]]), np.array([[0.0, 0.0]])).tolist() == [
        5.0,
        1.0,
    ]
    # A zero-length segment inside a polyline is a point too.
    line = np.array([[0.0, 0.0], [0.0, 0.0], [10.0, 0.0]])
    assert point_to_polyline(np.array([[-3.0, 4.0], [5.0, 2.0]]), line).tolist() == [5.0, 2.0]


def test_integer_coordinates_and_short_shapes() -> None:
    # Integer arrays work as floats do (a parallel copy 1 um away).
    d = shape_distance(np.array([[0, 0], [10, 0]]), np.array([[0, 1], [10, 1]]), 10.0)
    assert (d.mean_um, d.max_um) == (1.0, 1.0)
    # A shape shorter than 1 um is sampled along its length, not as one point: the 0.8 um
    # segment and its diagonal copy, (L / (2 sqrt 2) + L / 2) / 2 with L = 0.8.
    short = shape_distance(np.array([[0.0, 0.0], [0.8, 0.0]]), np.array([[0.0, 0.0], [0.8, 0.8]]), 0.8)
    assert short.mean_um == pytest.approx(0.5 * (0.8 / (2 * np.sqrt(2)) + 0.4), abs=1e-12)
