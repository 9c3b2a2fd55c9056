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

from dataclasses import dataclass

import numpy as np

TILE_PX = 32
NOISE_FLOOR = 0.25
"""No tile's noise is taken below this share of the median tile's (a flat, noise-free patch), nor
below the rounding noise of the image's grey steps (:func:`quantum_noise`)."""


@dataclass(frozen=True)
class Flat:
    """One flattened image (all (rows, cols) float32; bright positive).

    Attributes:
        z: ground-subtracted, noise-divided image: noise sigma 1, brighter than the ground > 0.
        signal: ``grey - level``, share of full scale.
        level: the ground's level, share of full scale.
        noise: the ground's noise sigma, share of full scale.
    """

    z: np.ndarray
    signal: np.ndarray
    level: np.ndarray
    noise: np.ndarray

    def signed(self, polarity: str) -> tuple[np.ndarray, np.ndarray]:
        """(z, signal) with the filament positive for ``polarity`` "bright" or "dark"."""
        return (self.z, self.signal) if polarity == "bright" else (-self.z, -self.signal)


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
    level = np.median(sub, axis=2)
    # every fourth row's neighbour differences: as many samples as the level's, a quarter of the work
    diff = np.diff(view[:, :, ::4, :], axis=3).reshape(nb_r, nb_c, -1)
    med = np.median(diff, axis=2)
    noise = 1.4826 * np.median(np.abs(diff - med[:, :, None]), axis=2) / np.sqrt(2.0)
    return _grid(level), _grid(noise), br, bc


def quantum_noise(grey: np.ndarray) -> float:
    """The noise of rounding to the image's grey steps, ``step / sqrt 12``: the least noise a
    stored image has, though its neighbours may differ by nothing (JPEG smooths flat ground
    into runs of one value, where the median difference is 0)."""
    step = max(1, grey.size // 65_536)
    levels = np.unique(grey.ravel()[::step])
    gaps = np.diff(levels)
    gaps = gaps[gaps > 0]
    return float(gaps.min()) / np.sqrt(12.0) if len(gaps) else 1e-5


def _extrapolating_index(n: int, m: int, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For ``n`` pixels between ``m`` tile centres ``size`` px apart: the two tiles used for each
    pixel and the second one's weight, which runs below 0 and above 1 beyond the outer centres."""
    if m == 1:
        zero = np.zeros(n, dtype=np.intp)
        return zero, zero, np.zeros(n, dtype=np.float32)
    centres = (np.arange(m) + 0.5) * size - 0.5
    x = np.arange(n, dtype=np.float64)
    j = np.clip(np.searchsorted(centres, x, side="right") - 1, 0, m - 2)
    f = (x - centres[j]) / (centres[j + 1] - centres[j])
    return j, j + 1, f.astype(np.float32)


def full_size(grid: np.ndarray, shape: tuple[int, int], br: int, bc: int) -> np.ndarray:
    """A tile grid at full size (step 3): bilinear inside, linear beyond the outer tile centres."""
    jr, jr1, fr = _extrapolating_index(shape[0], grid.shape[0], br)
    jc, jc1, fc = _extrapolating_index(shape[1], grid.shape[1], bc)
    by_row = (grid[jr] * (1 - fr)[:, None] + grid[jr1] * fr[:, None]).astype(np.float32, copy=False)
    # in place on the first product: one full-size temporary fewer (the same numbers)
    out = np.multiply(by_row[:, jc], 1 - fc, dtype=np.float32)
    out += by_row[:, jc1] * fc
    return out


def flatten(grey: np.ndarray, tile: int = TILE_PX) -> Flat:
    """``grey`` (rows, cols, values 0..1) flattened (module docstring, steps 1 to 4)."""
    grey = np.asarray(grey, dtype=np.float32)
    level_g, noise_g, br, bc = ground_grids(grey, tile)
    floor = max(NOISE_FLOOR * float(np.median(noise_g)), quantum_noise(grey))
    noise_g = np.maximum(noise_g, floor)
    level = full_size(level_g, grey.shape, br, bc)
    # extrapolated noise must stay positive: the floor again at full size
    noise = full_size(noise_g, grey.shape, br, bc)
    np.maximum(noise, np.float32(floor), out=noise)
    resid = np.subtract(grey, level, dtype=np.float32)
    return Flat(np.divide(resid, noise, dtype=np.float32), resid, level, noise)


def robust_sigma(values: np.ndarray) -> float:
    """Noise sigma from the median absolute deviation (1.4826 MAD; at most 65k samples)."""
    v = values.ravel()
    if v.size > 65_536:
        v = v[:: v.size // 65_536]  # a 65k-sample median is as good an estimate, and 4-30x faster
    med = np.median(v)
    return float(1.4826 * np.median(np.abs(v - med)))


def polarity_of(z: np.ndarray, keep_out: np.ndarray | None = None) -> str:
    """"bright" or "dark": the stronger of ``z``'s tails (0.1 % each), leaving out the pixels
    ``keep_out`` marks (scale bars and their text, whose polarity is the software's choice)."""
    step = (max(1, z.shape[0] // 512), max(1, z.shape[1] // 512))
    sample = z[:: step[0], :: step[1]]
    if keep_out is not None and keep_out.any():
        sample = sample[~keep_out[:: step[0], :: step[1]]]
    if sample.size == 0:
        return "bright"
    lo, hi = np.percentile(sample, [0.1, 99.9])
    return "bright" if hi >= -lo else "dark"
