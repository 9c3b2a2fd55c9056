"""When each frame of a video was taken: a folder's file numbers, a video file's own timestamps, gaps.

A frame's time never comes from its place in the sequence alone, because a
frame missing from a folder (``frame_015.png`` deleted) or dropped by the
camera would shift every later frame:

- **Folder of numbered images**: the file numbered ``N`` is at
  ``(N - N0) / fps`` s, ``N0`` the first file's number; a gap in the numbers
  keeps later files at their true times.
- **Video file** (MP4/AVI/...): the presentation timestamps (pts) of its
  packets, read without decoding (``ffmpeg -c copy -f framecrc``), sorted
  and counted from the first; a variable-rate or gappy video keeps its own
  times. ``--fps`` overrides them with ``k / fps`` (the user says the file's
  clock is wrong).
- **TIFF stack, still**: ``k / fps``.

A **gap** is an interval longer than :data:`GAP_FACTOR` times the usual
one (the stated frame interval for a folder, the median interval for a
video's timestamps); the commands warn about gaps on one line.
"""

from __future__ import annotations

import subprocess
from dataclasses import dataclass

import numpy as np

GAP_FACTOR = 1.5
"""An interval longer than this many usual intervals is a gap."""


def read_pts(path: str) -> np.ndarray:
    """The presentation times (s) of the first video stream's packets of ``path``, sorted, from 0.

    Raises :class:`RuntimeError` when ffmpeg cannot read the file or states no usable times."""
    import imageio_ffmpeg

    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-nostdin", "-i", path]
    cmd += ["-map", "0:v:0", "-c", "copy", "-f", "framecrc", "-"]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600, check=False)
    if done.returncode != 0:
        raise RuntimeError(done.stderr.strip().splitlines()[-1] if done.stderr.strip() else "ffmpeg failed")
    return parse_framecrc(done.stdout)


def parse_framecrc(text: str) -> np.ndarray:
    """Sorted packet times (s, from 0) out of ffmpeg's ``framecrc`` listing of one stream.

    The listing gives the time base once (``#tb 0: NUM/DEN``), then one line
    per packet: ``stream, dts, pts, duration, size, crc``. Packets come in
    decoding order, so the pts are sorted into presentation order."""
    tb: float | None = None
    pts: list[int] = []
    for line in text.splitlines():
        if line.startswith("#tb 0:"):
            num, den = line.split(":", 1)[1].strip().split("/")
            tb = int(num) / int(den)
        elif line and not line.startswith("#"):
            fields = [f.strip() for f in line.split(",")]
            if len(fields) < 3 or fields[0] != "0":
                continue
            try:
                pts.append(int(fields[2]))
            except ValueError:
                raise RuntimeError(f"a packet without a timestamp ({fields[2]!r})") from None
    if tb is None or not pts:
        raise RuntimeError("no video packets with timestamps")
    times = np.sort(np.asarray(pts, dtype=np.int64))
    if len(np.unique(times)) != len(times):
        raise RuntimeError("two packets with the same timestamp")
    return (times - times[0]).astype(np.float64) * tb


def numbered_times(numbers: list[int], fps: float) -> np.ndarray:
    """Times (s) of files numbered ``numbers`` (ascending) at ``fps``: ``(N - N0) / fps``."""
    n = np.asarray(numbers, dtype=np.float64)
    return (n - n[0]) / fps


@dataclass(frozen=True)
class Gaps:
    """The gaps of a frame sequence: after which frames, and how many usual intervals were lost."""

    after: list[int]
    """Index of the frame before each gap."""
    lost: list[int]
    """Frames missing in each gap (the gap's length in usual intervals, minus one)."""
    interval_s: float
    """The usual interval, s."""

    def __bool__(self) -> bool:
        return bool(self.after)


def find_gaps(times: np.ndarray, interval_s: float | None = None) -> Gaps:
    """Gaps in ``times`` (s, ascending): intervals over :data:`GAP_FACTOR` x ``interval_s``
    (default: the median interval)."""
    d = np.diff(np.asarray(times, dtype=np.float64))
    if len(d) == 0:
        return Gaps([], [], interval_s or 0.0)
    usual = float(np.median(d)) if interval_s is None else interval_s
    if usual <= 0:
        return Gaps([], [], usual)
    at = np.flatnonzero(d > GAP_FACTOR * usual)
    lost = [max(1, round(float(d[i]) / usual) - 1) for i in at]
    return Gaps(at.tolist(), lost, usual)


def gap_line(where: str, gaps: Gaps, times: np.ndarray, labels: list[str] | None = None) -> str:
    """The one-line warning about ``gaps`` (labels: the frames' names, e.g. the folder's files)."""
    first = gaps.after[0]
    name = labels[first] if labels else f"frame {first}"
    after = labels[first + 1] if labels else f"frame {first + 1}"
    total = sum(gaps.lost)
    return (
        f"warning: {where}: {total} frame{'s' if total != 1 else ''} missing in {len(gaps.after)} "
        f"gap{'s' if len(gaps.after) != 1 else ''} (first between {name} at {times[first]:g} s and "
        f"{after} at {times[first + 1]:g} s); every frame keeps its own time"
    )
