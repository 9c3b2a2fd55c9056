"""Following one point (the stress point) through a video to sub-pixel accuracy.

Method: normalised cross-correlation template matching
(``skimage.feature.match_template``) of a square patch around the point,
searched within ``search_px`` of where the point was in the previous frame;
the peak is refined to sub-pixel by a parabola through it and its two
neighbours along each axis.

Two templates are matched in every frame: the *anchor* (taken where the
track starts) and the *previous frame's* patch at the previous position.
The anchor is used while its match quality (the correlation peak, -1..1)
is at least :data:`REANCHOR_QUALITY`; below that (the filament around the
point has turned or bent) the previous frame's match is used and the anchor
is taken anew there. This keeps the error from growing frame by frame, as
it would if each frame were matched only with the one before.

The point is **lost** when the better of the two qualities falls below
``min_quality`` (default :data:`MIN_QUALITY`), or the match leaves the
image: tracking stops there (:attr:`TrackResult.lost_at`).

The point must be a distinctive feature (a robot's end, a bead, a probe's
tip): a patch in the middle of a straight filament matches all along it.

**Robot ends** (``end=True``): a patch around a filament's end matches a
turned end a little to the side (the patch's straight body pulls it), so
there the matched position (against the previous frame's patch only) is a
first guess: the filament is traced in a :data:`END_CROP_PX` crop around it
(:func:`observe.trace.find_filaments`) and the end nearest the guess, within
:data:`END_SEARCH_PX`, refined to its half maximum, is the point.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

MIN_QUALITY = 0.5
REANCHOR_QUALITY = 0.8
TEMPLATE_RADIUS_PX = 10
SEARCH_PX = 12
END_CROP_PX = 24
"""Half-size of the crop traced around a matched robot end, px."""
END_SEARCH_PX = 8.0
"""The traced end nearest the matched position, within this distance, is the point."""


@dataclass
class TrackResult:
    """Positions of the point per frame tracked.

    Attributes:
        frames: frame numbers, from the start frame on.
        xy_px: (n, 2) positions as (col, row), sub-pixel.
        quality: (n,) match quality (1 for the start frame).
        lost_at: the frame at which the point was lost, or None.
        lost_quality: the quality there.
    """

    frames: list[int]
    xy_px: np.ndarray
    quality: np.ndarray
    lost_at: int | None = None
    lost_quality: float = 0.0


def _patch(img: np.ndarray, center: tuple[int, int], r: int) -> np.ndarray | None:
    c, w = center
    rows, cols = img.shape
    if w - r < 0 or c - r < 0 or w + r + 1 > rows or c + r + 1 > cols:
        return None
    return img[w - r : w + r + 1, c - r : c + r + 1]


def _subpixel(score: np.ndarray, i: int, j: int) -> tuple[float, float]:
    """Parabola vertex offsets (d_row, d_col) in -0.5..0.5 around the integer peak (i, j)."""

    def vertex(a: float, b: float, c: float) -> float:
        den = a - 2 * b + c
        return 0.0 if den >= 0 else float(np.clip(0.5 * (a - c) / den, -0.5, 0.5))

    di = vertex(score[i - 1, j], score[i, j], score[i + 1, j]) if 0 < i < score.shape[0] - 1 else 0.0
    dj = vertex(score[i, j - 1], score[i, j], score[i, j + 1]) if 0 < j < score.shape[1] - 1 else 0.0
    return di, dj


def match(
    frame: np.ndarray, template: np.ndarray, template_center: np.ndarray, near: np.ndarray, search_px: int
) -> tuple[np.ndarray | None, float]:
    """Where ``template``'s point (``template_center``, its sub-pixel position in the patch)
    is in ``frame``, searched within ``search_px`` of ``near`` (col, row): (position, quality)."""
    from skimage.feature import match_template

    r = template.shape[0] // 2
    c0, r0 = round(near[0]), round(near[1])
    rows, cols = frame.shape
    top, left = max(0, r0 - r - search_px), max(0, c0 - r - search_px)
    bottom, right = min(rows, r0 + r + search_px + 1), min(cols, c0 + r + search_px + 1)
    window = frame[top:bottom, left:right]
    if window.shape[0] < template.shape[0] or window.shape[1] < template.shape[1]:
        return None, -1.0
    score = match_template(window, template)
    i, j = np.unravel_index(int(np.argmax(score)), score.shape)
    q = float(score[i, j])
    di, dj = _subpixel(score, int(i), int(j))
    pos = np.array([left + j + dj + template_center[0], top + i + di + template_center[1]])
    return pos, q


def track_point(
    frames: Iterable[tuple[int, np.ndarray]],
    start_px: tuple[float, float],
    *,
    radius_px: int = TEMPLATE_RADIUS_PX,
    search_px: int = SEARCH_PX,
    min_quality: float = MIN_QUALITY,
    end: bool = False,
) -> TrackResult:
    """Follow the point at ``start_px`` (col, row) in the first frame through the rest
    (``end``: it is a filament's end; see the module docstring)."""
    it = iter(frames)
    k0, first = next(it)
    pos = np.asarray(start_px, dtype=np.float64)

    def take(img: np.ndarray, p: np.ndarray) -> tuple[np.ndarray | None, np.ndarray]:
        ci = (round(p[0]), round(p[1]))
        t = _patch(img, ci, radius_px)
        return t, np.array([p[0] - ci[0] + radius_px, p[1] - ci[1] + radius_px])

    anchor, anchor_c = take(first, pos)
    if anchor is None:
        raise ValueError("the start point is too close to the image edge for a template")
    prev, prev_c = anchor, anchor_c
    out_frames, out_xy, out_q = [k0], [pos.copy()], [1.0]
    for k, img in it:
        if end:
            # The end is found anew in every frame, so the previous frame's patch (turned
            # least) is the better guess, and nothing drifts that the anchor would stop.
            new, q = match(img, prev, prev_c, pos, search_px)
        else:
            pa, qa = match(img, anchor, anchor_c, pos, search_px)
            if pa is not None and qa >= REANCHOR_QUALITY:
                new, q = pa, qa
            else:
                pp, qp = match(img, prev, prev_c, pos, search_px)
                new, q = (pp, qp) if pp is not None and qp >= qa else (pa, qa)
                if new is not None and q >= min_quality:
                    t, tc = take(img, new)
                    if t is not None:
                        anchor, anchor_c = t, tc
        if new is None or q < min_quality:
            return TrackResult(out_frames, np.asarray(out_xy), np.asarray(out_q), k, q)
        if end:
            new = refine_end(img, new)
        t, tc = take(img, new)
        if t is None:  # too close to the edge to go on
            return TrackResult(out_frames, np.asarray(out_xy), np.asarray(out_q), k, q)
        prev, prev_c = t, tc
        pos = new
        out_frames.append(k)
        out_xy.append(pos.copy())
        out_q.append(q)
    return TrackResult(out_frames, np.asarray(out_xy), np.asarray(out_q))


def refine_end(img: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """The filament end nearest ``guess`` (col, row), traced in a crop around it; ``guess`` if none."""
    from .trace import find_filaments

    rows, cols = img.shape
    c, r = round(guess[0]), round(guess[1])
    top, left = max(0, r - END_CROP_PX), max(0, c - END_CROP_PX)
    crop = img[top : min(rows, r + END_CROP_PX + 1), left : min(cols, c + END_CROP_PX + 1)]
    if min(crop.shape) < 16:
        return guess
    found = find_filaments(crop, min_length_px=6.0, min_aspect=1.0)
    # The guess can be several px to the side of a turning end (see the module docstring);
    # an end further than END_SEARCH_PX from it is not the one matched.
    best, best_d = guess, END_SEARCH_PX
    for f in found.filaments:
        line = f.centreline_px
        assert line is not None  # accepted filaments are refined
        for e in (line[0], line[-1]):
            p = e + np.array([left, top])
            d = float(np.hypot(*(p - guess)))
            if d < best_d:
                best, best_d = p, d
    return best
