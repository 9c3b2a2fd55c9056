"""A command that exits 0 has written the video it reports (issue 20).

``synth`` printed ``wrote ...: 26 frames`` and exited 0 over a video with no
``moov`` atom on a full disk (ffmpeg's seven error lines on the terminal), and
wrote a 0-byte file at ``--fps=1e-308``. Each video is now read back and its
frames counted; ffmpeg's messages never reach the terminal.
"""

from __future__ import annotations

import stat
import sys
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

import main
from observe import synth
from tests.conftest import SCENES

FIG3B = SCENES / "fig3b.json"

# A stand-in for ffmpeg on a disk that fills up: it swallows the frames, writes half a
# header and seven lines of complaint, and exits 1, as ffmpeg did. Reading (a counting
# run, "-f null") goes to the real ffmpeg.
FULL_DISK_FFMPEG = """#!{python}
import subprocess, sys
args = sys.argv[1:]
if "null" in args:
    sys.exit(subprocess.call([{real!r}, *args]))
sys.stdin.buffer.read()
with open(args[-1], "wb") as fh:
    fh.write(b"\\x00\\x00\\x00\\x20ftypisom")
for k in range(6):
    sys.stderr.write(f"[mp4 @ 0x55] write error {{k}}\\n")
sys.stderr.write("av_interleaved_write_frame(): No space left on device\\n")
sys.exit(1)
"""


@pytest.fixture
def full_disk_ffmpeg(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    fake = tmp_path / "ffmpeg"
    real = imageio_ffmpeg.get_ffmpeg_exe()
    fake.write_text(FULL_DISK_FFMPEG.format(python=sys.executable, real=real))
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setattr(imageio_ffmpeg._io, "get_ffmpeg_exe", lambda: str(fake))


def test_synth_on_a_full_disk_refuses_in_one_line_and_keeps_the_old_video(
    tmp_path: Path, capfd: pytest.CaptureFixture[str], full_disk_ffmpeg: None
) -> None:
    out = tmp_path / "v.mp4"
    out.write_bytes(b"the earlier video")
    assert main.main(["synth", str(FIG3B), "--out", str(out)]) == 2
    err = capfd.readouterr().err  # ffmpeg's own lines would land on the file descriptor
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"error: {out}: --out: "), lines[0]
    assert "No space left on device" in lines[0] and "wrote" not in err
    assert out.read_bytes() == b"the earlier video"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ffmpeg", "v.mp4"]


def test_synth_at_a_frame_rate_ffmpeg_cannot_write_is_refused(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    # 1e-308 fps once wrote a 0-byte file with exit 0; the option table now refuses it while
    # the command line is read (the write-time check is pinned by the two tests around this).
    out = tmp_path / "v.mp4"
    assert main.main(["synth", str(FIG3B), "--out", str(out), "--fps=1e-308"]) == 2
    lines = capfd.readouterr().err.splitlines()
    expected = "expected a number >= 0.001 and <= 10000 (frames per s), got 1e-308"
    assert lines == [f"error: command line: --fps: {expected}"]
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_a_video_short_of_one_frame_is_refused(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # The edge: the count read back is one less than the frames sent.
    from observe import video_out
    from sim_core import InputError

    real = video_out.frames_in
    monkeypatch.setattr(video_out, "frames_in", lambda p: real(p) - 1)
    frames = [np.full((16, 16), 40 * k, np.uint8) for k in range(4)]
    with pytest.raises(InputError, match=r"holds 3 of the 4 frames sent; nothing kept"):
        synth.write_mp4(tmp_path / "v.mp4", frames, 10.0)
    assert list(tmp_path.iterdir()) == []
    monkeypatch.setattr(video_out, "frames_in", real)
    synth.write_mp4(tmp_path / "v.mp4", frames, 10.0)
    # The packet count agrees with a count of the decoded frames.
    written = str(tmp_path / "v.mp4")
    assert imageio_ffmpeg.count_frames_and_secs(written)[0] == real(written) == 4


def test_a_file_cut_short_after_writing_is_refused(tmp_path: Path) -> None:
    # The packets are counted from the file itself: a file whose end (and so its index) is lost
    # cannot be read back, and that is said in one line.
    from observe import video_out

    good = tmp_path / "good.mp4"
    synth.write_mp4(good, [np.full((16, 16), 40 * k, np.uint8) for k in range(4)], 10.0)
    cut = tmp_path / "cut.mp4"
    cut.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(RuntimeError):
        video_out.frames_in(str(cut))
    assert video_out.frames_in(str(good)) == 4


# A stand-in for an ffmpeg that dies part way through the frames (killed, or out of memory):
# it takes a few frames' bytes, says why on stderr and exits 1.
DYING_FFMPEG = """#!{python}
import sys
sys.stdin.buffer.read(3 * 64 * 64)
sys.stderr.write("Conversion failed!\\n")
sys.exit(1)
"""


def test_ffmpeg_dying_mid_video_is_refused_in_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The frames go to ffmpeg from a writer thread: its broken pipe must still reach the caller,
    # at a later add or at close, as the one-line refusal naming the file, and nothing kept.
    from observe.video_out import CheckedMp4
    from sim_core import InputError

    fake = tmp_path / "ffmpeg"
    fake.write_text(DYING_FFMPEG.format(python=sys.executable))
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setattr(imageio_ffmpeg._io, "get_ffmpeg_exe", lambda: str(fake))
    mp4 = CheckedMp4(tmp_path / "v.mp4", (64, 64), 10.0, pix_fmt_in="gray", quality=5, output_params=[])
    frame = np.zeros((64, 64), np.uint8)
    with pytest.raises(InputError, match=r"ffmpeg stopped while the frames were written.*nothing kept"):
        for _ in range(200):
            mp4.add(frame)
        mp4.close()
    assert 3 <= mp4.sent <= 200
