"""Frames decoded ahead on a thread (observe/read_ahead.py) come out as they would without it.

Bugs these catch: items reordered or dropped at the end, the producer's error lost or raised
too early (before the frames that came first), a consumer that stops early leaving the thread
(and its ffmpeg) running, or a queue that grows without bound.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from observe import synth
from observe import video as video_module
from observe.read_ahead import read_ahead
from observe.video import open_video
from sim_core.errors import InputError


class Source:
    """Numbered items; fails at ``fail_at``; counts how far it was read and if it was closed."""

    def __init__(self, n: int, fail_at: int | None = None) -> None:
        self.n, self.fail_at, self.made, self.closed = n, fail_at, 0, False

    def __iter__(self) -> Iterator[int]:
        return self._items()

    def _items(self) -> Iterator[int]:
        try:
            for k in range(self.n):
                if k == self.fail_at:
                    raise ValueError(f"broken at {k}")
                self.made += 1
                yield k
        finally:
            self.closed = True


def test_every_item_comes_out_in_order_then_the_source_is_closed() -> None:
    src = Source(100)
    assert list(read_ahead(iter(src), 3)) == list(range(100))
    assert src.closed


def test_an_error_comes_after_the_items_made_before_it() -> None:
    src = Source(10, fail_at=4)
    got = []
    with pytest.raises(ValueError, match="broken at 4"):
        for k in read_ahead(iter(src), 8):
            got.append(k)
    assert got == [0, 1, 2, 3]


def test_stopping_early_stops_the_thread_and_closes_the_source() -> None:
    src = Source(1_000_000)
    ahead = read_ahead(iter(src), 4)
    assert next(ahead) == 0
    ahead.close()
    assert src.closed
    # Never more than the queue's depth beyond what was taken (1 out, 4 queued, 1 being offered).
    assert src.made <= 1 + 4 + 1
    assert not any(t.name == "read ahead" for t in threading.enumerate())


@pytest.mark.slow  # four ffmpeg runs
def test_a_video_read_ahead_equals_its_frames_one_by_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # 12 frames, 4 read ahead: the queue fills and drains; each frame equals the one frame()
    # decodes alone (a fresh ffmpeg each time), the last one included.
    monkeypatch.setattr(video_module, "READ_AHEAD_FRAMES", 4)
    line = np.array([[10.0, 30.0], [70.0, 30.0]])
    frames = [synth.render((60, 80), [line + np.array([k, 0.0])], synth.Look(), 0.5, k) for k in range(12)]
    synth.write_mp4(tmp_path / "v.mp4", frames, 10.0)
    video = open_video(tmp_path / "v.mp4")
    got = list(video.frames())
    assert [k for k, _ in got] == list(range(12))
    for k in (0, 5, 11):
        np.testing.assert_array_equal(got[k][1], video.frame(k))


@pytest.mark.slow  # two ffmpeg runs
def test_a_truncated_video_still_fails_in_one_line(tmp_path: Path) -> None:
    frames = [synth.render((60, 80), [], synth.Look(), 0.5, k) for k in range(20)]
    synth.write_mp4(tmp_path / "v.mp4", frames, 10.0)
    video = open_video(tmp_path / "v.mp4")
    data = (tmp_path / "v.mp4").read_bytes()
    (tmp_path / "v.mp4").write_bytes(data[: len(data) // 3])
    with pytest.raises(InputError, match="cannot decode the video"):
        list(video.frames())
