"""A micrograph flattened: its ground level subtracted and its noise divided out.

Microscope light is uneven (vignetting, a ramp across the field, glow) and so
is the noise with it (shot noise grows with the light). Both are estimated on
a coarse grid and taken out, so that every later rule (:mod:`observe.ridge_detect`,
:mod:`observe.scale_bar`, the candidate rule of :mod:`observe.trace`) sees the
same noise everywhere: one sigma is one sigma in a dark corner as in the
bright centre.

1. **Tiles** of ``TILE_PX`` x ``TILE_PX`` px: the ground level is a tile's
   median (every other pixel, which is plenty for a median), its noise the
   robust sigma (1.4826 MAD) of differences between horizontal neighbours
   (every fourth row), divided by sqrt 2; a smooth ground cancels in the difference, a thin
   filament fills too few pixels to move either median.
2. **Outlier tiles** (a scale bar or debris filling a tile) are replaced by the
   median of the 5 x 5 tiles around them, then the grid is smoothed a little.
3. **Full size** by bilinear interpolation between tile centres, and linear
   *extrapolation* beyond the outer centres (half a tile to each border): a
   vignette falls fastest in the corners, where holding the last tile's value
   would leave a ramp that looks like a filament.
4. ``z = (grey - level) / noise``; :func:`polarity_of` chooses the sign that makes
   the filament positive (the stronger tail of ``z`` outside the scale bars, unless
   the polarity is given).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

TILE_PX = 32
NOISE_FLOOR = 0.25
"""No tile's noise is taken below this share of the median tile's (a flat, noise-free patch), nor
below the rounding noise of the image's grey steps (:func:`quantum_noise`)."""


@dataclass(frozen=True)
class Flat:
    """One flattened image, or a part of one (arrays (rows, cols) float32; bright positive).

    Only the grids are kept; each full-size array is made on first use, so a caller that needs
    only parts (:meth:`part`, :meth:`z_at`) or the half-resolution image (:meth:`half_z`) never
    pays for whole-image passes. Every value equals the whole image's at that pixel, to the bit.

    Attributes:
        grey: the image (or its part), share of full scale.
        level_grid, noise_grid: the tile grids of the ground's level and noise (steps 1, 2).
        tile_px: the tiles' size (rows, cols) px.
        floor: the least noise sigma, share of full scale.
        rows_px, cols_px: the rows and columns of ``grey`` in the whole image (px).
    """

    grey: np.ndarray
    level_grid: np.ndarray
    noise_grid: np.ndarray
    tile_px: tuple[int, int]
    floor: float
    rows_px: np.ndarray
    cols_px: np.ndarray

    @functools.cached_property
    def level(self) -> np.ndarray:
        """The ground's level, share of full scale."""
        return _at(self.level_grid, self.rows_px, self.cols_px, self.tile_px)

    @functools.cached_property
    def noise(self) -> np.ndarray:
        """The ground's noise sigma, share of full scale (extrapolated, so floored again)."""
        noise = _at(self.noise_grid, self.rows_px, self.cols_px, self.tile_px)
        return np.maximum(noise, np.float32(self.floor), out=noise)

    @functools.cached_property
    def signal(self) -> np.ndarray:
        """``grey - level``, share of full scale."""
        return np.subtract(self.grey, self.level, dtype=np.float32)

    @functools.cached_property
    def z(self) -> np.ndarray:
        """Ground-subtracted, noise-divided image: noise sigma 1, brighter than the ground > 0."""
        return np.divide(self.signal, self.noise, dtype=np.float32)

    def signed(self, polarity: str) -> tuple[np.ndarray, np.ndarray]:
        """(z, signal) with the filament positive for ``polarity`` "bright" or "dark"."""
        return (self.z, self.signal) if polarity == "bright" else (-self.z, -self.signal)

    def part(self, rows: slice, cols: slice) -> Flat:
        """The part ``grey[rows, cols]`` (any slices, steps too), flattened as in the whole."""
        return Flat(
            self.grey[rows, cols],
            self.level_grid,
            self.noise_grid,
            self.tile_px,
            self.floor,
            self.rows_px[rows],
            self.cols_px[cols],
        )

    def z_at(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """``z`` at the pixels (``rows[i]``, ``cols[i]``) of this image (integer indices)."""
        level = _at(self.level_grid, self.rows_px[rows], self.cols_px[cols], self.tile_px, points=True)
        noise = _at(self.noise_grid, self.rows_px[rows], self.cols_px[cols], self.tile_px, points=True)
        np.maximum(noise, np.float32(self.floor), out=noise)
        return np.divide(np.subtract(self.grey[rows, cols], level, dtype=np.float32), noise, dtype=np.float32)

    def half_z(self) -> np.ndarray:
        """``z`` of the image's 2 x 2 means (rows // 2, cols // 2): the mean grey less the ground
        at each 2 x 2 block's centre, over the noise there. The ground is bilinear between tile
        centres, so its 2 x 2 mean is its value at the block's centre; the noise changes too
        little over 2 px for the mean of the quotient to differ much from the quotient of the
        means (within a thousandth of ``1 + |z|`` under a vignette of 0.7,
        ``tests/observe/test_trace_parts_match_the_whole.py``). One pass over the image instead
        of the five whole-image arrays of ``z``."""
        r2, c2 = self.grey.shape[0] // 2, self.grey.shape[1] // 2
        g = self.grey
        mean = np.add(g[0 : 2 * r2 : 2, 0 : 2 * c2 : 2], g[1 : 2 * r2 : 2, 0 : 2 * c2 : 2], dtype=np.float32)
        mean += g[0 : 2 * r2 : 2, 1 : 2 * c2 : 2]
        mean += g[1 : 2 * r2 : 2, 1 : 2 * c2 : 2]
        mean *= np.float32(0.25)
        rows = 0.5 * (self.rows_px[0 : 2 * r2 : 2] + self.rows_px[1 : 2 * r2 : 2])
        cols = 0.5 * (self.cols_px[0 : 2 * c2 : 2] + self.cols_px[1 : 2 * c2 : 2])
        half = Flat(mean, self.level_grid, self.noise_grid, self.tile_px, self.floor, rows, cols)
        return half.z


def _tiles(grey: np.ndarray, tile: int) -> tuple[np.ndarray, int, int]:
    """(grid rows, grid cols, tile rows, tile cols) view of ``grey``'s whole tiles, every other px."""
    rows, cols = grey.shape
    nb_r, nb_c = max(1, rows // tile), max(1, cols // tile)
    br, bc = rows // nb_r, cols // nb_c
    view = grey[: nb_r * br, : nb_c * bc].reshape(nb_r, br, nb_c, bc).transpose(0, 2, 1, 3)
    return view, br, bc


def _grid(values: np.ndarray) -> np.ndarray:
    """Outlier tiles replaced by their 5 x 5 neighbourhood's median, then lightly smoothed."""
    from scipy.ndimage import gaussian_filter, median_filter

    if min(values.shape) >= 5:
        values = median_filter(values, size=5, mode="mirror")
    if min(values.shape) >= 3:
        values = gaussian_filter(values, 0.7, mode="nearest")
    return values.astype(np.float32)


def ground_grids(grey: np.ndarray, tile: int = TILE_PX) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Per-tile ground level and noise sigma (steps 1 and 2), and the tile size (rows, cols) px."""
    view, br, bc = _tiles(grey, tile)
    nb_r, nb_c = view.shape[:2]
    sub = view[:, :, ::2, ::2].reshape(nb_r, nb_c, -1)
    level = _last_axis_median(sub)
    # every fourth row's neighbour differences: as many samples as the level's, a quarter of the work
    diff = np.diff(view[:, :, ::4, :], axis=3).reshape(nb_r, nb_c, -1)
    med = _last_axis_median(diff)
    noise = 1.4826 * _last_axis_median(np.abs(diff - med[:, :, None])) / np.sqrt(2.0)
    return _grid(level), _grid(noise), br, bc


def _last_axis_median(values: np.ndarray) -> np.ndarray:
    """``np.median(values, axis=-1)`` of finite values, to the bit, by sorting: NumPy sorts each
    tile's few hundred samples with SIMD, its partition goes one element at a time (on a
    2048 x 2048 image 10 ms for the three medians instead of 80)."""
    n = values.shape[-1]
    ordered = np.sort(values, axis=-1)
    if n % 2:
        return ordered[..., n // 2]
    return ordered[..., n // 2 - 1 : n // 2 + 1].mean(axis=-1)


def quantum_noise(grey: np.ndarray) -> float:
    """The noise of rounding to the image's grey steps, ``step / sqrt 12``: the least noise a
    stored image has, though its neighbours may differ by nothing (JPEG smooths flat ground
    into runs of one value, where the median difference is 0)."""
    step = max(1, grey.size // 65_536)
    levels = np.unique(grey.ravel()[::step])
    gaps = np.diff(levels)
    gaps = gaps[gaps > 0]
    return float(gaps.min()) / np.sqrt(12.0) if len(gaps) else 1e-5


def _weights_at(x: np.ndarray, m: int, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For pixel positions ``x`` (px, any, not only whole pixels) between ``m`` tile centres
    ``size`` px apart: the two tiles used at each and the second one's weight, which runs below
    0 and above 1 beyond the outer centres."""
    if m == 1:
        zero = np.zeros(len(x), dtype=np.intp)
        return zero, zero, np.zeros(len(x), dtype=np.float32)
    centres = (np.arange(m) + 0.5) * size - 0.5
    j = np.clip(np.searchsorted(centres, x, side="right") - 1, 0, m - 2)
    f = (x - centres[j]) / (centres[j + 1] - centres[j])
    return j, j + 1, f.astype(np.float32)


def full_size(grid: np.ndarray, shape: tuple[int, int], br: int, bc: int) -> np.ndarray:
    """A tile grid at full size (step 3): bilinear inside, linear beyond the outer tile centres."""
    return _at(grid, np.arange(shape[0], dtype=np.float64), np.arange(shape[1], dtype=np.float64), (br, bc))


def _at(
    grid: np.ndarray, rows: np.ndarray, cols: np.ndarray, tile_px: tuple[int, int], points: bool = False
) -> np.ndarray:
    """The grid (step 3) at the rows x cols of pixel positions (rows, cols) float32, or with
    ``points`` at the points (``rows[i]``, ``cols[i]``): the same arithmetic either way, so a
    part or a point has the whole image's value to the bit."""
    jr, jr1, fr = _weights_at(rows, grid.shape[0], tile_px[0])
    jc, jc1, fc = _weights_at(cols, grid.shape[1], tile_px[1])
    by_row = (grid[jr] * (1 - fr)[:, None] + grid[jr1] * fr[:, None]).astype(np.float32, copy=False)
    if points:
        at = np.arange(len(rows))
        out = np.multiply(by_row[at, jc], 1 - fc, dtype=np.float32)
        out += by_row[at, jc1] * fc
        return out
    # in place on the first product: one full-size temporary fewer (the same numbers)
    out = np.multiply(by_row[:, jc], 1 - fc, dtype=np.float32)
    out += by_row[:, jc1] * fc
    return out


def flatten(grey: np.ndarray, tile: int = TILE_PX) -> Flat:
    """``grey`` (rows, cols, values 0..1) flattened (module docstring, steps 1 to 4); the
    full-size arrays are made when first asked for (:class:`Flat`)."""
    grey = np.asarray(grey, dtype=np.float32)
    level_g, noise_g, br, bc = ground_grids(grey, tile)
    floor = max(NOISE_FLOOR * float(np.median(noise_g)), quantum_noise(grey))
    noise_g = np.maximum(noise_g, floor)
    rows, cols = (np.arange(n, dtype=np.float64) for n in grey.shape)
    return Flat(grey, level_g, noise_g, (br, bc), floor, rows, cols)


def robust_sigma(values: np.ndarray) -> float:
    """Noise sigma from the median absolute deviation (1.4826 MAD; at most 65k samples)."""
    v = values.ravel()
    if v.size > 65_536:
        v = v[:: v.size // 65_536]  # a 65k-sample median is as good an estimate, and 4-30x faster
    med = np.median(v)
    return float(1.4826 * np.median(np.abs(v - med)))


def polarity_of(z: np.ndarray | Flat, keep_out: np.ndarray | None = None) -> str:
    """"bright" or "dark": the stronger of ``z``'s tails (0.1 % each), leaving out the pixels
    ``keep_out`` marks (scale bars and their text, whose polarity is the software's choice).
    ``z`` may be a :class:`Flat`: only the sampled pixels' ``z`` is made."""
    rows, cols = z.grey.shape if isinstance(z, Flat) else z.shape
    step = (max(1, rows // 512), max(1, cols // 512))
    every = (slice(None, None, step[0]), slice(None, None, step[1]))
    sample = z.part(*every).z if isinstance(z, Flat) else z[every]
    if keep_out is not None and keep_out.any():
        sample = sample[~keep_out[every]]
    if sample.size == 0:
        return "bright"
    lo, hi = np.percentile(sample, [0.1, 99.9])
    return "bright" if hi >= -lo else "dark"
