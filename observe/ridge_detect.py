"""Where the filaments are: a ridge response of the flattened image, thresholded with hysteresis.

Input is :mod:`observe.flatten`'s ``z`` (noise sigma 1, filament positive).

1. **Smoothing** (the detection image): a 1 px Gaussian at full resolution, or
   2 x 2 means smoothed by 0.5 px for images detected at half resolution.
2. **Ridge response**: the Hessian of the smoothed image by central differences
   (and, at full resolution, of a 2 px Gaussian too), its eigenvalues
   ``l1 <= l2`` and the response ``max(0, -l1) - max(0, -l2)`` (curved across,
   not along: a blob or a filament's rounded tip scores low) in units of its own noise
   (the robust sigma of the Laplacian, which noise dominates, times
   sqrt(3/8), the ratio of one second derivative's noise to the Laplacian's
   for white noise). A filament is a ridge: strongly curved across, flat
   along. A ramp or a vignette has almost no curvature, so it has no ridge
   response at all; a round blob has one, and the aspect rule rejects it.
3. **Mask**: the *strong* pixels, the smoothed image above ``THRESHOLD_SIGMAS``
   of its own noise (a strong or wide filament, a blob, a scale bar), joined
   with the *faint* ones: ridge pixels above ``LOW_SIGMAS`` connected to one
   above ``HIGH_SIGMAS`` (hysteresis: a faint filament is seeded by its
   strongest stretch and kept whole along its weaker ones) where the smoothed
   image is above ``LEVEL_SIGMAS``. A joined region that holds exactly one
   strong piece keeps that piece alone: there the ridge pixels only add a
   1 px rim, whose bumps would grow skeleton spurs at a filament's tip. The
   faint pixels count where they join several strong pieces (a filament the
   plain threshold breaks) or make a region of their own (one it misses).
"""

from __future__ import annotations

import functools
import math

import numpy as np

THRESHOLD_SIGMAS = 5.0
HIGH_SIGMAS = 5.5
LOW_SIGMAS = 3.0
LEVEL_SIGMAS = 2.5
WIDE_SCALE_PX = 2.0


def detection_image(z: np.ndarray, f: int) -> np.ndarray:
    """Step 1: ``z`` smoothed by 1 px (``f == 1``), or 2 x 2 means smoothed by 0.5 px (``f == 2``)."""
    if f == 1:
        return smoothed(z, 1)
    r2, c2 = z.shape[0] // 2, z.shape[1] // 2
    small = z[: 2 * r2, : 2 * c2].reshape(r2, 2, c2, 2).mean(axis=(1, 3))
    return smoothed(small, f)


def smoothed(z: np.ndarray, f: int) -> np.ndarray:
    """Step 1's smoothing of an image already at ``1 / f`` resolution (for ``f == 2``, the 2 x 2
    means: :meth:`observe.flatten.Flat.half_z` makes them without the full-size ``z``)."""
    from scipy.ndimage import gaussian_filter

    return gaussian_filter(z, 1.0 if f == 1 else 0.5, truncate=3.0)


def _line_curvature(g: np.ndarray) -> np.ndarray:
    """Per pixel, ``max(0, -l1) - max(0, -l2)`` for the Hessian's eigenvalues ``l1 <= l2``
    (central differences; 0 on the border): a line's curvature across it, less what
    curves along it too (a blob's, or a filament's rounded tip, where the line measure
    alone would spread sideways and grow spurs)."""
    # the same arithmetic as l1 = (s - root) / 2, l2 = (s + root) / 2 with s = xx + yy, in place
    # (-l1 = (root - s) / 2 and -l2 = -(s + root) / 2 exactly): a third of the temporaries
    out = np.zeros_like(g)
    c = g[1:-1, 1:-1]
    twice = 2 * c
    xx = np.subtract(g[1:-1, 2:], twice)
    xx += g[1:-1, :-2]
    yy = np.subtract(g[2:, 1:-1], twice, out=twice)
    yy += g[:-2, 1:-1]
    xy = np.subtract(g[2:, 2:], g[2:, :-2])
    xy -= g[:-2, 2:]
    xy += g[:-2, :-2]
    xy *= 0.25
    root = np.subtract(xx, yy)
    root *= root
    cross = 4 * xy
    cross *= xy
    root += cross
    np.sqrt(root, out=root)
    xx += yy  # s
    up = np.subtract(root, xx, out=cross)
    np.maximum(up, 0.0, out=up)
    down = np.add(xx, root, out=root)
    np.negative(down, out=down)
    np.maximum(down, 0.0, out=down)
    up -= down
    up *= 0.5
    out[1:-1, 1:-1] = up
    return out


def _in_sigmas(g: np.ndarray) -> np.ndarray:
    """Step 2 at one scale: the line curvature over the noise of one second derivative."""
    sigma = noise_or_floor(_second_derivative_sigma(g), _floors()[1])
    return _line_curvature(g) / sigma


def _second_derivative_sigma(g: np.ndarray) -> float:
    """The noise sigma of one second derivative of ``g`` (from its 5-point Laplacian's)."""
    from .flatten import robust_sigma

    c = g[1:-1, 1:-1]
    lap = g[1:-1, 2:] + g[1:-1, :-2] + g[2:, 1:-1] + g[:-2, 1:-1] - 4 * c
    return robust_sigma(lap) * math.sqrt(3 / 8)


@functools.cache
def _floors() -> tuple[float, float]:
    """The least noise each measure is taken to have (the detection image's sigma, a second
    derivative's sigma): half what it measures on unit white noise (the flattened image's
    noise is about one sigma wherever the image has noise; half, because its
    neighbour-difference estimate runs high on blurred noise, and a faint filament at
    contrast-to-noise 2 is lost under the full value). A noise-free image (a generated one, or
    the loop's microscope at zero noise) would otherwise have a noise of 0, and every faint blur
    tail one grey step above the ground would count as a ridge."""
    from .flatten import robust_sigma

    patch = np.random.default_rng(0).standard_normal((128, 128)).astype(np.float32)
    smooth = detection_image(patch, 1)
    return 0.5 * robust_sigma(smooth), 0.5 * _second_derivative_sigma(smooth)


NOISE_FREE_SHARE = 0.1
"""A measured noise below this share of its floor is an image without noise (a noise-free
image measures 0 or one grey step's trace; a noisy one, however faint, near its floor or above)."""


def noise_or_floor(measured: float, floor: float) -> float:
    """``measured``, or ``floor`` where the image has no noise to measure."""
    return floor if measured < NOISE_FREE_SHARE * floor else measured


def detection_noise_floor() -> float:
    """The least noise sigma of the detection image: half that of unit white noise smoothed as it is."""
    return _floors()[0]


def ridge_response(smooth: np.ndarray, f: int) -> np.ndarray:
    """Step 2: the ridge response of the detection image in sigmas, the larger of two scales
    at full resolution (``f == 1``; filaments up to about 5 px wide), one at half."""
    from scipy.ndimage import gaussian_filter

    ridge = _in_sigmas(smooth)
    if f == 1:
        wide = gaussian_filter(smooth, math.sqrt(WIDE_SCALE_PX**2 - 1.0), truncate=3.0)
        np.maximum(ridge, _in_sigmas(wide), out=ridge)
    return ridge


def detection_mask(smooth: np.ndarray, ridge: np.ndarray, noise: float) -> np.ndarray:
    """Step 3: the hysteresis ridge mask joined with the plain threshold of the smoothed image."""
    from scipy.ndimage import label

    noise = max(noise, 1e-6)
    eight = np.ones((3, 3), dtype=bool)
    strong = smooth > THRESHOLD_SIGMAS * noise
    # hysteresis by hand (skimage.filters would cost a second of imports): the low regions
    # that hold a high pixel
    low, n_low = label(ridge > LOW_SIGMAS, structure=eight)
    seeded = np.zeros(n_low + 1, dtype=bool)
    seeded[low[ridge > HIGH_SIGMAS]] = True
    seeded[0] = False
    faint = seeded[low] & (smooth > LEVEL_SIGMAS * noise)
    joined = faint | strong
    lab, n = label(joined, structure=eight)
    strong_lab, _ = label(strong, structure=eight)
    # how many strong pieces each joined region holds: one means the ridge only added a rim
    # (a strong piece lies in one joined region: its region is that of any of its pixels)
    region_of = np.zeros(int(strong_lab.max()) + 1, dtype=lab.dtype)
    region_of[strong_lab[strong]] = lab[strong]
    pieces = np.bincount(region_of[1:], minlength=n + 1)
    return strong | (joined & (pieces != 1)[lab])
