"""``--exaggerate`` in the push PNGs and frames, and the one-line suggestion for flat runs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from draw.render import RenderFrame
from headless.reports.snapshots import FLAT_ASPECT, MAX_SUGGESTED, Stretch, exaggeration_for
from sim_core.model.chain import RobotSlice
from tests.conftest import SCENES


def box(width: float, height: float) -> np.ndarray:
    return np.array([[0.0, 0.0], [width, height]])


def test_the_suggestion_starts_just_below_one_to_ten() -> None:
    assert FLAT_ASPECT == 0.1
    assert exaggeration_for(box(100.0, 10.0)) is None  # exactly 1:10 reads at true shape
    assert exaggeration_for(box(100.0, 9.99)) == 3.0  # 0.25 * 100 / 9.99 = 2.5 -> 3 (to about 1:4)
    assert exaggeration_for(box(285.0, 9.0)) == 8.0  # Fig. 3B's waves: 0.25 * 285 / 9 = 7.9


def test_the_suggestion_stays_between_two_and_its_cap() -> None:
    assert exaggeration_for(box(100.0, 9.0)) == 3.0
    assert exaggeration_for(box(100.0, 1e-3)) == MAX_SUGGESTED
    assert exaggeration_for(box(100.0, 0.0)) is None  # a straight line: nothing to stretch
    assert exaggeration_for(box(0.0, 50.0)) is None  # upright: not flat


def test_a_stretch_scales_heights_about_its_middle_and_says_so() -> None:
    pos = np.array([[0.0, 10.0], [5.0, 12.0], [10.0, 9.0]])
    frame = RenderFrame(positions=pos, robots=[RobotSlice("r", 0, 3)], paths=[pos[:2]], ghosts=[pos],
                        target=pos[1:], title="fig3b: after push 1/3")  # fmt: skip
    out = Stretch(4.0, 10.0).frame(frame)
    assert out.positions.tolist() == [[0.0, 10.0], [5.0, 18.0], [10.0, 6.0]]  # 10 + 4 * (y - 10)
    assert out.paths[0].tolist() == [[0.0, 10.0], [5.0, 18.0]]
    assert out.ghosts[0].tolist() == out.positions.tolist()
    assert out.target is not None and out.target.tolist() == [[5.0, 18.0], [10.0, 6.0]]
    note = "(vertical exaggeration \u00d74 about y = 10 \u00b5m)"
    assert out.title == f"fig3b: after push 1/3  {note}"
    assert out.y_stretch == (4.0, 10.0)  # the renderer labels y in true um (tests/draw/test_y_grid...)
    assert pos[1, 1] == 12.0  # the run's own arrays are left alone
    assert Stretch(1.0, 10.0).frame(frame) is frame  # true shape: drawn as it is


@pytest.mark.slow  # three replays of Fig. 3B / 2A
def test_a_flat_replay_prints_one_note_and_an_exaggerated_one_none(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import main

    flat = ["replay", str(SCENES / "fig3b.json"), "--engine", "plain", "--out"]
    assert main.main([*flat, str(tmp_path / "a")]) == 0
    notes = [line for line in capsys.readouterr().out.splitlines() if "note:" in line]
    # Shapes and paths span x 14..299 and y 6..24 (9 µm up and 9 µm down from y = 15): 285 by 18,
    # flatter than 1:10; 0.25 * 285 / 18 = 3.96 -> 4.
    assert notes == [
        "  note: the shapes are flatter than 1:10: --exaggerate 4 stretches y in the PNGs and figures"
    ]
    assert main.main([*flat, str(tmp_path / "b"), "--exaggerate", "4"]) == 0
    assert "note:" not in capsys.readouterr().out
    assert main.main(["replay", str(SCENES / "fig2a.json"), "--out", str(tmp_path / "c")]) == 0
    assert "note:" not in capsys.readouterr().out


@pytest.mark.slow  # a replay with its PNGs
def test_exaggerated_push_pngs_differ_from_true_shape(tmp_path: Path) -> None:
    import main

    argv = ["replay", str(SCENES / "fig3b.json"), "--engine", "plain", "--out"]
    assert main.main([*argv, str(tmp_path / "true")]) == 0
    assert main.main([*argv, str(tmp_path / "tall"), "--exaggerate", "6"]) == 0
    for name in ("push-01.png", "final.png"):
        assert (tmp_path / "true" / name).read_bytes() != (tmp_path / "tall" / name).read_bytes()
