"""An iterator's items made ahead on a thread, so its producer and its consumer work at once.

A video's frames come out of ffmpeg (a separate process) through a pipe that
holds less than one frame: while a command works on frame ``k``, ffmpeg would
stop after a frame or two and wait. :func:`read_ahead` runs the reading
(waiting on the pipe, which releases the GIL, and turning the bytes into an
array) on a thread that keeps up to ``depth`` items ready, so decoding and the
command's own work overlap on a machine with more than one core, and ffmpeg is
never idle while the command traces its first frame.

Items come out in order, exactly as the source made them; an exception of the
source is raised in the consumer at the item where it happened. When the
consumer stops early (closes the generator, or fails), the thread is told to
stop, the source is closed on its own thread (it ends ffmpeg) and joined.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Generator, Iterator
from typing import TypeVar

T = TypeVar("T")

_DONE = object()
"""The source has no more items."""


class _Failed:
    """The source raised ``error`` (handed to the consumer, raised there)."""

    def __init__(self, error: BaseException) -> None:
        self.error = error


def read_ahead(source: Iterator[T], depth: int) -> Generator[T, None, None]:
    """The items of ``source`` in order, up to ``depth`` (at least 1) made ahead on a thread."""
    ready: queue.Queue[object] = queue.Queue(maxsize=max(1, depth))
    stop = threading.Event()

    def offer(item: object) -> bool:
        """Put ``item`` in the queue unless told to stop first; False if told to stop."""
        while not stop.is_set():
            try:
                ready.put(item, timeout=0.05)
                return True
            except queue.Full:
                continue
        return False

    def produce() -> None:
        try:
            for item in source:
                if not offer(item):
                    break
            else:
                offer(_DONE)
        except BaseException as err:  # handed over: the consumer raises it where it reads
            offer(_Failed(err))
        finally:
            close = getattr(source, "close", None)
            if close is not None:
                close()

    thread = threading.Thread(target=produce, name="read ahead", daemon=True)
    thread.start()
    try:
        while True:
            item = ready.get()
            if item is _DONE:
                return
            if isinstance(item, _Failed):
                raise item.error
            yield item  # type: ignore[misc]
    finally:
        stop.set()
        thread.join()
