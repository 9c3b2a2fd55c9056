"""Whether a window can open here, decided before pygame starts (no pygame import).

SDL falls back to an invisible offscreen driver where there is no display, so
a window "opens" that nobody can see or close; the front ends ask this first.
"""

from __future__ import annotations

import os
import sys

HEADLESS_DRIVERS = ("dummy", "offscreen")


def has_screen() -> bool:
    """True if a visible window can be opened (a display, and not SDL's dummy driver)."""
    if os.environ.get("SDL_VIDEODRIVER", "") in HEADLESS_DRIVERS:
        return False
    if os.environ.get("SDL_VIDEODRIVER"):
        return True  # the user chose a driver: let SDL say whether it works
    if sys.platform in ("win32", "darwin"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
