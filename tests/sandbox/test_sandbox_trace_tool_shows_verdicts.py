"""The sandbox's trace tool (key A) over a micrograph shows what ``trace`` finds there, each
candidate with its verdict, as ``trace --preview`` draws it; driven by posted events.

The image (hand-placed, 0.5 um per px, 320 x 200 px): one bright filament along y = 60 um from
x = 30 to 130 um (100 um), a 50 um scale bar (100 px) in the bottom-right corner (rows 185-187,
columns 208-307, so about (129, 6) um), and out-of-focus debris.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pygame
import pytest

from observe import preview, synth
from observe.pixels import PixelMap
from sandbox.trace_marks import summary
from tests.sandbox.test_sandbox_background_image_and_tracing import key, make_app

S = 0.5
ROWS, COLS = 200, 320


def micrograph(tmp: Path) -> Path:
    m = PixelMap(S, ROWS)
    line = m.to_px(np.array([[30.0, 60.0], [130.0, 60.0]]))
    look = synth.Look(debris=4, scale_bar_um=50, contrast=0.8)
    path = tmp / "micrograph.png"
    synth.write_png(path, synth.render((ROWS, COLS), [line], look, S, 3))
    return path


def colour_near(app: object, xy_um: tuple[float, float], colour: tuple[int, int, int], r: int = 2) -> bool:
    """``colour`` on the screen within ``r`` px of the point ``xy_um``."""
    x, y = np.round(app.view.to_px(np.asarray(xy_um))).astype(int)  # type: ignore[attr-defined]
    patch = pygame.surfarray.pixels3d(app.screen)[x - r : x + r + 1, y - r : y + r + 1]  # type: ignore[attr-defined]
    return bool((patch == colour).all(axis=2).any())


def count_colour(app: object, colour: tuple[int, int, int]) -> int:
    return int((pygame.surfarray.pixels3d(app.screen) == colour).all(axis=2).sum())  # type: ignore[attr-defined]


@pytest.mark.slow  # a sandbox and a trace: 4-10 s (load 4)
def test_trace_tool_draws_each_candidate_with_its_verdict(tmp_path: Path) -> None:
    app = make_app(tmp_path, background=str(micrograph(tmp_path)), um_per_px=S)
    app.view.center_um, app.view.px_per_um = (80.0, 50.0), 3.0  # the whole 160 x 100 um image
    app.frame()
    assert count_colour(app, preview.ROBOT) == 0  # nothing drawn before the tool starts
    before = {c: count_colour(app, c) for c in (preview.BAR, preview.REJECTED)}  # the sandbox's own
    key(app, pygame.K_a)
    assert re.match(r"trace: 1 robot, 1 scale bar, \d+ rejected; add a robot", app.message)
    found = app.image_tools.marks
    robot = [m for m in found if m.kind == "robot"]
    bar = [m for m in found if m.kind == "scale bar"]
    # the robot: named and measured in um (100 um between the tips' centres, the visible tips a
    # little beyond: within 3 %)
    (length,) = re.fullmatch(r"robot: ([\d.]+) µm", robot[0].text).groups()  # type: ignore[union-attr]
    assert abs(float(length) - 100.0) <= 3.0
    # drawn on the filament where its um say, and not 10 um beside it
    for x in (40.0, 80.0, 120.0):
        assert colour_near(app, (x, 60.0), preview.ROBOT)
        assert not colour_near(app, (x, 70.0), preview.ROBOT)
    # the scale bar: its length in px (100 px by hand, within 1 px), boxed around (129, 6) um
    assert abs(float(re.fullmatch(r"scale bar ([\d.]+) px", bar[0].text).groups()[0]) - 100.0) <= 1.0  # type: ignore[union-attr]
    assert colour_near(app, (129.0, 7.25 + 2 * S), preview.BAR, r=3)  # the box's top edge
    assert not colour_near(app, (80.0, 60.0), preview.BAR, r=3)
    # every rejected candidate says why, in the preview's words, in the preview's colour
    rejected = [m for m in found if m.kind == "rejected"]
    assert rejected and {m.text.split(" (")[0] for m in rejected} <= {"too short", "too faint", "artefact"}
    assert count_colour(app, preview.REJECTED) > before[preview.REJECTED]
    assert count_colour(app, preview.BAR) > before[preview.BAR]
    key(app, pygame.K_ESCAPE)  # the tool put away: the marks go with it
    assert count_colour(app, preview.ROBOT) == 0
    assert {c: count_colour(app, c) for c in before} == before
    app.window.alive = False


@pytest.mark.slow  # two sandboxes and a trace: about 4 s
def test_hidden_background_hides_the_marks_and_no_background_traces_nothing(tmp_path: Path) -> None:
    app = make_app(tmp_path, background=str(micrograph(tmp_path)), um_per_px=S)
    app.view.center_um, app.view.px_per_um = (80.0, 50.0), 3.0
    key(app, pygame.K_b)  # hide the image first
    key(app, pygame.K_a)
    assert app.image_tools.marks and count_colour(app, preview.ROBOT) == 0
    app.window.alive = False
    (tmp_path / "bare").mkdir()
    bare = make_app(tmp_path / "bare")  # no image: the hand trace alone
    key(bare, pygame.K_a)
    assert bare.image_tools.marks == [] and bare.message.startswith("add a robot")
    bare.window.alive = False


def test_summary_counts_in_words() -> None:
    def mark(kind: str) -> preview.Mark:
        return preview.Mark(kind, np.zeros((2, 2)), "", (0.0, 0.0), "mm", (0, 0, 0), 1)

    kinds = ["robot", "scale bar", "scale bar", "label", "rejected"]
    assert summary([mark(k) for k in kinds]) == "trace: 1 robot, 2 scale bars, 1 rejected"
    assert summary([]) == "trace: 0 robots, 0 scale bars, 0 rejected"
