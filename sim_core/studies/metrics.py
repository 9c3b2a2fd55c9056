"""The shape distance: how far a predicted polyline is from a target or observed one.

One measure is used everywhere (planning, calibration, the sandbox's live
readout), defined as follows. Both polylines are first resampled at equal
arc-length steps of at most :data:`SAMPLE_STEP_UM` (and at least
:data:`MIN_SAMPLES` samples each), so the result does not depend on how
densely either polyline was given. Then, for every sample of A, the distance
to the closest point of polyline B (point-to-segment, not point-to-vertex) is
taken, and likewise from every sample of B to polyline A. With ``d_AB`` and
``d_BA`` those two sets of distances:

- ``mean_um = (mean(d_AB) + mean(d_BA)) / 2``: the symmetric mean
  closest-point distance, an arc-length average. It is zero only when each
  polyline lies on the other, and it grows when a part of either one is
  missing from the other (a too-short robot is penalised by ``d_BA``).
- ``max_um = max(max(d_AB), max(d_BA))``: the symmetric maximum, i.e. the
  Hausdorff distance between the two (sampled) curves.

Percentages are of the robot's length (the arc length of its rest chain).
Neither measure cares about the direction in which a polyline is listed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from sim_core.model.chain import arc_lengths

SAMPLE_STEP_UM = 1.0
"""Largest arc-length step between samples of a polyline, um."""

MIN_SAMPLES = 20
"""Fewest samples taken of a polyline, so short ones are measured finely too."""

MAX_SAMPLES = 4000
"""Most samples taken of a polyline (bounds the time and memory of one distance)."""


@dataclass(frozen=True)
class ShapeDistance:
    """Symmetric closest-point distances between two shapes.

    Attributes:
        mean_um: symmetric mean closest-point distance, um.
        max_um: symmetric maximum (Hausdorff) distance, um.
        length_um: the robot length the percentages refer to, um.
    """

    mean_um: float
    max_um: float
    length_um: float

    @property
    def mean_pct(self) -> float:
        """``mean_um`` as a percentage of the robot's length."""
        return 100.0 * self.mean_um / self.length_um

    @property
    def max_pct(self) -> float:
        """``max_um`` as a percentage of the robot's length."""
        return 100.0 * self.max_um / self.length_um

    def to_dict(self) -> dict[str, float]:
        """The distance as a JSON-ready dict (um and %)."""
        return {
            "mean_um": self.mean_um,
            "max_um": self.max_um,
            "mean_pct": self.mean_pct,
            "max_pct": self.max_pct,
            "robot_length_um": self.length_um,
        }


def sample_polyline(points_um: np.ndarray, step_um: float = SAMPLE_STEP_UM) -> np.ndarray:
    """Samples (m, 2) at equal arc-length steps of at most ``step_um``, both ends included.

    A polyline of zero length (all points equal) gives its one point.
    """
    pts = np.asarray(points_um, dtype=np.float64).reshape(-1, 2)
    cum = arc_lengths(pts)
    total = float(cum[-1])
    if not total > 0:
        return pts[:1].copy()
    count = min(MAX_SAMPLES, max(MIN_SAMPLES, math.ceil(total / step_um) + 1))
    arc = np.linspace(0.0, total, count)
    x = np.interp(arc, cum, pts[:, 0])
    y = np.interp(arc, cum, pts[:, 1])
    return np.column_stack((x, y))


BRUTE_FORCE_PAIRS = 1_000_000
"""Up to this many point-segment pairs are measured all at once; beyond, a KD-tree
(scipy.spatial.cKDTree) picks the few segments that can be nearest."""


def point_to_polyline(points_um: np.ndarray, polyline_um: np.ndarray) -> np.ndarray:
    """Distance (m,) from each point to the closest point of the polyline (n, 2), um.

    Point-to-segment distances; a one-point polyline is a point. Small inputs
    are measured over all point-segment pairs; a long polyline (a 10^6-row
    target) goes through a KD-tree of segment midpoints, with the same
    arithmetic per pair, so the result is the same to the last bit, in memory
    linear in m + n.
    """
    p = np.asarray(points_um, dtype=np.float64).reshape(-1, 2)
    line = np.asarray(polyline_um, dtype=np.float64).reshape(-1, 2)
    if len(line) == 1:
        d = p - line[0]
        return np.sqrt((d * d).sum(axis=1))
    if len(p) * (len(line) - 1) <= BRUTE_FORCE_PAIRS:
        segs = _Segments(line)
        return np.sqrt(_pair_d2(p[:, None, :], segs, slice(None)).min(axis=1))
    return _tree_distances(p, line)


class _Segments:
    """A polyline's segments: start ``a``, vector ``ab``, 1/|ab|^2 (0 for a zero-length one)."""

    def __init__(self, line: np.ndarray) -> None:
        self.a = line[:-1]
        self.ab = line[1:] - self.a
        ab2 = (self.ab * self.ab).sum(axis=1)
        # Zero-length segments act as points: their projection parameter is 0. So do segments
        # shorter than 1.5e-154 um, whose squared length's reciprocal would overflow to inf
        # (and 0 * inf gives NaN distances); treating them as points errs by less than that.
        self.inv = np.divide(1.0, ab2, out=np.zeros_like(ab2), where=ab2 > np.finfo(np.float64).tiny)
        self.half = 0.5 * np.sqrt(ab2)


def _pair_d2(p: np.ndarray, segs: _Segments, index: np.ndarray | slice) -> np.ndarray:
    """Squared distance of points ``p`` (broadcast against ``index``) to segments ``index``.

    Per pair: ``t = clip((ap . ab) / |ab|^2, 0, 1)``, ``d = ap - t ab``, ``|d|^2``, each product
    and sum in this order, so the bits are those of the plain expression; written in place into
    three arrays (a fit measures about a thousand shapes: half the time of allocating a new
    array for every operation).
    """
    a, ab, inv = segs.a[index], segs.ab[index], segs.inv[index]
    ab_x, ab_y = ab[..., 0], ab[..., 1]
    ap_x = p[..., 0] - a[..., 0]
    ap_y = p[..., 1] - a[..., 1]
    t = ap_x * ab_x
    d_y = ap_y * ab_y
    t += d_y
    t *= inv
    np.clip(t, 0.0, 1.0, out=t)
    np.multiply(t, ab_y, out=d_y)
    np.subtract(ap_y, d_y, out=d_y)
    t *= ab_x
    np.subtract(ap_x, t, out=ap_x)  # now d_x
    ap_x *= ap_x
    d_y *= d_y
    ap_x += d_y
    return ap_x


_TREES: dict[tuple[object, ...], tuple[object, _Segments, np.ndarray, np.ndarray, float]] = {}


def _tree_for(line: np.ndarray) -> tuple[object, _Segments, np.ndarray, np.ndarray, float]:
    """The KD-tree of the short segments' midpoints, the long segments, the largest
    short half-length; cached for the last few polylines (a plan measures one target
    hundreds of times)."""
    key = (len(line), float(line.sum()), *line[0], *line[-1], *line[len(line) // 2])
    if key in _TREES:
        return _TREES[key]
    from scipy.spatial import cKDTree  # only here: a large polyline

    segs = _Segments(line)
    # Segments much longer than most would widen every search: measure those directly.
    cut = max(4.0 * float(np.median(segs.half)), 1e-300)
    short = np.flatnonzero(segs.half <= cut)
    long = np.flatnonzero(segs.half > cut)
    mid = segs.a[short] + 0.5 * segs.ab[short]
    entry = (cKDTree(mid), segs, short, long, float(segs.half[short].max()) if len(short) else 0.0)
    if len(_TREES) >= 4:
        _TREES.pop(next(iter(_TREES)))
    _TREES[key] = entry
    return entry


def _tree_distances(p: np.ndarray, line: np.ndarray) -> np.ndarray:
    tree, segs, short, long, reach = _tree_for(line)
    best = np.full(len(p), np.inf)
    for start in range(0, len(long), max(1, BRUTE_FORCE_PAIRS // max(1, len(p)))):
        chunk = long[start : start + max(1, BRUTE_FORCE_PAIRS // max(1, len(p)))]
        best = np.minimum(best, _pair_d2(p[:, None, :], segs, chunk[None, :]).min(axis=1))
    if len(short):
        # An upper bound from the segment of the nearest midpoint, then every segment that
        # can be closer: its midpoint lies within that distance plus the longest half.
        _, nearest = tree.query(p)  # type: ignore[attr-defined]
        best = np.minimum(best, _pair_d2(p, segs, short[nearest]))
        radius = np.sqrt(best) * (1 + 1e-12) + reach * (1 + 1e-12) + 1e-300
        step = max(1, BRUTE_FORCE_PAIRS // 64)
        for start in range(0, len(p), step):
            rows = slice(start, start + step)
            hits = tree.query_ball_point(p[rows], radius[rows])  # type: ignore[attr-defined]
            counts = np.fromiter((len(h) for h in hits), dtype=np.int64, count=len(hits))
            if not counts.sum():
                continue
            owner = np.repeat(np.arange(start, start + len(hits)), counts)
            cand = short[np.concatenate([np.asarray(h, dtype=np.int64) for h in hits if h])]
            d2 = _pair_d2(p[owner], segs, cand)
            np.minimum.at(best, owner, d2)
    return np.sqrt(best)


def shape_distance(predicted_um: np.ndarray, target_um: np.ndarray, robot_length_um: float) -> ShapeDistance:
    """The symmetric shape distance between two polylines (see the module docstring).

    ``robot_length_um`` is what the percentages are of (normally the robot's
    rest length).
    """
    a = np.asarray(predicted_um, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(target_um, dtype=np.float64).reshape(-1, 2)
    d_ab = point_to_polyline(sample_polyline(a), b)
    d_ba = point_to_polyline(sample_polyline(b), a)
    mean = 0.5 * (float(d_ab.mean()) + float(d_ba.mean()))
    worst = max(float(d_ab.max()), float(d_ba.max()))
    return ShapeDistance(mean_um=mean, max_um=worst, length_um=float(robot_length_um))


def combine(distances: Mapping[str, ShapeDistance]) -> ShapeDistance:
    """One distance for several robots: length-weighted mean of the means, max of the maxima.

    The combined ``length_um`` (what ``mean_pct`` refers to) is the robots'
    mean length; for robots of equal length ``mean_pct`` is then the mean of
    their own percentages.
    """
    if not distances:
        raise ValueError("no distances to combine")
    lengths = np.array([d.length_um for d in distances.values()])
    means = np.array([d.mean_um for d in distances.values()])
    mean = float((lengths * means).sum() / lengths.sum())
    worst = max(d.max_um for d in distances.values())
    return ShapeDistance(mean_um=mean, max_um=worst, length_um=float(lengths.mean()))


def scene_distance(
    final_points: Mapping[str, np.ndarray],
    targets: Mapping[str, np.ndarray] | Mapping[str, MeasuredShape],
    robot_lengths_um: Mapping[str, float],
) -> tuple[ShapeDistance, dict[str, ShapeDistance]]:
    """Distance of every robot that has a target, and their combination (:func:`combine`);
    targets given as :class:`MeasuredShape` are not sampled again."""
    per = {
        name: target.distance(final_points[name], robot_lengths_um[name])
        if isinstance(target, MeasuredShape)
        else shape_distance(final_points[name], target, robot_lengths_um[name])
        for name, target in targets.items()
    }
    return combine(per), per


class MeasuredShape:
    """A target or observed polyline measured against many predictions (a plan's or a fit's
    hundreds of model runs): its samples and its segments made once, not per distance.

    :meth:`distance` is :func:`shape_distance` with this shape as ``target_um``, to the bit
    (the same samples, the same pairs in the same order, the same choice between all pairs
    and the KD-tree).
    """

    def __init__(self, polyline_um: np.ndarray) -> None:
        self.line = np.asarray(polyline_um, dtype=np.float64).reshape(-1, 2)
        self.samples = sample_polyline(self.line)
        self.segments = _Segments(self.line) if len(self.line) > 1 else None

    def __len__(self) -> int:
        return len(self.line)

    def distances_from(self, points_um: np.ndarray) -> np.ndarray:
        """:func:`point_to_polyline` of ``points_um`` (m, 2) to this shape, um."""
        p = np.asarray(points_um, dtype=np.float64).reshape(-1, 2)
        if self.segments is None or len(p) * (len(self.line) - 1) > BRUTE_FORCE_PAIRS:
            return point_to_polyline(p, self.line)
        return np.sqrt(_pair_d2(p[:, None, :], self.segments, slice(None)).min(axis=1))

    def distance(self, predicted_um: np.ndarray, robot_length_um: float) -> ShapeDistance:
        """:func:`shape_distance` of ``predicted_um`` to this shape."""
        a = np.asarray(predicted_um, dtype=np.float64).reshape(-1, 2)
        d_ab = self.distances_from(sample_polyline(a))
        d_ba = point_to_polyline(self.samples, a)
        mean = 0.5 * (float(d_ab.mean()) + float(d_ba.mean()))
        worst = max(float(d_ab.max()), float(d_ba.max()))
        return ShapeDistance(mean_um=mean, max_um=worst, length_um=float(robot_length_um))


def measured_shapes(shapes: Mapping[str, np.ndarray]) -> dict[str, MeasuredShape]:
    """Each polyline as a :class:`MeasuredShape`, for :func:`scene_distance` run many times."""
    return {name: MeasuredShape(poly) for name, poly in shapes.items()}
