"""``track``: the stress point of a generated video against its known path."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import main
from observe import synth
from observe.images import to_grey
from observe.track import track_point
from sim_core.files.csv_shapes import read_shapes
from sim_core.files.scene import load_scene
from sim_core.files.track_csv import read_track
from sim_core.studies.metrics import shape_distance

SHAPE = (200, 240)
S = 0.5  # um per px
LOOK = synth.Look(debris=4, scale_bar_um=20)


def rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(((a - b) ** 2).sum(axis=1).mean()))


@pytest.mark.slow  # tracks a whole generated video
def test_robot_end_followed_within_0_3_px() -> None:
    lines, ends = synth.bending_filament(40)
    frames = [
        (k, to_grey(f, "x")[0]) for k, f in enumerate(synth.render_video(SHAPE, [[ln] for ln in lines], LOOK))
    ]
    result = track_point(frames, tuple(ends[0]), end=True)
    assert result.lost_at is None and len(result.frames) == 40
    assert rms(result.xy_px, ends) < 0.3


def test_a_bead_followed_by_template_alone() -> None:
    # A marker (a 6 px rod, no robot end) moving on a circle: the template does it all.
    k = np.arange(30)
    path = np.column_stack((120 + 30 * np.cos(k / 10), 100 + 30 * np.sin(k / 10)))
    bead = synth.Look(debris=0, scale_bar_um=0)
    frames = [
        (
            i,
            to_grey(
                synth.render(
                    SHAPE, [np.array([p - np.array([3.0, 0.0]), p + np.array([3.0, 0.0])])], bead, S, i
                ),
                "x",
            )[0],
        )
        for i, p in enumerate(path)
    ]
    result = track_point(frames, tuple(path[0] + (0.25, 0)))
    assert rms(result.xy_px, path + np.array([0.25, 0])) < 0.3


@pytest.fixture(scope="module")
def video(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path, np.ndarray]:
    tmp = tmp_path_factory.mktemp("track")
    lines, ends = synth.bending_filament(30)
    frames = synth.render_video(SHAPE, [[ln] for ln in lines], LOOK)
    synth.write_tiff_stack(tmp / "v.tif", np.stack(frames), S, fps=10)
    synth.write_mp4(tmp / "v.mp4", frames, fps=10)
    scene = tmp / "scene.json"
    assert main.main(["trace", str(tmp / "v.tif"), "--out", str(scene)]) == 0
    return tmp, scene, ends


def end_um(scene: Path) -> str:
    poly = np.asarray(load_scene(scene).robots[0].polyline_um)
    end = max(poly[0], poly[-1], key=lambda p: p[0])  # the free end is the right one
    return f"{end[0]},{end[1]}"


@pytest.mark.parametrize("name", ["v.tif", "v.mp4"])
def test_cli_writes_a_track_import_track_reads(video: tuple[Path, Path, np.ndarray], name: str) -> None:
    tmp, scene, ends = video
    out = tmp / f"{name}.csv"
    assert (
        main.main(
            ["track", str(tmp / name), "--scene", str(scene), "--point", end_um(scene), "--out", str(out)]
        )
        == 0
    )
    track = read_track(out)
    assert track.time_s == pytest.approx(tuple(k / 10 for k in range(30)))
    got = np.asarray(track.xy_um)
    truth = np.column_stack((ends[:, 0] * S, (SHAPE[0] - 1 - ends[:, 1]) * S))  # the documented map
    assert rms(got, truth) < 0.3 * S
    new = tmp / f"{name}-scene.json"
    assert main.main(["import-track", str(out), "--scene", str(scene), "--out", str(new)]) == 0
    assert len(load_scene(new).pushes) == 1


def test_shapes_every_k_for_fit(video: tuple[Path, Path, np.ndarray]) -> None:
    tmp, scene, _ = video
    out = tmp / "t.csv"
    args = ["track", str(tmp / "v.tif"), "--scene", str(scene), "--point", end_um(scene), "--out", str(out)]
    assert main.main([*args, "--shapes-every", "10"]) == 0
    files = sorted(p.name for p in (tmp / "t-shapes").iterdir())
    assert files == [".mfcr-outputs.json", "frame-00000.csv", "frame-00010.csv", "frame-00020.csv"]
    lines, _ = synth.bending_filament(30)
    shape = read_shapes(tmp / "t-shapes" / "frame-00020.csv")["robot"]
    truth = np.column_stack((lines[20][:, 0] * S, (SHAPE[0] - 1 - lines[20][:, 1]) * S))
    assert shape_distance(shape, truth, 1.0).mean_um < 0.5 * S


def bad(capsys: pytest.CaptureFixture[str], out: Path, *argv: str) -> str:
    assert main.main(["track", *argv, "--out", str(out)]) == 2
    assert not out.exists()
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err
    return err


def test_bad_points_and_lost_tracks(
    video: tuple[Path, Path, np.ndarray], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    tmp, scene, _ = video
    out = tmp_path / "t.csv"
    base = [str(tmp / "v.tif"), "--scene", str(scene)]
    assert "outside the 240 x 200 px image" in bad(capsys, out, *base, "--point", "500,10")
    assert "from the nearest robot ('robot')" in bad(capsys, out, *base, "--point", "10,10")
    # A video that shows the robot only for 5 frames, then a blank field: lost at frame 5 (t = 0.5 s).
    lines, _ = synth.bending_filament(10)
    frames = synth.render_video(SHAPE, [[ln] for ln in lines[:5]] + [[]] * 5, LOOK)
    synth.write_tiff_stack(tmp_path / "gone.tif", np.stack(frames), S, fps=10)
    args = [str(tmp_path / "gone.tif"), "--scene", str(scene), "--point", end_um(scene)]
    msg = bad(capsys, out, *args)
    assert "lost the point at frame 5 (t = 0.5 s)" in msg and "nothing written" in msg
    assert main.main(["track", *args, "--out", str(out), "--keep-partial"]) == 1
    assert len(read_track(out).time_s) == 5
    assert "warning: " in capsys.readouterr().err
    out.unlink()
    # No scale anywhere: an MP4 has no tags, and a scene without an image record.
    plain = tmp_path / "plain.json"
    plain.write_text('{"format": "mfcr-scene", "version": 1, "robots": [{"polyline_um": [[0, 0], [50, 0]]}]}')
    assert "no scale" in bad(capsys, out, str(tmp / "v.mp4"), "--scene", str(plain), "--point", "50,0")


def test_an_end_that_turns_a_right_angle() -> None:
    # A straight filament swinging about its base by 80 degrees in 20 frames (4 degrees a
    # frame): the matched patch lands beside the turned end, the local trace puts it back.
    base, length = np.array([60.0, 170.0]), 120.0
    angles = np.radians(np.linspace(0.0, 80.0, 21))
    tips = base + length * np.column_stack((np.cos(angles), -np.sin(angles)))
    frames = [
        (k, to_grey(synth.render(SHAPE, [np.array([base, tip])], LOOK, S, k), "x")[0])
        for k, tip in enumerate(tips)
    ]
    result = track_point(frames, tuple(tips[0]), end=True)
    assert result.lost_at is None
    assert rms(result.xy_px, tips) < 0.3
