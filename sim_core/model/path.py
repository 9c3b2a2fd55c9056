"""A stress point's prescribed path, advanced at a fixed speed per time step.

The path starts at the stress point's position when the push starts and runs
through the waypoints in order. Each time step the stress point advances at
most ``speed * dt`` of arc length. A waypoint can carry the number of time
steps that had been taken when it became known (a live drag adds waypoints
while the point is travelling); the point never runs ahead of the waypoints
known so far, so a replay waits exactly where the live run waited.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence


class StressPath:
    """Arc-length walk along a growing polyline of waypoints (um)."""

    def __init__(self, start_um: Sequence[float], step_length_um: float) -> None:
        self.step_length_um = float(step_length_um)
        self.points: list[tuple[float, float]] = [(float(start_um[0]), float(start_um[1]))]
        self.known_after: list[int] = [0]
        self.cum: list[float] = [0.0]
        self.arc_um = 0.0
        self.position: tuple[float, float] = self.points[0]

    def add(self, xy_um: Sequence[float], known_after: int = 0) -> None:
        """Append a waypoint, usable from time step ``known_after + 1`` on.

        ``known_after`` is the number of time steps the push had taken when
        the waypoint arrived; it must not decrease along the path.
        """
        if known_after < self.known_after[-1]:
            raise ValueError("waypoint times must not decrease")
        x, y = float(xy_um[0]), float(xy_um[1])
        px, py = self.points[-1]
        dx, dy = x - px, y - py
        self.points.append((x, y))
        self.known_after.append(int(known_after))
        self.cum.append(self.cum[-1] + math.sqrt(dx * dx + dy * dy))

    @property
    def length_um(self) -> float:
        """Total arc length of all waypoints, um."""
        return self.cum[-1]

    def available_um(self, step: int) -> float:
        """Arc length usable during time step ``step`` (1-based), um."""
        k = bisect.bisect_left(self.known_after, step) - 1
        return self.cum[k]

    def advance(self, step: int) -> tuple[float, float]:
        """Move along the path for time step ``step`` (1-based); return the position."""
        limit = self.available_um(step)
        self.arc_um = min(self.arc_um + self.step_length_um, limit)
        self.position = self.at(self.arc_um)
        return self.position

    def reached_end(self, step: int) -> bool:
        """True after time step ``step`` if the point is at the last waypoint and
        every waypoint was usable in that step (none is still pending)."""
        return self.arc_um >= self.cum[-1] and self.known_after[-1] < step

    def at(self, arc: float) -> tuple[float, float]:
        """The point ``arc`` um along the waypoints (the last waypoint beyond their end)."""
        if arc >= self.cum[-1]:
            return self.points[-1]
        # cum[k] <= arc < cum[k + 1], so segment k has positive length.
        k = bisect.bisect_right(self.cum, arc) - 1
        x0, y0 = self.points[k]
        x1, y1 = self.points[k + 1]
        t = (arc - self.cum[k]) / (self.cum[k + 1] - self.cum[k])
        return (x0 + (x1 - x0) * t, y0 + (y1 - y0) * t)
