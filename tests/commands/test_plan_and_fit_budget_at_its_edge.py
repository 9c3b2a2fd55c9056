"""``plan`` and ``fit`` price their whole search up front, as replay and sweep do: refused one
visit over the estimate, let through at it (then the search itself is replaced by a stub, so the
test costs nothing). The estimates are worked out by hand from the budget's weights.

Which bug fails it: a command that checks the budget after searching (the stub is reached
first), counts the runs of the optimiser without the first guesses or the grids, forgets the
target's rows, or checks with ``>=`` instead of ``>`` (refused at the estimate itself).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import main
import sim_core.studies as studies
from sim_core import InputError
from sim_core.studies.budget import (
    COMMAND_OVERHEAD,
    FIT_RUN_OVERHEAD,
    PLAN_GUESS_OVERHEAD,
    ROW_COST,
    RUN_OVERHEAD,
    STEP_OVERHEAD,
)
from tests.conftest import SCENES

FIG2A = SCENES / "fig2a.json"
"""One 140 um robot of 29 points (rest 5 um), 10 sub-steps, 2.5 um per time step, one push
walking 50 um (20 steps)."""


REACHED = "the search was started"


def stub(*args: object, **kwargs: object) -> None:
    """The search replaced: it says it was reached as a one-line input error (exit 2)."""
    raise InputError("stub", "", REACHED)


def shape_csv(tmp_path: Path) -> Path:
    shape = tmp_path / "shape.csv"
    shape.write_text("x_um,y_um\n10,10\n80,30\n140,60\n")  # 3 rows
    return shape


def refused_below_and_through_at(argv: list[str], work: float, capsys: pytest.CaptureFixture[str]) -> None:
    assert main.main(["--max-work", repr(work - 1), *argv]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and "--max-work" in lines[0] and f"over {work:.3g} visits" in lines[0], lines
    assert main.main(["--max-work", repr(work), *argv]) == 2
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 1 and REACHED in lines[0], lines


def test_plan_is_refused_one_visit_over_its_estimate(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(studies, "plan", stub)
    # A planned path walks the robot's length: ceil(140 / 2.5) + 1 = 57 steps of 29 points x 10
    # sub-steps; 0 evaluations leave the 16 first-guess runs, each measured against 3 rows.
    run = 57 * 29 * 10 + 57 * STEP_OVERHEAD + RUN_OVERHEAD + 3 * ROW_COST
    work = COMMAND_OVERHEAD + 16 * run + 16 * PLAN_GUESS_OVERHEAD
    argv = ["plan", "--scene", str(FIG2A), "--target", str(shape_csv(tmp_path))]
    argv += ["--out", str(tmp_path / "out"), "--evaluations", "0"]
    refused_below_and_through_at(argv, work, capsys)
    assert not (tmp_path / "out").exists()


def test_fit_is_refused_one_visit_over_its_estimate(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(studies, "fit", stub)
    # One reading, 0 simplex evaluations: the 500 grid and profile runs, each the scene's push
    # (20 steps of 29 points x 10 sub-steps) measured against 3 observed rows.
    run = 20 * 29 * 10 + 20 * STEP_OVERHEAD + RUN_OVERHEAD + 3 * ROW_COST + FIT_RUN_OVERHEAD
    work = COMMAND_OVERHEAD + 500 * run + 3 * ROW_COST  # and the observed rows read once
    argv = ["fit", "--scene", str(FIG2A), "--observed", str(shape_csv(tmp_path)), "--reading", "follow"]
    argv += ["--out", str(tmp_path / "out"), "--evaluations", "0", "--workers", "1"]
    refused_below_and_through_at(argv, work, capsys)
    assert not (tmp_path / "out").exists()


def test_a_long_observed_curve_is_priced_at_max_samples_rows_a_run() -> None:
    from sim_core.studies import measured_rows
    from sim_core.studies.metrics import MAX_SAMPLES

    # MAX_SAMPLES rows are measured as given in every run; one more is resampled once (all its
    # rows read once), then measured at MAX_SAMPLES rows at most (the distance's sampling).
    at, over = np.zeros((MAX_SAMPLES, 2)), np.zeros((MAX_SAMPLES + 1, 2))
    assert measured_rows([{"a": at}]) == (MAX_SAMPLES, MAX_SAMPLES)
    assert measured_rows([{"a": at, "b": over}, {"a": over}]) == (3 * MAX_SAMPLES, 3 * MAX_SAMPLES + 2)
