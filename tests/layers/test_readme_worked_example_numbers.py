"""The README's worked example states what its commands give on the shipped scenes (issue 24: the
scenes moved to ``net`` and the numbers with them); a number left from another reading fails here."""

from __future__ import annotations

import re

from sim_core.files.scene import load_scene
from sim_core.model.runner import run_scene
from tests.conftest import ROOT, SCENES

README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_the_fig2a_replay_is_stationary_after_the_steps_the_readme_gives() -> None:
    said = re.search(r"stationary after (\d+) time\s+steps, the last (\d+) relaxing", README)
    assert said, "the README's worked example no longer gives the replay's time steps"
    scene = load_scene(SCENES / "fig2a.json")
    push = run_scene(scene, engine="plain").pushes[0]
    assert push.reason == "within_threshold"
    # The stress end travels 50 um at 25 um/s in steps of 0.1 s: it arrives after 20 steps.
    travel_steps = round(50.0 / (scene.params.speed_um_per_s * scene.params.dt_s))
    assert travel_steps == 20
    assert (int(said[1]), int(said[2])) == (push.steps, push.steps - travel_steps)


def test_the_planned_u_distance_is_the_one_the_slow_plan_test_pins() -> None:
    # Planning the U takes about a minute; tests/commands/test_plan_command_under_net.py runs it
    # (slow tier) and pins the mean distance, so the README must give that number.
    from tests.commands.test_plan_command_under_net import LETTERS

    said = re.search(r"robot into the U, ([\d.]+) % of the robot's length", README)
    assert said and float(said[1]) == LETTERS["U"][2]
