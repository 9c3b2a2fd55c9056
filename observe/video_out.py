"""Writing an MP4 through imageio-ffmpeg's own ffmpeg, quietly and checked.

imageio-ffmpeg lets ffmpeg write its messages straight onto the user's
terminal (seven lines on a full disk) and never looks at how ffmpeg ended,
so a broken file (no ``moov`` atom, or 0 bytes at an absurd frame rate)
passed for a video. Here ffmpeg's messages go to a temporary log, and when
the file is finished it is opened again and its frames counted: fewer (or
more) than were sent, or a file ffmpeg cannot read, is refused with one line
naming the file and ffmpeg's last message, so a command that exits 0 has
written the video it reports.

The frames are counted as the file's video packets (:func:`frames_in`: ffmpeg
reads the index and every packet's bytes, ``-c copy``, and decodes nothing;
x264 writes one packet per frame): 0.03 CPU s for compare's 300 frames of
640 x 480, where decoding them to count (``imageio_ffmpeg.count_frames_and_secs``)
took 0.35 CPU s.
"""

from __future__ import annotations

import contextlib
import os
import queue
import subprocess
import tempfile
import threading
from collections.abc import Iterator
from typing import IO, NoReturn

from sim_core import InputError

from .video_times import read_pts

WRITE_BEHIND_FRAMES = 8
"""Most frames waiting for ffmpeg's pipe (a frame of compare's 640 x 480 video: 1.2 MB)."""
_END = object()
"""No more frames (to the writer thread)."""


@contextlib.contextmanager
def _stderr_into(log: IO[bytes]) -> Iterator[None]:
    """Point file descriptor 2 at ``log`` for the block (a child process started in it keeps
    writing there); restore it after."""
    saved = os.dup(2)
    try:
        os.dup2(log.fileno(), 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)


def last_line(log: IO[bytes]) -> str:
    """The last non-empty line of ffmpeg's log (at most 160 characters), or ''."""
    log.flush()
    log.seek(0)
    lines = [ln.strip() for ln in log.read().decode("utf-8", "replace").splitlines() if ln.strip()]
    return lines[-1][:160] if lines else ""


class CheckedMp4:
    """An H.264 MP4 being written frame by frame: :meth:`add` each frame (bytes or a
    C-contiguous array), then :meth:`close`, which raises :class:`InputError` unless the
    file holds every frame sent. ``name`` is the file as the user knows it (``--out``)."""

    def __init__(
        self,
        path: str | os.PathLike[str],
        size: tuple[int, int],
        fps: float,
        *,
        pix_fmt_in: str,
        quality: float,
        output_params: list[str],
        name: str | None = None,
    ) -> None:
        import imageio_ffmpeg

        self.path = os.fspath(path)
        self.name = name or self.path
        self.sent = 0
        self._log = tempfile.TemporaryFile()  # noqa: SIM115 (closed by close or abandon)
        self._gen = imageio_ffmpeg.write_frames(
            self.path,
            size,
            fps=fps,
            pix_fmt_in=pix_fmt_in,
            codec="libx264",
            quality=quality,
            macro_block_size=2,
            ffmpeg_log_level="error",
            output_params=output_params,
        )
        with _stderr_into(self._log):
            self._gen.send(None)  # starts ffmpeg, which inherits the log as its stderr
        # Frames go to ffmpeg from a thread: the caller draws the next frame while the pipe
        # takes this one (ffmpeg reads a frame only as fast as x264 codes them).
        self._pending: queue.Queue[object] = queue.Queue(maxsize=WRITE_BEHIND_FRAMES)
        self._error: BaseException | None = None
        self._writer = threading.Thread(target=self._write_behind, name="mp4 writer", daemon=True)
        self._writer.start()

    def add(self, frame: object) -> None:
        """Append one frame (bytes or an array that is not changed after this call)."""
        self._raise_if_broken()
        self._pending.put(frame)
        self.sent += 1

    def _write_behind(self) -> None:
        while (frame := self._pending.get()) is not _END:
            if self._error is not None:
                continue  # ffmpeg has stopped: the frames left are dropped, so add never waits
            try:
                self._gen.send(frame)
            except BaseException as err:  # handed to the caller's thread (_raise_if_broken)
                self._error = err

    def _all_handed_over(self) -> None:
        """Wait until the writer thread has given ffmpeg every frame (or dropped them) and ended."""
        if self._writer.is_alive():
            self._pending.put(_END)
            self._writer.join()

    def _raise_if_broken(self) -> None:
        err = self._error
        if err is None:
            return
        if isinstance(err, OSError):
            self._fail("ffmpeg stopped while the frames were written")
        self.abandon()
        raise err

    def close(self) -> None:
        """Finish the file and count its frames again; refuse a file short of any."""
        self._all_handed_over()
        self._raise_if_broken()
        try:
            self._gen.close()
        except OSError:
            self._fail("ffmpeg stopped while finishing the file")
        try:
            n = frames_in(self.path)
        except (RuntimeError, OSError, subprocess.SubprocessError):
            self._fail("the file written cannot be read back as a video")
        if n != self.sent:
            self._fail(f"the file written holds {n} of the {self.sent} frames sent")
        self._log.close()

    def abandon(self) -> None:
        """Stop ffmpeg without checking (the caller is failing anyway)."""
        if self._error is None:
            self._error = InputError(self.name, "--out", "abandoned")  # the writer drops the rest
        with contextlib.suppress(Exception):
            self._all_handed_over()
        with contextlib.suppress(Exception):
            self._gen.close()
        self._log.close()

    def _fail(self, what: str) -> NoReturn:
        told = last_line(self._log)
        self.abandon()
        raise InputError(self.name, "--out", f"{what}{f' (ffmpeg: {told})' if told else ''}; nothing kept")


def frames_in(path: str) -> int:
    """How many frames the video file ``path`` holds: its first video stream's packets, counted
    without decoding (:func:`observe.video_times.read_pts`); RuntimeError if ffmpeg cannot read it."""
    return len(read_pts(path))
