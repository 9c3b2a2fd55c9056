"""Make pygame work without a screen, before it starts.

The replay must run on a laptop over SSH, in CI or on a cluster node: no
window may open and nothing may be asked. SDL reads the video driver when
pygame initialises, so this is called first thing in a headless command,
before any pygame module is initialised.
"""

from __future__ import annotations

import os


def use_headless_sdl() -> None:
    """Force SDL's dummy video and audio drivers and hide pygame's banner.

    Forced (not a default): a replay asked for on a machine that does have
    a screen still must not open a window.
    """
    os.environ["SDL_VIDEODRIVER"] = "dummy"
    os.environ["SDL_AUDIODRIVER"] = "dummy"
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
