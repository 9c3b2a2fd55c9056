"""Roles of the points after (or during) a push, as the paper's Fig. 2A names them.

- *stress*: the points the push drives.
- *active*: points between a stress point and its threshold point; their
  neighbours moved relative to each other by more than the deadband.
- *threshold*: on each side of a stress point, the outermost point whose
  spring toward the stress point changed by more than the deadband: where
  the deformation stops ("the point achieving the stop threshold").
- *passive*: the points beyond; "viewed as unmoved with respect to each
  other", they may still translate together toward the stress point.

Relative motion of a spring (p, q) is ``|u_q - u_p|`` with ``u`` each
point's displacement since the push started; it exceeds the deadband when
it is larger than ``threshold * rest``. Points of robots the push does not
touch are passive.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .chain import ChainState
from .relax import nearest_stress

ROLE_NAMES = ("passive", "active", "threshold", "stress")
PASSIVE, ACTIVE, THRESHOLD, STRESS = range(4)


def classify(
    state: ChainState,
    start: np.ndarray,
    current: np.ndarray,
    stress: Sequence[int],
    threshold: float,
) -> tuple[np.ndarray, list[int]]:
    """Roles of every point (codes into :data:`ROLE_NAMES`) and the threshold points.

    ``start`` and ``current`` are (P, 2) positions in um at the push's start
    and now; ``stress`` the push's stress points (flat indices).
    """
    roles = np.full(len(start), PASSIVE, dtype=np.int8)
    u = current - start
    du = np.diff(u, axis=0)
    rel = np.sqrt(du[:, 0] * du[:, 0] + du[:, 1] * du[:, 1])
    limit = threshold * state.rest_um[:-1]
    threshold_points: list[int] = []
    for robot in state.robots:
        own = sorted(s for s in stress if robot.start <= s < robot.stop)
        for s in own:
            roles[s] = STRESS
        for s in own:
            for direction in (1, -1):
                side: list[int] = []
                p = s + direction
                while robot.start <= p < robot.stop and p not in own and nearest_stress(p, own) == s:
                    side.append(p)
                    p += direction
                last = -1
                prev = s
                for k, q in enumerate(side):
                    spring = min(prev, q)
                    if rel[spring] > limit[spring]:
                        last = k
                    prev = q
                if last >= 0:
                    roles[side[:last]] = ACTIVE
                    roles[side[last]] = THRESHOLD
                    threshold_points.append(side[last])
    return roles, sorted(threshold_points)


def role_names(codes: np.ndarray) -> list[str]:
    """The role codes as names."""
    return [ROLE_NAMES[c] for c in codes.tolist()]
