"""A one-line progress display on stderr for long batch runs.

Shown only when the stream is a terminal, so logs, pipes and CI output stay
clean. Wall-clock time here is for the display only; it never drives the
model (a fixed time step does).
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

REDRAW_S = 0.2


class Progress:
    """Rewrites one status line (``\\r``) at most every :data:`REDRAW_S` seconds.

    ``enabled=None`` means "if the stream is a terminal".
    """

    def __init__(self, stream: TextIO | None = None, enabled: bool | None = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            isatty = getattr(self.stream, "isatty", None)
            enabled = bool(isatty and isatty())
        self.enabled = enabled
        self.t0 = time.monotonic()
        self._last = -1.0
        self._width = 0

    def update(self, text: str, *, force: bool = False) -> None:
        """Show ``text`` (elapsed time appended), throttled unless ``force``."""
        if not self.enabled:
            return
        now = time.monotonic()
        if not force and now - self._last < REDRAW_S:
            return
        self._last = now
        line = f"{text}, {now - self.t0:.1f} s"
        pad = max(0, self._width - len(line))
        self._width = len(line)
        self.stream.write("\r" + line + " " * pad)
        self.stream.flush()

    def close(self) -> None:
        """Clear the status line so following messages start on a clean line."""
        if self.enabled and self._width:
            self.stream.write("\r" + " " * self._width + "\r")
            self.stream.flush()
            self._width = 0
