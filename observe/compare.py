"""A scene's prediction in step with a video of the same robots: which state goes with which frame.

Model time: the replay's time steps, pushes one after the other, each step
``dt_s`` long; entry ``n`` of :func:`timeline` (0 = the initial state) is the
state at model time ``n * dt_s``. Video time: frame ``k`` at ``k / fps``.
A frame stands for the time until the next one, so ``n`` frames cover
``n / fps`` s, which must reach the model's last step.
The model starts at video time ``start_s`` (default 0): frame ``k`` shows
the state at step ``floor((k / fps - start_s) / dt_s)``, the initial state
before the start and the final state after the last step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim_core import InputError
from sim_core.model import SceneResult
from sim_core.studies import ShapeDistance, combine, shape_distance


@dataclass(frozen=True)
class Step:
    """One entry of the timeline: the push it belongs to (-1 before any) and its step."""

    push: int
    step: int
    positions: np.ndarray


def timeline(result: SceneResult) -> list[Step]:
    """Every model state of a run with ``keep_frames=True``, initial state first."""
    out = [Step(0 if result.pushes else -1, 0, result.initial)]
    for k, push in enumerate(result.pushes):
        if push.frames is None:
            raise ValueError("timeline needs a run with keep_frames=True")
        out.extend(Step(k, s, pos) for s, pos in enumerate(push.frames, start=1))
    return out


def model_duration_s(steps: list[Step], dt_s: float) -> float:
    """Model time of the last state, s."""
    return (len(steps) - 1) * dt_s


def check_long_enough(
    where: str, n_frames: int, fps: float, start_s: float, steps: list[Step], dt_s: float
) -> None:
    """:class:`InputError` unless the video lasts until the model's last step.

    Frame ``k`` stands for the time from ``k / fps`` to the next frame, so
    ``n_frames`` frames cover ``n_frames / fps`` seconds.
    """
    video_s = n_frames / fps
    need = start_s + model_duration_s(steps, dt_s)
    if video_s + 1e-9 < need:
        raise InputError(
            where,
            "",
            f"the video is too short for the pushes: {n_frames} frames at {fps:g} fps cover {video_s:g} s, "
            f"the pushes take {model_duration_s(steps, dt_s):g} s of model time "
            f"({len(steps) - 1} steps of {dt_s:g} s)" + (f" from {start_s:g} s" if start_s else ""),
        )


def step_at(time_s: float, start_s: float, dt_s: float, count: int) -> int:
    """Index into the timeline for video time ``time_s`` (see the module docstring)."""
    n = math.floor((time_s - start_s) / dt_s + 1e-9)
    return min(max(n, 0), count - 1)


def robot_lengths(result: SceneResult) -> dict[str, float]:
    """Each robot's rest length (its initial arc length), um."""
    out = {}
    for r in result.state.robots:
        pts = result.initial[r.start : r.stop]
        out[r.name] = float(np.hypot(*np.diff(pts, axis=0).T).sum())
    return out


def frame_distance(
    result: SceneResult, positions: np.ndarray, observed: dict[str, np.ndarray]
) -> tuple[ShapeDistance, dict[str, ShapeDistance]]:
    """Predicted vs observed shape distance per robot and combined (:mod:`sim_core.studies.metrics`)."""
    lengths = robot_lengths(result)
    per = {
        r.name: shape_distance(positions[r.start : r.stop], observed[r.name], lengths[r.name])
        for r in result.state.robots
    }
    return combine(per), per
