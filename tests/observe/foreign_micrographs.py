"""Micrographs drawn another way than ``observe/synth.py``, so the tracer's rules are not tested
only on their own generator.

Drawing: a round-capped tube of radius ``radius_px`` around a polyline, from the exact
distance of each pixel to the polyline, with a soft edge (``0.5 erfc((d - r) / (sqrt 2 s))``:
a flat top, not a Gaussian). Light: a Gaussian spot (the lamp off-centre), not a vignette.
Noise: Gaussian with a sigma that grows with the level, plus salt-and-pepper pixels. The
scale bar: a rectangle of any grey, drawn before the noise, with a label in another font
size. Truth: the polyline, each end extended by ``radius_px`` along its end direction (a
round cap's visible tip, where the tracer puts the end: the half-maximum of the edge).
"""

from __future__ import annotations

import itertools
import math

import numpy as np


def distance_to_polyline(shape: tuple[int, int], line: np.ndarray) -> np.ndarray:
    """Each pixel centre's distance to the polyline (n, 2) as (col, row), px (inf beyond 12 px)."""
    from scipy.spatial import cKDTree

    rows, cols = shape
    p = np.asarray(line, dtype=np.float64)
    # the polyline sampled every 0.02 px: the nearest sample is within 0.0001 px of the exact distance
    pieces = [np.linspace(a, b, max(2, int(np.hypot(*(b - a)) / 0.02) + 1)) for a, b in itertools.pairwise(p)]
    yy, xx = np.mgrid[0:rows, 0:cols]
    # beyond 12 px the tube is nothing: the search stops there (inf), far faster
    pixels = np.column_stack((xx.ravel(), yy.ravel()))
    d, _ = cKDTree(np.vstack(pieces)).query(pixels, distance_upper_bound=12.0)
    return d.reshape(shape)


def tip_truth(line: np.ndarray, radius_px: float) -> np.ndarray:
    """The polyline with each end extended by ``radius_px`` (where the tracer's ends belong)."""
    p = np.asarray(line, dtype=np.float64)
    t0 = (p[0] - p[1]) / np.hypot(*(p[0] - p[1]))
    t1 = (p[-1] - p[-2]) / np.hypot(*(p[-1] - p[-2]))
    return np.vstack([p[0] + radius_px * t0, p, p[-1] + radius_px * t1])


def draw(
    shape: tuple[int, int],
    lines: list[np.ndarray],
    seed: int,
    *,
    radius_px: float = 1.8,
    edge_px: float = 0.8,
    contrast: float = 0.35,
    ground: float = 0.3,
    bright: bool = True,
    bar_px: int = 0,
    bar_grey: float = 0.85,
) -> np.ndarray:
    """An 8-bit micrograph (rows, cols) of tubes along ``lines`` (module docstring)."""
    from scipy.special import erfc

    rng = np.random.default_rng(seed)
    rows, cols = shape
    tube = np.zeros(shape)
    for line in lines:
        d = distance_to_polyline(shape, line)
        tube = np.maximum(tube, 0.5 * erfc((d - radius_px) / (math.sqrt(2) * edge_px)))
    yy, xx = np.mgrid[0:rows, 0:cols]
    lamp = 0.55 + 0.45 * np.exp(-((xx - 0.3 * cols) ** 2 + (yy - 0.35 * rows) ** 2) / (2 * (0.5 * cols) ** 2))
    level = (ground + (contrast if bright else -contrast) * tube) * lamp
    if bar_px:
        _bar(level, bar_px, bar_grey)
    level = level + rng.normal(0.0, 1.0, shape) * (0.004 + 0.03 * np.sqrt(np.clip(level, 0, 1)))
    salt = rng.random(shape)
    level[salt < 0.001] = 0.0
    level[salt > 0.999] = 1.0
    return np.round(np.clip(level, 0.0, 1.0) * 255).astype(np.uint8)


def bar_origin(shape: tuple[int, int], bar_px: int) -> tuple[int, int]:
    """(row, col) of the bar's top-left pixel: bottom left, 10 px in."""
    return shape[0] - 10 - 4, 10


def _bar(level: np.ndarray, bar_px: int, grey: float) -> None:
    from PIL import Image, ImageDraw, ImageFont

    r0, c0 = bar_origin(level.shape, bar_px)
    level[r0 : r0 + 4, c0 : c0 + bar_px] = grey
    mask = Image.new("L", (level.shape[1], level.shape[0]), 0)
    ImageDraw.Draw(mask).text((c0 + 4, r0 - 16), "20 µm", fill=255, font=ImageFont.load_default(size=12))
    level[np.asarray(mask) > 127] = grey
