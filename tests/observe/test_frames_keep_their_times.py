"""Frame times (issue 22): a folder's file numbers and a video's own timestamps, never the frame's place."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

import main
from observe import synth
from observe.video import gap_warning, open_video, video_times
from observe.video_times import find_gaps, parse_framecrc
from sim_core.files.track_csv import read_track

SHAPE = (200, 240)
LOOK = synth.Look(debris=4, scale_bar_um=20)


def test_framecrc_times_sorted_into_presentation_order() -> None:
    # Packets in decoding order (B-frames: pts 0, 4096, 2048, ...) at a time base of 1/10240 s.
    text = "#tb 0: 1/10240\n0, -4096, 0, 2048, 10, 0x0\n0, -2048, 4096, 2048, 9, 0x0\n"
    text += "0, 0, 2048, 2048, 9, 0x0\n0, 2048, 10240, 2048, 9, 0x0\n"
    assert parse_framecrc(text).tolist() == [0.0, 0.2, 0.4, 1.0]
    with pytest.raises(RuntimeError, match="without a timestamp"):
        parse_framecrc("#tb 0: 1/10\n0, 0, NOPTS, 1, 1, 0x0\n")
    with pytest.raises(RuntimeError, match="no video packets"):
        parse_framecrc("#tb 0: 1/10\n")


def test_a_gap_is_over_one_and_a_half_intervals() -> None:
    assert not find_gaps(np.array([0.0, 0.1, 0.25]), 0.1)  # 0.15 s: exactly 1.5 intervals, no gap
    gaps = find_gaps(np.array([0.0, 0.1, 0.2501, 0.65]), 0.1)
    assert gaps.after == [1, 2] and gaps.lost == [1, 3]  # 1.5 intervals + (1 missing), then 4 (3 missing)


def folder_of_frames(tmp: Path, drop: set[int]) -> tuple[Path, np.ndarray]:
    lines, ends = synth.bending_filament(20)
    frames = synth.render_video(SHAPE, [[ln] for ln in lines], LOOK)
    folder = tmp / "frames"
    folder.mkdir()
    for k, f in enumerate(frames):
        if k not in drop:
            synth.write_png(folder / f"frame_{k:03d}.png", f)
    return folder, ends


@pytest.mark.slow  # writes and reads a generated video
def test_a_missing_file_keeps_later_frames_at_their_true_time(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    folder, _ = folder_of_frames(tmp_path, {15})
    video = open_video(folder)
    times = video_times(video, 10.0)
    # 19 files: 0..14 at k / 10 s, then frame_016 at 1.6 s (not 1.5), ... frame_019 at 1.9 s.
    assert times.tolist() == pytest.approx([k / 10 for k in [*range(15), 16, 17, 18, 19]])
    line = gap_warning(video, times, 10.0)
    assert line is not None and "\n" not in line
    assert (
        "1 frame missing in 1 gap (first between frame_014.png at 1.4 s and frame_016.png at 1.6 s)" in line
    )
    # The whole command: the track's times are the files' times, and the gap is warned once.
    scene = tmp_path / "scene.json"
    assert main.main(["trace", str(folder / "frame_000.png"), "--um-per-px", "0.5", "--out", str(scene)]) == 0
    capsys.readouterr()
    end = "75,50"  # frame 0's end (150, 100) px in um: (150 * 0.5, (199 - 100) * 0.5) = (75, 49.5)
    out = tmp_path / "t.csv"
    argv = ["track", str(folder), "--scene", str(scene), "--point", end, "--fps", "10", "--out", str(out)]
    assert main.main(argv) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("warning: ") and "frame_016.png at 1.6 s" in err[0]
    assert read_track(out).time_s == pytest.approx(tuple(times.tolist()))


@pytest.mark.slow  # writes and reads a generated video
def test_no_gap_no_warning(tmp_path: Path) -> None:
    folder, _ = folder_of_frames(tmp_path, set())
    video = open_video(folder)
    assert gap_warning(video, video_times(video, 10.0), 10.0) is None


@pytest.fixture(scope="module")
def gappy_mp4(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """An MP4 at 10 fps whose frames from the 10th on are 0.5 s later (a pause in the camera's
    clock): pts k / 10 s for k < 10, k / 10 + 0.5 s after."""
    import imageio_ffmpeg

    tmp = tmp_path_factory.mktemp("pts")
    lines, _ = synth.bending_filament(20)
    synth.write_mp4(tmp / "even.mp4", synth.render_video(SHAPE, [[ln] for ln in lines], LOOK), fps=10)
    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-y", "-i", str(tmp / "even.mp4")]
    cmd += ["-vf", r"setpts=if(gte(N\,10)\,PTS+0.5/TB\,PTS)", "-fps_mode", "passthrough"]
    cmd += ["-c:v", "libx264", "-pix_fmt", "yuv420p", str(tmp / "gappy.mp4")]
    subprocess.run(cmd, check=True)
    return tmp / "gappy.mp4"


def expected_pts() -> list[float]:
    return [k / 10 + (0.5 if k >= 10 else 0.0) for k in range(20)]


@pytest.mark.slow  # writes and reads a generated video
def test_a_video_uses_its_own_timestamps(
    gappy_mp4: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    video = open_video(gappy_mp4)
    assert video.n_frames == 20  # one frame per packet: no frames repeated to fill the pause
    assert len(list(video.frames())) == 20
    assert video_times(video, None).tolist() == pytest.approx(expected_pts(), abs=1e-3)
    assert video_times(video, 10.0).tolist() == pytest.approx([k / 10 for k in range(20)])  # --fps wins
    scene = tmp_path / "scene.json"
    assert main.main(["trace", str(gappy_mp4), "--um-per-px", "0.5", "--out", str(scene)]) == 0
    out = tmp_path / "t.csv"
    assert (
        main.main(["track", str(gappy_mp4), "--scene", str(scene), "--point", "75,50", "--out", str(out)])
        == 0
    )
    assert read_track(out).time_s == pytest.approx(tuple(expected_pts()), abs=1e-3)
    err = capsys.readouterr().err
    assert "between frame 9 at 0.9 s and frame 10 at 1.5 s" in err
