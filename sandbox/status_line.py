"""The sandbox's message line: the one sentence under the view that says what just happened.

Every part that reports something is given the app's :class:`StatusLine`
and calls :meth:`StatusLine.say`; the HUD reads :attr:`StatusLine.text`.
"""

from __future__ import annotations


class StatusLine:
    """The last message shown on the status line ("" for none)."""

    def __init__(self) -> None:
        self.text = ""

    def say(self, text: str) -> None:
        """Show ``text`` from now on (it replaces the message before)."""
        self.text = text

    def clear(self) -> None:
        self.text = ""
