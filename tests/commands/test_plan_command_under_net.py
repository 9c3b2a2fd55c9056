"""Planning under the net reading: the README's three commands with ``--reading net`` reach the
letters P, U and K within 3 % of the robot's length (the condition, with the claims count, for net
being the default reading), replayed from the written scene files."""

from __future__ import annotations

from pathlib import Path

import pytest

import main
from sim_core.files.scene import load_scene
from tests.commands.test_plan_command_reaches_letters import TARGETS, replayed_distance
from tests.conftest import SCENES

# every test plans a letter from the command line
pytestmark = pytest.mark.slow

LETTERS = {
    "P": ("fig4b-P", ["robot:-1"], 2.64),
    "U": ("fig4b-U", [], 0.32),
    "K": ("fig4b-K", ["right:0", "right:14", "right:16", "right:30"], 0.67),
}


@pytest.mark.parametrize("letter", sorted(LETTERS))
def test_plan_under_net_reaches_the_letter_within_3_percent(letter: str, tmp_path: Path) -> None:
    scene, driven, measured_pct = LETTERS[letter]
    args = ["plan", "--scene", str(SCENES / f"{scene}.json"), "--target", letter, "--out", str(tmp_path)]
    args += [x for d in driven for x in ("--driven", d)] + ["--reading", "net"]
    assert main.main(args) == 0
    planned = load_scene(tmp_path / "plan.json")
    assert planned.params.reading == "net"
    total, per = replayed_distance(tmp_path / "plan.json", TARGETS / f"{letter}.csv")
    assert total.mean_pct < 3.0
    assert total.mean_pct == pytest.approx(measured_pct, abs=0.01)
    if letter == "K":
        assert per["right"].mean_pct == pytest.approx(1.35, abs=0.01)
