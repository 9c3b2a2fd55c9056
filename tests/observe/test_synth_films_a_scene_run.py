"""``main.py synth``: a scene's run filmed as a generated video the other commands can read."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import main
from observe.video import open_video
from sim_core.files.scene import load_scene, save_scene, scene_from_dict
from sim_core.studies.metrics import shape_distance
from tests.builders import scene_dict


def test_filmed_run_traces_back_to_the_scene(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = scene_dict(
        [{"polyline_um": [[20, 20], [80, 20]]}],
        [{"stress": [{"index": 12, "path_um": [[80, 30]]}]}],
        model={"reading": "follow"},  # the frame count worked out below is follow's
    )
    scene = tmp_path / "s.json"
    save_scene(scene_from_dict(data, str(scene)), scene)
    video = tmp_path / "v.tif"
    assert main.main(["synth", str(scene), "--out", str(video), "--hold-s", "0.3", "--bits", "16"]) == 0
    v = open_video(video)
    # 10 um at 25 um/s is 4 steps of 0.1 s, then 0.3 s held: frames at 0, 0.1, ..., 0.7 s
    assert (v.n_frames, v.fps, v.um_per_px) == (8, pytest.approx(10.0), 0.5)
    out = tmp_path / "t.json"
    assert main.main(["trace", str(video), "--out", str(out)]) == 0  # scale from the TIFF tags
    traced = np.asarray(load_scene(out).robots[0].polyline_um)
    assert shape_distance(traced, np.array([[20.0, 20.0], [80.0, 20.0]]), 60.0).mean_um < 0.25


def test_bad_set(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scene = Path(__file__).resolve().parents[2] / "assets" / "scenes" / "fig2a.json"
    out = tmp_path / "v.mp4"
    assert main.main(["synth", str(scene), "--out", str(out), "--set", "nope=1"]) == 2
    assert main.main(["synth", str(scene), "--out", str(out), "--set", "alpha=x"]) == 2
    assert not out.exists()
    assert "--set" in capsys.readouterr().err
