"""The sweep's summary figure and its representative overlay."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from headless.reports.sweep_figure import MAX_LINES, representative
from headless.reports.sweep_summary import param_axis_label, param_value_text, variant_numbers
from sim_core.files.scene import load_scene
from sim_core.model.roles import ACTIVE
from sim_core.model.runner import run_scene
from sim_core.studies.batch import param_variants, run_variant
from tests.conftest import SCENES


def test_numbers_of_a_run_without_a_push_are_zero() -> None:
    scene = load_scene(SCENES / "fig2a.json").with_pushes([])
    far, active, peak = variant_numbers(scene, run_variant(scene, engine="plain").final)
    assert np.isnan(far) and active == 0 and peak == 0.0  # straight robot, no stress point


def test_numbers_agree_with_the_replay_of_a_one_push_scene() -> None:
    scene = load_scene(SCENES / "fig2a.json")
    (variant,) = param_variants(scene, [{"threshold": 0.1}])
    far, active, _ = variant_numbers(variant, run_variant(variant, engine="plain").final)
    replay = run_scene(variant, engine="plain")
    push = replay.pushes[0]
    assert active == int((push.roles == ACTIVE).sum()) > 0
    # The stress point is the robot's last point, so the far end is its first.
    assert push.stress == (len(push.start) - 1,)
    assert far == float(np.hypot(*(push.final[0] - push.start[0])))


def test_overlay_draws_at_most_a_dozen_spread_over_the_range() -> None:
    values = [float(v) for v in np.linspace(0.01, 0.3, 1000)]
    picks = representative(list(range(1000)), values)
    assert len(picks) == MAX_LINES and picks[0] == 0 and picks[-1] == 999
    assert picks == sorted(picks)
    assert representative([4, 2, 3], values) == [2, 3, 4]  # few: all, in value order


@pytest.mark.slow  # a whole sweep with its figures
def test_sweep_writes_the_summary(tmp_path: Path) -> None:
    import main

    out = tmp_path / "s"
    args = ["sweep", str(SCENES / "fig2a.json"), "--param", "threshold=0.05:0.25:5", "--out", str(out)]
    assert main.main([*args, "--workers", "1"]) == 0
    assert (out / "summary.png").stat().st_size > 10_000


def test_parameters_in_words_with_units() -> None:
    assert param_value_text("threshold", 0.1) == "threshold = 10 %"
    assert param_value_text("rest_length_um", 5.0) == "rest length = 5 µm"
    assert param_value_text("alpha", 0.5) == "α = 0.5"
    assert param_axis_label("speed_um_per_s") == "stress-point speed (µm/s)"


@pytest.mark.slow  # a whole sweep with its figures
def test_summary_with_a_swept_reading(tmp_path: Path) -> None:
    import main

    out = tmp_path / "s"
    args = ["sweep", str(SCENES / "fig2a.json"), "--param", "reading=follow,net"]
    args += ["--param", "alpha=0.2:0.5:2"]
    assert main.main([*args, "--out", str(out), "--workers", "1"]) == 0
    assert (out / "summary.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    ("typed", "meant"), [("alpah", "alpha"), ("treshold", "threshold"), ("rest_length", "rest_length_um")]
)
def test_unknown_param_name_gets_a_suggestion(
    typed: str, meant: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import main

    args = ["sweep", str(SCENES / "fig2a.json"), "--param", f"{typed}=0.1:0.2:2"]
    args += ["--out", str(tmp_path / "s")]
    assert main.main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"got {typed!r} (did you mean {meant!r}?)" in err


def test_no_suggestion_for_a_name_like_nothing() -> None:
    from headless.cli.suggest import did_you_mean

    assert did_you_mean("zzzz", ("alpha", "threshold")) == ""
