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

from sim_core.model.readings.sweeps import stress_regions

from .chain import ChainState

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

    Each stress point's sides end where its region does
    (:func:`sim_core.model.readings.sweeps.stress_regions`). Vectorised per side (called every
    frame of a live drag on chains of 10,000 points); the tests check it
    against the point-by-point definition.
    """
    roles = np.full(len(start), PASSIVE, dtype=np.int8)
    u = current - start
    du = np.diff(u, axis=0)
    rel = np.sqrt(du[:, 0] * du[:, 0] + du[:, 1] * du[:, 1])
    # exceeds[i]: spring (i, i + 1) moved by more than its deadband (False across robots: NaN rest).
    exceeds = rel > threshold * state.rest_um[:-1]
    threshold_points: list[int] = []
    for robot in state.robots:
        for s, lo, hi in stress_regions(robot.start, robot.stop, stress):
            roles[s] = STRESS
            # Outward (+1): points s+1 .. hi, their springs toward s are s .. hi-1.
            hit = np.flatnonzero(exceeds[s:hi])
            if hit.size:
                t = s + 1 + int(hit[-1])
                roles[s + 1 : t] = ACTIVE
                roles[t] = THRESHOLD
                threshold_points.append(t)
            # Outward (-1): points s-1 .. lo, their springs toward s are s-1 .. lo.
            hit = np.flatnonzero(exceeds[lo:s])
            if hit.size:
                t = lo + int(hit[0])
                roles[t + 1 : s] = ACTIVE
                roles[t] = THRESHOLD
                threshold_points.append(t)
    return roles, sorted(threshold_points)
