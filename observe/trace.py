"""Finding filaments in a grey image and their centrelines to sub-pixel accuracy.

Steps of :func:`find_filaments`:

1. **Background**: the median of 32 x 32 px blocks (each then replaced by
   the median of the 5 x 5 blocks around it, so a scale bar filling a few
   blocks does not count), smoothed and stretched back to full size, is
   subtracted (uneven illumination, glow of a large field).
   The polarity (bright filament on dark, or dark on bright) is the sign of
   the stronger tail of what remains, unless given.
2. **Threshold**: the corrected image, smoothed with a 1 px Gaussian, above
   ``THRESHOLD_SIGMAS`` times its noise (the median absolute deviation,
   a robust sigma the filament does not inflate). A hole in a region makes a
   loop in its skeleton, which the longest path (4.) goes round, so holes are
   left as they are.
3. **Small objects**: connected regions under ``MIN_AREA_PX`` pixels go.
4. **Skeleton** (``skimage.morphology.skeletonize``) of each region, its graph
   (:mod:`observe.skeleton_graph`) and the whole filaments through it, paired at
   junctions by tangent continuity (:mod:`observe.skeleton_paths`): crossing
   filaments are two candidates, a curl or loop stays one. A skeleton the graph
   leaves nothing of falls back to its longest path (graph diameter).
5. **Candidate rule** (what may become a robot). A region is a filament when
   all three hold; anything else (debris, specks, the scale bar's text, the
   scale bar) is listed as rejected with the reason:
   - its path is at least ``min_length_px`` long (default
     :data:`MIN_LENGTH_PX`): glyphs and specks are shorter;
   - its aspect ratio, path length over mean width (area / path length),
     is at least :data:`MIN_ASPECT`: out-of-focus debris is round;
   - fewer than half of the pixels along its path are at the image's
     full-scale value (>= 98 % white, or <= 2 % for black): burned-in overlays (scale bar and
     text) are drawn at full scale, a filament seen through optics is not.
6. **Sub-pixel refinement** (:mod:`observe.centreline`): the centre across the
   normal every 1 px, the width at each point, each free end moved along the
   filament by arc length to the blurred line's half maximum (the visible tip),
   and an end at the image border put on the border and reported.

Positions are pixel positions (col, row) as in :mod:`observe.pixels`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .centreline import Centreline, arc_length, refine

if TYPE_CHECKING:
    from .flatten import Flat
    from .regions import Region

THRESHOLD_SIGMAS = 5.0
MIN_AREA_PX = 20
MIN_LENGTH_PX = 40.0
MIN_ASPECT = 5.0
SATURATED = 0.98
SATURATED_SHARE = 0.5
MIN_CONTRAST = 1.0
"""A candidate's median contrast-to-noise along its path (flattened signal over noise) must reach this."""
STRAIGHT_PX = 3.0
"""A candidate at full scale is an overlay only if no point of its path is this far from its chord."""
BORDER_PX = 3.0
BORDER_SHARE = 0.5
"""A candidate with this share of its path within ``BORDER_PX`` of the border is an artefact of light."""
FULL_RES_DETECT_PX = 1024 * 1024
"""Images with more pixels than this are detected at half resolution (see find_filaments)."""


@dataclass
class Candidate:
    """One connected region: its skeleton path and, if accepted, the refined centreline.

    Attributes:
        path_px: the skeleton path (n, 2) as (col, row), pixel centres (whole through junctions).
        length_px: arc length of ``path_px``.
        width_px: mean width, area / length.
        centroid_px: (col, row) of the region.
        reason: why it is not a filament ("" if it is).
        centreline_px: refined centreline (m, 2) (accepted candidates only).
        ends: what each end of the path is: "end" (a free tip) or "junction" (stops against
            another filament or itself), see :mod:`observe.skeleton_paths`.
        widths_px: apparent width (FWHM) at each centreline point (accepted candidates only).
        border_ends: 0 (first end) and/or 1 (last end) where the filament leaves the image.
        contrast: median contrast-to-noise along ``path_px`` (the flattened signal over the noise).
    """

    path_px: np.ndarray
    length_px: float
    width_px: float
    centroid_px: tuple[float, float]
    area_px: int
    reason: str = ""
    centreline_px: np.ndarray | None = None
    ends: tuple[str, str] = ("end", "end")
    widths_px: np.ndarray | None = None
    border_ends: tuple[int, ...] = ()
    contrast: float = 0.0

    @property
    def accepted(self) -> bool:
        """True if the candidate rule makes it a filament."""
        return not self.reason


@dataclass
class TraceResult:
    """Filaments (left to right), the rejected regions and the scale bars of one image."""

    filaments: list[Candidate]
    rejected: list[Candidate] = field(default_factory=list)
    polarity: str = "bright"
    noise: float = 0.0
    bars: list[Any] = field(default_factory=list)


def find_filaments(
    grey: np.ndarray,
    polarity: str = "auto",
    min_length_px: float = MIN_LENGTH_PX,
    min_aspect: float = MIN_ASPECT,
) -> TraceResult:
    """Every filament of ``grey`` (rows, cols, values 0..1), left to right, the rejected regions
    and the scale bars.

    Detection: :mod:`observe.flatten` (ground and noise out), :mod:`observe.scale_bar` (bars and
    labels kept out), :mod:`observe.ridge_detect` (the mask). Images over
    :data:`FULL_RES_DETECT_PX` pixels are *detected* at half resolution (2 x 2 means); the
    refinement (6.) always runs on the full-resolution signal.
    """
    from .faint_line import smooth_along, smoothing_px
    from .flatten import flatten, polarity_of
    from .regions import regions
    from .scale_bar import keep_out

    flat = flatten(grey)
    f = 2 if grey.size > FULL_RES_DETECT_PX else 1
    smooth, bars, out = _detection_image(flat, f)
    bars_out = keep_out(bars, grey.shape)
    if polarity == "auto":
        polarity = polarity_of(flat, bars_out)
    sign = np.float32(1.0 if polarity == "bright" else -1.0)
    smooth, noise, mask = _detection_mask(smooth if polarity == "bright" else -smooth, f, out)
    filaments: list[Candidate] = []
    rejected: list[Candidate] = []
    for region in regions(mask):
        if region.area * f * f < MIN_AREA_PX:
            continue  # small objects: specks of noise, not even listed
        for cand in _candidates(region, f, min_length_px, smooth):
            on = np.round(cand.path_px).astype(np.intp)
            on = np.clip(on, 0, np.array(grey.shape[::-1]) - 1)  # a border end may sit on the last centre
            sat_share = _saturated_share(grey[on[:, 1], on[:, 0]], polarity) if len(on) else 0.0
            cand.contrast = float(np.median(sign * flat.z_at(on[:, 1], on[:, 0]))) if len(on) else 0.0
            cand.reason = _rejection(cand, sat_share, min_length_px, min_aspect, grey.shape)
            if cand.accepted:
                line = _refine(flat, sign, cand)
                cand.centreline_px = smooth_along(line.points, smoothing_px(cand.contrast))
                cand.widths_px, cand.border_ends = line.widths, line.border
                cand.length_px = arc_length(cand.centreline_px)
                filaments.append(cand)
            else:
                rejected.append(cand)
    filaments.sort(key=lambda c: (round(c.centroid_px[0]), c.centroid_px[1]))
    return TraceResult(filaments, rejected, polarity, noise, bars)


def _refine(flat: Flat, sign: np.float32, cand: Candidate) -> Centreline:
    """The candidate's sub-pixel centreline (:func:`observe.centreline.refine`) on its contrast
    relative to the local light: under a ramp or vignette a filament's dim end is then as strong
    as its bright middle, and each end's half maximum is where it should be. Made only within
    the reach of the refinement around its path: no whole-image pass per image."""
    from .centreline import reach_px

    rows, cols = flat.grey.shape
    margin = reach_px(cand.width_px)
    lo = np.floor(cand.path_px.min(axis=0)).astype(int) - margin
    hi = np.ceil(cand.path_px.max(axis=0)).astype(int) + margin + 1
    c0, r0 = max(0, int(lo[0])), max(0, int(lo[1]))
    part = flat.part(slice(r0, min(rows, int(hi[1]))), slice(c0, min(cols, int(hi[0]))))
    light = np.maximum(part.level, np.float32(1e-3))
    signal = np.divide(sign * part.signal, light, out=light)  # into the light's array: no third one
    return refine(signal, cand.path_px, cand.width_px, cand.ends, (c0, r0), (rows, cols))


def _saturated_share(values: np.ndarray, polarity: str) -> float:
    """Share of ``values`` (grey, 0..1) at the full-scale value of ``polarity`` (rule 5)."""
    at_full = values >= SATURATED if polarity == "bright" else values <= 1 - SATURATED
    return float(at_full.mean())


def _detection_image(flat: Flat, f: int) -> tuple[np.ndarray, list[Any], np.ndarray]:
    """The smoothed flattened image that detection works on (at ``1 / f`` resolution), the
    scale bars found in it and the mask of them and their labels at that resolution."""
    from .ridge_detect import detection_image, smoothed
    from .scale_bar import find_scale_bars, keep_out

    smooth = detection_image(flat.z, f) if f == 1 else smoothed(flat.half_z(), f)
    bars = find_scale_bars(flat, smooth, f)
    shape = flat.grey.shape
    out = keep_out(bars, shape)[f // 2 :: f, f // 2 :: f][: smooth.shape[0], : smooth.shape[1]]
    return smooth, bars, out


def _detection_mask(smooth: np.ndarray, f: int, out: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """(the signed detection image, its noise sigma, the mask of what may be a filament)."""
    from .flatten import robust_sigma
    from .ridge_detect import detection_mask, detection_noise_floor, noise_or_floor, ridge_response

    noise = noise_or_floor(robust_sigma(smooth), detection_noise_floor())
    mask = detection_mask(smooth, ridge_response(smooth, f), noise)
    mask &= ~out
    return smooth, noise, mask


def _candidates(region: Region, f: int, min_length_px: float, detect: np.ndarray) -> list[Candidate]:
    """One detected region's filaments (whole paths through its skeleton's graph,
    :mod:`observe.skeleton_paths`) in full-resolution pixels: path, length, the region's mean
    width, centroid and area (px)."""
    from skimage.morphology import skeletonize

    from .skeleton_graph import build_graph, longest_path
    from .skeleton_paths import Stroke, strokes

    r0, c0, r1, c1 = region.bbox
    skel = skeletonize(region.image)
    n_skel = int(skel.sum())
    cy, cx = region.centroid
    centroid = (float(cx) * f + (f - 1) / 2, float(cy) * f + (f - 1) / 2)
    area = int(region.area * f * f)
    if n_skel * math.sqrt(2) * f < min_length_px:  # too few pixels for the length rule: no graph
        found = [Stroke(np.argwhere(skel)[:1], ("end", "end"))]
    else:
        patch = detect[r0:r1, c0:c1]

        def weakest(px: np.ndarray) -> int:
            return int(np.argmin(patch[px[:, 0].astype(np.intp), px[:, 1].astype(np.intp)]))

        found = strokes(build_graph(skel), region.area / max(n_skel, 1), weakest)
        if not found:
            found = [Stroke(longest_path(skel).astype(np.float64), ("end", "end"))]
    out = []
    for stroke in found:
        rc = stroke.pixels
        # a detection pixel i covers full-resolution pixels f i .. f i + f - 1: centre f i + (f - 1) / 2
        path = (np.column_stack((rc[:, 1] + c0, rc[:, 0] + r0)) * f + (f - 1) / 2).astype(np.float64)
        length = arc_length(path)
        where = centroid if len(found) == 1 else (float(path[:, 0].mean()), float(path[:, 1].mean()))
        out.append(Candidate(path, length, area / max(length, 1.0), where, area, ends=stroke.ends))
    if len(out) > 1:  # the region's width is shared by its filaments
        width = area / max(sum(c.length_px for c in out), 1.0)
        for c in out:
            c.width_px = width
    return out


def _rejection(
    cand: Candidate,
    sat_share: float,
    min_length_px: float,
    min_aspect: float,
    shape: tuple[int, int] = (0, 0),
) -> str:
    """Why ``cand`` is not a filament ('' when it is one)."""
    if cand.length_px < min_length_px:
        return f"shorter than {min_length_px:g} px"
    if cand.contrast < MIN_CONTRAST:
        return f"too faint: contrast-to-noise {cand.contrast:.2g} below {MIN_CONTRAST:g}"
    if cand.length_px / cand.width_px < min_aspect:
        return f"aspect ratio {cand.length_px / cand.width_px:.2g} below {min_aspect:g} (round: debris)"
    if sat_share >= SATURATED_SHARE and _chord_gap(cand.path_px) < STRAIGHT_PX:
        return "drawn at full scale (scale bar or text)"
    if _along_border(cand.path_px, shape) >= BORDER_SHARE:
        return "artefact: runs along the image border (uneven light)"
    return ""


def _chord_gap(path_px: np.ndarray) -> float:
    """Largest distance (px) of ``path_px`` from the chord between its ends: 0 for a straight line.
    A burned-in overlay is straight; a filament dark enough to clip at full scale need not be."""
    if len(path_px) < 3:
        return 0.0
    a, b = path_px[0], path_px[-1]
    d = b - a
    n = math.hypot(*d)
    if n == 0:
        return float(np.hypot(*(path_px - a).T).max())
    return float(np.abs((path_px[:, 0] - a[0]) * d[1] - (path_px[:, 1] - a[1]) * d[0]).max() / n)


def _along_border(path_px: np.ndarray, shape: tuple[int, int]) -> float:
    """Share of ``path_px`` within ``BORDER_PX`` of the image's border (0 for no shape)."""
    rows, cols = shape
    if rows == 0 or len(path_px) == 0:
        return 0.0
    x, y = path_px[:, 0], path_px[:, 1]
    near = (x < BORDER_PX) | (y < BORDER_PX) | (x > cols - 1 - BORDER_PX) | (y > rows - 1 - BORDER_PX)
    return float(near.mean())


def position_names(count: int) -> list[str]:
    """Robot names by position, left to right: left/right, left/middle/right, else f1..fN."""
    if count == 1:
        return ["robot"]
    if count == 2:
        return ["left", "right"]
    if count == 3:
        return ["left", "middle", "right"]
    return [f"f{k + 1}" for k in range(count)]
