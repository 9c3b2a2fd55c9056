"""Writing the session: Ctrl+S's save and the recovery file of unsaved pushes.

A file that cannot be written is said on the status line and the sandbox
carries on; nothing on screen is lost (a failed save keeps the recovery file).
"""

from __future__ import annotations

from pathlib import Path

from sim_core.files import save_scene

from .session import Session
from .state import FileState, PlaybackState, SessionState
from .status_line import StatusLine


class Saver:
    """Saves ``live.session`` to ``paths.save_path`` and keeps ``paths.recovery`` up to date."""

    def __init__(self, live: SessionState, play: PlaybackState, paths: FileState, status: StatusLine) -> None:
        self.live = live
        self.play = play
        self.paths = paths
        self.status = status

    def save(self) -> Path | None:
        """Ctrl+S: write the scene with its finished pushes (atomically); drop the recovery file.

        Returns the path, or None if the file could not be written (said on the status line).
        """
        if self.play.playback is not None:  # a save holds the whole plan
            self.play.playback.finish_all()
            self.play.playback = None
        session = self.live.session
        session.finish()
        self.live.dragging = False
        path = self.paths.save_path
        try:
            save_scene(session.recorded_scene(), path)
        except OSError as err:
            self.status.say(f"not saved: cannot write {path}: {err.strerror}")
            return None
        self.paths.recovery.unlink(missing_ok=True)
        self.paths.last_save = path
        self.status.say(f"saved {len(session.history)} push(es) to {path}")
        return path

    def write_recovery(self, session: Session) -> None:
        """Keep the recovery file equal to the recorded pushes.

        With no push recorded (all undone, or reset) the file is left as it was:
        it then holds more than the screen, never less.
        """
        recovery = self.paths.recovery
        try:
            if session.history:
                save_scene(session.recorded_scene(), recovery)
        except OSError as err:
            self.status.say(f"could not write the recovery file {recovery}: {err.strerror}")
