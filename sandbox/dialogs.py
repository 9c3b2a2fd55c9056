"""The sandbox's one confirmation dialog: ask a question, run the answer's callback.

Only one dialog is open at a time (:attr:`Dialogs.dialog`); asking again
replaces it. While it is open, keys and presses in the view are ignored
(:mod:`sandbox.events`).
"""

from __future__ import annotations

from collections.abc import Callable

import pygame
from pygame_gui.windows import UIConfirmationDialog

from .state import SessionState, Window


class Dialogs:
    """Opens the confirmation dialog in ``window`` and carries out the user's answer."""

    def __init__(self, window: Window, live: SessionState) -> None:
        self.window = window
        self.live = live
        self.dialog: UIConfirmationDialog | None = None
        self._on_yes: Callable[[], object] | None = None

    def ask(
        self, question: str, on_yes: Callable[[], object], *, title: str = "Confirm", ok: str = "OK"
    ) -> None:
        """Show a confirmation dialog; ``on_yes`` runs if the user confirms."""
        if self.dialog is not None:
            self.dialog.kill()
        w, h = self.window.size
        self.dialog = UIConfirmationDialog(
            pygame.Rect(w // 2 - 220, h // 2 - 120, 440, 240),
            question,
            self.window.manager,
            window_title=title,
            action_short_name=ok,
        )
        self._on_yes = on_yes

    def confirm(self) -> None:
        """Accept the open dialog (as its OK button does)."""
        if self.dialog is not None:
            self.dialog.kill()
            self.confirmed()

    def confirmed(self) -> None:
        """The dialog's OK button was pressed (pygame_gui has closed it): run the answer."""
        self.dialog = None
        callback, self._on_yes = self._on_yes, None
        if callback is not None:
            callback()

    def closed(self) -> None:
        """The dialog was closed without OK: nothing changes, the panel shows what is in force."""
        self.dialog = None
        self._on_yes = None
        self.window.panel.show_params(self.live.session.params)
