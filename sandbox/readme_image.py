"""Make the README's sandbox picture (docs/img/sandbox.png) with the real app.

    SDL_VIDEODRIVER=dummy python -m sandbox.readme_image [OUT.png]

It opens the shipped Fig. 2A scene (under the default reading, ``net``, which the file names),
drags the free end up and to the left with
posted mouse events, lets the chain settle, lays a ruler from the first point
to the stress point, hovers a point and saves the whole window (view, status
lines and panel).
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import pygame

from sim_core.files import DEFAULT_SCENE, ROOT, atomic_write_with

from .app import AppOptions, SandboxApp


def make(out: Path) -> Path:
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        app = SandboxApp(
            DEFAULT_SCENE,
            AppOptions(
                size=(1280, 720),
                screenshots=tmp,
                save_path=tmp / "readme.session.json",
                state_file=tmp / "state.json",
                show_help=False,
                recover=False,
            ),
        )
        pygame.event.clear()
        app.frame()

        def px(i: int) -> tuple[int, int]:
            x, y = app.view.to_px(app.session.state.positions[i])
            return (round(x), round(y))

        def post(kind: int, **attrs: object) -> None:
            pygame.event.post(pygame.event.Event(kind, **attrs))

        n = len(app.session.state.positions)
        x, y = px(n - 1)
        post(pygame.MOUSEBUTTONDOWN, pos=(x, y), button=1)
        app.frame()
        for k in range(1, 31):
            post(pygame.MOUSEMOTION, pos=(x - 6 * k, y - 8 * k), rel=(-6, -8), buttons=(1, 0, 0))
            app.frame()
        post(pygame.MOUSEBUTTONUP, pos=(x - 180, y - 240), button=1)
        for _ in range(60):
            app.frame()
        # A ruler from the first point to the stress point (Ctrl+drag), then a hovered point.
        a, b = px(0), px(n - 1)
        post(pygame.MOUSEBUTTONDOWN, pos=a, button=1, mod=pygame.KMOD_CTRL)
        app.frame()
        post(pygame.MOUSEMOTION, pos=b, rel=(b[0] - a[0], b[1] - a[1]), buttons=(1, 0, 0))
        post(pygame.MOUSEBUTTONUP, pos=b, button=1, mod=pygame.KMOD_CTRL)
        app.frame()
        post(pygame.MOUSEMOTION, pos=px(n - 6), rel=(0, 0), buttons=(0, 0, 0))  # hover readout
        app.frame()
        out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_with(out, lambda tmp_name: pygame.image.save(app.screen, tmp_name))
    return out


if __name__ == "__main__":
    target = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "img" / "sandbox.png"
    print(make(target))
