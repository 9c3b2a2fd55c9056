"""The shape distance's point-to-segment kernel, written in place, gives the bits of the plain
expression ``|ap - clip((ap . ab) / |ab|^2, 0, 1) ab|^2``, in both of its broadcast forms (all
pairs, and one segment per point as the KD-tree path uses it), zero-length segments included.

Bugs caught: a product or sum taken in another order (the fit's distances, and so its choices,
moved by an ulp), an in-place write into an array still read (``t`` overwritten before both
components use it), the x and y components swapped.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from sim_core.studies.metrics import _pair_d2, _Segments

finite = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False, allow_infinity=False)


def plain(p: np.ndarray, segs: _Segments, index: np.ndarray | slice) -> np.ndarray:
    a, ab, inv = segs.a[index], segs.ab[index], segs.inv[index]
    ap_x = p[..., 0] - a[..., 0]
    ap_y = p[..., 1] - a[..., 1]
    t = np.clip((ap_x * ab[..., 0] + ap_y * ab[..., 1]) * inv, 0.0, 1.0)
    dx = ap_x - t * ab[..., 0]
    dy = ap_y - t * ab[..., 1]
    return dx * dx + dy * dy


def bits(x: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(x).view(np.uint64)


@pytest.mark.slow  # Hypothesis draws arrays
@settings(max_examples=30)
@given(
    arrays(np.float64, st.tuples(st.integers(1, 12), st.just(2)), elements=finite),
    arrays(np.float64, st.tuples(st.integers(2, 12), st.just(2)), elements=finite),
)
def test_in_place_pairs_have_the_plain_expressions_bits(points: np.ndarray, line: np.ndarray) -> None:
    line[1] = line[0]  # one zero-length segment: a point
    segs = _Segments(line)
    assert np.array_equal(
        bits(_pair_d2(points[:, None, :], segs, slice(None))),
        bits(plain(points[:, None, :], segs, slice(None))),
    )
    one_each = np.arange(len(points)) % (len(line) - 1)
    assert np.array_equal(bits(_pair_d2(points, segs, one_each)), bits(plain(points, segs, one_each)))


def test_by_hand_beside_along_and_beyond_a_segment() -> None:
    segs = _Segments(np.array([[0.0, 0.0], [4.0, 0.0]]))
    points = np.array([[2.0, 3.0], [-3.0, 4.0], [7.0, -4.0]])  # above the middle, beyond each end
    assert _pair_d2(points[:, None, :], segs, slice(None))[:, 0].tolist() == [9.0, 25.0, 25.0]
