"""Open and save-as through pygame_gui's file dialog, and the list of recent files.

``Ctrl+O`` opens any scene or session file, ``Ctrl+Shift+S`` saves the
session where the user picks; both put the file at the top of the recent
files (kept in the sandbox's state file, at most :data:`MAX_RECENT`), which
the scene picker lists first.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pygame
import pygame_gui
from pygame_gui.windows import UIFileDialog

from . import files
from .state import FileState, Window

MAX_RECENT = 8


def read_recent(state_file: Path) -> list[str]:
    """The recent files (newest first) remembered in ``state_file``."""
    recent = files.read_state(state_file).get("recent", [])
    return [str(p) for p in recent if isinstance(p, str)][:MAX_RECENT] if isinstance(recent, list) else []


def remember(state_file: Path, path: Path) -> list[str]:
    """Put ``path`` first in the recent files; return the new list."""
    text = str(path.resolve())
    recent = [text, *(p for p in read_recent(state_file) if p != text)][:MAX_RECENT]
    files.write_state(state_file, {**files.read_state(state_file), "recent": recent})
    return recent


class FileDialogs:
    """At most one file dialog at a time; ``on_pick(kind, path)`` gets the chosen file."""

    def __init__(self, window: Window, paths: FileState, on_pick: Callable[[str, Path], None]) -> None:
        self.window = window
        self.paths = paths
        self.on_pick = on_pick
        self.dialog: UIFileDialog | None = None
        self.kind = ""

    def ask(self, kind: str) -> None:
        """Open the dialog for ``"open"`` (an existing .json) or ``"save_as"``."""
        if self.dialog is not None:
            self.dialog.kill()
        w, h = self.window.size
        rect = pygame.Rect(0, 0, min(560, w - 40), min(460, h - 40))
        rect.center = (w // 2, h // 2)
        start = self.paths.save_path if kind == "save_as" else self.paths.scene_path
        self.dialog = UIFileDialog(
            rect,
            self.window.manager,
            window_title="Open a scene or session" if kind == "open" else "Save the session as",
            initial_file_path=str(start.resolve()),
            allow_existing_files_only=kind == "open",
            always_on_top=True,
        )
        self.kind = kind

    def handle(self, event: pygame.event.Event) -> bool:
        """The dialog's events: a picked path or a closed window. True if it was the dialog's."""
        if self.dialog is None or getattr(event, "ui_element", None) is not self.dialog:
            return False
        if event.type == pygame_gui.UI_FILE_DIALOG_PATH_PICKED:
            self.dialog = None
            self.on_pick(self.kind, Path(event.text))
            return True
        if event.type == pygame_gui.UI_WINDOW_CLOSE:
            self.dialog = None
            return True
        return False
