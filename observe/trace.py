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
4. **Skeleton** (``skimage.morphology.skeletonize``) of each region and the
   **longest path** through it (the skeleton's graph diameter, found with two
   Dijkstra searches of ``scipy.sparse.csgraph``; side branches are dropped).
5. **Candidate rule** (what may become a robot). A region is a filament when
   all three hold; anything else (debris, specks, the scale bar's text, the
   scale bar) is listed as rejected with the reason:
   - its longest path is at least ``min_length_px`` long (default
     :data:`MIN_LENGTH_PX`): glyphs and specks are shorter;
   - its aspect ratio, path length over mean width (area / path length),
     is at least :data:`MIN_ASPECT`: out-of-focus debris is round;
   - fewer than half of the pixels along its path are at the image's
     full-scale value (>= 98 % white, or <= 2 % for black): burned-in overlays (scale bar and
     text) are drawn at full scale, a filament seen through optics is not.
6. **Sub-pixel refinement**: every 1 px along the path, the intensity-weighted
   centre of the corrected signal across the path's normal (the lobe
   around the profile's peak above a fifth of it, within one mean width;
   twice, re-centred), so the centreline no longer sits on
   the pixel grid. Each **end** is moved along the end tangent to where the
   signal falls to half the filament's median peak: the end of a blurred
   line is at its half maximum.

Positions are pixel positions (col, row) as in :mod:`observe.pixels`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

BLOCK_PX = 32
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
        path_px: the longest skeleton path (n, 2) as (col, row), pixel centres.
        length_px: arc length of ``path_px``.
        width_px: mean width, area / length.
        centroid_px: (col, row) of the region.
        reason: why it is not a filament ("" if it is).
        centreline_px: refined centreline (m, 2) (accepted candidates only).
        contrast: median contrast-to-noise along ``path_px`` (the flattened signal over the noise).
    """

    path_px: np.ndarray
    length_px: float
    width_px: float
    centroid_px: tuple[float, float]
    area_px: int
    reason: str = ""
    centreline_px: np.ndarray | None = None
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


def background(grey: np.ndarray, block: int = BLOCK_PX) -> np.ndarray:
    """Smooth background: median of ``block`` x ``block`` tiles (every other pixel of each, which
    is plenty for a median and four times faster), outlier tiles replaced by the median of
    their neighbours, smoothed, bilinear to full size."""
    from scipy.ndimage import gaussian_filter, median_filter

    rows, cols = grey.shape
    nb_r, nb_c = max(1, rows // block), max(1, cols // block)
    br, bc = rows // nb_r, cols // nb_c
    tiles = grey[: nb_r * br, : nb_c * bc].reshape(nb_r, br, nb_c, bc)[:, ::2, :, ::2]
    med = np.median(tiles.transpose(0, 2, 1, 3).reshape(nb_r, nb_c, -1), axis=2).astype(np.float32)
    if min(nb_r, nb_c) >= 5:
        # A tile that a large bright object fills (a burned-in scale bar) is an outlier among
        # its neighbours: the 5 x 5 median of the tile grid replaces it.
        med = median_filter(med, size=5, mode="mirror")
    if min(nb_r, nb_c) >= 3:
        med = gaussian_filter(med, 0.7, mode="nearest")
    # Bilinear between tile centres: rows, then columns, each a gather of two neighbours.
    jr, jr1, fr = _interp_index(rows, nb_r, br)
    jc, jc1, fc = _interp_index(cols, nb_c, bc)
    by_row = med[jr] * (1 - fr)[:, None] + med[jr1] * fr[:, None]
    return (by_row[:, jc] * (1 - fc) + by_row[:, jc1] * fc).astype(np.float32)


def _interp_index(n: int, m: int, size: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For ``n`` pixels between ``m`` tile centres ``size`` px apart: the tiles left and right
    of each pixel and the right one's weight (0 beyond the first and last centre)."""
    if m == 1:
        zero = np.zeros(n, dtype=np.intp)
        return zero, zero, np.zeros(n, dtype=np.float32)
    centres = (np.arange(m) + 0.5) * size - 0.5
    x = np.clip(np.arange(n, dtype=np.float64), centres[0], centres[-1])
    j = np.clip(np.searchsorted(centres, x, side="right") - 1, 0, m - 2)
    f = (x - centres[j]) / (centres[j + 1] - centres[j])
    return j, j + 1, f.astype(np.float32)


def robust_sigma(values: np.ndarray) -> float:
    """Noise sigma from the median absolute deviation (1.4826 MAD)."""
    v = values.ravel()
    if v.size > 65_536:
        v = v[:: v.size // 65_536]  # a 65k-sample median is as good an estimate, and 4-30x faster
    med = np.median(v)
    return float(1.4826 * np.median(np.abs(v - med)))


def corrected_signal(grey: np.ndarray, polarity: str = "auto") -> tuple[np.ndarray, str]:
    """Background-subtracted signal, filament positive; and the polarity used."""
    resid = grey.astype(np.float32) - background(grey)
    if polarity == "auto":
        lo, hi = np.percentile(
            resid[:: max(1, resid.shape[0] // 512), :: max(1, resid.shape[1] // 512)], [0.1, 99.9]
        )
        polarity = "bright" if hi >= -lo else "dark"
    return (resid if polarity == "bright" else -resid), polarity


def longest_path(skeleton: np.ndarray) -> np.ndarray:
    """The longest shortest path (graph diameter) of a skeleton's pixels, (n, 2) as (row, col)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    rr, cc = np.nonzero(skeleton)
    n = len(rr)
    if n <= 1:
        return np.column_stack((rr, cc))
    index = -np.ones(skeleton.shape, dtype=np.int64)
    index[rr, cc] = np.arange(n)
    rows, cols = skeleton.shape
    src, dst, w = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        r2, c2 = rr + dr, cc + dc
        ok = (r2 >= 0) & (r2 < rows) & (c2 >= 0) & (c2 < cols)
        j = np.full(n, -1, dtype=np.int64)
        j[ok] = index[r2[ok], c2[ok]]
        has = j >= 0
        src.append(np.flatnonzero(has))
        dst.append(j[has])
        w.append(np.full(int(has.sum()), math.hypot(dr, dc)))
    graph = coo_matrix((np.concatenate(w), (np.concatenate(src), np.concatenate(dst))), shape=(n, n)).tocsr()
    d0 = dijkstra(graph, directed=False, indices=0)
    d0[~np.isfinite(d0)] = -1
    a = int(np.argmax(d0))
    da, pred = dijkstra(graph, directed=False, indices=a, return_predecessors=True)
    da[~np.isfinite(da)] = -1
    b = int(np.argmax(da))
    path = [b]
    while path[-1] != a:
        path.append(int(pred[path[-1]]))
    idx = np.asarray(path[::-1])
    return np.column_stack((rr[idx], cc[idx]))


def arc_length(p: np.ndarray) -> float:
    """Length of a polyline (n, 2)."""
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) >= 2 else 0.0


def _resample(p: np.ndarray, step: float) -> np.ndarray:
    seg = np.hypot(*np.diff(p, axis=0).T)
    cum = np.concatenate(([0.0], np.cumsum(seg)))
    n = max(2, round(cum[-1] / step) + 1)
    s = np.linspace(0, cum[-1], n)
    return np.column_stack((np.interp(s, cum, p[:, 0]), np.interp(s, cum, p[:, 1])))


def _smooth(p: np.ndarray, k: int) -> np.ndarray:
    """Moving average over ``2k + 1`` points, ends kept fixed-width by reflection."""
    if len(p) < 2 * k + 1 or k < 1:
        return p.copy()
    pad = np.concatenate([2 * p[:1] - p[k:0:-1], p, 2 * p[-1:] - p[-2 : -k - 2 : -1]])
    ker = np.ones(2 * k + 1) / (2 * k + 1)
    return np.column_stack([np.convolve(pad[:, i], ker, mode="valid") for i in range(2)])


def _normals(p: np.ndarray) -> np.ndarray:
    t = np.gradient(p, axis=0)
    t /= np.maximum(np.hypot(t[:, 0], t[:, 1]), 1e-12)[:, None]
    return np.column_stack((-t[:, 1], t[:, 0]))


def _sample(img: np.ndarray, xy: np.ndarray) -> np.ndarray:
    from scipy.ndimage import map_coordinates

    shape = xy.shape[:-1]
    coords = np.stack([xy[..., 1].ravel(), xy[..., 0].ravel()])
    return map_coordinates(img, coords, order=1, mode="nearest").reshape(shape)


def refine(signal: np.ndarray, path_px: np.ndarray, width_px: float) -> np.ndarray:
    """Sub-pixel centreline (m, 2) as (col, row) from a pixel path (see the module docstring, 6)."""
    p = _resample(_smooth(path_px.astype(np.float64), 3), 1.0)
    half = max(3.0, width_px)
    u = np.arange(-half, half + 1e-9, 0.25)
    idx = np.arange(len(u))
    for _ in range(2):
        nrm = _normals(_smooth(p, 3))
        xy = p[:, None, :] + u[None, :, None] * nrm[:, None, :]
        prof = _sample(signal, xy)
        # Only the lobe around the profile's peak counts (never a neighbouring strand),
        # and only what rises above a fifth of that peak (noise tails would pull to the middle).
        central = np.abs(u) <= half / 2
        m = np.flatnonzero(central)[np.argmax(prof[:, central], axis=1)]
        level = 0.2 * prof[np.arange(len(p)), m]
        above = prof > level[:, None]
        left = np.where(~above & (idx[None, :] < m[:, None]), idx[None, :], -1).max(axis=1)
        right = np.where(~above & (idx[None, :] > m[:, None]), idx[None, :], len(u)).min(axis=1)
        inside = (idx[None, :] > left[:, None]) & (idx[None, :] < right[:, None])
        w = np.where(inside, prof - level[:, None], 0.0)
        tot = w.sum(axis=1)
        off = np.divide((w * u[None, :]).sum(axis=1), tot, out=np.zeros(len(p)), where=tot > 0)
        p = p + np.clip(off, -half, half)[:, None] * nrm
    peak = float(np.median(_sample(signal, p)))
    return _refine_ends(signal, p, peak)


def _refine_ends(signal: np.ndarray, p: np.ndarray, peak: float) -> np.ndarray:
    """Move each end along its tangent to where the signal falls to half of ``peak``."""
    half = 0.5 * peak
    for end in (0, 1):
        q = p if end == 1 else p[::-1]
        k = min(len(q) - 1, 5)
        t = q[-1] - q[-1 - k]
        norm = math.hypot(*t)
        if norm == 0:
            continue
        t = t / norm
        u = np.arange(-min(8.0, 0.5 * arc_length(q)), 12.0 + 1e-9, 0.1)
        raw = _sample(signal, q[-1][None, :] + u[:, None] * t[None, :])
        vals = np.convolve(raw, np.ones(11) / 11, mode="same")  # a 1 px running mean for the first guess
        inside = np.flatnonzero(u <= 0)
        start = inside[np.argmax(vals[inside])] if len(inside) else 0
        below = np.flatnonzero(vals[start:] < half)
        if len(below) == 0:
            continue
        j = start + int(below[0])
        if j == 0:
            continue
        # linear interpolation of the half-maximum crossing: the first guess ...
        v0, v1 = vals[j - 1], vals[j]
        uc = u[j - 1] + (v0 - half) / (v0 - v1) * (u[j] - u[j - 1]) if v0 != v1 else u[j]
        # ... refined by fitting a blurred end (an erfc step) to the whole profile, which
        # the noise at one crossing cannot pull inwards.
        uc = _fit_end(u, raw, uc, peak)
        new_end = q[-1] + uc * t
        proj = (q - q[-1]) @ t
        keep = proj < uc - 0.5
        q = np.concatenate([q[keep], new_end[None, :]])
        p = q if end == 1 else q[::-1]
    return p


def _fit_end(u: np.ndarray, vals: np.ndarray, guess: float, peak: float) -> float:
    """Position ``u0`` of ``b + a/2 erfc((u - u0) / (sqrt(2) s))`` fitted to ``vals``, or ``guess``."""
    from scipy.optimize import curve_fit
    from scipy.special import erfc

    def model(x: np.ndarray, u0: float, a: float, s: float, b: float) -> np.ndarray:
        return b + 0.5 * a * erfc((x - u0) / (math.sqrt(2) * abs(s) + 1e-9))

    import warnings

    from scipy.optimize import OptimizeWarning

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", OptimizeWarning)  # the covariance is not used
            (u0, _, _, _), _ = curve_fit(model, u, vals, p0=(guess, peak, 1.8, 0.0), maxfev=400)
    except (RuntimeError, ValueError):
        return guess
    return float(u0) if math.isfinite(u0) and abs(u0 - guess) < 3.0 else guess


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
    from skimage.measure import label, regionprops

    from .faint_line import smooth_along, smoothing_px
    from .flatten import flatten, polarity_of
    from .scale_bar import keep_out

    flat = flatten(grey)
    f = 2 if grey.size > FULL_RES_DETECT_PX else 1
    smooth, bars, out = _detection_image(flat.z, f)
    bars_out = keep_out(bars, grey.shape)
    if polarity == "auto":
        polarity = polarity_of(flat.z, bars_out)
    z, signal = flat.signed(polarity)
    # contrast relative to the local light: under a ramp or vignette a filament's dim end is then
    # as strong as its bright middle, and each end's half maximum is where it should be
    signal = np.divide(signal, np.maximum(flat.level, 1e-3), dtype=np.float32)
    smooth, noise, mask = _detection_mask(smooth if polarity == "bright" else -smooth, f, out)
    labels = label(mask, connectivity=2)
    saturated = grey >= SATURATED if polarity == "bright" else grey <= 1 - SATURATED
    filaments: list[Candidate] = []
    rejected: list[Candidate] = []
    for region in regionprops(labels):
        if region.area * f * f < MIN_AREA_PX:
            continue  # small objects: specks of noise, not even listed
        cand = _candidate(region, f, min_length_px)
        on = np.round(cand.path_px).astype(np.intp)
        sat_share = float(saturated[on[:, 1], on[:, 0]].mean()) if len(on) else 0.0
        cand.contrast = float(np.median(z[on[:, 1], on[:, 0]])) if len(on) else 0.0
        cand.reason = _rejection(cand, sat_share, min_length_px, min_aspect, grey.shape)
        if cand.accepted:
            line = refine(signal, cand.path_px, cand.width_px)
            cand.centreline_px = smooth_along(line, smoothing_px(cand.contrast))
            cand.length_px = arc_length(cand.centreline_px)
            filaments.append(cand)
        else:
            rejected.append(cand)
    filaments.sort(key=lambda c: (round(c.centroid_px[0]), c.centroid_px[1]))
    return TraceResult(filaments, rejected, polarity, noise, bars)


def _detection_image(z: np.ndarray, f: int) -> tuple[np.ndarray, list[Any], np.ndarray]:
    """The smoothed flattened image that detection works on (at ``1 / f`` resolution), the
    scale bars found in it and the mask of them and their labels at that resolution."""
    from .ridge_detect import detection_image
    from .scale_bar import find_scale_bars, keep_out

    smooth = detection_image(z, f)
    bars = find_scale_bars(z, smooth, f)
    out = keep_out(bars, z.shape)[f // 2 :: f, f // 2 :: f][: smooth.shape[0], : smooth.shape[1]]
    return smooth, bars, out


def _detection_mask(smooth: np.ndarray, f: int, out: np.ndarray) -> tuple[np.ndarray, float, np.ndarray]:
    """(the signed detection image, its noise sigma, the mask of what may be a filament)."""
    from .flatten import robust_sigma
    from .ridge_detect import detection_mask, ridge_response

    noise = robust_sigma(smooth)
    mask = detection_mask(smooth, ridge_response(smooth, f), noise)
    mask &= ~out
    return smooth, noise, mask


def _candidate(region: Any, f: int, min_length_px: float) -> Candidate:
    """One detected region as a candidate: its skeleton's longest path in full-resolution
    pixels, length, mean width, centroid and area (px)."""
    from skimage.morphology import skeletonize

    r0, c0, _, _ = region.bbox
    skel = skeletonize(region.image)
    # Too few skeleton pixels for the length rule: no search for the longest path.
    too_short = skel.sum() * math.sqrt(2) * f < min_length_px
    path_rc = np.argwhere(skel)[:1] if too_short else longest_path(skel)
    # a detection pixel i covers full-resolution pixels f i .. f i + f - 1: centre f i + (f - 1) / 2
    path = (np.column_stack((path_rc[:, 1] + c0, path_rc[:, 0] + r0)) * f + (f - 1) / 2).astype(np.float64)
    length = arc_length(path)
    width = region.area * f * f / max(length, 1.0)
    cy, cx = region.centroid
    centroid = (float(cx) * f + (f - 1) / 2, float(cy) * f + (f - 1) / 2)
    return Candidate(path, length, width, centroid, int(region.area * f * f))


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
