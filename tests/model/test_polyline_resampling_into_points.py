"""Resampling a robot's polyline into mass points, worked out by hand and at its exact edges:
samples every rest length along the arc through corners (three segments, so the last one is
told from the others), the end kept exactly, a shorter last spring, a repeated point skipped
without a NumPy warning, the shortest accepted polyline (a millionth of the rest length) and
the remainder rule (a remainder of exactly a millionth of the rest length is dropped, one float
more is a spring). Rest lengths are chosen so that every threshold is an exact float."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from sim_core.model.chain import MIN_LENGTH_FRACTION, resample_polyline


def resample(polyline: list[tuple[float, float]], rest: float) -> tuple[list[list[float]], list[float]]:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        points, springs = resample_polyline(polyline, rest)
    return points.tolist(), springs.tolist()


def test_three_segments_through_two_corners() -> None:
    """(0,0) -> (16,0) -> (16,8) -> (13,12): 16 + 8 + 5 = 29 um at rest 5. Arc 5, 10, 15 on
    the first segment; 20 is 4 um up the second, (16, 4); 25 is 1/5 along the third,
    (16 - 3/5, 8 + 4/5); the end (13, 12) closes a 4 um spring."""
    points, springs = resample([(0, 0), (16, 0), (16, 8), (13, 12)], 5.0)
    assert points[:5] == [[0, 0], [5, 0], [10, 0], [15, 0], [16, 4]]
    np.testing.assert_allclose(points[5], [15.4, 8.8], rtol=0, atol=1e-12)
    assert points[6] == [13, 12]
    assert springs == [5, 5, 5, 5, 5, 4]


def test_exact_multiple_has_no_zero_spring() -> None:
    points, springs = resample([(0, 0), (10, 0)], 5.0)
    assert points == [[0, 0], [5, 0], [10, 0]] and springs == [5, 5]


def test_float_noise_at_the_end_makes_no_spring() -> None:
    """10 + 1e-9 um at rest 5: the 1e-9 um remainder is dropped, the end stays exact."""
    points, springs = resample([(0, 0), (10 + 1e-9, 0)], 5.0)
    assert springs == [5.0, 5.0]
    assert points[-1] == [10 + 1e-9, 0.0]


@pytest.mark.parametrize(
    "polyline",
    [
        [(0, 0), (10, 0), (10, 0)],  # the last point repeated (a double click)
        [(0, 0), (0, 0), (10, 0)],
        [(0, 0), (4, 0), (4, 0), (10, 0)],
    ],
)
def test_repeated_points_are_skipped(polyline: list[tuple[float, float]]) -> None:
    assert resample(polyline, 5.0) == ([[0, 0], [5, 0], [10, 0]], [5, 5])


def test_shortest_accepted_polyline() -> None:
    """At rest 2 um the shortest robot is 2e-6 um long (two points, one spring); one float
    shorter is refused, naming the limit."""
    assert MIN_LENGTH_FRACTION * 2.0 == 2e-6
    assert resample([(0, 0), (2e-6, 0)], 2.0) == ([[0, 0], [2e-6, 0]], [2e-6])
    with pytest.raises(ValueError, match=r"^polyline shorter than 2e-06 um$"):
        resample_polyline([(0, 0), (math.nextafter(2e-6, 0.0), 0)], 2.0)


REST = 1e6 / 2**16  # 15.2587890625 um: a millionth of it is 2**-16 um exactly
EDGE = 2 * REST + 2**-16  # two rest lengths and exactly the largest remainder that is dropped


def test_remainder_of_exactly_a_millionth_is_dropped() -> None:
    assert MIN_LENGTH_FRACTION * REST == 2**-16 and EDGE - 2 * REST == 2**-16
    points, springs = resample([(0, 0), (EDGE, 0)], REST)
    assert points == [[0, 0], [REST, 0], [EDGE, 0]]
    assert springs == [REST, REST]


def test_remainder_one_float_longer_is_a_spring() -> None:
    end = math.nextafter(EDGE, math.inf)
    points, springs = resample([(0, 0), (end, 0)], REST)
    assert points == [[0, 0], [REST, 0], [2 * REST, 0], [end, 0]]
    assert springs == [REST, REST, end - 2 * REST]


def test_rest_below_one_micrometre() -> None:
    """1 um at rest 0.25 um: five points, four springs (the sample count scales as length / rest)."""
    points, springs = resample([(0, 0), (1, 0)], 0.25)
    assert points == [[0, 0], [0.25, 0], [0.5, 0], [0.75, 0], [1, 0]]
    assert springs == [0.25, 0.25, 0.25, 0.25]


def test_a_sample_on_a_corner_is_the_corner_exactly() -> None:
    """(0.7, 0) -> (2.9, 0) -> (2.9, 2.2) at rest 2.9 - 0.7 um: the second sample falls on the
    corner, and is the corner itself, not 0.7 + (2.9 - 0.7), which is 2.9000000000000004."""
    rest = 2.9 - 0.7
    assert 0.7 + rest != 2.9
    points, _ = resample([(0.7, 0), (2.9, 0), (2.9, rest)], rest)
    assert points[1] == [2.9, 0.0]
