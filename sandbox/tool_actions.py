"""The handlers of the inspecting tools' rows of :data:`sandbox.controls.TABLE`.

A mixin of :class:`sandbox.actions.Actions` (whose :attr:`~sandbox.actions.Actions.handlers`
finds these by the names the rows give): the ruler, recording the window, and opening or
saving files through a file dialog. (Drawing a new robot is the trace tool,
``A``, of :mod:`sandbox.image_tools`.)
"""

from __future__ import annotations

import datetime as _dt

from .options import AppOptions
from .recorder import Recorder
from .state import FileState, PlaybackState, SessionState, ToolState, Window, model_steps
from .status_line import StatusLine
from .storage import Storage


class ToolActions:
    """Handlers for the ruler, the recorder and the file dialogs (the pieces are
    :class:`sandbox.actions.Actions`')."""

    window: Window
    tools: ToolState
    play: PlaybackState
    live: SessionState
    paths: FileState
    status: StatusLine
    options: AppOptions
    storage: Storage

    # ------------------------------------------------------------ ruler
    def clear_ruler(self) -> None:
        self.tools.ruler = None
        self.tools.ruler_dragging = False

    # ------------------------------------------------------------ recording
    def toggle_recording(self) -> None:
        """Start recording the window (MP4, or GIF with ``--record-format gif``), or stop."""
        tools, params = self.tools, self.live.session.params
        if tools.recorder is not None:
            frames = tools.recorder.close()
            seconds = frames * params.dt_s
            path = tools.recorder.path
            self.status.say(f"recorded {frames} frame(s) ({seconds:g} s of model time) to {path}")
            tools.last_recording = tools.recorder.path
            tools.recorder = None
            return
        folder = self.options.screenshots
        stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        stem = self.paths.scene_path.stem.removesuffix(".session")
        path = folder / f"{stem}-{stamp}.{self.options.record_format}"
        try:
            folder.mkdir(parents=True, exist_ok=True)
            tools.recorder = Recorder(path, params.dt_s)
        except (OSError, ImportError, RuntimeError, ValueError) as err:
            self.status.say(f"cannot record to {path}: {err}")
            return
        tools.recorder.add(self.window.screen)  # the window as recording starts
        tools.recorded_steps = model_steps(self.live, self.play)
        self.status.say(f"recording to {path} (V stops)")

    # ------------------------------------------------------------ files
    def open_file(self) -> None:
        """Ctrl+O: a file dialog for any scene or session file."""
        self.storage.file_dialogs.ask("open")

    def save_as(self) -> None:
        """Ctrl+Shift+S: a file dialog for where to save the session."""
        self.storage.file_dialogs.ask("save_as")
