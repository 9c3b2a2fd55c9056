"""The handlers of the inspecting tools' rows of :data:`sandbox.controls.TABLE`.

A mixin of :class:`sandbox.actions.Actions` (so every handler a row names is
a method of ``Actions``): the ruler, recording the window, and opening or
saving files through a file dialog. (Drawing a new robot is the trace tool,
``A``, of :mod:`sandbox.image_tools`.)
"""

from __future__ import annotations

import datetime as _dt
from typing import TYPE_CHECKING

from .recorder import Recorder

if TYPE_CHECKING:
    from .state import AppState
    from .storage import Storage


class ToolActions:
    """Handlers for the ruler, the recorder and the file dialogs."""

    state: AppState
    storage: Storage

    # ------------------------------------------------------------ ruler
    def clear_ruler(self) -> None:
        self.state.ruler = None
        self.state.ruler_dragging = False

    # ------------------------------------------------------------ recording
    def toggle_recording(self) -> None:
        """Start recording the window (MP4, or GIF with ``--record-format gif``), or stop."""
        st = self.state
        if st.recorder is not None:
            frames = st.recorder.close()
            seconds = frames * st.session.params.dt_s
            st.message = f"recorded {frames} frame(s) ({seconds:g} s of model time) to {st.recorder.path}"
            st.last_recording = st.recorder.path
            st.recorder = None
            return
        folder = st.options.screenshots
        stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        path = folder / f"{st.scene_path.stem.removesuffix('.session')}-{stamp}.{st.options.record_format}"
        try:
            folder.mkdir(parents=True, exist_ok=True)
            st.recorder = Recorder(path, st.session.params.dt_s)
        except (OSError, ImportError, RuntimeError, ValueError) as err:
            st.message = f"cannot record to {path}: {err}"
            return
        st.recorder.add(st.screen)  # the window as recording starts
        st.recorded_steps = model_steps(st)
        st.message = f"recording to {path} (V stops)"

    # ------------------------------------------------------------ files
    def open_file(self) -> None:
        """Ctrl+O: a file dialog for any scene or session file."""
        self.storage.file_dialogs.ask("open")

    def save_as(self) -> None:
        """Ctrl+Shift+S: a file dialog for where to save the session."""
        self.storage.file_dialogs.ask("save_as")


def model_steps(state: AppState) -> int:
    """Time steps the model has taken in the session so far (pushes recorded, in progress, playing)."""
    s = state.session
    total = sum(e.steps for e in s.history) + (s.drag.run.steps if s.drag is not None else 0)
    play = state.playback
    if play is not None and play.run is not None:
        total += play.run.steps
    return total
