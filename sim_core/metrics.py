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

from .chain import arc_lengths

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


def point_to_polyline(points_um: np.ndarray, polyline_um: np.ndarray) -> np.ndarray:
    """Distance (m,) from each point to the closest point of the polyline (n, 2), um.

    Point-to-segment distances, vectorised over all point-segment pairs; a
    one-point polyline is a point.
    """
    p = np.asarray(points_um, dtype=np.float64).reshape(-1, 2)
    line = np.asarray(polyline_um, dtype=np.float64).reshape(-1, 2)
    if len(line) == 1:
        d = p - line[0]
        return np.sqrt((d * d).sum(axis=1))
    a = line[:-1]
    ab = line[1:] - a
    ab2 = (ab * ab).sum(axis=1)
    # Zero-length segments act as points: their projection parameter is 0. So do segments
    # shorter than 1.5e-154 um, whose squared length's reciprocal would overflow to inf
    # (and 0 * inf gives NaN distances); treating them as points errs by less than that.
    inv = np.divide(1.0, ab2, out=np.zeros_like(ab2), where=ab2 > np.finfo(np.float64).tiny)
    ap_x = p[:, None, 0] - a[None, :, 0]
    ap_y = p[:, None, 1] - a[None, :, 1]
    t = np.clip((ap_x * ab[None, :, 0] + ap_y * ab[None, :, 1]) * inv[None, :], 0.0, 1.0)
    dx = ap_x - t * ab[None, :, 0]
    dy = ap_y - t * ab[None, :, 1]
    return np.sqrt((dx * dx + dy * dy).min(axis=1))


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
    targets: Mapping[str, np.ndarray],
    robot_lengths_um: Mapping[str, float],
) -> tuple[ShapeDistance, dict[str, ShapeDistance]]:
    """Distance of every robot that has a target, and their combination (:func:`combine`)."""
    per = {
        name: shape_distance(final_points[name], target, robot_lengths_um[name])
        for name, target in targets.items()
    }
    return combine(per), per
