"""Report figures: the push profile's curvature, the labelled vertical exaggeration, µm labels."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from headless.reports.figure import shape_figure, units_in_words
from headless.reports.push_profile import curvature_per_um, profile_figure
from sim_core.files.scene import load_scene
from sim_core.model.runner import run_scene
from tests.conftest import SCENES


def test_curvature_of_a_circle_is_one_over_its_radius() -> None:
    # 73 points on a counter-clockwise circle of radius 20 µm: turning angle 5° per chord of
    # length 2 R sin(2.5°); curvature = angle / chord, within 0.1 % of 1/R.
    t = np.radians(np.arange(0, 361, 5))
    pts = 20.0 * np.column_stack([np.cos(t), np.sin(t)])
    k = curvature_per_um(pts)
    assert k[0] == 0.0 and k[-1] == 0.0
    assert np.allclose(k[1:-1], np.radians(5) / (40.0 * np.sin(np.radians(2.5))))
    assert np.allclose(k[1:-1], 1 / 20.0, rtol=1e-3)
    assert np.all(curvature_per_um(pts[::-1])[1:-1] < 0)  # clockwise: negative
    assert np.all(curvature_per_um(np.array([[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]])) == 0.0)


def test_profile_has_one_line_per_push_and_says_its_units() -> None:
    result = run_scene(load_scene(SCENES / "fig3c.json"), engine="plain")
    fig = profile_figure(result)
    top, bottom = fig.axes
    assert len(top.lines) == len(result.pushes) == 3
    assert "µm" in top.get_ylabel() and "1/µm" in bottom.get_ylabel() and "arc length" in bottom.get_xlabel()
    moved = top.lines[0].get_ydata()
    push = result.pushes[0]
    assert np.allclose(moved, np.hypot(*(push.final - push.start).T))


def test_exaggeration_is_off_by_default_and_labelled_when_on() -> None:
    result = run_scene(load_scene(SCENES / "fig3c.json"), engine="plain")
    plain = shape_figure(result).axes[0]
    assert plain.get_aspect() == 1.0 and "exaggeration" not in plain.get_ylabel()
    stretched = shape_figure(result, exaggeration=4).axes[0]
    assert stretched.get_aspect() == 4.0 and "vertical exaggeration ×4" in stretched.get_ylabel()


def test_scene_labels_say_micrometres() -> None:
    assert units_in_words("point a moved 10 um up") == "point a moved 10 µm up"
    assert units_in_words("10um, drum, um") == "10µm, drum, µm"


@pytest.mark.slow  # a fresh interpreter loading matplotlib
def test_shape_figures_folder_that_cannot_be_made_is_one_line(tmp_path: Path) -> None:
    import subprocess
    import sys

    from tests.conftest import ROOT

    a_file = tmp_path / "file"
    a_file.write_text("x")
    cmd = [sys.executable, "-m", "headless.reports.shape_figures", str(a_file / "img")]
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert done.stderr.count("\n") == 1 and done.stderr.startswith(f"error: {a_file / 'img'}: cannot make")


def test_readme_pictures_use_the_shipped_scenes_which_name_the_default_reading() -> None:
    """Every README picture shows the default reading because the shipped scenes name it: no
    picture command replaces a scene's reading (a stale override would hide a scene gone astray)."""
    import inspect

    from headless.reports import readme_figures
    from sandbox import readme_image
    from sim_core.files import SCENES_DIR, load_scene
    from sim_core.model import ModelParams

    assert {load_scene(p).params.reading for p in SCENES_DIR.glob("*.json")} == {ModelParams().reading}
    for module in (readme_figures, readme_image):
        assert "with_changes(reading" not in inspect.getsource(module), module.__name__


def test_readme_pictures_folder_that_cannot_be_made_is_one_line(tmp_path: Path) -> None:
    from headless.reports import readme_figures

    a_file = tmp_path / "file"
    a_file.write_text("x")
    assert readme_figures.main([str(a_file / "img")]) == 2


def test_readme_pictures_a_failing_step_is_one_line_and_exit_2(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from headless.reports import readme_figures, shape_figures

    monkeypatch.setattr(readme_figures, "readme_figures", lambda out: [])
    monkeypatch.setattr(shape_figures, "pku_figure", lambda out: [])
    bad = (("trace", "missing.mp4", "--um-per-px", "0.5", "--out", "traced.json"),)
    monkeypatch.setattr(readme_figures, "WORKED_EXAMPLE", bad)
    assert readme_figures.main([str(tmp_path / "img")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "trace missing.mp4" in err and "failed with exit 2" in err, err
