"""The wiring between the sandbox's state pieces and its parts, driven by posted pygame events.

Each part is given only the pieces it uses (sandbox/state.py); these tests
check, through real key presses and mouse events, that a part writes the
piece another part reads: the view the HUD draws, the status line it shows,
the window's ``alive`` flag the loop reads. The answers are worked out by
hand from the table's arguments (60 px per arrow key, x1.25 per PageUp).
"""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pygame
import pytest

from sandbox.controls import PAN_PX
from sandbox.panel import PANEL_WIDTH
from tests.conftest import ROOT
from tests.sandbox.test_sandbox_driven_by_posted_events import drag, key, make_app, point_px, post, settle

SANDBOX = ROOT / "sandbox"


@pytest.mark.parametrize(
    ("code", "dx", "dy"),
    [
        (pygame.K_LEFT, PAN_PX, 0),
        (pygame.K_RIGHT, -PAN_PX, 0),
        (pygame.K_UP, 0, PAN_PX),
        (pygame.K_DOWN, 0, -PAN_PX),
    ],
)
def test_an_arrow_key_moves_the_picture_by_its_rows_pixels(
    tmp_path: Path, code: int, dx: int, dy: int
) -> None:
    app = make_app(tmp_path)
    before = app.view.to_px(app.session.state.positions[:1])[0]
    key(app, code)
    after = app.view.to_px(app.session.state.positions[:1])[0]
    assert np.allclose(after - before, (dx, dy))


def test_page_keys_zoom_at_the_centre_and_home_frames_the_scene_again(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    framed = (app.view.center_um, app.view.px_per_um)
    key(app, pygame.K_PAGEUP)
    assert app.view.px_per_um == pytest.approx(framed[1] * 1.25)
    assert app.view.center_um == pytest.approx(framed[0])  # the centre stays put
    key(app, pygame.K_PAGEDOWN)
    key(app, pygame.K_PAGEDOWN)
    assert app.view.px_per_um == pytest.approx(framed[1] * 1.25 * 0.8 * 0.8)
    key(app, pygame.K_LEFT)
    key(app, pygame.K_HOME)
    assert app.view.center_um == pytest.approx(framed[0]) and app.view.px_per_um == pytest.approx(framed[1])


def test_tab_hides_the_panel_and_gives_the_view_its_width(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    w = app.window.size[0]
    assert app.view.size_px[0] == w - PANEL_WIDTH
    key(app, pygame.K_TAB)
    assert app.view.size_px[0] == w and not app.panel.panel.visible
    key(app, pygame.K_TAB)
    assert app.view.size_px[0] == w - PANEL_WIDTH and app.panel.panel.visible


def test_path_and_ghost_keys_change_what_the_view_draws(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x, y - 40), (x - 20, y - 60)])
    settle(app)
    shown = app.render_frame()
    assert len(shown.paths) == 1 and len(shown.ghosts) == 1
    key(app, pygame.K_t)
    key(app, pygame.K_g)
    hidden = app.render_frame()
    assert hidden.paths == [] and hidden.ghosts == []
    key(app, pygame.K_t)
    assert len(app.render_frame().paths) == 1 and app.render_frame().ghosts == []


def test_a_message_of_any_part_is_what_the_status_line_shows(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    key(app, pygame.K_k)  # the view's toggle, with no target: said by Actions
    assert app.message.startswith("no target")
    assert app.status_lines()[0].endswith(f"  -  {app.message}")
    key(app, pygame.K_c)  # the image tools, with no background: said by ImageTools
    assert app.message.startswith("no background image") and app.image_tools.mode is None
    assert app.status_lines()[0].endswith(f"  -  {app.message}")
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x, y - 40)])  # a new push clears the line (Input)
    assert app.message == "" and " - " not in app.status_lines()[0]


def test_closing_the_window_ends_the_loop(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    post(pygame.QUIT)
    assert app.frame() is False and not app.window.alive


def test_no_part_writes_the_status_line_text_or_an_app_message_directly() -> None:
    """The message line has one owner: parts call ``status.say``; only StatusLine sets its text."""
    found = []
    for path in sorted(SANDBOX.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            targets = node.targets if isinstance(node, ast.Assign) else []
            for t in targets:
                if not isinstance(t, ast.Attribute):
                    continue
                if t.attr == "message" or (t.attr == "text" and "status" in ast.unparse(t.value)):
                    found.append(f"{path.name}:{node.lineno} {ast.unparse(t)}")
    assert found == []


def test_no_part_is_handed_untyped_state() -> None:
    """Every argument of every sandbox function is annotated, and never with Any (outside the
    video writer's keyword arguments, which imageio types so)."""
    found = []
    for path in sorted(SANDBOX.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if not isinstance(node, ast.FunctionDef):
                continue
            for arg in [*node.args.args, *node.args.kwonlyargs]:
                if arg.arg in ("self", "cls"):
                    continue
                note = ast.unparse(arg.annotation) if arg.annotation is not None else ""
                if not note or "Any" in note:
                    found.append(f"{path.name}:{node.lineno} {node.name}({arg.arg}: {note or '?'})")
    assert found == []
