"""The sandbox's one confirmation dialog: ask a question, run the answer's callback.

Only one dialog is open at a time (``state.dialog``); asking again replaces
it. While it is open, keys and presses in the view are ignored
(:mod:`sandbox.events`).
"""

from __future__ import annotations

from collections.abc import Callable

import pygame
from pygame_gui.windows import UIConfirmationDialog

from .state import AppState


class Dialogs:
    """Opens the confirmation dialog and carries out the user's answer."""

    def __init__(self, state: AppState) -> None:
        self.state = state
        self._on_yes: Callable[[], None] | None = None

    def ask(
        self, question: str, on_yes: Callable[[], None], *, title: str = "Confirm", ok: str = "OK"
    ) -> None:
        """Show a confirmation dialog; ``on_yes`` runs if the user confirms."""
        s = self.state
        if s.dialog is not None:
            s.dialog.kill()
        w, h = s.options.size
        s.dialog = UIConfirmationDialog(
            pygame.Rect(w // 2 - 220, h // 2 - 120, 440, 240),
            question,
            s.manager,
            window_title=title,
            action_short_name=ok,
        )
        self._on_yes = on_yes

    def confirm(self) -> None:
        """Accept the open dialog (as its OK button does)."""
        if self.state.dialog is not None:
            self.state.dialog.kill()
            self.confirmed()

    def confirmed(self) -> None:
        """The dialog's OK button was pressed (pygame_gui has closed it): run the answer."""
        self.state.dialog = None
        callback, self._on_yes = self._on_yes, None
        if callback is not None:
            callback()

    def closed(self) -> None:
        """The dialog was closed without OK: nothing changes, the panel shows what is in force."""
        s = self.state
        s.dialog = None
        self._on_yes = None
        s.panel.show_params(s.session.params)
