"""Reading videos frame by frame: MP4/AVI (imageio-ffmpeg), multi-page TIFF, a folder of images.

A :class:`Video` yields grey frames (float32, 0..1, see
:mod:`observe.images`) in order without holding them all in memory. Frame
``k`` is shown at ``t = k / fps`` seconds (frame 0 at t = 0); the rate is
``--fps`` when given, else the file's own (the container's frame rate for
MP4/AVI, ImageJ's ``finterval`` for a TIFF stack), else an error: see
:func:`frame_rate`. A single still image is a video of one frame.

Folder of images: every PNG/JPEG/TIFF file in it, ordered by the last number
in the name (``img_2.png`` before ``img_10.png``); all must have the same size.

Each frame's time (:func:`video_times`) is its file's number over the rate for
a folder, and the file's own timestamps for an MP4/AVI
(:mod:`observe.video_times`), so a missing frame shifts no later one.
"""

from __future__ import annotations

import itertools
import os
import re
import subprocess
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sim_core import InputError
from sim_core.files import MAX_INPUT_MB

from .images import (
    STILL_SUFFIXES,
    TIFF_SUFFIXES,
    Still,
    _short,
    check_file,
    check_frame_size,
    check_tiff_page,
    quiet_tifffile,
    read_still,
    tiff_info,
    to_grey,
)
from .video_times import find_gaps, gap_line, numbered_times, read_pts

FFMPEG_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".m4v", ".webm")
MAX_FPS = 1e7
READ_AHEAD_FRAMES = 32
"""Most frames of a video file decoded ahead of the one in use (about a second of video) ..."""
READ_AHEAD_MB = 64.0
"""... and at most this many MB of them (grey float32 frames; at least two frames)."""


@dataclass
class Video:
    """An opened video: its frame count, size, stated rate and scale.

    Attributes:
        path: the file or folder.
        kind: ``"ffmpeg"``, ``"tiff"``, ``"folder"`` or ``"still"``.
        n_frames: number of frames.
        shape: (rows, cols) of every frame.
        fps: frames per second the file states, or None.
        um_per_px: scale the file states (TIFF tags), or None.
        scale_source: where ``um_per_px`` came from.
    """

    path: str
    kind: str
    n_frames: int
    shape: tuple[int, int]
    fps: float | None = None
    um_per_px: float | None = None
    scale_source: str = "none"
    files: list[str] = field(default_factory=list)
    max_mb: float = MAX_INPUT_MB
    """The input cap (MB) each file of a folder is read under (``--max-input-mb``)."""
    numbers: list[int] = field(default_factory=list)
    """A folder's frame numbers (the last number in each file's name), ascending."""
    pts_s: np.ndarray | None = None
    """A video file's presentation times, s from its first frame (None: not stated)."""

    def frames(self, start: int = 0) -> Iterator[tuple[int, np.ndarray]]:
        """Yield ``(k, grey)`` for frames ``start``, ``start + 1``, ... in order."""
        if self.kind == "ffmpeg":
            yield from self._ffmpeg_frames(start)
        elif self.kind == "tiff":
            yield from self._tiff_frames(start)
        elif self.kind == "folder":
            for k in range(start, self.n_frames):
                yield k, self._checked(read_still(self.files[k], 0, self.max_mb).grey, self.files[k])
        else:
            if start == 0:
                yield 0, read_still(self.path).grey

    def frame(self, k: int) -> np.ndarray:
        """Frame ``k`` as grey (0..1); :class:`InputError` if there is none."""
        if not 0 <= k < self.n_frames:
            raise InputError(self.path, "--frame", f"expected a frame 0..{self.n_frames - 1}, got {k}")
        # One frame wanted: decoded without the read-ahead, which would decode frames never used.
        for _, grey in self._decoded(k) if self.kind == "ffmpeg" else self.frames(k):
            return grey
        raise InputError(self.path, "--frame", f"frame {k} could not be read (truncated video?)")

    def _checked(self, grey: np.ndarray, where: str) -> np.ndarray:
        if grey.shape != self.shape:
            raise InputError(
                where,
                "",
                f"expected a {self.shape[1]} x {self.shape[0]} px frame like the first, "
                f"got {grey.shape[1]} x {grey.shape[0]}",
            )
        return grey

    def _ffmpeg_frames(self, start: int) -> Iterator[tuple[int, np.ndarray]]:
        """The decoded frames, up to :data:`READ_AHEAD_MB` of them made ahead on a thread while
        the caller works on the one before (:mod:`observe.read_ahead`)."""
        from .read_ahead import read_ahead

        depth = int(READ_AHEAD_MB * 2**20 // (4 * self.shape[0] * self.shape[1]))
        yield from read_ahead(self._decoded(start), max(2, min(READ_AHEAD_FRAMES, depth)))

    def _decoded(self, start: int) -> Iterator[tuple[int, np.ndarray]]:
        import imageio_ffmpeg

        rows, cols = self.shape
        # passthrough: one frame out per frame in; ffmpeg's default for raw output would
        # repeat or drop frames of a variable-rate video to make a constant rate.
        gen = imageio_ffmpeg.read_frames(
            self.path, pix_fmt="gray", bpp=1, output_params=["-fps_mode", "passthrough"]
        )
        try:
            next(gen)  # the metadata
            for k, raw in enumerate(gen):
                if k >= start:
                    a = np.frombuffer(raw, dtype=np.uint8)
                    if a.size != rows * cols:
                        raise InputError(self.path, f"frame {k}", "truncated frame data")
                    grey = a.reshape(rows, cols).astype(np.float32)
                    grey *= np.float32(1 / 255)  # in place: no second 4-byte-per-pixel temporary
                    yield k, grey
        except (RuntimeError, OSError) as err:
            raise InputError(self.path, "", f"cannot decode the video: {_short(err)}") from None
        finally:
            gen.close()

    def _tiff_frames(self, start: int) -> Iterator[tuple[int, np.ndarray]]:
        import tifffile

        try:
            with quiet_tifffile(), tifffile.TiffFile(self.path) as tif:
                for k in range(start, self.n_frames):
                    check_tiff_page(self.path, tif.pages[k], f"page {k}")
                    raw = tif.pages[k].asarray()
                    grey, _ = to_grey(raw, self.path)
                    yield k, self._checked(grey, f"{self.path} page {k}")
        except InputError:
            raise
        except Exception as err:
            raise InputError(self.path, "", f"cannot decode the TIFF stack: {_short(err)}") from None


def open_video(path: str | os.PathLike[str], max_mb: float = MAX_INPUT_MB) -> Video:
    """Open a video (file or folder) and read its size and metadata; :class:`InputError` if unusable.

    Every file read is at most ``max_mb`` MB (``--max-input-mb``)."""
    where = str(path)
    p = Path(path)
    if p.is_dir():
        return _open_folder(where, max_mb)
    check_file(path, "a video (MP4/AVI, TIFF stack, folder of images) or an image", max_mb)
    suffix = p.suffix.lower()
    if suffix in FFMPEG_SUFFIXES:
        return _open_ffmpeg(where)
    if suffix in TIFF_SUFFIXES:
        n, scale = tiff_info(where)
        first = read_still(where, 0, max_mb)
        fps = 1.0 / scale.frame_interval_s if scale.frame_interval_s else None
        kind = "tiff" if n > 1 else "still"
        return Video(where, kind, n, first.grey.shape, fps, scale.um_per_px, scale.source)
    if suffix in STILL_SUFFIXES:
        first = read_still(where, 0, max_mb)
        return Video(where, "still", 1, first.grey.shape)
    raise InputError(
        where,
        "",
        f"unknown file type {suffix or '(none)'}; expected one of "
        f"{', '.join(FFMPEG_SUFFIXES + STILL_SUFFIXES)} or a folder of images",
    )


def _open_ffmpeg(where: str) -> Video:
    import imageio_ffmpeg

    try:
        gen = imageio_ffmpeg.read_frames(where, pix_fmt="gray", bpp=1)
        meta = next(gen)
        gen.close()
        cols, rows = meta.get("size", (0, 0))
        check_frame_size(where, int(cols), int(rows))  # before counting, which decodes every frame
        pts = read_pts(where)  # one line per packet, no decoding
    except (RuntimeError, OSError, StopIteration, subprocess.SubprocessError) as err:
        raise InputError(
            where, "", f"cannot decode the video (truncated or not a video?): {_short(err)}"
        ) from None
    if len(pts) <= 0 or rows <= 0:
        raise InputError(where, "", "the video holds no frames")
    fps = meta.get("fps")
    fps = float(fps) if isinstance(fps, (int, float)) and 0 < fps < MAX_FPS else None
    return Video(where, "ffmpeg", len(pts), (int(rows), int(cols)), fps, pts_s=pts)


def _frame_number(name: str) -> int | None:
    found = re.findall(r"\d+", Path(name).stem)
    return int(found[-1]) if found else None


def _open_folder(where: str, max_mb: float) -> Video:
    files = [f for f in Path(where).iterdir() if f.is_file() and f.suffix.lower() in STILL_SUFFIXES]
    if not files:
        raise InputError(where, "", "the folder holds no images (PNG, JPEG, TIFF)")
    numbered = [(_frame_number(f.name), f) for f in files]
    missing = [f.name for n, f in numbered if n is None]
    if missing:
        raise InputError(where, missing[0], "expected a frame number in every image name")
    numbered.sort(key=lambda nf: (nf[0], nf[1].name))
    for (a, fa), (b, fb) in itertools.pairwise(numbered):
        if a == b:
            raise InputError(where, "", f"{fa.name} and {fb.name} have the same frame number {a}")
    names = [str(f) for _, f in numbered]
    first: Still = read_still(names[0], 0, max_mb)
    return Video(
        where,
        "folder",
        len(names),
        first.grey.shape,
        None,
        first.um_per_px,
        first.scale_source,
        names,
        max_mb,
        [int(n) for n, _ in numbered if n is not None],
    )


def frame_rate(video: Video, fps_arg: float | None) -> float:
    """Frames per second: ``--fps`` if given, else the file's; :class:`InputError` if neither."""
    if fps_arg is not None:
        if not (0 < fps_arg < MAX_FPS):
            raise InputError("command line", "--fps", f"expected a number > 0, got {fps_arg!r}")
        return float(fps_arg)
    if video.fps is None:
        raise InputError(video.path, "", "the video states no frame rate; give --fps (frames per second)")
    return video.fps


def frame_times(n_frames: int, fps: float) -> np.ndarray:
    """Time of each frame, s: ``k / fps``."""
    return np.arange(n_frames, dtype=np.float64) / fps


def video_times(video: Video, fps_arg: float | None) -> np.ndarray:
    """Time of each frame, s (see :mod:`observe.video_times`): a video file's own timestamps
    unless ``--fps`` is given, a folder's file numbers over the rate, else ``k / fps``."""
    fps = frame_rate(video, fps_arg) if fps_arg is not None or video.pts_s is None else None
    if fps is None and video.pts_s is not None:
        return np.asarray(video.pts_s, dtype=np.float64)
    assert fps is not None
    if video.kind == "folder" and len(video.numbers) == video.n_frames:
        return numbered_times(video.numbers, fps)
    return frame_times(video.n_frames, fps)


def gap_warning(video: Video, times: np.ndarray, fps_arg: float | None) -> str | None:
    """One line about the gaps in the frames' times (None if there are none)."""
    own_clock = video.pts_s is not None and fps_arg is None
    interval = None if own_clock or len(times) < 2 else 1.0 / frame_rate(video, fps_arg)
    gaps = find_gaps(times, interval)
    if not gaps:
        return None
    labels = [Path(f).name for f in video.files] if video.kind == "folder" else None
    return gap_line(video.path, gaps, times, labels)
