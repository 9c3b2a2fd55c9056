"""The sandbox's recording (no window): every shipped scene, every reading, replays exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sandbox.session import Session
from sim_core.files.scene import load_scene, scene_from_text, scene_to_json
from sim_core.model.runner import run_scene
from tests.builders import shipped_scene
from tests.conftest import SCENES

SCENE_FILES = sorted(SCENES.glob("*.json"))


@pytest.mark.parametrize("reading", ["follow", "two-sided", "net"])
@pytest.mark.parametrize("path", SCENE_FILES, ids=lambda p: p.stem)
def test_live_push_on_every_scene_replays_bit_identically(path: Path, reading: str) -> None:
    scene = shipped_scene(path.stem, reading)  # Fig. 2B's alpha 0.9 as the paper's where accepted
    s = Session(scene, engine="plain")
    free = np.flatnonzero(~s.state.pinned)
    k = int(free[len(free) // 2])
    x, y = s.state.positions[k]
    s.begin_push(k)
    for j in range(1, 9):
        s.add_waypoint((x + 3 * j, y + 5 * j))
        s.step(j % 3)  # waypoints arrive while 0, 1 or 2 steps pass: uneven, as a real drag
    s.release()
    s.finish()
    assert not s.running and s.history[-1].reason != "step_limit"
    assert np.abs(s.state.positions - s.initial.positions).max() > 10.0
    # Through the file text, as a saved session would be read back.
    saved = scene_from_text(scene_to_json(s.recorded_scene()), "saved")
    assert np.array_equal(run_scene(saved, engine="plain").state.positions, s.state.positions)


def test_a_click_without_motion_records_nothing_and_changes_nothing() -> None:
    s = Session(load_scene(SCENES / "fig2a.json"), engine="plain")
    before = s.state.positions.copy()
    s.begin_push(10)
    s.step(3)
    s.release()
    assert not s.running and s.history == []
    assert np.array_equal(s.state.positions, before)


def test_pin_changes_are_recorded_with_the_next_push_only_when_they_differ() -> None:
    s = Session(load_scene(SCENES / "fig2a.json"), engine="plain")
    n = len(s.state.positions)
    s.toggle_pin(3)
    s.toggle_pin(3)  # pinned and unpinned again: no change to record
    s.begin_push(n - 1)
    s.add_waypoint((150.0, 30.0))
    s.finish()
    s.toggle_pin(0)
    s.begin_push(n - 1)
    s.add_waypoint((140.0, 40.0))
    s.finish()
    first, second = s.recorded_scene().pushes
    assert first.pins == () and second.pins == (("robot", (0,)),)
    with pytest.raises(ValueError):
        s.begin_push(0)  # a pinned point cannot be pushed
    assert np.array_equal(run_scene(s.recorded_scene(), engine="plain").state.positions, s.state.positions)


def test_a_live_drag_gives_the_hand_worked_shape() -> None:
    """The replay tests above check the recording (both sides run PushRun); this checks the
    model through a live drag: the straight chain x = 0, 5, 10, 12 dragged by its end along
    its axis to x = 15 under follow with alpha = 1 ends at 3, 8, 13, 15 (every pull restores
    a spring's own rest length exactly; tests/model/test_model_rules_against_hand_answers.py derives it)."""
    scene = scene_from_text(
        '{"format": "mfcr-scene", "version": 1, "name": "straight",'
        ' "model": {"reading": "follow", "alpha": 1.0, "substeps": 1, "speed_um_per_s": 30.0},'
        ' "robots": [{"name": "robot", "polyline_um": [[0, 0], [12, 0]]}], "pushes": []}',
        "straight",
    )
    s = Session(scene, engine="plain")
    s.begin_push(3)
    s.add_waypoint((15.0, 0.0))
    s.release()
    s.finish()
    assert s.state.positions[:, 0] == pytest.approx([3.0, 8.0, 13.0, 15.0], abs=1e-13)
    assert np.array_equal(s.state.positions[:, 1], np.zeros(4))
    assert s.history[-1].reason == "within_threshold"


def test_redo_during_a_push_finishes_it_and_then_has_nothing_to_redo() -> None:
    # fig2a's own push waits on the redo stack; a new push made meanwhile clears it when it
    # ends, so a redo pressed while that push is in progress has nothing left to make.
    s = Session(load_scene(SCENES / "fig2a.json"), engine="plain")
    assert len(s.redo_stack) == 1
    n = len(s.state.positions)
    x, y = s.state.positions[n - 1]
    s.begin_push(n - 1)
    s.add_waypoint((x - 20.0, y + 30.0))
    s.step(2)
    assert s.redo() is False
    assert not s.running and len(s.history) == 1 and s.redo_stack == []
    assert np.array_equal(run_scene(s.recorded_scene(), engine="plain").state.positions, s.state.positions)
    # A click without motion records nothing: the redo after it still makes the file's push.
    t = Session(load_scene(SCENES / "fig2a.json"), engine="plain")
    t.begin_push(n - 1)
    assert t.redo() is True and len(t.history) == 1 and t.redo_stack == []
