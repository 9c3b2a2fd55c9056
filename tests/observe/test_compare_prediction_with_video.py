"""``compare``: a prediction against a video of known shapes (analytic truth, not the reading)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import main
from observe import synth
from observe.pixels import PixelMap
from sim_core.files.scene import load_scene, save_scene, scene_from_dict
from sim_core.model.runner import run_scene
from tests.builders import scene_dict

S = 0.5
SHAPE = (160, 240)  # rows, cols
FPS = 10.0
LOOK = synth.Look(debris=3, scale_bar_um=20)


def scene_file(tmp: Path) -> Path:
    """A straight 80 um robot along y = 40 um whose right end is pushed 20 um up (0.8 s)."""
    data = scene_dict(
        [{"name": "robot", "polyline_um": [[20, 40], [100, 40]]}],
        [{"stress": [{"index": 16, "path_um": [[100, 60]]}]}],
        name="push",
        model={"reading": "follow"},  # the step counts worked out below are follow's
        image={"path": "v.tif", "um_per_px": S, "origin_um": [0, 0], "size_px": [SHAPE[1], SHAPE[0]]},
    )
    path = tmp / "scene.json"
    save_scene(scene_from_dict(data, str(path)), path)
    return path


def model_states(scene: Path, n_frames: int) -> list[np.ndarray]:
    """The predicted chain at each frame's time, worked out here from the run's own frames:
    frame k at k / FPS s shows model step floor(k / FPS / dt), the last state after the end."""
    result = run_scene(load_scene(scene), keep_frames=True)
    states = [result.initial, *result.pushes[0].frames]
    dt = load_scene(scene).params.dt_s
    return [states[min(len(states) - 1, int(np.floor(k / FPS / dt + 1e-9)))] for k in range(n_frames)]


def render(tmp: Path, states: list[np.ndarray], shift_px: float = 0.0, name: str = "v.tif") -> Path:
    m = PixelMap(S, SHAPE[0])
    lines = [[m.to_px(p) + np.array([0.0, shift_px])] for p in states]
    frames = synth.render_video(SHAPE, lines, LOOK, S)
    path = tmp / name
    synth.write_tiff_stack(path, np.stack(frames), S, FPS)
    return path


@pytest.fixture(scope="module")
def setup(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, list[np.ndarray]]:
    tmp = tmp_path_factory.mktemp("compare")
    scene = scene_file(tmp)
    return tmp, scene, model_states(scene, 15)


def test_video_of_the_model_itself(setup: tuple[Path, Path, list[np.ndarray]]) -> None:
    tmp, scene, states = setup
    video = render(tmp, states)
    out = tmp / "same"
    assert main.main(["compare", str(video), "--scene", str(scene), "--out", str(out)]) == 0
    rows = np.genfromtxt(out / "distance.csv", delimiter=",", names=True)
    assert len(rows) == 15
    assert rows["time_s"].tolist() == pytest.approx([k / FPS for k in range(15)])
    assert rows["step"][-1] == 8  # 20 um at 25 um/s: 8 steps of 0.1 s, then the final state
    assert rows["mean_um"].max() < 0.5 * S
    summary = json.loads((out / "compare.json").read_text())
    assert summary["mean_distance_um"] < 0.5 * S
    names = {p.name for p in out.iterdir()}
    assert {"compare.mp4", "distance.csv", "distance.png", "compare.json"} <= names
    assert "compare.gif" not in names  # the GIF only on request (--gif)
    assert {"at-0s.png", "at-0.7s.png", "at-1.4s.png"} <= names
    assert summary["video_shorter_than_pushes"] is False


def test_video_of_another_shape_reports_the_difference(setup: tuple[Path, Path, list[np.ndarray]]) -> None:
    # The video shows the prediction moved 6 px (3 um) down, rigidly: the true distance is
    # 3 um everywhere (parallel curves of a shift perpendicular to a straight robot at the start,
    # and within 10 % as it bends: worked out below from the analytic shift, not from the tracing).
    from sim_core.studies.metrics import shape_distance

    tmp, scene, states = setup
    video = render(tmp, states, shift_px=6.0, name="shifted.tif")
    out = tmp / "other"
    assert main.main(["compare", str(video), "--scene", str(scene), "--out", str(out), "--at", "0.5"]) == 0
    rows = np.genfromtxt(out / "distance.csv", delimiter=",", names=True)
    truth = [shape_distance(p, p - np.array([0.0, 6.0 * S]), 80.0).mean_um for p in states]
    assert truth[0] == pytest.approx(3.0)
    assert rows["mean_um"] == pytest.approx(truth, rel=0.10)
    assert (out / "at-0.5s.png").exists() and not (out / "at-0s.png").exists()


def bad(capsys: pytest.CaptureFixture[str], out: Path, *argv: str) -> str:
    assert main.main(["compare", *argv, "--out", str(out)]) == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err
    return err


def test_bad_inputs(
    setup: tuple[Path, Path, list[np.ndarray]], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    _, scene, states = setup
    out = tmp_path / "out"
    two = tmp_path / "two.tif"
    m = PixelMap(S, SHAPE[0])
    frames = [
        synth.render(SHAPE, [m.to_px(states[0]), np.array([[20.0, 20.0], [200.0, 30.0]])], LOOK, S)
    ] * 15
    synth.write_tiff_stack(two, np.stack(frames), S, FPS)
    msg = bad(capsys, out, str(two), "--scene", str(scene))
    assert "frame 0: 2 filaments where 1 is needed" in msg and "1: length" in msg and "2: length" in msg
    assert "--at" in bad(capsys, out, str(two), "--scene", str(scene), "--at", "9")


@pytest.mark.slow  # a whole compare run
def test_video_shorter_than_the_pushes_is_compared_over_the_overlap(
    setup: tuple[Path, Path, list[np.ndarray]], capsys: pytest.CaptureFixture[str]
) -> None:
    # 7 frames at 10 fps cover 0.7 s; the push takes 8 steps of 0.1 s = 0.8 s. The frames at
    # 0 .. 0.6 s show model steps 0 .. 6 (floor(t / 0.1)): those are compared, and said so.
    tmp, scene, states = setup
    short = render(tmp, states[:7], name="short.tif")
    out = tmp / "short"
    assert main.main(["compare", str(short), "--scene", str(scene), "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "the video (0.7 s) ends before the pushes do (0.8 s): compared over the 0.7 s both cover" in said
    assert "model steps 0..6 of 8" in said
    rows = np.genfromtxt(out / "distance.csv", delimiter=",", names=True)
    assert rows["step"].tolist() == [0, 1, 2, 3, 4, 5, 6]
    assert rows["mean_um"].max() < 0.5 * S  # the frames it has agree with the model
    summary = json.loads((out / "compare.json").read_text())
    assert summary["video_shorter_than_pushes"] is True
    assert summary["compared_until_s"] == pytest.approx(0.7)
    assert summary["model_end_s"] == pytest.approx(0.8)
    assert summary["last_model_step_compared"] == 6
    assert "compared over the 0.7 s both cover" in summary["compared"]


def test_coverage_rule_at_its_edges() -> None:
    from observe.compare import Step, coverage
    from sim_core.errors import InputError

    steps = [Step(0, n, np.zeros((2, 2))) for n in range(9)]  # 8 steps of 0.1 s: 0.8 s
    times = np.arange(8) / 10.0
    assert not coverage("v", times, 0.1, 0.0, steps, 0.1).short  # 8 frames cover 0.8 s: all of it
    short = coverage("v", times[:7], 0.1, 0.0, steps, 0.1)
    assert short.short and short.last_step == 6 and short.video_end_s == pytest.approx(0.7)
    late = coverage("v", times, 0.1, 0.1, steps, 0.1)  # the model starts 0.1 s in: ends at 0.9 s
    assert late.short and late.model_end_s == pytest.approx(0.9) and late.last_step == 6
    # A video that ends (0.8 s) exactly where the model starts has nothing in common with it.
    with pytest.raises(InputError, match=r"it ends at 0\.8 s, the model starts at 0\.8 s"):
        coverage("v", times, 0.1, 0.8, steps, 0.1)
    assert coverage("v", times, 0.1, 0.79, steps, 0.1).last_step == 0


def test_trace_every_k_frames(setup: tuple[Path, Path, list[np.ndarray]]) -> None:
    tmp, scene, states = setup
    video = render(tmp, states, name="every.tif")
    out = tmp / "every"
    assert (
        main.main(
            ["compare", str(video), "--scene", str(scene), "--out", str(out), "--trace-every", "4", "--gif"]
        )
        == 0
    )
    rows = np.genfromtxt(out / "distance.csv", delimiter=",", names=True)
    assert rows["frame"].tolist() == [0, 4, 8, 12, 14]  # every 4th and the last
    assert (out / "compare.gif").exists()  # asked for
