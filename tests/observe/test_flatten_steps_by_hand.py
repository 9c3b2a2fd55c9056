"""The flattening's steps worked by hand: the tile grid brought to full size (extrapolated beyond
the outer centres, also for an image one tile high), the grey-step noise floor and the polarity.

Written against the surviving mutants of ``bench/mutation.py``'s observe group (docs/testing.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from observe.flatten import full_size, polarity_of, quantum_noise


def test_full_size_is_linear_beyond_the_outer_centres() -> None:
    # one tile row of 3 tiles, 10 px wide: centres at columns 4.5, 14.5, 24.5, values 1, 2, 3;
    # a straight line through them: value = 1 + (col - 4.5) / 10, also beyond the outer centres
    grid = np.array([[1.0, 2.0, 3.0]], dtype=np.float32)
    out = full_size(grid, (5, 30), 5, 10)
    want = 1 + (np.arange(30) - 4.5) / 10
    assert out.shape == (5, 30)
    assert np.allclose(out, want[None, :], atol=1e-6)  # every row the same: one tile high
    assert out[0, 0] == pytest.approx(0.55) and out[0, 29] == pytest.approx(3.45)
    # and down the rows: two tile rows 8 px high, centres at rows 3.5 and 11.5
    tall = full_size(np.array([[0.0], [8.0]], dtype=np.float32), (16, 3), 8, 3)
    assert np.allclose(tall[:, 0], np.arange(16) - 3.5, atol=1e-6)


def test_grey_step_noise_floor() -> None:
    # 8-bit steps: the least gap between stored values is 1 / 255, its rounding noise 1 / (255 sqrt 12)
    grey = np.array([[0, 3, 4], [10, 200, 255]]) / 255.0
    assert quantum_noise(grey) == pytest.approx(1 / 255 / np.sqrt(12))
    assert quantum_noise(np.full((4, 4), 0.5)) == 1e-5  # one value only: no step to measure


def test_polarity_from_the_stronger_tail_outside_the_bars() -> None:
    rng = np.random.default_rng(2)
    z = rng.standard_normal((200, 200))
    dark = z.copy()
    dark[100, 20:180] = -40.0  # a dark line
    assert polarity_of(dark) == "dark"
    bright = z.copy()
    bright[100, 20:180] = 40.0
    assert polarity_of(bright) == "bright"
    # a bright bar kept out: the dark line decides
    both = dark.copy()
    both[10:14, 20:180] = 60.0
    out = np.zeros(z.shape, bool)
    out[8:16, 18:182] = True
    assert polarity_of(both) == "bright" and polarity_of(both, out) == "dark"
    assert polarity_of(z, np.ones(z.shape, bool)) == "bright"  # nothing left to judge: bright
