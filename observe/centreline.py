"""A filament's sub-pixel centreline from its pixel path: across the normal, then its ends.

Steps of :func:`refine` (positions (col, row) px, as in :mod:`observe.pixels`):

1. **Across the normal**: every 1 px along the path (smoothed over 7 pixels),
   the signal is sampled across the path's normal within one mean width; the
   lobe around the profile's peak above a fifth of it gives the
   intensity-weighted centre, and the offsets, smoothed along the filament
   by a Gaussian of ``OFFSET_SMOOTH_PX`` (so noise cannot make neighbours
   zig-zag: a filament's centre moves smoothly), move the points. Twice,
   re-centred; then the points are spaced 1 px again and smoothed by a cubic
   Savitzky-Golay fit over ``SAVGOL_PX`` points, which keeps a bend's
   curvature but not noise's turning between neighbours.
2. **Width**: at each point, the full width at half maximum of its profile
   (the apparent width: the filament blurred by the optics), px.
3. **Ends along the filament**: a free end's profile is the signal sampled
   *along the centreline itself* over its last 8 px, then straight on along
   the end's tangent for 12 px; a blurred end (an erfc step) fitted to it
   puts the end at its half maximum, at arc length ``u0`` from the old end.
   ``u0 < 0`` trims the centreline back to that arc length, ``u0 > 0`` extends
   it along the tangent: an end never moves across the filament, and no
   point of the body is dropped for lying behind the end's tangent (a curl
   keeps its whole length). **End convention**: a free end is the visible
   tip, the blurred line's half maximum.
4. **Border**: an end whose path reaches within ``BORDER_PX`` of the image
   edge is where the filament leaves the image: it is put where the
   centreline meets the outermost pixel centres (row or column 0 or the
   last), never beyond, and reported (its true end is not seen).

An end where the filament stops against another (``"junction"``, see
:mod:`observe.skeleton_paths`) stays at the junction's centre.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

OFFSET_SMOOTH_PX = 3.0
SAVGOL_PX = 11
END_INSIDE_PX = 8.0
END_OUTSIDE_PX = 12.0
BORDER_PX = 3.0


@dataclass
class Centreline:
    """A refined centreline (n, 2) (col, row) px, its width (n,) px and which ends leave the image.

    ``border`` holds 0 for the first end and 1 for the last when that end lies on the image border.
    """

    points: np.ndarray
    widths: np.ndarray
    border: tuple[int, ...] = ()


def arc_length(p: np.ndarray) -> float:
    """Length of a polyline (n, 2)."""
    return float(np.hypot(*np.diff(p, axis=0).T).sum()) if len(p) >= 2 else 0.0


def _cumulative(p: np.ndarray) -> np.ndarray:
    return np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))))


def resample(p: np.ndarray, step: float) -> np.ndarray:
    """Points every ``step`` px (about) along a polyline, both ends kept."""
    cum = _cumulative(p)
    n = max(2, round(cum[-1] / step) + 1)
    s = np.linspace(0, cum[-1], n)
    return np.column_stack((np.interp(s, cum, p[:, 0]), np.interp(s, cum, p[:, 1])))


def smooth(p: np.ndarray, k: int) -> np.ndarray:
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


def sample(img: np.ndarray, xy: np.ndarray, origin: tuple[int, int] = (0, 0)) -> np.ndarray:
    """Bilinear samples of ``img`` at (col, row) positions ``xy`` (..., 2), ``img`` being the part
    of an image whose first pixel is (col, row) ``origin`` of it (subtracting a whole number
    from a position is exact: a part samples as the whole would)."""
    from scipy.ndimage import map_coordinates

    shape = xy.shape[:-1]
    coords = np.stack([xy[..., 1].ravel() - origin[1], xy[..., 0].ravel() - origin[0]])
    return map_coordinates(img, coords, order=1, mode="nearest").reshape(shape)


def _lobe(prof: np.ndarray, u: np.ndarray, half: float) -> tuple[np.ndarray, np.ndarray]:
    """Per profile: the weighted centre of the lobe around its central peak, and its FWHM (px)."""
    idx = np.arange(len(u))
    rows = np.arange(len(prof))
    central = np.abs(u) <= half / 2
    m = np.flatnonzero(central)[np.argmax(prof[:, central], axis=1)]
    peak = prof[rows, m]
    level = 0.2 * peak
    above = prof > level[:, None]
    left = np.where(~above & (idx[None, :] < m[:, None]), idx[None, :], -1).max(axis=1)
    right = np.where(~above & (idx[None, :] > m[:, None]), idx[None, :], len(u)).min(axis=1)
    # as wide on both sides of the peak as its narrower side: a strand touching on one side
    # (a junction, a close neighbour) cannot pull the centre towards it
    reach = np.minimum(m - left, right - m)
    inside = np.abs(idx[None, :] - m[:, None]) < reach[:, None]
    w = np.where(inside, prof - level[:, None], 0.0)
    tot = w.sum(axis=1)
    off = np.divide((w * u[None, :]).sum(axis=1), tot, out=np.zeros(len(prof)), where=tot > 0)
    # FWHM: the half-maximum crossings on each side of the peak, linearly interpolated
    hm = 0.5 * peak
    below = prof < hm[:, None]
    lo = np.where(below & (idx[None, :] < m[:, None]), idx[None, :], 0).max(axis=1)
    hi = np.where(below & (idx[None, :] > m[:, None]), idx[None, :], len(u) - 1).min(axis=1)
    du = u[1] - u[0]

    def cross(i0: np.ndarray, i1: np.ndarray) -> np.ndarray:
        v0, v1 = prof[rows, i0], prof[rows, i1]
        f = np.divide(hm - v0, v1 - v0, out=np.zeros(len(prof)), where=v1 != v0)
        return u[i0] + np.clip(f, 0.0, 1.0) * du

    width = cross(np.minimum(hi - 1, len(u) - 2), hi) - cross(lo, np.minimum(lo + 1, len(u) - 1))
    return off, width


def across(
    signal: np.ndarray, path_px: np.ndarray, width_px: float, origin: tuple[int, int] = (0, 0)
) -> tuple[np.ndarray, np.ndarray]:
    """Steps 1 and 2: the centreline every 1 px and the width at each point (``origin``: see
    :func:`sample`)."""
    from scipy.ndimage import gaussian_filter1d

    p = resample(smooth(path_px.astype(np.float64), 3), 1.0)
    half = max(3.0, width_px)
    u = np.arange(-half, half + 1e-9, 0.25)
    width = np.zeros(len(p))
    for _ in range(2):
        nrm = _normals(smooth(p, 3))
        prof = sample(signal, p[:, None, :] + u[None, :, None] * nrm[:, None, :], origin)
        off, width = _lobe(prof, u, half)
        if len(off) > 4:
            off = gaussian_filter1d(off, OFFSET_SMOOTH_PX, mode="nearest")
        p = p + np.clip(off, -half, half)[:, None] * nrm
    # evenly every 1 px again: points moved along converging normals bunch up on the inside of a
    # bend, and a 0.2 px step turns sharply for the least noise
    cum = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))))
    even = resample(p, 1.0)
    if len(even) > SAVGOL_PX:
        # a cubic fitted through every SAVGOL_PX points keeps a bend (to third order) and takes
        # out the turning that noise gives neighbouring points
        even = cubic_smooth(even, SAVGOL_PX)
    s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(even, axis=0).T))))
    return even, np.interp(s, cum, width)


def cubic_smooth(p: np.ndarray, window: int) -> np.ndarray:
    """Savitzky-Golay smoothing of points (n, 2), n > ``window`` (odd): each point replaced by the
    least-squares cubic through the ``window`` points around it; the first and last half windows
    by the cubic through the first and last ``window`` points (scipy.signal's ``mode="interp"``,
    written out here because importing scipy.signal costs ``trace`` 1-4 s)."""
    half = window // 2
    x = np.arange(-half, half + 1, dtype=np.float64)
    fit = np.linalg.pinv(np.vander(x, 4, increasing=True))  # (4, window): data -> coefficients
    out = p.copy()
    for i in range(2):
        out[half:-half, i] = np.convolve(p[:, i], fit[0][::-1], mode="valid")
    ends = np.vander(x, 4, increasing=True) @ fit  # (window, window): data -> fitted values
    out[:half] = (ends @ p[:window])[:half]
    out[-half:] = (ends @ p[-window:])[-half:]
    return out


def refine(
    signal: np.ndarray,
    path_px: np.ndarray,
    width_px: float,
    ends: tuple[str, str] = ("end", "end"),
    origin: tuple[int, int] = (0, 0),
    shape: tuple[int, int] | None = None,
) -> Centreline:
    """The sub-pixel centreline of a pixel path (see the module docstring). ``signal`` may be a
    part of the image, from (col, row) ``origin``, of an image of ``shape`` (rows, cols); it
    must hold every pixel within :func:`reach_px` of the path."""
    p, widths = across(signal, path_px, width_px, origin)
    peak = float(np.median(sample(signal, p, origin)))
    rows, cols = signal.shape if shape is None else shape
    border: list[int] = []
    for end in (0, 1):
        q = p if end == 1 else p[::-1]
        wq = widths if end == 1 else widths[::-1]
        if _near_border(q[-1], rows, cols):
            q, wq = _to_border(q, wq, rows, cols)
            border.append(end)
        elif ends[end] == "end" and len(q) >= 3:
            q, wq = _refine_end(signal, q, wq, peak, origin)
        p, widths = (q, wq) if end == 1 else (q[::-1], wq[::-1])
    return Centreline(p, widths, tuple(border))


def reach_px(width_px: float) -> int:
    """How far from its pixel path :func:`refine` may sample (px): the profiles reach one half
    width (at least 3 px) beyond a point, and each of the two passes may move the point by as
    much; an end then looks ``END_OUTSIDE_PX`` on along its tangent; a few px more for the
    smoothing and the bilinear neighbour."""
    return math.ceil(3 * max(3.0, width_px) + END_OUTSIDE_PX) + 8


def _near_border(pt: np.ndarray, rows: int, cols: int) -> bool:
    x, y = pt
    return min(x, y, cols - 1 - x, rows - 1 - y) < BORDER_PX


def _tangent(q: np.ndarray, back_px: float = 5.0) -> np.ndarray | None:
    """Unit tangent at the last point of ``q``, the chord over its last ``back_px`` px of arc."""
    cum = _cumulative(q)
    s = max(0.0, cum[-1] - back_px)
    start = np.array([np.interp(s, cum, q[:, 0]), np.interp(s, cum, q[:, 1])])
    t = q[-1] - start
    norm = math.hypot(*t)
    return None if norm == 0 else t / norm


def _to_border(q: np.ndarray, wq: np.ndarray, rows: int, cols: int) -> tuple[np.ndarray, np.ndarray]:
    """The end (last point) put where the centreline meets the outermost pixel centres."""
    lo, hi = np.zeros(2), np.array([cols - 1.0, rows - 1.0])
    inside = np.all((q >= lo) & (q <= hi), axis=1)
    last = int(np.flatnonzero(inside)[-1]) if inside.any() else len(q) - 1
    q, wq = q[: last + 1], wq[: last + 1]
    t = _tangent(q)
    if t is None:
        return q, wq
    # how far along t the last point is from leaving the box
    with np.errstate(divide="ignore", invalid="ignore"):
        steps = np.where(t > 0, (hi - q[-1]) / t, np.where(t < 0, (lo - q[-1]) / t, np.inf))
    reach = float(np.min(steps))
    if 0 < reach <= 2 * BORDER_PX:
        q = np.concatenate([q, (q[-1] + reach * t)[None, :]])
        wq = np.concatenate([wq, wq[-1:]])
    return q, wq


def _points_at(q: np.ndarray, cum: np.ndarray, s: np.ndarray) -> np.ndarray:
    return np.column_stack((np.interp(s, cum, q[:, 0]), np.interp(s, cum, q[:, 1])))


def _refine_end(
    signal: np.ndarray, q: np.ndarray, wq: np.ndarray, peak: float, origin: tuple[int, int] = (0, 0)
) -> tuple[np.ndarray, np.ndarray]:
    """Step 3 for the last point of ``q``: trimmed or extended along the filament by arc length."""
    t = _tangent(q)
    if t is None:
        return q, wq
    cum = _cumulative(q)
    length = cum[-1]
    u = np.arange(-min(END_INSIDE_PX, 0.5 * length), END_OUTSIDE_PX + 1e-9, 0.1)
    xy = np.where(
        (u <= 0)[:, None],
        _points_at(q, cum, length + np.minimum(u, 0.0)),
        q[-1] + np.maximum(u, 0)[:, None] * t,
    )
    raw = sample(signal, xy, origin)
    uc = _half_max_crossing(u, raw, peak)
    if uc is None:
        return q, wq
    uc = fit_end(u, raw, uc, peak)
    if uc <= 0:
        keep = cum < length + uc
        new = _points_at(q, cum, np.array([length + uc]))
        return np.concatenate([q[keep], new]), np.concatenate([wq[keep], wq[-1:]])
    return np.concatenate([q, (q[-1] + uc * t)[None, :]]), np.concatenate([wq, wq[-1:]])


def _half_max_crossing(u: np.ndarray, raw: np.ndarray, peak: float) -> float | None:
    """Where a 1 px running mean of ``raw`` first falls below half of ``peak`` after its inner
    maximum (linear interpolation), or None."""
    half = 0.5 * peak
    vals = np.convolve(raw, np.ones(11) / 11, mode="same")
    inside = np.flatnonzero(u <= 0)
    start = inside[np.argmax(vals[inside])] if len(inside) else 0
    below = np.flatnonzero(vals[start:] < half)
    if len(below) == 0:
        return None
    j = start + int(below[0])
    if j == 0:
        return None
    v0, v1 = vals[j - 1], vals[j]
    return float(u[j - 1] + (v0 - half) / (v0 - v1) * (u[j] - u[j - 1]) if v0 != v1 else u[j])


def fit_end(u: np.ndarray, vals: np.ndarray, guess: float, peak: float) -> float:
    """Position ``u0`` of ``b + a/2 erfc((u - u0) / (sqrt(2) s))`` fitted to ``vals``, or ``guess``:
    the whole profile, which the noise at one crossing cannot pull inwards."""
    import warnings

    from scipy.optimize import OptimizeWarning, curve_fit
    from scipy.special import erfc

    def model(x: np.ndarray, u0: float, a: float, s: float, b: float) -> np.ndarray:
        return b + 0.5 * a * erfc((x - u0) / (math.sqrt(2) * abs(s) + 1e-9))

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", OptimizeWarning)  # the covariance is not used
            (u0, _, _, _), _ = curve_fit(model, u, vals, p0=(guess, peak, 1.8, 0.0), maxfev=400)
    except (RuntimeError, ValueError):
        return guess
    return float(u0) if math.isfinite(u0) and abs(u0 - guess) < 3.0 else guess
