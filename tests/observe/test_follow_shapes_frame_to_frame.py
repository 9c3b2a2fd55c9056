"""Following the robots frame to frame (observe/follow.py) against tracing every frame from scratch."""

from __future__ import annotations

import numpy as np
import pytest

from observe import synth
from observe.follow import ShapeFollower, follow_line
from observe.images import to_grey
from observe.pixels import PixelMap
from observe.shapes import observed_shapes
from sim_core.errors import InputError
from sim_core.files.scene import scene_from_dict
from sim_core.model import Scene
from sim_core.studies.metrics import point_to_polyline
from tests.builders import scene_dict

S = 0.5
SHAPE = (200, 240)
LOOK = synth.Look(debris=4, scale_bar_um=20)
MAP = PixelMap(S, SHAPE[0])


def rms_px(a_um: np.ndarray, b_um: np.ndarray) -> float:
    """Symmetric RMS closest-point distance between two centrelines, px."""
    d = np.concatenate([point_to_polyline(a_um, b_um), point_to_polyline(b_um, a_um)]) / S
    return float(np.sqrt((d * d).mean()))


def scene_for(line_px: np.ndarray) -> Scene:
    poly = MAP.to_um(line_px[::10]).tolist()
    return scene_from_dict(scene_dict([{"name": "robot", "polyline_um": poly}], []), "scene.json")


def grey(img: np.ndarray) -> np.ndarray:
    return to_grey(img, "x")[0]


@pytest.mark.slow  # traces 40 frames twice
def test_following_stays_within_0_3_px_rms_of_tracing_each_frame() -> None:
    # The bending filament: its end travels 50 px over 40 frames while the middle sags 15 px.
    lines, _ = synth.bending_filament(40)
    frames = [grey(f) for f in synth.render_video(SHAPE, [[ln] for ln in lines], LOOK)]
    scene = scene_for(lines[0])
    follower = ShapeFollower(scene, MAP, "v")
    worst = 0.0
    for k, g in enumerate(frames):
        followed = follower.shapes(g, k)["robot"]
        scratch = observed_shapes(g, scene, MAP, "v")["robot"]
        worst = max(worst, rms_px(followed, scratch))
        truth = MAP.to_um(lines[k])
        assert rms_px(followed, truth) < 0.3  # and near the analytic truth itself
    assert worst < 0.3
    assert (follower.retraced, follower.followed) == (1, 39)  # it really followed: one trace only


def test_a_jump_beyond_the_search_is_traced_from_scratch() -> None:
    # The filament moves 20 px down between two frames: more than the 6 px search, so the
    # local fit fails and the frame is traced anew (and comes out right).
    line = synth.dense(np.array([[40.0, 80.0], [200.0, 80.0]]), 0.5)
    moved = line + np.array([0.0, 20.0])
    frames = [grey(synth.render(SHAPE, [ln], LOOK, S, k)) for k, ln in enumerate([line, moved])]
    follower = ShapeFollower(scene_for(line), MAP, "v")
    follower.shapes(frames[0], 0)
    got = follower.shapes(frames[1], 1)["robot"]
    assert follower.retraced == 2 and follower.followed == 0
    assert "frame 1: 'robot': moved" in follower.last_problem
    assert rms_px(got, MAP.to_um(moved)) < 0.3


def test_a_robot_gone_fails_the_local_fit_and_the_retrace_says_so() -> None:
    line = synth.dense(np.array([[40.0, 80.0], [200.0, 80.0]]), 0.5)
    blank = grey(synth.render(SHAPE, [], LOOK, S, 1))
    first = grey(synth.render(SHAPE, [line], LOOK, S, 0))
    got, problem = follow_line(blank, MAP.to_px(MAP.to_um(line)), 3.0, "bright")
    assert got is None and problem
    follower = ShapeFollower(scene_for(line), MAP, "v")
    follower.shapes(first, 0)
    with pytest.raises(InputError, match="v frame 1"):
        follower.shapes(blank, 1)


def test_an_end_that_grows_is_followed_by_arc_length() -> None:
    # The filament grows 4 px a frame at its right end (the robot slides out): the end is
    # carried on along its tangent each frame, never cut back.
    frames, lines = [], []
    for k in range(6):
        ln = synth.dense(np.array([[40.0, 80.0], [150.0 + 4 * k, 80.0]]), 0.5)
        lines.append(ln)
        frames.append(grey(synth.render(SHAPE, [ln], LOOK, S, k)))
    follower = ShapeFollower(scene_for(lines[0]), MAP, "v")
    for k, g in enumerate(frames):
        got = MAP.to_px(follower.shapes(g, k)["robot"])
        assert got[:, 0].max() == pytest.approx(150.0 + 4 * k, abs=0.6)  # the visible tip
    assert follower.followed == 5
