"""Burned-in scale bars and their text labels, recognised by geometry.

Microscope software burns a scale bar into the image: a straight,
axis-aligned rectangle of constant width with square ends, usually near a
corner, often with its length written beside it. Its grey level is the
software's choice (white, black, any grey), and resampling, noise and JPEG
compression blur it a little, so the rule uses only its shape, on the
flattened image ``z`` of :mod:`observe.flatten` (noise sigma 1), either sign:

1. **Region**: a connected region of the detection image beyond
   ``BAR_SIGMAS`` (above, or below: either polarity) at least ``MIN_BAR_PX``
   long along a pixel axis and at most a quarter as thick.
2. **Level**: in full resolution, ``P`` is the 95th percentile of the region's
   signal; the bar's pixels are those beyond ``P / 2``.
3. **Constant width**: the bar rows (for a horizontal bar; columns for a vertical
   one) are the rows whose count of bar pixels is at least 90 % of the fullest
   row's, at least ``MIN_THICK_PX`` of them, side by side: a label touching the
   bar adds rows far shorter than these.
4. **Sharp sides and square ends**: the mean across the bar (over the middle
   80 % of its length) climbs from below 15 % to above 85 % of ``P`` within
   ``EDGE_PX`` px on each side, and the mean along it from 25 % to 75 % of its
   median at both ends (JPEG shades a bar's blocks unevenly). A filament seen
   through optics is blurred: a 3 px wide one takes 2.2 px to make that climb
   at its ends, so a straight filament is never a bar.
5. **Length**: between the two half-``P`` crossings of the mean along the bar,
   linear between pixel centres (sub-pixel; a bar drawn over pixels ``a`` to ``b``
   is ``b - a + 1`` px long).
6. **Label**: every region wholly within the label zone (``LABEL_ZONE`` bar
   lengths above and below the bar, half that beyond each end) that is shorter
   than the bar is its text.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .flatten import Flat

if TYPE_CHECKING:
    from .regions import Region

BAR_SIGMAS = 5.0
MIN_BAR_PX = 20
MIN_THICK_PX = 2
EDGE_PX = 1.5
END_SHARE = 0.25
LABEL_ZONE = 0.3
AGREE = 0.005


@dataclass
class ScaleBar:
    """A recognised scale bar (pixel positions (col, row); boxes (top, left, bottom, right), the
    bottom and right exclusive).

    Attributes:
        length_px: its length along its axis, sub-pixel.
        thickness_px: rows (or columns) at full width.
        box: the bar's own box.
        vertical: True for a bar along the rows' direction (up the image).
        labels: boxes of its text.
    """

    length_px: float
    thickness_px: int
    box: tuple[int, int, int, int]
    vertical: bool = False
    labels: list[tuple[int, int, int, int]] = field(default_factory=list)


def _region_is_long_and_thin(region: Region, f: int) -> bool:
    r0, c0, r1, c1 = region.bbox
    long_side, short_side = max(r1 - r0, c1 - c0) * f, min(r1 - r0, c1 - c0) * f
    return long_side >= MIN_BAR_PX and short_side * 4 <= long_side + 4 * f * 2


def _crossings(profile: np.ndarray, level: float) -> tuple[float, float] | None:
    """First rise above and last fall below ``level`` of ``profile``, linear between samples."""
    above = np.flatnonzero(profile >= level)
    if len(above) == 0 or above[0] == 0 or above[-1] == len(profile) - 1:
        return None
    i, j = int(above[0]), int(above[-1])
    a = i - 1 + (level - profile[i - 1]) / (profile[i] - profile[i - 1])
    b = j + (profile[j] - level) / (profile[j] - profile[j + 1])
    return float(a), float(b)


def _sharp(profile: np.ndarray, peak: float, lo_share: float = 0.15) -> bool:
    """Step 4: the climb from ``lo_share`` to ``1 - lo_share`` of ``peak`` on each side takes at
    most ``EDGE_PX`` px."""
    lo, hi = _crossings(profile, lo_share * peak), _crossings(profile, (1 - lo_share) * peak)
    if lo is None or hi is None:
        return False
    return hi[0] - lo[0] <= EDGE_PX and lo[1] - hi[1] <= EDGE_PX


def _measure(crop: np.ndarray) -> tuple[float, int, int, int, int, int] | None:
    """Steps 2 to 5 on a crop with the bar along its rows' axis (horizontal) and bright:
    (length, thickness, first bar row, last bar row + 1, first column, last column + 1), or None."""
    inside = crop[4:-4, 4:-4]
    peak = float(np.percentile(inside[inside > 0], 95)) if (inside > 0).any() else 0.0
    if peak <= 0:
        return None
    counts = (crop > peak / 2).sum(axis=1)
    rows = np.flatnonzero(counts >= 0.9 * counts.max())
    if len(rows) < MIN_THICK_PX or rows[-1] - rows[0] + 1 != len(rows):
        return None
    top, bottom = int(rows[0]), int(rows[-1]) + 1
    along = crop[top:bottom].mean(axis=0)
    # the bar's own level along it (JPEG blocks shade it unevenly): the median of its pixels
    strong = along[along > peak / 2]
    if len(strong) < MIN_BAR_PX:
        return None  # full rows that are not one bar (a slanted line crosses each row briefly)
    level = float(np.median(strong))
    ends = _crossings(along, level / 2)
    if ends is None or not _sharp(along, level, END_SHARE):
        return None
    left, right = ends
    a, b = int(np.ceil(left)), int(np.floor(right)) + 1
    if b - a < MIN_BAR_PX:
        return None
    mid = slice(a + (b - a) // 10, b - (b - a) // 10)
    # across, only 3 px either side of the bar rows: a label may lie just beyond
    across = crop[max(0, top - 3) : bottom + 3, mid].mean(axis=1)
    if not _sharp(across, peak):
        return None
    return right - left, bottom - top, top, bottom, a, b


def _bar_of(z: np.ndarray | Flat, region: Region, f: int, sign: float) -> ScaleBar | None:
    """The region as a scale bar (full resolution ``z``, or the flattened image it comes from), or None."""
    r0, c0, r1, c1 = (v * f for v in region.bbox)
    rows, cols = _shape(z)
    t, l_ = max(0, r0 - 4), max(0, c0 - 4)
    window = (slice(t, min(rows, r1 + 4)), slice(l_, min(cols, c1 + 4)))
    crop = sign * (z.part(*window).z if isinstance(z, Flat) else z[window])
    vertical = (r1 - r0) > (c1 - c0)
    if vertical:
        crop = crop.T
    got = _measure(np.ascontiguousarray(crop))
    if got is None:
        return None
    length, thick, top, bottom, a, b = got
    box = (t + a, l_ + top, t + b, l_ + bottom) if vertical else (t + top, l_ + a, t + bottom, l_ + b)
    return ScaleBar(length, thick, box, vertical)


def _label_zone(bar: ScaleBar, shape: tuple[int, int]) -> tuple[int, int, int, int]:
    top, left, bottom, right = bar.box
    across = int(np.ceil(LABEL_ZONE * bar.length_px))  # above and below (left and right if vertical)
    along = int(np.ceil(LABEL_ZONE / 2 * bar.length_px))  # beyond each end
    dr, dc = (along, across) if bar.vertical else (across, along)
    rows, cols = shape
    return max(0, top - dr), max(0, left - dc), min(rows, bottom + dr), min(cols, right + dc)


def _shape(z: np.ndarray | Flat) -> tuple[int, int]:
    rows, cols = z.grey.shape if isinstance(z, Flat) else z.shape
    return rows, cols


def find_scale_bars(z: np.ndarray | Flat, smooth: np.ndarray, f: int) -> list[ScaleBar]:
    """Every scale bar of the flattened image ``z`` (module docstring), ``smooth`` being its
    detection image at ``1 / f`` resolution, with the boxes of their labels. ``z`` may be the
    :class:`~observe.flatten.Flat` itself: then only the crops around candidate bars are made."""
    from .regions import regions

    bars: list[ScaleBar] = []
    others: list[tuple[int, int, int, int]] = []
    for sign in (1.0, -1.0):
        for region in regions(sign * smooth > BAR_SIGMAS):
            bar = _bar_of(z, region, f, sign) if _region_is_long_and_thin(region, f) else None
            if bar is None:
                r0, c0, r1, c1 = region.bbox
                others.append((r0 * f, c0 * f, r1 * f, c1 * f))
            else:
                bars.append(bar)
    for bar in bars:
        zt, zl, zb, zr = _label_zone(bar, _shape(z))
        size = bar.length_px
        for box in others:
            top, left, bottom, right = box
            inside = top >= zt and left >= zl and bottom <= zb and right <= zr
            if inside and max(bottom - top, right - left) < size:
                bar.labels.append(box)
    return bars


def keep_out(bars: list[ScaleBar], shape: tuple[int, int], margin: int = 3) -> np.ndarray:
    """A mask of the bars and their labels, ``margin`` px wider on every side (rows, cols)."""
    mask = np.zeros(shape, dtype=bool)
    for bar in bars:
        for top, left, bottom, right in [bar.box, *bar.labels]:
            mask[max(0, top - margin) : bottom + margin, max(0, left - margin) : right + margin] = True
    return mask


def um_per_px_from_bar(
    bars: list[ScaleBar], bar_um: float, um_per_px: float | None, where: str
) -> tuple[float, str]:
    """(um per px, where it came from) for ``--scale-bar-um``: ``bar_um`` over the longest bar's
    length in px. :class:`InputError` when no bar was found, or when ``--um-per-px`` is given
    too and differs from it by more than ``AGREE`` (0.5 %)."""
    from sim_core import InputError

    if not bars:
        raise InputError(
            where, "--scale-bar-um", "no scale bar found in the image; give --um-per-px instead"
        )
    bar = max(bars, key=lambda b: b.length_px)
    s = bar_um / bar.length_px
    if um_per_px is not None and abs(um_per_px - s) > AGREE * s:
        raise InputError(
            where,
            "--scale-bar-um",
            f"the {bar.length_px:.1f} px scale bar gives {s:.4g} um/px, --um-per-px says {um_per_px:g}: "
            "give one of them",
        )
    return s, f"the {bar.length_px:.1f} px scale bar of {bar_um:g} um"
