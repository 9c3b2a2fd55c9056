"""The sandbox's rough edges of issue 24, each driven by posted pygame events or the command line.

Every test looks at what a user sees: the HUD and status lines drawn under the
view, the view's framing in pixels, the PNG a screenshot or ``--shot`` writes,
the line the command prints. The expected texts are written out by hand.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pygame
import pytest

from sandbox.app import SandboxApp
from sandbox.panel import PANEL_WIDTH
from sandbox.state import STATUS_HEIGHT
from sim_core.files.scene import save_scene
from sim_core.model.roles import ACTIVE
from tests.builders import shipped_scene
from tests.conftest import SCENES
from tests.sandbox.test_sandbox_driven_by_posted_events import drag, key, make_app, point_px, post, settle

FIG2A = SCENES / "fig2a.json"
U_SCENE = SCENES / "fig4b-U.json"
HUD_ACTIVE = re.compile(r"\| active (\d+) \|")


def hud(app: SandboxApp) -> str:
    return app.status_lines()[1]


# ---------------------------------------------------------------- steps per frame
def test_the_hud_says_steps_per_frame_in_words_singular_at_one(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    assert "| 1 step per frame |" in hud(app)
    for _ in range(3):  # x2 per press: 2, 4, 8
        key(app, pygame.K_EQUALS)
    assert "| 8 steps per frame |" in hud(app) and "step/frame" not in hud(app)
    key(app, pygame.K_MINUS)
    key(app, pygame.K_MINUS)
    assert "| 2 steps per frame |" in hud(app)
    key(app, pygame.K_MINUS)
    assert "| 1 step per frame |" in hud(app)


# ---------------------------------------------------------------- active points while a push runs
def _hud_active(app: SandboxApp) -> int:
    found = HUD_ACTIVE.search(hud(app))
    assert found is not None, hud(app)
    return int(found.group(1))


def test_the_hud_counts_the_running_pushs_active_points_during_and_after_the_drag(tmp_path: Path) -> None:
    """The HUD's ``active N`` is the count of the roles drawn for the push running, at every frame.

    (Issue 24 saw ``active 0`` while a push ran; on this branch every scene's drag counts its
    points, so this pins the rule down: a HUD fed stale or last-push roles fails here.)
    Under follow, whose active region only grows while the tip is dragged away (under net it
    does not: docs/model.md, claims table), so the count's order is checked too.
    """
    scene = tmp_path / "fig2a.json"
    save_scene(shipped_scene("fig2a", "follow"), scene)
    app = make_app(tmp_path, scene=scene)
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    post(pygame.MOUSEMOTION, pos=(x, y), rel=(0, 0), buttons=(0, 0, 0))
    post(pygame.MOUSEBUTTONDOWN, pos=(x, y), button=1)
    app.frame()
    seen = []
    for k in range(1, 26):  # the mouse leads; one time step per frame follows it
        post(pygame.MOUSEMOTION, pos=(x - 3 * k, y - 5 * k), rel=(-3, -5), buttons=(1, 0, 0))
        app.frame()
        run = app.session.drag.run  # type: ignore[union-attr]
        drawn = int(np.count_nonzero(app.render_frame().roles == ACTIVE))
        assert _hud_active(app) == drawn == int(np.count_nonzero(run.roles_now()[0] == ACTIVE))
        seen.append(drawn)
    assert app.session.running and seen[-1] > 0  # the count follows the push, not a stale 0
    assert seen == sorted(seen)  # under follow the region only grows while the tip is dragged away
    post(pygame.MOUSEBUTTONUP, pos=(x - 75, y - 125), button=1)
    app.frame()
    while app.session.running:  # released, relaxing: still the running push's count
        assert _hud_active(app) == int(np.count_nonzero(app.session.roles() == ACTIVE)) > 0
        app.frame()
    assert _hud_active(app) == int(np.count_nonzero(app.session.history[-1].roles == ACTIVE)) > 0


# ---------------------------------------------------------------- Home / F frames everything drawn
def _inside(app: SandboxApp, points_um: np.ndarray) -> bool:
    px = app.view.to_px(points_um)
    w, h = app.view.size_px
    return bool(((px[:, 0] >= 0) & (px[:, 0] < w) & (px[:, 1] >= 0) & (px[:, 1] < h)).all())


@pytest.mark.parametrize("code", [pygame.K_HOME, pygame.K_f])
def test_home_frames_the_robot_its_stress_path_and_the_before_push_outline(tmp_path: Path, code: int) -> None:
    app = make_app(tmp_path)
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    # The tip pulled far up and back: the bent robot is much shorter in x than the straight
    # outline before the push, and the path runs above both.
    drag(app, (x, y), [(x - 60, y - 150), (x - 200, y - 300)], frames_per_move=40)
    settle(app)
    shown = app.render_frame()
    assert len(shown.paths) == 1 and len(shown.ghosts) == 1
    for _ in range(4):
        key(app, pygame.K_PAGEUP)  # zoomed in and panned: most of it is out of the view
    key(app, pygame.K_LEFT)
    assert not _inside(app, shown.ghosts[0])
    key(app, code)
    assert _inside(app, app.session.state.positions)
    assert _inside(app, shown.paths[0]) and _inside(app, shown.ghosts[0])
    # Framed as tightly as the view's margin allows: the outline's ends are not lost in empty space.
    everything = np.concatenate([app.session.state.positions, shown.paths[0], shown.ghosts[0]])
    span_px = np.ptp(app.view.to_px(everything), axis=0)
    assert max(span_px / np.asarray(app.view.size_px)) == pytest.approx(0.76, abs=0.01)


def test_home_frames_the_target_while_shown_and_the_robots_alone_while_hidden(tmp_path: Path) -> None:
    far = tmp_path / "far.csv"  # a target 300 um above the flat robot, well off its framing
    far.write_text("x_um,y_um\n0,300\n50,300\n100,300\n", encoding="utf-8")
    app = make_app(tmp_path, target=str(far))
    target = next(iter(app.session_state.targets.targets.values()))  # type: ignore[union-attr]
    key(app, pygame.K_PAGEUP)
    key(app, pygame.K_HOME)
    assert _inside(app, target) and _inside(app, app.session.state.positions)
    key(app, pygame.K_k)  # hidden: Home frames what is drawn, the robot alone
    key(app, pygame.K_HOME)
    assert _inside(app, app.session.state.positions) and not _inside(app, target)
    robot_only = (app.view.center_um, app.view.px_per_um)
    app.view_state.frame(app.session.state.positions, None, None)
    assert robot_only == (app.view.center_um, app.view.px_per_um)


# ---------------------------------------------------------------- the screenshot and the hover ring
def test_the_p_screenshot_shows_the_scene_without_the_cursors_hover_ring(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    away = (5, app.view.size_px[1] // 2)  # an empty part of the view
    post(pygame.MOUSEMOTION, pos=away, rel=(0, 0), buttons=(0, 0, 0))
    app.frame()
    assert app.view_state.hover is None
    key(app, pygame.K_p)
    plain = app.file_state.last_screenshot
    post(pygame.MOUSEMOTION, pos=point_px(app, 10), rel=(0, 0), buttons=(0, 0, 0))
    app.frame()
    assert app.view_state.hover == 10
    assert app.render_frame().hover == 10  # the window does show the ring, around point 10
    key(app, pygame.K_p)
    hovered = app.file_state.last_screenshot
    assert plain is not None and hovered is not None and hovered != plain
    a = pygame.surfarray.array3d(pygame.image.load(str(plain)))
    b = pygame.surfarray.array3d(pygame.image.load(str(hovered)))
    assert np.array_equal(a, b)


# ---------------------------------------------------------------- toggles say what changed
@pytest.mark.parametrize(
    ("code", "hidden", "shown"),
    [
        (pygame.K_t, "stress path hidden (T to show)", "stress path shown"),
        (pygame.K_g, "before-push outlines hidden (G to show)", "before-push outlines shown"),
    ],
)
def test_path_and_ghost_keys_say_what_they_changed(
    tmp_path: Path, code: int, hidden: str, shown: str
) -> None:
    app = make_app(tmp_path)
    key(app, code)
    assert app.message == hidden and app.status_lines()[0].endswith(f"  -  {hidden}")
    key(app, code)
    assert app.message == shown and app.status_lines()[0].endswith(f"  -  {shown}")


def test_the_panels_path_button_says_the_same_as_its_key(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    app.do("toggle_path")
    assert app.message == "stress path hidden (T to show)" and not app.view_state.show_path


def test_k_with_a_target_says_hidden_and_shown(tmp_path: Path) -> None:
    app = make_app(tmp_path, scene=U_SCENE, target="U")
    key(app, pygame.K_k)
    assert app.message == "target hidden (K to show)" and app.render_frame().target is None
    key(app, pygame.K_k)
    assert app.message == "target shown" and app.render_frame().target is not None


# ---------------------------------------------------------------- --frames N --shot X
def _view_pixels(path: Path) -> np.ndarray:
    """The view's pixels of a window PNG (no panel, no status bar: the HUD's FPS differs per run)."""
    image = pygame.surfarray.array3d(pygame.image.load(str(path)))
    w, h = image.shape[0], image.shape[1]
    return image[: w - PANEL_WIDTH, : h - STATUS_HEIGHT]


def _sandbox(argv: list[str]) -> int:
    import main

    os.environ["SDL_VIDEODRIVER"] = "dummy"
    return main.main(["sandbox", *argv])


def test_a_frames_shot_on_a_first_start_shows_the_scene_not_the_help(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    first, seen = tmp_path / "first-state.json", tmp_path / "seen-state.json"
    seen.write_text(json.dumps({"help_seen": True}), encoding="utf-8")
    base = [str(FIG2A), "--frames", "2", "--no-recover"]
    assert _sandbox([*base, "--state-file", str(first), "--shot", str(tmp_path / "first.png")]) == 0
    assert _sandbox([*base, "--state-file", str(seen), "--shot", str(tmp_path / "seen.png")]) == 0
    capsys.readouterr()
    assert np.array_equal(_view_pixels(tmp_path / "first.png"), _view_pixels(tmp_path / "seen.png"))
    # The help was never on screen, so the next real start still opens it.
    assert not first.exists()
    app = make_app(tmp_path, state_file=first, show_help=None)
    assert app.view_state.help_visible
    app.frame()
    pygame.image.save(app.screen, str(tmp_path / "help.png"))
    # The comparison can fail: the same view with the help open differs.
    assert not np.array_equal(_view_pixels(tmp_path / "help.png"), _view_pixels(tmp_path / "seen.png"))


def test_a_frames_run_prints_one_line_naming_what_it_wrote(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    shot, save = tmp_path / "last.png", tmp_path / "mine.session.json"
    state = ["--state-file", str(tmp_path / "state.json"), "--no-recover"]
    assert _sandbox([str(FIG2A), "--frames", "3", *state, "--shot", str(shot)]) == 0
    assert capsys.readouterr().out == f"wrote {shot} (1280 x 780 px) after 3 frames\n"
    assert pygame.image.load(str(shot)).get_size() == (1280, 780)

    argv = [
        str(FIG2A),
        "--frames",
        "1",
        *state,
        "--size",
        "800x600",
        "--shot",
        str(shot),
        "--save",
        str(save),
    ]
    assert _sandbox(argv) == 0
    assert capsys.readouterr().out == f"wrote {shot} (800 x 600 px) and {save} (0 push(es)) after 1 frame\n"
    assert save.exists()

    assert _sandbox([str(FIG2A), "--frames", "2", *state]) == 0
    assert capsys.readouterr().out == "ran 2 frames; nothing written (--shot PNG, --save SESSION)\n"


def test_a_frames_run_that_cannot_write_prints_no_success_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    shot = tmp_path / "taken"
    shot.mkdir()  # a folder where the PNG should go: the write fails
    state = ["--state-file", str(tmp_path / "state.json"), "--no-recover"]
    assert _sandbox([str(FIG2A), "--frames", "1", *state, "--shot", str(shot)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("error: no screenshot: cannot write")


def test_home_frames_the_rod_ghost_while_it_is_drawn(tmp_path: Path) -> None:
    from draw.view import View
    from tests.sandbox.test_sandbox_rod_ghost import catch_up

    app = make_app(tmp_path)
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x, y - 30 * k) for k in range(1, 5)])
    settle(app)
    key(app, pygame.K_m)
    catch_up(app)
    rod = app.session_state.rod_ghost.state.positions  # type: ignore[union-attr]
    shown = app.render_frame()
    drawn = np.concatenate([app.session.state.positions, *shown.paths, *shown.ghosts])
    with_rod, without = View(size_px=app.view.size_px), View(size_px=app.view.size_px)
    with_rod.frame(np.concatenate([drawn, rod]))
    without.frame(drawn)
    assert (with_rod.center_um, with_rod.px_per_um) != (without.center_um, without.px_per_um)
    key(app, pygame.K_PAGEUP)
    key(app, pygame.K_HOME)
    assert (app.view.center_um, app.view.px_per_um) == (with_rod.center_um, with_rod.px_per_um)
    assert _inside(app, rod)
    key(app, pygame.K_m)  # hidden: no longer framed
    key(app, pygame.K_HOME)
    assert (app.view.center_um, app.view.px_per_um) == (without.center_um, without.px_per_um)
