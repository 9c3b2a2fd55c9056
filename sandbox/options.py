"""What the sandbox's command line chose, handed to :class:`sandbox.app.SandboxApp`."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from sim_core.model import RelaxFn


@dataclass
class AppOptions:
    """What the command line chose (see :mod:`sandbox.cli`)."""

    size: tuple[int, int] = (1280, 780)
    screenshots: Path = Path("screenshots")
    screenshot_scale: float = 1.0
    save_path: Path | None = None
    state_file: Path | None = None
    show_help: bool | None = None
    recover: bool | None = None
    engine: str | RelaxFn = "auto"
    steps_per_frame: int = 1
    target: str | None = None
    record_format: str = "mp4"
    """What V records the window to: ``mp4`` (imageio-ffmpeg) or ``gif``."""
    plan_evaluations: int = 400
    """Model runs the planner's optimiser may make (the ``plan`` command's ``--evaluations``)."""
    background: str | None = None
    """An image drawn beneath the chain (``--background``; default the scene's recorded image)."""
    um_per_px: float | None = None
    """The background's scale (``--um-per-px``; default its tags or the scene's record)."""
