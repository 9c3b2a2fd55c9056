"""Robots as chains of mass points: resampling and the shared state array.

A scene's robots live in one flat state: ``positions`` holds every mass point
of every robot, robot after robot, so one sweep plan and one kernel call can
relax all of them. ``rest_um[i]`` is the rest length of the spring from point
``i`` to point ``i + 1`` of the same robot (NaN after a robot's last point).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RobotSlice:
    """Where one robot's points sit in the flat state arrays."""

    name: str
    start: int
    count: int

    @property
    def stop(self) -> int:
        """One past the robot's last point in the flat arrays."""
        return self.start + self.count


MIN_LENGTH_FRACTION = 1e-6
"""A robot (and a last spring) must be at least this fraction of the rest length long."""


def segment_lengths(points_um: np.ndarray) -> np.ndarray:
    """Length (n - 1,) of each segment of a polyline (n, 2), um."""
    seg = np.diff(points_um, axis=0)
    return np.sqrt(seg[:, 0] * seg[:, 0] + seg[:, 1] * seg[:, 1])


def arc_lengths(points_um: np.ndarray) -> np.ndarray:
    """Arc length (n,) from the first point of a polyline (n, 2) to each of its points, um.

    The one cumulative sum the resampling, the shape distance and the planner share.
    """
    return np.concatenate(([0.0], np.cumsum(segment_lengths(points_um))))


def resample_polyline(
    polyline_um: Sequence[Sequence[float]], rest_length_um: float
) -> tuple[np.ndarray, np.ndarray]:
    """Resample a polyline into mass points ``rest_length_um`` apart along its arc.

    Returns ``(points, rest)``: ``points`` (n, 2) in um, the first at the
    polyline's start and one every ``rest_length_um`` of arc length after it;
    the polyline's end is the last point, so the last spring may be shorter
    and then keeps that shorter rest length. ``rest`` (n - 1,) holds each
    spring's rest length in um. Zero-length segments of the input are skipped.
    A remainder shorter than a millionth of the rest length is dropped (the
    end is then the last regular sample), so float noise never creates a
    near-zero spring.

    Raises ``ValueError`` when the polyline is shorter than a millionth of
    the rest length (:data:`MIN_LENGTH_FRACTION`): below that a spring's
    deadband is smaller than the rounding of its coordinates, so the chain
    could never be seen to be within it.
    """
    pts = np.asarray(polyline_um, dtype=np.float64).reshape(-1, 2)
    seg = np.diff(pts, axis=0)
    seg_len = segment_lengths(pts)
    keep = seg_len > 0
    seg, seg_len = seg[keep], seg_len[keep]
    starts = pts[:-1][keep]
    total = float(seg_len.sum())
    if not total >= MIN_LENGTH_FRACTION * rest_length_um:
        raise ValueError(f"polyline shorter than {MIN_LENGTH_FRACTION * rest_length_um:g} um")
    # The arc length at the start of each kept segment, and at the end (a zero-length
    # segment adds exactly 0.0, so skipping it changes no value).
    cum = arc_lengths(pts)[np.concatenate((keep, [True]))]
    n_full = math.floor(total / rest_length_um + 1e-9)
    arc = rest_length_um * np.arange(n_full + 1, dtype=np.float64)
    arc = arc[arc <= total]
    remainder = total - float(arc[-1])
    if remainder > MIN_LENGTH_FRACTION * rest_length_um or len(arc) == 1:
        arc = np.append(arc, total)
    k = np.clip(np.searchsorted(cum, arc, side="right") - 1, 0, len(seg_len) - 1)
    frac = (arc - cum[k]) / seg_len[k]
    points = starts[k] + seg[k] * frac[:, None]
    # The ends are the polyline's own ends exactly, not re-derived by interpolation.
    points[0] = starts[0]
    points[-1] = starts[-1] + seg[-1]
    rest = np.diff(arc)
    return points, rest


class ChainState:
    """Positions, rest lengths and pins of all robots of a scene.

    Attributes:
        positions: (P, 2) float64, um, every robot's points in order.
        rest_um: (P,) float64, rest length of spring (i, i + 1), NaN at a
            robot's last point.
        pinned: (P,) bool, points held fixed.
        robots: the robots' slices, in scene order.
    """

    def __init__(
        self,
        positions: np.ndarray,
        rest_um: np.ndarray,
        pinned: np.ndarray,
        robots: Sequence[RobotSlice],
    ) -> None:
        self.positions = positions
        self.rest_um = rest_um
        self.pinned = pinned
        self.robots = tuple(robots)
        self._by_name = {r.name: r for r in self.robots}

    @classmethod
    def from_polylines(
        cls,
        robots: Sequence[tuple[str, Sequence[Sequence[float]], Sequence[int]]],
        rest_length_um: float,
    ) -> ChainState:
        """Build the state from ``(name, polyline_um, pinned_indices)`` triples."""
        pos_parts, rest_parts, pin_parts, slices = [], [], [], []
        start = 0
        for name, polyline, pinned in robots:
            pts, rest = resample_polyline(polyline, rest_length_um)
            pin = np.zeros(len(pts), dtype=bool)
            pin[list(pinned)] = True
            pos_parts.append(pts)
            rest_parts.append(np.append(rest, np.nan))
            pin_parts.append(pin)
            slices.append(RobotSlice(name, start, len(pts)))
            start += len(pts)
        return cls(
            np.concatenate(pos_parts),
            np.concatenate(rest_parts),
            np.concatenate(pin_parts),
            slices,
        )

    def robot_lengths_um(self) -> dict[str, float]:
        """Rest length of every robot (the sum of its springs), um; 0 for a one-point robot."""
        return {
            r.name: float(np.nansum(self.rest_um[r.start : r.stop])) if r.count > 1 else 0.0
            for r in self.robots
        }

    def robot(self, name: str) -> RobotSlice:
        """The slice of the robot called ``name`` (KeyError if none)."""
        return self._by_name[name]

    def robot_of(self, index: int) -> RobotSlice:
        """The robot that owns flat point ``index``."""
        for r in self.robots:
            if r.start <= index < r.stop:
                return r
        raise IndexError(index)

    def points(self, name: str) -> np.ndarray:
        """A view of one robot's (n, 2) positions, um."""
        r = self._by_name[name]
        return self.positions[r.start : r.stop]

    def spring_lengths(self) -> np.ndarray:
        """Current length of spring (i, i + 1) for every i, NaN at robot ends, um."""
        d = np.diff(self.positions, axis=0)
        length = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        out = np.full(len(self.positions), np.nan)
        out[:-1] = length
        out[np.isnan(self.rest_um)] = np.nan
        return out

    def max_stretch_excess(self, threshold: float, robots: Sequence[RobotSlice]) -> float:
        """Largest ``length - rest - threshold * rest`` over the robots' springs, um.

        Positive means some spring is stretched beyond the deadband.
        """
        lengths = self.spring_lengths()
        worst = -math.inf
        for r in robots:
            sl = slice(r.start, r.stop - 1)
            if r.count < 2:
                continue
            rest = self.rest_um[sl]
            excess = lengths[sl] - rest - threshold * rest
            worst = max(worst, float(excess.max()))
        return worst
