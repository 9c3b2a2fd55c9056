"""A scene's prediction in step with a video of the same robots: which state goes with which frame.

Model time: the replay's time steps, pushes one after the other, each step
``dt_s`` long; entry ``n`` of :func:`timeline` (0 = the initial state) is the
state at model time ``n * dt_s``. Video time: frame ``k`` at its own time
``t_k`` (:func:`observe.video.video_times`: ``k / fps``, a folder's file
numbers, a video's timestamps). A frame stands for the time until the next
one, so the video covers until ``t_last`` plus one frame interval.
The model starts at video time ``start_s`` (default 0): frame ``k`` shows
the state at step ``floor((t_k - start_s) / dt_s)``, the initial state
before the start and the final state after the last step.

A video that ends before the pushes do is compared over the time both cover
(:func:`coverage`): its frames are compared as usual, and the result says
which model steps were never filmed. Only a video that ends before the
model starts has nothing to compare (an :class:`InputError`).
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


@dataclass(frozen=True)
class Coverage:
    """How much of the model's run the video covers.

    Attributes:
        video_end_s: the video's last frame time plus one frame interval, s.
        model_end_s: video time of the model's last step, s (``start_s`` + the model's duration).
        last_step: the last model step any frame shows.
        model_steps: the model's step count.
    """

    video_end_s: float
    model_end_s: float
    last_step: int
    model_steps: int

    @property
    def short(self) -> bool:
        """True if the video ends before the model's last step."""
        return self.video_end_s + 1e-9 < self.model_end_s

    def sentence(self) -> str:
        """What was compared, for the command's output (one line, no newline)."""
        if not self.short:
            return f"the video ({self.video_end_s:g} s) covers the pushes (until {self.model_end_s:g} s)"
        return (
            f"the video ({self.video_end_s:g} s) ends before the pushes do ({self.model_end_s:g} s): "
            f"compared over the {self.video_end_s:g} s both cover, model steps 0..{self.last_step} "
            f"of {self.model_steps}"
        )

    def to_dict(self) -> dict[str, float | int | bool]:
        """The fields for ``compare.json``."""
        return {
            "video_end_s": self.video_end_s,
            "model_end_s": self.model_end_s,
            "video_shorter_than_pushes": self.short,
            "compared_until_s": min(self.video_end_s, self.model_end_s),
            "last_model_step_compared": self.last_step,
        }


def coverage(
    where: str, times_s: np.ndarray, interval_s: float, start_s: float, steps: list[Step], dt_s: float
) -> Coverage:
    """How far the video (frames at ``times_s``, each standing for ``interval_s``) covers the
    model's run started at ``start_s``; :class:`InputError` if it ends before the model starts."""
    video_end = float(times_s[-1]) + interval_s
    model_end = start_s + model_duration_s(steps, dt_s)
    if video_end <= start_s + 1e-9 and len(steps) > 1:
        raise InputError(
            where,
            "--start-s",
            f"expected the model to start within the video: it ends at {video_end:g} s, "
            f"the model starts at {start_s:g} s",
        )
    last = step_at(float(times_s[-1]), start_s, dt_s, len(steps))
    return Coverage(video_end, model_end, last, len(steps) - 1)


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
