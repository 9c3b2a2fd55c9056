"""Bad videos for track and compare: one-line message naming the file, exit 2, nothing written."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import main
from observe import synth
from observe.pixels import PixelMap
from sim_core.files.scene import save_scene, scene_from_dict
from tests.builders import scene_dict

S = 0.5
SHAPE = (128, 192)
LINE_UM = [[20.0, 30.0], [70.0, 30.0]]


@pytest.fixture
def scene(tmp_path: Path) -> Path:
    data = scene_dict(
        [{"polyline_um": LINE_UM}],
        [{"stress": [{"index": 10, "path_um": [[70, 35]]}]}],
        image={"path": "x.png", "um_per_px": S},
    )
    path = tmp_path / "scene.json"
    save_scene(scene_from_dict(data, str(path)), path)
    return path


def frame(blank: bool = False) -> np.ndarray:
    line = PixelMap(S, SHAPE[0]).to_px(np.asarray(LINE_UM))
    return synth.render(SHAPE, [] if blank else [line], synth.Look(debris=0, scale_bar_um=0), S)


def fail(
    capsys: pytest.CaptureFixture[str], command: str, video: Path, scene: Path, out: Path, *extra: str
) -> str:
    argv = [command, str(video), "--scene", str(scene), "--out", str(out), "--fps", "10", *extra]
    if command == "track":
        argv += ["--point", "70,30"]
    assert main.main(argv) == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: {video}") and "\n" not in err
    return err


@pytest.mark.parametrize("command", ["track", "compare"])
def test_truncated_and_empty_videos(
    command: str, tmp_path: Path, scene: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    synth.write_mp4(tmp_path / "ok.mp4", [frame()] * 10, fps=10)
    data = (tmp_path / "ok.mp4").read_bytes()
    (tmp_path / "cut.mp4").write_bytes(data[: len(data) // 3])
    (tmp_path / "empty.mp4").write_bytes(b"")
    out = tmp_path / ("out.csv" if command == "track" else "out")
    assert "cannot decode the video" in fail(capsys, command, tmp_path / "cut.mp4", scene, out)
    assert "empty file" in fail(capsys, command, tmp_path / "empty.mp4", scene, out)


def test_compare_fails_late_and_leaves_nothing(
    tmp_path: Path, scene: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # A folder of frames whose 8th is cut short: found only while the MP4 is being written.
    folder = tmp_path / "frames"
    folder.mkdir()
    for k in range(12):
        synth.write_png(folder / f"f{k:03d}.png", frame())
    data = (folder / "f007.png").read_bytes()
    (folder / "f007.png").write_bytes(data[:200])
    out = tmp_path / "out"
    msg = fail(capsys, "compare", folder, scene, out)
    assert f"{folder / 'f007.png'}: cannot decode the image" in msg
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no staging left


def test_compare_frame_without_filament(
    tmp_path: Path, scene: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    frames = [frame()] * 5 + [frame(blank=True)] + [frame()] * 6
    synth.write_tiff_stack(tmp_path / "v.tif", np.stack(frames), S, 10)
    msg = fail(capsys, "compare", tmp_path / "v.tif", scene, tmp_path / "out")
    assert "frame 5: no filament found" in msg
