"""Where the sandbox keeps its files: session saves, recovery files, screenshots, state.

- The session save of ``SCENE.json`` is ``SCENE.session.json`` in the current
  folder (or the ``--save`` path), so a shipped scene is never overwritten;
  a scene that already is a ``*.session.json`` is saved back to itself.
- The recovery file sits beside the save: ``SCENE.recovery.json``. It is
  rewritten (atomically) after every finished push, and removed by a save.
- The small state file (has the help been shown once?) lives in the user's
  config folder; ``MFCR_SANDBOX_STATE`` or ``--state-file`` moves it.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
from pathlib import Path

from sim_core.files import atomic_write_text

SESSION_SUFFIX = ".session.json"
RECOVERY_SUFFIX = ".recovery.json"
STATE_ENV = "MFCR_SANDBOX_STATE"


def default_save_path(scene_path: Path, cwd: Path | None = None) -> Path:
    """Where Ctrl+S writes the session of the scene opened from ``scene_path``."""
    if scene_path.name.endswith(SESSION_SUFFIX):
        return scene_path
    return (cwd or Path.cwd()) / f"{scene_path.stem}{SESSION_SUFFIX}"


def recovery_path(save_path: Path) -> Path:
    """The recovery file kept beside ``save_path``."""
    name = save_path.name
    stem = name[: -len(SESSION_SUFFIX)] if name.endswith(SESSION_SUFFIX) else save_path.stem
    return save_path.with_name(f"{stem}{RECOVERY_SUFFIX}")


def screenshot_path(folder: Path, scene_name: str, now: _dt.datetime | None = None) -> Path:
    """A new PNG path in ``folder`` named by scene and time (never an existing file)."""
    stamp = (now or _dt.datetime.now()).strftime("%Y%m%d-%H%M%S")
    base = f"{scene_name}-{stamp}"
    path = folder / f"{base}.png"
    k = 2
    while path.exists():
        path = folder / f"{base}-{k}.png"
        k += 1
    return path


def default_state_file() -> Path:
    """The state file: ``$MFCR_SANDBOX_STATE``, else under the user's config folder."""
    env = os.environ.get(STATE_ENV)
    if env:
        return Path(env)
    if os.name == "nt":
        base = Path(os.environ.get("APPDATA", Path.home()))
    else:
        base = Path(os.environ.get("XDG_CONFIG_HOME", Path.home() / ".config"))
    return base / "mfcr-shape" / "sandbox-state.json"


def read_state(path: Path) -> dict[str, object]:
    """The saved state, or an empty one if the file is missing or unreadable."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def write_state(path: Path, state: dict[str, object]) -> None:
    """Save the state; a read-only config folder only loses the reminder, so errors pass."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(path, json.dumps(state, indent=2) + "\n")
    except OSError:
        pass
