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
        self._show(f"{text}, {now - self.t0:.1f} s")

    def _show(self, line: str) -> None:
        """Rewrite the status line with ``line``, blanking what a longer one left."""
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


class ProgressBar(Progress):
    """``sweep [#####-----] 512/1000 variants`` on one line, only on a terminal.

    Called as ``bar(done, total)``; redraws only when the bar grows (or at the
    end), and :meth:`close` leaves the finished bar on its own line.
    """

    WIDTH = 30

    def __init__(self, stream: TextIO | None = None, label: str = "sweep", unit: str = "variants") -> None:
        super().__init__(stream)
        self.label = label
        self.unit = unit
        self._shown = -1

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled or total <= 0:
            return
        filled = self.WIDTH * done // total
        if filled == self._shown and done != total:
            return
        self._shown = filled
        bar = "#" * filled + "-" * (self.WIDTH - filled)
        self._show(f"{self.label} [{bar}] {done}/{total} {self.unit}")

    def close(self) -> None:
        if self.enabled and self._shown >= 0:
            self.stream.write("\n")
            self.stream.flush()
