"""PNG screenshots of a replay, drawn by the sandbox's own renderer.

Every picture goes through :func:`draw.render.draw_frame`, so a replay
PNG looks like the sandbox showing the same state. One :class:`View` framed
on the whole scene run (every shape and path) is used for all pictures of a
scene, so consecutive PNGs line up when flipped through.
"""

from __future__ import annotations

import io
import os
from dataclasses import dataclass, replace

import numpy as np
import pygame

from draw.render import RenderFrame, draw_frame
from draw.view import View
from headless.reports.export import push_file_stem
from sim_core.files import atomic_write_bytes
from sim_core.model import SceneResult, apply_pins, classify

SIZE_PX = (960, 640)
UM = "\u00b5m"
FLAT_ASPECT = 0.1
"""Pictures of a run whose shapes are flatter than this (height over width, 1:10) read better
with ``--exaggerate``; the replay says so in one line."""
MAX_SUGGESTED = 20
"""The largest exaggeration the replay suggests (a nearly straight robot needs no more)."""


def stress_paths(result: SceneResult, k: int) -> list[np.ndarray]:
    """Push ``k``'s stress-point paths, each (n, 2) um from the start position through the waypoints."""
    spec = result.scene.pushes[k]
    push = result.pushes[k]
    paths = []
    for flat, s in zip(push.stress, spec.stress):
        start = push.start[flat][None, :]
        paths.append(np.concatenate([start, np.asarray(s.path_um, dtype=np.float64).reshape(-1, 2)]))
    return paths


def pinned_per_push(result: SceneResult) -> list[np.ndarray]:
    """The (P,) pinned flags in force during each push (pins change between pushes)."""
    state = result.scene.initial_state()
    out = []
    for spec in result.scene.pushes:
        apply_pins(state, spec)
        out.append(state.pinned.copy())
    return out


def scene_points(result: SceneResult) -> np.ndarray:
    """Every position the pictures of this run must show (shapes, paths), (N, 2) um."""
    parts = [result.initial, result.state.positions]
    for k, push in enumerate(result.pushes):
        parts.append(push.final)
        parts.extend(stress_paths(result, k))
        if push.frames:
            parts.extend(push.frames)
    return np.concatenate(parts)


@dataclass(frozen=True)
class Stretch:
    """A vertical exaggeration of the pictures (``replay --exaggerate``): y stretched ``factor``
    times about ``y0_um``, said in each picture's title. Factor 1 draws the true shape."""

    factor: float = 1.0
    y0_um: float = 0.0

    def points(self, pts: np.ndarray) -> np.ndarray:
        """(..., 2) µm points as drawn."""
        out = np.array(pts, dtype=np.float64, copy=True)
        out[..., 1] = self.y0_um + (out[..., 1] - self.y0_um) * self.factor
        return out

    def frame(self, frame: RenderFrame) -> RenderFrame:
        """``frame`` as drawn: every shape and path stretched, the title saying so."""
        if self.factor == 1.0:
            return frame
        return replace(
            frame,
            positions=self.points(frame.positions),
            paths=[self.points(p) for p in frame.paths],
            ghosts=[self.points(g) for g in frame.ghosts],
            target=None if frame.target is None else self.points(frame.target),
            title=f"{frame.title}  (vertical exaggeration \u00d7{self.factor:g} "
            f"about y = {self.y0_um:.4g} {UM})",
            y_stretch=(self.factor, self.y0_um),  # the y grid and its labels stay in true um
        )


NO_STRETCH = Stretch()
"""The true shape."""


def stretch_for(result: SceneResult, exaggeration: float = 1.0) -> Stretch:
    """The stretch of a run's pictures, about the middle of everything they show."""
    pts = scene_points(result)
    return Stretch(float(exaggeration), float(0.5 * (pts[:, 1].min() + pts[:, 1].max())))


def suggested_exaggeration(result: SceneResult) -> float | None:
    """:func:`exaggeration_for` the shapes and paths of a run."""
    return exaggeration_for(scene_points(result))


def exaggeration_for(points_um: np.ndarray) -> float | None:
    """A vertical exaggeration that brings shapes flatter than 1:10 (height below
    :data:`FLAT_ASPECT` of the width) to about 1:4: a whole number from 2 to
    :data:`MAX_SUGGESTED`; None for shapes that read at their true shape, or
    a straight line (nothing to stretch)."""
    span = np.ptp(np.asarray(points_um, dtype=np.float64).reshape(-1, 2), axis=0)
    if not span[0] > 0 or not span[1] > 0 or span[1] >= FLAT_ASPECT * span[0]:
        return None
    return float(min(MAX_SUGGESTED, max(2, round(0.25 * span[0] / span[1]))))


def framed_view(
    result: SceneResult, size_px: tuple[int, int] = SIZE_PX, stretch: Stretch = NO_STRETCH
) -> View:
    """A view that shows the whole run with a margin (the scene's own ``view`` is for the sandbox),
    as stretched by ``stretch``."""
    view = View(size_px=size_px)
    view.frame(stretch.points(scene_points(result)))
    return view


def push_frame(result: SceneResult, k: int, pinned: np.ndarray | None = None) -> RenderFrame:
    """The state at the end of push ``k`` (0-based) with its path and a ghost of the shape before it."""
    push = result.pushes[k]
    n = len(result.pushes)
    status = "" if push.stationary else "  NOT CONVERGED (step limit)"
    return RenderFrame(
        positions=push.final,
        robots=result.state.robots,
        roles=push.roles,
        pinned=pinned,
        paths=stress_paths(result, k),
        ghosts=[push.start],
        title=f"{result.scene.name}: after push {k + 1}/{n}, {push.steps} steps{status}",
    )


def final_frame(result: SceneResult) -> RenderFrame:
    """The final state, with every push's path and a ghost of the initial shape."""
    paths = [p for k in range(len(result.pushes)) for p in stress_paths(result, k)]
    roles = result.pushes[-1].roles if result.pushes else None
    state = "converged" if result.converged else "NOT CONVERGED"
    return RenderFrame(
        positions=result.state.positions,
        robots=result.state.robots,
        roles=roles,
        pinned=result.state.pinned,
        paths=paths,
        ghosts=[result.initial],
        title=f"{result.scene.name}: final state ({_count(len(result.pushes), 'push')}, {state})",
    )


def step_frame(
    result: SceneResult, k: int, step: int, positions: np.ndarray, pinned: np.ndarray | None
) -> RenderFrame:
    """The state after time step ``step`` of push ``k``, roles as they stand then."""
    push = result.pushes[k]
    roles, _ = classify(result.state, push.start, positions, push.stress, result.scene.params.threshold)
    t = step * result.scene.params.dt_s
    return RenderFrame(
        positions=positions,
        robots=result.state.robots,
        roles=roles,
        pinned=pinned,
        paths=stress_paths(result, k),
        ghosts=[push.start],
        title=f"{result.scene.name}: push {k + 1}/{len(result.pushes)}, step {step}, t = {t:.2f} s",
    )


def render(view: View, frame: RenderFrame, stretch: Stretch = NO_STRETCH) -> pygame.Surface:
    """Draw ``frame`` (stretched by ``stretch``) on a new surface of the view's size and return it."""
    surface = pygame.Surface(view.size_px)
    draw_frame(surface, view, stretch.frame(frame))
    return surface


def png_bytes(surface: pygame.Surface) -> bytes:
    """``surface`` encoded as PNG, in memory: the file is then written by Python, so a
    full disk is an ``OSError`` naming the file (SDL's own writer gives a bare pygame.error)."""
    buf = io.BytesIO()
    pygame.image.save(surface, buf, "image.png")
    return buf.getvalue()


def save_png(path: str | os.PathLike[str], surface: pygame.Surface) -> None:
    """Write a pygame surface as PNG, atomically."""
    atomic_write_bytes(path, png_bytes(surface))


def write_snapshots(
    folder: str | os.PathLike[str],
    result: SceneResult,
    view: View | None = None,
    stretch: Stretch = NO_STRETCH,
) -> list[str]:
    """Write ``push-NN.png`` after every push and ``final.png``; return the file names."""
    view = view or framed_view(result, stretch=stretch)
    pins = pinned_per_push(result)
    names = []
    for k in range(len(result.pushes)):
        name = f"{push_file_stem(k)}.png"
        save_png(os.path.join(folder, name), render(view, push_frame(result, k, pins[k]), stretch))
        names.append(name)
    save_png(os.path.join(folder, "final.png"), render(view, final_frame(result), stretch))
    names.append("final.png")
    return names


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}" if n == 1 else f"{n} {noun}es" if noun.endswith("sh") else f"{n} {noun}s"
