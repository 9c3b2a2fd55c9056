"""A scene's robots followed from frame to frame: each frame's centreline starts from the previous one.

Tracing a frame from scratch (:func:`observe.trace.find_filaments`:
background of the whole frame, threshold, labels, skeleton, longest path)
costs tens of milliseconds; between two frames of a video the robot moves a
few pixels at most. So :class:`ShapeFollower` traces the first frame from
scratch and then, for every robot, in each next frame:

1. **Resample** the previous centreline every 1 px; all samples below are
   bilinear, straight from the frame (no whole-frame background: the
   background is measured beside the filament, step 4).
2. **Coarse shift**: along the centreline's normals, within +-:data:`SEARCH_PX`,
   each point's brightest position (the polarity of the first frame); those
   offsets, with a running median over :data:`MEDIAN_POINTS` points (one noisy
   profile moves nothing), move the line.
3. **Centre** it across the filament (:func:`centre_across`: the signal-weighted
   centre of each normal profile's lobe around its peak, twice) and **place
   each end** (:func:`place_ends`) from a point :data:`END_INSET_PX` inside it at
   the half maximum along the end's tangent: carried on along the tangent
   when the filament grew, trimmed by arc length when it shrank, never by a
   half-plane cut.
4. **Check** the fit (:func:`fit_problem`): the line moved less than the search,
   stays inside the image, its median height above the ground beside it is at
   least :data:`MIN_SIGNAL_SIGMAS` noise sigmas (both measured at 1.5 to 2
   widths either side), and its length changed by at most
   :data:`MAX_LENGTH_CHANGE` of the previous frame's, or
   :data:`MAX_LENGTH_CHANGE_PX`. If any fails, the frame is **re-traced from
   scratch** (:func:`observe.shapes.observed_shapes`), which also re-anchors
   the following.

Centrelines are pixel positions (col, row) inside, micrometres outside
(:class:`observe.pixels.PixelMap`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sim_core.model import Scene

from .pixels import PixelMap
from .shapes import observed_shapes, shapes_of
from .trace import arc_length, find_filaments

SEARCH_PX = 6.0
"""How far (px) a centreline point may move along its normal from one frame to the next."""
MIN_SIGNAL_SIGMAS = 3.0
"""A followed robot's median signal must be at least this many noise sigmas of its crop."""
MAX_LENGTH_CHANGE = 0.1
"""A followed robot's length may change by this share of the previous frame's ..."""
MAX_LENGTH_CHANGE_PX = 6.0
"""... or by this many pixels, whichever is more."""
END_INSET_PX = 3.0
"""Each end is placed anew from the point this far (px) inside it."""
MEDIAN_POINTS = 9
"""The coarse offsets are smoothed by a running median over this many points (1 px apart)."""


@dataclass
class ShapeFollower:
    """Observed shapes of a video's frames, in order, each frame started from the one before.

    Attributes:
        scene: the robots seen in the video (names, and the matching of a re-trace).
        pixel_map: pixels <-> um of the frames.
        where: the video's name, for errors (``"<where> frame <k>"``).
        followed: frames measured by following (the first frame and re-traces not counted).
        retraced: frames traced from scratch, the first one included.
        last_problem: why the last re-trace after the first frame was needed ("" if none was).
    """

    scene: Scene
    pixel_map: PixelMap
    where: str
    followed: int = 0
    retraced: int = 0
    last_problem: str = ""
    _lines: dict[str, np.ndarray] = field(default_factory=dict)
    _polarity: str = "auto"
    _width: float = 3.0

    def shapes(self, grey: np.ndarray, k: int) -> dict[str, np.ndarray]:
        """Robot name -> centreline (n, 2) in um of frame ``k`` (frames in increasing order)."""
        if self._lines:
            lines, problem = self._follow(grey)
            if lines is not None:
                self.followed += 1
                self._lines = lines
                return {name: self.pixel_map.to_um(line) for name, line in lines.items()}
            self.last_problem = f"frame {k}: {problem}"
        return self._retrace(grey, k)

    def _retrace(self, grey: np.ndarray, k: int) -> dict[str, np.ndarray]:
        where = f"{self.where} frame {k}"
        if not self._lines:  # the first frame fixes polarity and width for the following
            found = find_filaments(grey, self._polarity)
            self._polarity = found.polarity
            if found.filaments:
                self._width = float(np.median([f.width_px for f in found.filaments]))
            out = shapes_of(found, self.scene, self.pixel_map, where)  # traced once, not again
        else:
            out = observed_shapes(grey, self.scene, self.pixel_map, where, self._polarity)
        self.retraced += 1
        self._lines = {name: self.pixel_map.to_px(line) for name, line in out.items()}
        return out

    def _follow(self, grey: np.ndarray) -> tuple[dict[str, np.ndarray] | None, str]:
        out = {}
        for name, prev in self._lines.items():
            line, problem = follow_line(grey, prev, self._width, self._polarity)
            if line is None:
                return None, f"{name!r}: {problem}"
            out[name] = line
        return out, ""


def follow_line(
    grey: np.ndarray, prev_px: np.ndarray, width_px: float, polarity: str
) -> tuple[np.ndarray | None, str]:
    """The centreline (px) in ``grey`` of the filament that was at ``prev_px`` in the frame before,
    or None and why the local fit failed (steps 1 to 4 of the module docstring)."""
    sign = 1.0 if polarity == "bright" else -1.0
    half = max(3.0, float(width_px))
    prev = resample(prev_px, 1.0)
    shifted, reach = coarse_shift(grey, prev, sign, half)
    line = centre_across(grey, shifted, sign, half)
    line, level, noise = place_ends(grey, line, sign, half)
    problem = fit_problem(grey.shape, line, prev, reach, level, noise)
    return (None, problem) if problem else (line, "")


def resample(line: np.ndarray, step: float) -> np.ndarray:
    """``line`` (n, 2) at points ``step`` apart along its arc length (ends kept)."""
    cum = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(line, axis=0).T))))
    s = np.linspace(0.0, cum[-1], max(2, round(cum[-1] / step) + 1))
    return np.column_stack((np.interp(s, cum, line[:, 0]), np.interp(s, cum, line[:, 1])))


def normals(line: np.ndarray) -> np.ndarray:
    """Unit normals (n, 2) of a polyline, from central differences."""
    t = np.empty_like(line)
    if len(line) < 2:
        t[:] = 0.0
    else:  # np.gradient's own arithmetic (the same bits), without its general-purpose overhead
        t[1:-1] = (line[2:] - line[:-2]) / 2.0
        t[0], t[-1] = line[1] - line[0], line[-1] - line[-2]
    t /= np.maximum(np.hypot(t[:, 0], t[:, 1]), 1e-12)[:, None]
    return np.column_stack((-t[:, 1], t[:, 0]))


def profiles(grey: np.ndarray, line: np.ndarray, direction: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Bilinear samples (n, len(u)) of ``grey`` at ``line + u direction`` (clamped to the image).

    Written out in NumPy: for the few thousand samples of a frame this is several times
    faster than ``scipy.ndimage.map_coordinates``, which has a large fixed cost per call."""
    rows, cols = grey.shape
    # x and y as one (2, n, len(u)) array, worked in place: half the NumPy calls, no temporaries.
    xy = np.multiply.outer(np.ascontiguousarray(direction.T), u)
    xy += line.T[:, :, None]
    np.maximum(xy, 0.0, out=xy)  # np.clip's arithmetic, without its wrapper's cost
    np.minimum(xy, np.array([cols - 1.000001, rows - 1.000001])[:, None, None], out=xy)
    corner = xy.astype(np.intp)
    frac = xy - corner
    fx, fy = frac[0], frac[1]
    at = corner[1] * cols + corner[0]  # one flat index for the four corners
    flat = grey.ravel()
    gx = 1 - fx
    top = flat[at] * gx
    top += flat[at + 1] * fx
    at += cols
    bottom = flat[at] * gx
    at += 1
    bottom += flat[at] * fx
    top *= 1 - fy
    bottom *= fy
    top += bottom
    return top


def smoothed(line: np.ndarray, k: int = 3) -> np.ndarray:
    """A running mean over ``2k + 1`` points (ends reflected), for steadier normals."""
    if len(line) < 2 * k + 1:
        return line
    pad = np.concatenate([2 * line[:1] - line[k:0:-1], line, 2 * line[-1:] - line[-2 : -k - 2 : -1]])
    c = np.cumsum(np.vstack([np.zeros((1, 2)), pad]), axis=0)
    return (c[2 * k + 1 :] - c[: -2 * k - 1]) / (2 * k + 1)


def coarse_shift(grey: np.ndarray, line: np.ndarray, sign: float, half: float) -> tuple[np.ndarray, float]:
    """``line`` moved along its normals to the brightest position within +-:data:`SEARCH_PX`
    (offsets smoothed by a running median); and the largest offset, px."""
    from scipy.ndimage import median_filter

    nrm = normals(smoothed(line))
    u = np.arange(-SEARCH_PX, SEARCH_PX + 1e-9, 0.5)
    off = u[np.argmax(sign * profiles(grey, line, nrm, u), axis=1)]
    if len(off) >= MEDIAN_POINTS:
        off = median_filter(off, size=MEDIAN_POINTS, mode="nearest")
    return line + off[:, None] * nrm, float(np.abs(off).max(initial=0.0))


def centre_across(grey: np.ndarray, line: np.ndarray, sign: float, half: float) -> np.ndarray:
    """Each point moved to the signal-weighted centre across the filament (twice, re-centred):
    the samples within ``half`` px along the normal, above the profile's lowest plus a fifth
    of its height, in the lobe around its peak (a neighbouring strand never counts)."""
    u = np.arange(-half, half + 1e-9, 0.5)
    idx = np.arange(len(u))
    central = np.flatnonzero(np.abs(u) <= half / 2)
    for _ in range(2):
        nrm = normals(smoothed(line))
        prof = sign * profiles(grey, line, nrm, u)
        prof = prof - prof.min(axis=1, keepdims=True)
        m = central[np.argmax(prof[:, central], axis=1)]
        level = 0.2 * prof[np.arange(len(line)), m]
        below = prof <= level[:, None]
        left = np.where(below & (idx < m[:, None]), idx, -1).max(axis=1)
        right = np.where(below & (idx > m[:, None]), idx, len(u)).min(axis=1)
        w = np.where((idx > left[:, None]) & (idx < right[:, None]), prof - level[:, None], 0.0)
        tot = w.sum(axis=1)
        off = np.divide((w * u).sum(axis=1), tot, out=np.zeros(len(line)), where=tot > 0)
        line = line + np.clip(off, -half / 2, half / 2)[:, None] * nrm
    return line


def place_ends(
    grey: np.ndarray, line: np.ndarray, sign: float, half: float
) -> tuple[np.ndarray, float, float]:
    """Each end moved along the filament to where the signal falls to half its median height
    (the end of a blurred line is at its half maximum): extended along the end's tangent, or
    trimmed by arc length. Also the median height and the noise sigma beside the filament."""
    nrm = normals(smoothed(line))
    side = np.array([-2.0, -1.5, 1.5, 2.0]) * half
    beside = sign * profiles(grey, line, nrm, side)
    ground = float(np.median(beside))
    noise = float(1.4826 * np.median(np.abs(beside - ground)))
    on = sign * profiles(grey, line, nrm, np.zeros(1))[:, 0]
    height = float(np.median(on)) - ground
    u = np.arange(-8.0, 12.0 + 1e-9, 0.25)
    for end in (0, 1):
        q = line if end == 1 else line[::-1]
        # The last few points were centred on profiles that pass beyond the tip; the end
        # is found anew from a point END_INSET_PX inside, along the tangent there.
        q = trim(q, min(END_INSET_PX, 0.25 * arc_length(q)))
        k = min(len(q) - 1, 5)
        t = (q[-1] - q[-1 - k]) / max(float(np.hypot(*(q[-1] - q[-1 - k]))), 1e-12)
        vals = sign * profiles(grey, q[-1:], t[None, :], u)[0] - ground
        vals = np.convolve(vals, np.ones(5) / 5, mode="same")
        start = int(np.argmax(np.where(u <= 0, vals, -np.inf)))
        below = np.flatnonzero(vals[start:] < 0.5 * height)
        if len(below) == 0 or start + below[0] == 0:
            continue
        j = start + int(below[0])
        v0, v1 = vals[j - 1], vals[j]
        uc = float(u[j - 1] + (v0 - 0.5 * height) / (v0 - v1) * 0.25) if v0 != v1 else float(u[j])
        q = extend(q, t, uc) if uc >= 0 else trim(q, -uc)
        line = q if end == 1 else q[::-1]
    return line, height, noise


def extend(q: np.ndarray, t: np.ndarray, by: float) -> np.ndarray:
    """``q`` with its last point carried ``by`` px on along the unit tangent ``t``."""
    return np.vstack([q, q[-1] + by * t]) if by > 0.05 else q


def trim(q: np.ndarray, by: float) -> np.ndarray:
    """``q`` shortened by ``by`` px of arc length at its last point (never below 2 points)."""
    cum = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(q, axis=0).T))))
    cut = cum[-1] - by
    if cut <= cum[1]:
        return q[:2]
    keep = q[cum < cut]
    x, y = np.interp(cut, cum, q[:, 0]), np.interp(cut, cum, q[:, 1])
    return np.vstack([keep, [x, y]])


def fit_problem(
    shape: tuple[int, ...], line: np.ndarray, prev: np.ndarray, reach: float, level: float, noise: float
) -> str:
    """Why a followed centreline (px) is not trusted, or "" (step 4 of the module docstring)."""
    if reach >= SEARCH_PX - 0.25:
        return f"moved {reach:g} px or more along its normals (search {SEARCH_PX:g} px)"
    rows, cols = shape[0], shape[1]
    if (line.min(axis=0) < 0).any() or line[:, 0].max() > cols - 1 or line[:, 1].max() > rows - 1:
        return "reached the image's border"
    if level < MIN_SIGNAL_SIGMAS * max(noise, 1e-6):
        return f"its signal {level / max(noise, 1e-6):.2g} noise sigmas, below {MIN_SIGNAL_SIGMAS:g}"
    before, now = arc_length(prev), arc_length(line)
    if abs(now - before) > max(MAX_LENGTH_CHANGE * before, MAX_LENGTH_CHANGE_PX):
        return f"its length changed from {before:.4g} to {now:.4g} px"
    return ""
