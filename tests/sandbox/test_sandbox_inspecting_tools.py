"""The sandbox's inspecting tools, driven by posted pygame events under the dummy driver."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pygame
import pygame_gui
import pytest

from draw.palette import RULER
from sim_core.files.scene import load_scene
from sim_core.model.chain import resample_polyline
from tests.sandbox.test_sandbox_driven_by_posted_events import (
    FIG2A,
    click,
    drag,
    key,
    make_app,
    point_px,
    post,
    settle,
)

UM = "µm"


def test_cursor_position_and_hover_readout(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x, y - 80)])
    settle(app)
    before = app.session.history[-1].before.positions
    k = n - 3  # an active point two springs from the stress point
    px = point_px(app, k)
    post(pygame.MOUSEMOTION, pos=px, rel=(0, 0), buttons=(0, 0, 0))
    app.frame()
    assert app.view_state.hover == k
    line = app.hud.inspect_line()
    ux, uy = app.view.to_um(px)
    assert f"cursor ({ux:.1f}, {uy:.1f}) {UM}" in line
    p = app.session.state.positions
    moved = math.hypot(*(p[k] - before[k]))
    rest = app.session.params.rest_length_um
    left = (math.hypot(*(p[k] - p[k - 1])) - rest) / rest
    right = (math.hypot(*(p[k + 1] - p[k])) - rest) / rest
    assert f"robot[{k}] active, moved {moved:.2f} {UM} this push" in line, line
    assert f"springs {100 * left:+.1f} %, {100 * right:+.1f} %" in line, line
    assert moved > 1.0  # it really moved in that push
    # The last point has one spring: the readout says so with a dash.
    post(pygame.MOUSEMOTION, pos=point_px(app, n - 1), rel=(0, 0), buttons=(0, 0, 0))
    app.frame()
    assert "stress point" in app.hud.inspect_line() and ", -" in app.hud.inspect_line()


def test_ruler_measures_distance_and_angle_until_dismissed(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    start, end = (200, 300), (200 + 90, 300 - 120)  # a 3-4-5 triangle: 150 px at atan2(4, 3)
    positions = app.session.state.positions.copy()
    post(pygame.MOUSEMOTION, pos=start, rel=(0, 0), buttons=(0, 0, 0))
    post(pygame.MOUSEBUTTONDOWN, pos=start, button=1, mod=pygame.KMOD_CTRL)
    app.frame()
    post(pygame.MOUSEMOTION, pos=end, rel=(90, -120), buttons=(1, 0, 0))
    app.frame()
    post(pygame.MOUSEBUTTONUP, pos=end, button=1, mod=pygame.KMOD_CTRL)
    for _ in range(3):
        app.frame()
    assert app.tool_state.ruler is not None and not app.session.running  # a ruler, not a push
    assert np.array_equal(app.session.state.positions, positions)
    assert math.isclose(app.tool_state.ruler.distance_um, 150.0 / app.view.px_per_um, rel_tol=1e-9)
    assert math.isclose(app.tool_state.ruler.angle_deg, math.degrees(math.atan2(4, 3)), rel_tol=1e-9)
    assert f"{app.tool_state.ruler.distance_um:.2f} {UM}, 53.1°" in app.hud.inspect_line()
    mid = app.screen.get_at((245, 240))[:3]  # on the segment, halfway
    assert tuple(mid) == RULER
    key(app, pygame.K_BACKSPACE)
    assert app.tool_state.ruler is None and tuple(app.screen.get_at((245, 240))[:3]) != RULER


def test_slider_moves_the_value_and_applies_it(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    slider = next(s for s, name in app.panel.sliders.sliders.items() if name == "alpha")
    assert slider.get_current_value() == 0.5
    # One step of 0.01 down: 0.5 is the most the scene's reading (net) takes.
    click(app, slider.left_button.rect.center, frames=4)
    assert app.panel.entries["alpha"].get_text() == "0.49"
    assert math.isclose(app.session.params.alpha, 0.49)  # applied: no push was recorded yet
    steps = next(s for s, name in app.panel.sliders.sliders.items() if name == "max_steps")
    assert steps.get_current_value() == app.session.params.max_steps  # the step limit has one too
    assert "dt_s" in app.panel.entries and "max_steps" in app.panel.entries


def test_slider_drag_applies_on_release(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    slider = next(s for s, name in app.panel.sliders.sliders.items() if name == "threshold")
    app.view_state.mouse_held = True  # the mouse is down on the slider while it moves
    slider.set_current_value(0.2)
    post(pygame_gui.UI_HORIZONTAL_SLIDER_MOVED, ui_element=slider, value=0.2)
    app.frame()
    assert app.panel.entries["threshold"].get_text() == "0.2" and app.session.params.threshold != 0.2
    post(pygame.MOUSEBUTTONUP, pos=(5, 5), button=1)
    app.frame()
    assert app.session.params.threshold == 0.2


def _pick_in_dialog(app: object, path: Path) -> None:
    dialog = app.storage.file_dialogs.dialog  # type: ignore[attr-defined]
    assert dialog is not None
    dialog.file_path_text_line.set_text(str(path))
    post(pygame_gui.UI_TEXT_ENTRY_CHANGED, ui_element=dialog.file_path_text_line, text=str(path))
    app.frame()  # type: ignore[attr-defined]
    click(app, dialog.ok_button.rect.center, frames=4)  # type: ignore[arg-type]
    assert app.storage.file_dialogs.dialog is None  # type: ignore[attr-defined]


def test_save_as_and_open_round_trip_with_recent_files(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x - 40, y - 60)])
    settle(app)
    mine = tmp_path / "elsewhere" / "my-session.json"
    mine.parent.mkdir()
    key(app, pygame.K_s, pygame.KMOD_CTRL | pygame.KMOD_SHIFT)
    _pick_in_dialog(app, mine)
    assert mine.exists() and len(load_scene(mine).pushes) == 1
    shape = app.session.state.positions.copy()
    key(app, pygame.K_RIGHTBRACKET, frames=2)  # another scene
    assert app.file_state.scene_path != mine
    key(app, pygame.K_o, pygame.KMOD_CTRL)
    _pick_in_dialog(app, mine)
    assert app.file_state.scene_path == mine
    key(app, pygame.K_y, pygame.KMOD_CTRL, frames=2)  # its push waits on redo
    assert np.array_equal(app.session.state.positions, shape)
    options = [o[0] if isinstance(o, tuple) else o for o in app.panel.scene_menu.options_list]
    assert f"recent: {mine.resolve()}" in options
    # A new app (same state file) lists it too.
    again = make_app(tmp_path)
    assert again.panel.recent[0] == str(mine.resolve())


def test_a_drawn_robot_is_resampled_and_saved(tmp_path: Path) -> None:
    # Drawing a robot is issue 13's trace tool (A, or the panel's "Draw robot"): one tool.
    app = make_app(tmp_path)
    button = next(b for b, action in app.panel.buttons.items() if action == "trace_by_hand")
    assert button.text == "Draw robot"
    click(app, button.rect.center, frames=2)
    clicks = [(150, 500), (350, 500), (350, 380)]
    for pos in clicks:
        click(app, pos, frames=1)
    key(app, pygame.K_RETURN)
    robot = app.session.state.robots[-1]
    assert robot.name == "traced" and len(app.session.state.robots) == 2
    polyline = [app.view.to_um(p) for p in clicks]
    expected, _ = resample_polyline(polyline, app.session.params.rest_length_um)
    assert np.array_equal(app.session.state.points("traced"), expected)
    gaps = np.hypot(*np.diff(expected, axis=0).T)
    # Points a rest length apart along the arc: every chord is one, but across the corner and
    # the remainder at the far end.
    assert np.isclose(gaps, app.session.params.rest_length_um).sum() >= len(gaps) - 2
    saved = app.save()
    assert saved is not None
    assert [r.name for r in load_scene(saved).robots] == ["robot", "traced"]


def _count_frames(path: Path) -> int:
    import imageio.v3 as iio

    return sum(1 for _ in iio.imiter(path))


@pytest.mark.slow  # draws and writes every frame of a push
def test_recording_writes_one_frame_per_time_step(tmp_path: Path) -> None:
    import imageio.v3 as iio

    for fmt in ("mp4", "gif"):
        app = make_app(tmp_path, record_format=fmt, size=(800, 600))
        key(app, pygame.K_v)
        assert app.tool_state.recorder is not None
        n = len(app.session.state.positions)
        x, y = point_px(app, n - 1)
        drag(app, (x, y), [(x, y - 30)], frames_per_move=2)
        settle(app)
        steps = app.session.history[-1].steps
        app.play_state.paused = True
        for _ in range(3):
            app.frame()  # paused: no time passes in the video
        key(app, pygame.K_v)
        assert app.tool_state.recorder is None and app.tool_state.last_recording is not None
        path = app.tool_state.last_recording
        assert path.suffix == f".{fmt}" and path.stat().st_size > 1000
        assert _count_frames(path) == 1 + steps  # the first frame, then one per time step
        first = iio.imread(path, index=0)
        assert first.shape[:2] == (600, 800)
        if fmt == "mp4":
            meta = iio.immeta(path)
            assert math.isclose(meta["fps"], 1 / app.session.params.dt_s, rel_tol=1e-3)


def test_every_stress_point_path_is_drawn(tmp_path: Path) -> None:
    app = make_app(tmp_path, scene=FIG2A.parent / "fig4b-U.json")
    key(app, pygame.K_y, pygame.KMOD_CTRL, frames=2)  # redo the scene's first push
    stress = app.session.history[-1].spec.stress
    frame = app.render_frame()
    assert len(stress) >= 2 and len(frame.paths) == len(stress)
