"""Every command prices its run before it starts (issue 20): steps, visits, runs, files and
frames, refused above ``--max-work`` in one line naming it, before anything is written."""

from __future__ import annotations

from pathlib import Path

import pytest

import main
from sim_core.files.scene import load_scene, save_scene
from sim_core.studies.budget import (
    COMMAND_OVERHEAD,
    FILE_COST,
    RUN_OVERHEAD,
    STEP_OVERHEAD,
    SYNTH_FRAME_COST,
    run_cost,
)
from tests import builders
from tests.conftest import SCENES

FIG2A = SCENES / "fig2a.json"


def test_synth_is_refused_one_visit_over_its_estimate_and_runs_at_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Fig. 2A under follow (still as soon as its point stops, so the film is the path's own
    # length): 20 steps x (29 points x 10 sub-steps + STEP_OVERHEAD), one run; filmed at
    # 10 fps over 2 s plus the 0.5 s hold: 26 frames; one file.
    (tmp_path / "in").mkdir()
    scene = tmp_path / "in" / "fig2a-follow.json"
    save_scene(builders.shipped_scene("fig2a", "follow"), scene)
    model = 20 * (29 * 10 + STEP_OVERHEAD) + RUN_OVERHEAD
    assert run_cost(load_scene(scene)).work() == model
    work = COMMAND_OVERHEAD + model + FILE_COST + 26 * SYNTH_FRAME_COST
    out = tmp_path / "v.tif"
    assert main.main(["--max-work", repr(work - 1), "synth", str(scene), "--out", str(out)]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and "--max-work" in lines[0] and f"budget of {work - 1:.3g}" in lines[0]
    assert list(tmp_path.iterdir()) == [tmp_path / "in"]
    assert main.main(["--max-work", repr(work), "synth", str(scene), "--out", str(out)]) == 0
    assert "26 frames" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv",
    [
        ["plan", "--scene", str(FIG2A), "--target", "{shape}", "--out", "{out}"],
        ["fit", "--scene", str(FIG2A), "--observed", "{shape}", "--out", "{out}"],
        ["loop", "--scene", str(FIG2A), "--target", "{shape}", "--out", "{out}"],
        ["compare", "{video}", "--scene", str(FIG2A), "--out", "{out}", "--um-per-px", "0.5"],
        ["track", "{video}", "--scene", str(FIG2A), "--point", "150,10", "--out", "{out}.csv"],
        ["sweep", str(FIG2A), "--param", "alpha=0.3:0.5:3", "--out", "{out}"],
    ],
    ids=lambda a: a[0],
)
def test_every_command_is_refused_above_the_budget_before_it_writes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], argv: list[str]
) -> None:
    import numpy as np

    from observe import synth

    shape = tmp_path / "shape.csv"
    shape.write_text("x_um,y_um\n10,10\n80,30\n140,60\n")
    video = tmp_path / "v.tif"
    synth.write_tiff_stack(video, np.zeros((3, 40, 60), np.uint8), 0.5, 10.0)
    names = {"shape": str(shape), "video": str(video), "out": str(tmp_path / "out")}
    before = sorted(p.name for p in tmp_path.iterdir())
    # The command's fixed cost alone is over a budget of COMMAND_OVERHEAD - 1.
    status = main.main(["--max-work", repr(COMMAND_OVERHEAD - 1), *(a.format(**names) for a in argv)])
    assert status == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and "the estimated work is over" in lines[0] and "--max-work" in lines[0], lines
    assert sorted(p.name for p in tmp_path.iterdir()) == before
