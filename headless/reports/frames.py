"""Every time step of a replay as PNG frames and one animated GIF, for talks.

Needs the run's frames (``run_scene(..., keep_frames=True)``). Frames are
drawn by the sandbox renderer through one fixed view, so the animation does
not jump. The GIF is written with Pillow (matplotlib's own dependency): one
frame per time step, shown for dt_s of model time (real-time playback, at
least 20 ms per frame as GIF viewers allow), the final state held for a
second. Long runs are thinned to at most :data:`GIF_MAX_FRAMES` frames in
the GIF (every n-th step); the PNG frames always hold every step.
"""

from __future__ import annotations

import os

import pygame
from PIL import Image

from draw.view import View
from headless.reports.snapshots import (
    NO_STRETCH,
    Stretch,
    final_frame,
    pinned_per_push,
    png_bytes,
    render,
    step_frame,
)
from sim_core.files import atomic_write_with
from sim_core.model import SceneResult

GIF_MAX_FRAMES = 400
GIF_WIDTH_PX = 640
FRAMES_DIR = "frames"
GIF_NAME = "animation.gif"


def write_frames(
    folder: str | os.PathLike[str], result: SceneResult, view: View, stretch: Stretch = NO_STRETCH
) -> list[str]:
    """Write ``frames/frame-NNNNN.png`` (the initial state, then every time step
    of every push, then the final state) and ``animation.gif`` into ``folder``,
    which must be a staging folder (see :mod:`headless.output.staging`); return the
    names written."""
    if any(p.frames is None for p in result.pushes):
        raise ValueError("write_frames needs a run with keep_frames=True")
    out_dir = os.path.join(folder, FRAMES_DIR)
    os.makedirs(out_dir, exist_ok=True)
    pins = pinned_per_push(result)
    surfaces: list[pygame.Surface] = []
    names: list[str] = []

    def emit(surface: pygame.Surface) -> None:
        name = f"frame-{len(names):05d}.png"
        # Plain save, not atomic_write: frames go into the replay's staging folder,
        # which is moved into place only when complete, and a per-file fsync for
        # thousands of frames would cost seconds.
        path = os.path.join(out_dir, name)
        try:
            with open(path, "wb") as fh:
                fh.write(png_bytes(surface))
        except OSError as err:
            err.filename = err.filename or path  # a failed write() names no file
            raise
        names.append(f"{FRAMES_DIR}/{name}")
        surfaces.append(_small(surface))

    if result.pushes:
        first = result.pushes[0]
        emit(render(view, step_frame(result, 0, 0, first.start, pins[0]), stretch))
    for k, push in enumerate(result.pushes):
        for step, positions in enumerate(push.frames or (), start=1):
            emit(render(view, step_frame(result, k, step, positions, pins[k]), stretch))
    emit(render(view, final_frame(result), stretch))
    write_gif(os.path.join(folder, GIF_NAME), surfaces, result.scene.params.dt_s)
    names.append(GIF_NAME)
    return names


def _small(surface: pygame.Surface) -> pygame.Surface:
    w, h = surface.get_size()
    if w <= GIF_WIDTH_PX:
        return surface.copy()
    return pygame.transform.smoothscale(surface, (GIF_WIDTH_PX, round(h * GIF_WIDTH_PX / w)))


def write_gif(path: str | os.PathLike[str], surfaces: list[pygame.Surface], dt_s: float) -> None:
    """An animated GIF of ``surfaces`` (one per time step of ``dt_s`` seconds), atomically."""
    stride = max(1, -(-len(surfaces) // GIF_MAX_FRAMES))
    picked = surfaces[::stride]
    if picked[-1] is not surfaces[-1]:
        picked.append(surfaces[-1])
    images = [
        Image.frombytes("RGB", s.get_size(), pygame.image.tobytes(s, "RGB")).quantize(colors=128)
        for s in picked
    ]
    frame_ms = max(20, round(dt_s * 1000 * stride))
    durations = [frame_ms] * (len(images) - 1) + [1000]

    def save(tmp: str) -> None:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:], duration=durations, loop=0)

    atomic_write_with(path, save)
