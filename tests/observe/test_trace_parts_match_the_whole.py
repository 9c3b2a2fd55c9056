"""What lets ``trace`` skip whole-image passes: a part of the flattened image, its values at
points and a refinement on a part are the whole image's, to the bit; the half-resolution image
made from the 2 x 2 means is the 2 x 2 means of ``z`` within a thousandth; the end's erfc fit
(scipy's curve_fit) finds a step worked out by hand, and gives up where there is none."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from observe import synth
from observe.centreline import fit_end, reach_px, refine
from observe.flatten import flatten


def vignetted(shape: tuple[int, int], seed: int) -> np.ndarray:
    """A 16-bit-like micrograph whose ground and noise change across it (vignette 0.7, debris)."""
    line = synth.arc((shape[1] / 2, shape[0] * 0.8), shape[0] * 0.4, 30.0, 150.0)
    look = synth.Look(bits=16, debris=4, vignette=0.7, contrast=0.1)
    return synth.render(shape, [line], look, 0.5, seed).astype(np.float64) / 65535.0


GREY = vignetted((150, 170), 3)
FLAT = flatten(GREY)


@settings(max_examples=10, deadline=None, derandomize=True)
@given(
    st.integers(0, 149),
    st.integers(1, 150),
    st.integers(0, 169),
    st.integers(1, 170),
    st.integers(1, 5),
    st.integers(1, 5),
)
def test_a_part_is_the_whole_to_the_bit(r0: int, n: int, c0: int, m: int, sr: int, sc: int) -> None:
    # any window and any stride (the polarity samples every 4th pixel of a 2048 px image)
    rows, cols = slice(r0, r0 + n, sr), slice(c0, c0 + m, sc)
    part = FLAT.part(rows, cols)
    for name in ("level", "noise", "signal", "z"):
        assert np.array_equal(getattr(part, name), getattr(FLAT, name)[rows, cols]), name


def test_points_are_the_whole_to_the_bit() -> None:
    rng = np.random.default_rng(0)
    r, c = rng.integers(0, 150, 500), rng.integers(0, 170, 500)
    assert np.array_equal(FLAT.z_at(r, c), FLAT.z[r, c])
    # corners and edges, where the ground is extrapolated beyond the outer tile centres
    r, c = np.array([0, 0, 149, 149, 75]), np.array([0, 169, 0, 169, 0])
    assert np.array_equal(FLAT.z_at(r, c), FLAT.z[r, c])


@pytest.mark.parametrize(("shape", "seed"), [((256, 300), 5), ((320, 384), 1), ((300, 256), 2)])
def test_half_resolution_z_is_the_mean_of_z_within_a_thousandth(shape: tuple[int, int], seed: int) -> None:
    flat = flatten(vignetted(shape, seed))
    r2, c2 = shape[0] // 2, shape[1] // 2
    means = flat.z[: 2 * r2, : 2 * c2].reshape(r2, 2, c2, 2).mean(axis=(1, 3))
    half = flat.half_z()
    assert half.shape == (r2, c2)
    # the ground is bilinear: its 2 x 2 mean is exact; the noise falls by a third from the
    # middle to the corners (vignette 0.7), so the quotient of the means differs from the mean
    # of the quotients by the noise's change over 1 px times the contrast across the block
    # (measured: at most 0.0009 of 1 + |z|, the median 6e-5 sigma)
    assert np.all(np.abs(half - means) <= 2e-3 * (1 + np.abs(means)))
    assert float(np.median(np.abs(half - means))) < 1e-3


def test_half_resolution_of_an_odd_size_drops_the_last_row_and_column() -> None:
    flat = flatten(vignetted((65, 67), 1))
    assert flat.half_z().shape == (32, 33)


def test_refine_on_a_part_is_the_whole_to_the_bit() -> None:
    signal = FLAT.signal
    path = np.column_stack((np.arange(40.0, 130.0), np.full(90, 60.0)))
    whole = refine(signal, path, 3.0)
    margin = reach_px(3.0)
    r0, r1, c0, c1 = 60 - margin, 61 + margin, 40 - margin, 130 + margin
    r0, c0 = max(0, r0), max(0, c0)
    part = refine(signal[r0:r1, c0:c1], path, 3.0, origin=(c0, r0), shape=signal.shape)
    assert np.array_equal(part.points, whole.points)
    assert np.array_equal(part.widths, whole.widths)
    assert part.border == whole.border


def erfc_step(u: np.ndarray, u0: float, a: float, s: float, b: float) -> np.ndarray:
    return b + 0.5 * a * np.array([math.erfc((x - u0) / (math.sqrt(2) * s)) for x in u])


def test_end_fit_finds_a_step_worked_out_by_hand() -> None:
    # a blurred end: level 0.05 + 0.8 inside, half maximum at u0 = 1.3 px, blur sigma 1.5 px;
    # the guess (what the 1 px running mean's crossing gives) is 0.8 px off
    u = np.arange(-8.0, 12.0 + 1e-9, 0.1)
    vals = erfc_step(u, 1.3, 0.8, 1.5, 0.05)
    assert fit_end(u, vals, 0.5, 0.85) == pytest.approx(1.3, abs=1e-6)
    # the same step in noise (sigma 0.05, a sixteenth of its height): within 0.1 px
    noisy = vals + np.random.default_rng(4).normal(0.0, 0.05, len(u))
    assert fit_end(u, noisy, 0.5, 0.85) == pytest.approx(1.3, abs=0.1)


def test_end_fit_keeps_the_guess_without_a_step() -> None:
    u = np.arange(-8.0, 12.0 + 1e-9, 0.1)
    # flat: the step's height goes to 0 and its position stays about where it was guessed
    assert fit_end(u, np.full(len(u), 0.3), 2.0, 0.3) == pytest.approx(2.0, abs=0.05)
    # a step 5 px from the guess: more than 3 px away is not this end's
    assert fit_end(u, erfc_step(u, 7.0, 0.8, 1.0, 0.0), 2.0, 0.8) == 2.0


@settings(max_examples=15, deadline=None, derandomize=True)
@given(st.integers(1, 3), st.integers(1, 300), st.booleans(), st.integers(0, 2**31))
def test_tile_median_is_numpys_to_the_bit(tiles: int, n: int, single: bool, seed: int) -> None:
    # odd and even counts, ties (a tile of few grey steps), float32 like the flattened image
    from observe.flatten import _last_axis_median

    rng = np.random.default_rng(seed)
    values = rng.integers(0, 6, (tiles, 2, n)).astype(np.float32) / 5
    values = values if single else values + rng.standard_normal(values.shape).astype(np.float32)
    assert np.array_equal(_last_axis_median(values), np.median(values, axis=-1))
