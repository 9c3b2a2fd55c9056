"""Make pygame work without a screen, before it starts.

The replay must run on a laptop over SSH, in CI or on a cluster node: no
window may open and nothing may be asked. SDL reads the video driver when
pygame initialises, so :func:`use_headless_sdl` is called first thing in a
headless command, before any pygame module is initialised.
"""

from __future__ import annotations

import os


def use_headless_sdl() -> None:
    """Force SDL's dummy video and audio drivers and hide pygame's banner.

    Forced (not a default): a replay asked for on a machine that does have
    a screen still must not open a window. SDL 3 spells the variable
    ``SDL_VIDEO_DRIVER``; both are set.
    """
    os.environ["SDL_VIDEODRIVER"] = "dummy"
    os.environ["SDL_VIDEO_DRIVER"] = "dummy"
    os.environ["SDL_AUDIODRIVER"] = "dummy"
    # SDL would take SIGINT/SIGTERM for its own quit event, which a replay never polls.
    os.environ["SDL_NO_SIGNAL_HANDLERS"] = "1"
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")


def init_headless_display() -> None:
    """Set the dummy drivers, then give pygame a 1x1 display mode on the dummy driver.

    Drawing onto plain surfaces needs no display, but ``Surface.convert`` and
    ``convert_alpha`` (which a renderer may use for cached images) need a
    mode to be set; on the dummy driver this opens nothing.
    """
    use_headless_sdl()
    import pygame

    if not pygame.display.get_init():
        pygame.display.init()
        _restore_signal_handlers()
    if pygame.display.get_surface() is None:
        pygame.display.set_mode((1, 1))
    if not pygame.font.get_init():
        pygame.font.init()


def _restore_signal_handlers() -> None:
    """Put back the command's SIGINT/SIGTERM handlers in case SDL replaced them at C level."""
    from headless.cli.guard import reinstall_signal_handlers

    reinstall_signal_handlers()
