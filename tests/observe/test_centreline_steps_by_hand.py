"""The centreline's steps on profiles and paths whose answers are worked out by hand: the
moving average, the border test, the lobe's centre and width across the filament, and the
end's half-maximum crossing along it.

Written against the surviving mutants of ``bench/mutation.py``'s observe group (docs/testing.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from observe import centreline


def test_moving_average_reflects_its_ends() -> None:
    # three points, k = 1: the ends are reflected through themselves, (-1, -3) and (3, -3)
    p = np.array([[0.0, 0.0], [1.0, 3.0], [2.0, 0.0]])
    assert np.allclose(centreline.smooth(p, 1), [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])
    # too short for the window, or no window: unchanged (a copy)
    assert np.array_equal(centreline.smooth(p[:2], 1), p[:2])
    same = centreline.smooth(p, 0)
    assert np.array_equal(same, p) and same is not p


@pytest.mark.parametrize(
    ("pt", "near"),
    [
        ((2.99, 50.0), True),  # 3 px is the edge: a point 2.99 px from the left border is near
        ((3.0, 50.0), False),
        ((50.0, 2.99), True),
        ((50.0, 3.0), False),
        ((96.01, 50.0), True),  # 99 - 96.01 = 2.99 from the right border
        ((96.0, 50.0), False),
        ((50.0, 76.01), True),  # 79 - 76.01 = 2.99 from the bottom row of an 80-row image
        ((50.0, 76.0), False),
    ],
)
def test_near_border_within_three_px_of_each_side(pt: tuple[float, float], near: bool) -> None:
    assert bool(centreline._near_border(np.array(pt), 80, 100)) is near


def test_lobe_centre_and_width_of_an_off_centre_gaussian() -> None:
    # a Gaussian of sigma 1.5 px centred 0.3 px right of the middle sample, sampled every 1 px:
    # the weighted centre of its lobe is 0.3 px right (within the 11-sample window's truncation,
    # 0.05 px) and its full width at half maximum 2.355 sigma = 3.53 px (linear between samples)
    u = np.arange(-5.0, 6.0)
    prof = np.exp(-0.5 * ((u - 0.3) / 1.5) ** 2)
    off, width = centreline._lobe(np.vstack([prof, prof[::-1]]), u, 4.0)
    assert off[0] == pytest.approx(0.3, abs=0.05) and off[1] == pytest.approx(-0.3, abs=0.05)
    assert width == pytest.approx([3.53, 3.53], abs=0.15)


def test_lobe_ignores_a_strand_touching_one_side() -> None:
    # the filament at 0 and, 3 px to its right, a brighter touching strand: the window is only
    # as wide on both sides as the narrow side, so the centre stays within 0.1 px of 0
    u = np.arange(-6.0, 7.0)
    prof = np.exp(-0.5 * (u / 1.0) ** 2) + 0.6 * np.exp(-0.5 * ((u - 3.0) / 1.0) ** 2)
    off, _ = centreline._lobe(prof[None, :], u, 4.0)
    assert abs(off[0]) < 0.1


def test_half_max_crossing_after_the_inside_maximum_only() -> None:
    # along the filament (u <= 0 inside), the signal 1 up to u = -0.6 and 0 from u = -0.5: its
    # 1 px running mean falls through half (0.5) midway, at u = -0.55; a bright speck beyond
    # the end (3 from u = 0.5 to 1.0) must not move the end past it
    u = np.arange(-8.0, 12.0001, 0.1)
    raw = np.where(u <= -0.6 + 1e-9, 1.0, 0.0)
    assert centreline._half_max_crossing(u, raw, 1.0) == pytest.approx(-0.55, abs=0.01)
    raw[(u >= 0.5 - 1e-9) & (u <= 1.0 + 1e-9)] = 3.0
    assert centreline._half_max_crossing(u, raw, 1.0) == pytest.approx(-0.55, abs=0.01)
    # never below half: no crossing
    assert centreline._half_max_crossing(u, np.ones_like(u), 1.0) is None
