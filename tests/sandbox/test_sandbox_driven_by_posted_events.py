"""The real sandbox under the SDL dummy driver, driven by posted pygame events.

No pygame mocks: each test builds a :class:`SandboxApp`, posts mouse and key
events the way SDL would deliver them, and runs frames with
:meth:`SandboxApp.frame` (fixed steps per frame, no clock).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pygame
import pytest

from sandbox import controls
from sandbox.app import AppOptions, SandboxApp
from sim_core.files.scene import load_scene
from sim_core.model.runner import run_scene
from tests.conftest import ROOT, SCENES

FIG2A = SCENES / "fig2a.json"


def make_app(tmp_path: Path, scene: Path = FIG2A, **changes: object) -> SandboxApp:
    opts = {
        "screenshots": tmp_path / "shots",
        "save_path": tmp_path / "mine.session.json",
        "state_file": tmp_path / "state.json",
        "show_help": False,
        "recover": False,
        "engine": "plain",
    }
    opts.update(changes)
    app = SandboxApp(scene, AppOptions(**opts))  # type: ignore[arg-type]
    pygame.event.clear()
    app.frame()
    return app


def post(kind: int, **attrs: object) -> None:
    pygame.event.post(pygame.event.Event(kind, **attrs))


def key(app: SandboxApp, code: int, mod: int = 0, frames: int = 1) -> None:
    post(pygame.KEYDOWN, key=code, mod=mod, unicode="", scancode=0)
    post(pygame.KEYUP, key=code, mod=mod, unicode="", scancode=0)
    for _ in range(frames):
        app.frame()


def point_px(app: SandboxApp, index: int) -> tuple[int, int]:
    x, y = app.view.to_px(app.session.state.positions[index])
    return (round(x), round(y))


def drag(
    app: SandboxApp, start: tuple[int, int], moves: list[tuple[int, int]], frames_per_move: int = 1
) -> None:
    """Press at ``start``, move through ``moves`` (frames between), release at the last."""
    post(pygame.MOUSEMOTION, pos=start, rel=(0, 0), buttons=(0, 0, 0))
    post(pygame.MOUSEBUTTONDOWN, pos=start, button=1)
    app.frame()
    last = start
    for pos in moves:
        post(pygame.MOUSEMOTION, pos=pos, rel=(pos[0] - last[0], pos[1] - last[1]), buttons=(1, 0, 0))
        last = pos
        for _ in range(frames_per_move):
            app.frame()
    post(pygame.MOUSEBUTTONUP, pos=last, button=1)
    app.frame()


def settle(app: SandboxApp, max_frames: int = 2000) -> None:
    for _ in range(max_frames):
        if not app.session.running:
            return
        app.frame()
    raise AssertionError("push did not end")


@pytest.mark.parametrize("engine", ["plain", "auto"])
def test_drag_through_events_equals_headless_run_to_the_last_bit(tmp_path: Path, engine: str) -> None:
    app = make_app(tmp_path, steps_per_frame=2, engine=engine)
    n = len(app.session.state.positions)
    start_pos = app.session.state.positions.copy()
    # Shift-click pins the robot's base point first.
    pygame.key.set_mods(pygame.KMOD_SHIFT)
    post(pygame.MOUSEBUTTONDOWN, pos=point_px(app, 0), button=1)
    post(pygame.MOUSEBUTTONUP, pos=point_px(app, 0), button=1)
    app.frame()
    pygame.key.set_mods(0)
    assert app.session.state.pinned[0]
    # A fast flick: 40 px per frame is far more than the 2.5 um per time step the model allows.
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x - 15 * k, y - 40 * k) for k in range(1, 6)])
    assert app.session.running, "a flick is followed over several time steps, not jumped"
    settle(app)
    live = app.session.state.positions.copy()
    assert np.abs(live - start_pos).max() > 20.0  # the drag really bent the robot
    assert np.array_equal(live[0], start_pos[0])  # the pinned base did not move

    scene = app.session.recorded_scene()
    assert len(scene.pushes) == 1
    spec = scene.pushes[0]
    assert spec.pins == (("robot", (0,)),)
    assert spec.stress[0].index == n - 1 and spec.release_step > 0
    replay = run_scene(scene, engine=engine)
    assert np.array_equal(replay.state.positions, live)
    assert replay.pushes[0].steps == app.session.history[0].steps


def test_pause_single_step_and_run_to_stationary(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    n = len(app.session.state.positions)
    key(app, pygame.K_SPACE)
    assert app.play_state.paused
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x, y - 150)])
    run = app.session.drag.run  # type: ignore[union-attr]
    assert run.steps == 0  # paused: the frames took no time step
    key(app, pygame.K_o)
    assert run.steps == 1
    key(app, pygame.K_RETURN)
    assert not app.session.running
    assert app.session.status().startswith("stationary")


def test_undo_then_redo_restores_positions_and_pins_exactly(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x, y - 100)])
    settle(app)
    after_first = app.session.state.positions.copy()
    pins_first = app.session.state.pinned.copy()
    pygame.key.set_mods(pygame.KMOD_SHIFT)
    post(pygame.MOUSEBUTTONDOWN, pos=point_px(app, 5), button=1)
    app.frame()
    pygame.key.set_mods(0)
    x, y = point_px(app, 15)
    drag(app, (x, y), [(x + 40, y + 60), (x + 80, y + 60)])
    settle(app)
    after_second = app.session.state.positions.copy()
    pins_second = app.session.state.pinned.copy()
    assert pins_second[5] and not pins_first[5]

    key(app, pygame.K_z, pygame.KMOD_CTRL)
    assert np.array_equal(app.session.state.positions, after_first)
    # Undo brings back the pins as they were when the push started (point 5 pinned just before it).
    assert np.array_equal(app.session.state.pinned, pins_second)
    key(app, pygame.K_z, pygame.KMOD_CTRL)
    assert np.array_equal(app.session.state.positions, app.session.initial.positions)
    key(app, pygame.K_y, pygame.KMOD_CTRL)
    assert np.array_equal(app.session.state.positions, after_first)
    key(app, pygame.K_z, pygame.KMOD_CTRL | pygame.KMOD_SHIFT)  # the other redo chord
    assert np.array_equal(app.session.state.positions, after_second)
    assert np.array_equal(app.session.state.pinned, pins_second)
    replay = run_scene(app.session.recorded_scene(), engine="plain")
    assert np.array_equal(replay.state.positions, after_second)

    # Reset goes back to the initial state and loses nothing: redo replays both pushes.
    key(app, pygame.K_r)
    assert np.array_equal(app.session.state.positions, app.session.initial.positions)
    assert np.array_equal(app.session.state.pinned, app.session.initial.pinned)
    key(app, pygame.K_y, pygame.KMOD_CTRL)
    key(app, pygame.K_y, pygame.KMOD_CTRL)
    assert np.array_equal(app.session.state.positions, after_second)


def test_save_load_replay_round_trip_and_recovery(tmp_path: Path) -> None:
    asset_before = FIG2A.read_bytes()
    app = make_app(tmp_path)
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x - 30, y - 90)], frames_per_move=3)
    settle(app)
    recovery = tmp_path / "mine.recovery.json"
    assert recovery.exists()  # written as soon as the push finished, before any save
    recovered = run_scene(load_scene(recovery), engine="plain")
    assert np.array_equal(recovered.state.positions, app.session.state.positions)
    x, y = point_px(app, n // 2)
    drag(app, (x, y), [(x, y + 50)])
    settle(app)
    key(app, pygame.K_s, pygame.KMOD_CTRL)
    saved = tmp_path / "mine.session.json"
    assert saved.exists() and not recovery.exists()
    assert FIG2A.read_bytes() == asset_before  # the shipped scene is never overwritten
    scene = load_scene(saved)
    assert len(scene.pushes) == 2 and scene.params == app.session.params
    replay = run_scene(scene, engine="plain")
    assert np.array_equal(replay.state.positions, app.session.state.positions)

    # Opening the saved session puts its pushes on the redo stack: redo replays them exactly.
    again = make_app(tmp_path, scene=saved)
    key(again, pygame.K_y, pygame.KMOD_CTRL)
    key(again, pygame.K_y, pygame.KMOD_CTRL)
    assert np.array_equal(again.session.state.positions, replay.state.positions)


def test_recovery_file_is_restored_on_the_next_start(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x, y - 80)])
    settle(app)
    crashed = app.session.state.positions.copy()
    # No save: the next start offers the recovery file; confirming restores the pushes.
    asked = make_app(tmp_path, recover=None)
    assert asked.dialogs.dialog is not None
    asked.confirm()
    assert np.array_equal(asked.session.state.positions, crashed)
    restored = make_app(tmp_path, recover=True)
    assert np.array_equal(restored.session.state.positions, crashed)
    assert len(restored.session.history) == 1


def test_screenshot_is_written_not_blank_and_scaled(tmp_path: Path) -> None:
    app = make_app(tmp_path, screenshot_scale=2.0)
    key(app, pygame.K_p)
    shots = list((tmp_path / "shots").glob("fig2a-*.png"))
    assert len(shots) == 1 and app.file_state.last_screenshot == shots[0]
    assert str(shots[0]) in app.status_lines()[0]  # the path is shown on screen
    img = pygame.image.load(str(shots[0]))
    w, h = app.view.size_px
    assert img.get_size() == (2 * w, 2 * h)  # the view only (no panel), at the chosen scale
    pixels = pygame.surfarray.array3d(img).reshape(-1, 3)
    colours = {tuple(c) for c in pixels[:: max(1, len(pixels) // 20000)]}
    assert len(colours) > 10
    # The robot's passive colour (draw.palette) is in the picture.
    from draw.palette import ROLE_COLOURS
    from sim_core.model.roles import PASSIVE

    assert (np.abs(pixels.astype(int) - ROLE_COLOURS[PASSIVE]).sum(axis=1) < 30).sum() > 50


def test_help_overlay_lists_every_control_and_opens_on_first_start(tmp_path: Path) -> None:
    state = tmp_path / "first" / "state.json"
    app = make_app(tmp_path, state_file=state, show_help=None)
    assert app.view_state.help_visible and state.exists()
    drawn = dict(app.view_state.help_rows)
    for control in controls.CONTROLS:
        assert drawn[control.trigger] == control.description
        for k in control.keys:
            assert k.label in control.trigger
    key(app, pygame.K_F1)
    assert not app.view_state.help_visible and app.view_state.help_rows == []
    key(app, pygame.K_h)
    assert app.view_state.help_visible
    second = make_app(tmp_path, state_file=state, show_help=None)
    assert not second.view_state.help_visible  # only the first start opens it


def test_every_bound_key_dispatches_its_own_action() -> None:
    seen = set()
    for control in controls.CONTROLS:
        for k in control.keys:
            assert controls.action_for_key(k.code, k.mods) == control.action
            seen.add((k.code, k.mods))
    assert len(seen) == sum(len(c.keys) for c in controls.CONTROLS)  # no chord bound twice
    assert controls.action_for_key(pygame.K_z, 0) is None  # zoom moved off Z: Ctrl+Z is undo
    assert controls.action_for_key(pygame.K_PAGEUP, 0) == "zoom_in"
    assert controls.action_for_key(pygame.K_z, pygame.KMOD_LCTRL) == "undo"
    assert controls.action_for_key(pygame.K_q, 0) is None


def test_docs_key_table_matches_the_code() -> None:
    page = (ROOT / "docs" / "sandbox.md").read_text(encoding="utf-8")
    m = re.search(r"<!-- sandbox-keys -->\n(.*?)<!-- /sandbox-keys -->", page, re.S)
    assert m, "docs/sandbox.md needs the generated key table between sandbox-keys markers"
    assert m.group(1) == controls.markdown_table()


def test_parameter_change_with_pushes_reruns_them_and_replays_exactly(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    fresh = app.session.params.with_changes(speed_um_per_s=50.0)
    assert app.request_params(fresh) == "applied"  # no push yet: simply used from the next push
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x, y - 120)])
    settle(app)
    shape = app.session.state.positions.copy()
    softer = app.session.params.with_changes(alpha=0.3)  # net takes alpha <= 0.5
    assert app.request_params(softer) == "asked" and app.dialogs.dialog is not None
    assert np.array_equal(app.session.state.positions, shape)  # nothing changes before the answer
    app.confirm()
    assert app.session.params == softer
    assert not np.array_equal(app.session.state.positions, shape)  # the push was re-run under alpha 0.3
    saved = load_scene(app.save())
    assert saved.params == softer
    assert np.array_equal(run_scene(saved, engine="plain").state.positions, app.session.state.positions)

    shorter = softer.with_changes(rest_length_um=2.5)
    assert app.request_params(shorter) == "asked"
    app.confirm()
    assert app.session.history == [] and len(app.session.state.positions) == 2 * (n - 1) + 1


def test_parameter_panel_rejects_bad_values_with_a_message(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    before = app.session.params
    app.panel.entries["alpha"].set_text("1.5")
    app.do("apply_params")
    assert app.session.params == before
    assert "alpha" in app.message and "not applied" in app.message


def test_scene_picker_keys_cycle_through_assets(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    names = sorted(p.stem for p in SCENES.glob("*.json"))
    key(app, pygame.K_RIGHTBRACKET)
    assert app.file_state.scene_path.stem == names[(names.index("fig2a") + 1) % len(names)]
    key(app, pygame.K_LEFTBRACKET)
    assert app.file_state.scene_path.stem == "fig2a"


def test_zoom_at_cursor_keeps_the_point_under_it(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    n = len(app.session.state.positions)
    pos = point_px(app, n // 2)
    under = app.view.to_um(pos)
    post(pygame.MOUSEMOTION, pos=pos, rel=(0, 0), buttons=(0, 0, 0))
    post(pygame.MOUSEWHEEL, x=0, y=3, precise_x=0.0, precise_y=3.0, flipped=False)
    app.frame()
    assert app.view.px_per_um > 4.0 * 1.0 and app.view_state.hover == n // 2
    assert np.allclose(app.view.to_um(pos), under)


@pytest.mark.parametrize(
    "args",
    [["sandbox", "no/such/scene.json"], ["sandbox", str(FIG2A), "--scale", "0"]],
)
def test_bad_input_exits_2_with_one_line(args: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    import main

    assert main.main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1


def test_bad_scene_content_is_one_line_naming_the_field(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import main

    bad = tmp_path / "bad.json"
    bad.write_text(FIG2A.read_text().replace('"alpha": 0.5', '"alpha": 2'))
    assert main.main(["sandbox", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "model.alpha" in err and str(bad) in err


def test_target_is_drawn_with_a_live_shape_distance(tmp_path: Path) -> None:
    app = make_app(tmp_path, scene=SCENES / "fig4b-U.json", target="U")
    assert app.session_state.targets is not None and app.render_frame().target is not None
    before = app.session_state.targets.distance(app.session.state)
    assert f"{before.mean_um:.2f} µm" in app.status_lines()[1]
    n = len(app.session.state.positions)
    x, y = point_px(app, n // 2)
    drag(app, (x, y), [(x, y + 60)])
    settle(app)
    after = app.session_state.targets.distance(app.session.state)
    assert after.mean_um != before.mean_um
    assert f"{after.mean_um:.2f} µm" in app.status_lines()[1]
    key(app, pygame.K_k)
    assert app.render_frame().target is None


def test_bad_target_exits_2_with_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import main

    assert main.main(["sandbox", str(SCENES / "fig4b-U.json"), "--target", str(tmp_path / "none.csv")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1


def test_steps_per_frame_control_and_right_drag_pan(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    key(app, pygame.K_EQUALS)
    key(app, pygame.K_EQUALS)
    assert app.play_state.steps_per_frame == 4
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    post(pygame.MOUSEBUTTONDOWN, pos=(x, y), button=1)
    app.frame()
    post(pygame.MOUSEMOTION, pos=(x, y - 200), rel=(0, -200), buttons=(1, 0, 0))
    app.frame()
    app.frame()
    assert app.session.push_steps() == 12  # 4 time steps in each frame from the press on (3 frames)
    key(app, pygame.K_MINUS)
    assert app.play_state.steps_per_frame == 2
    post(pygame.MOUSEBUTTONUP, pos=(x, y - 200), button=1)
    settle(app)
    centre = app.view.center_um
    post(pygame.MOUSEBUTTONDOWN, pos=(300, 300), button=3)
    post(pygame.MOUSEMOTION, pos=(340, 280), rel=(40, -20), buttons=(0, 0, 1))
    post(pygame.MOUSEBUTTONUP, pos=(340, 280), button=3)
    app.frame()
    ppu = app.view.px_per_um
    assert np.allclose(app.view.center_um, (centre[0] - 40 / ppu, centre[1] - 20 / ppu))
    assert len(app.session.history) == 1  # panning pushed nothing


def test_compile_message_is_on_screen_before_the_kernel_compiles(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import sim_core.model

    seen: list[int] = []

    def warm_up() -> None:
        shot = pygame.display.get_surface()
        ink = pygame.surfarray.array3d(shot).reshape(-1, 3).astype(int)
        seen.append(int((ink.sum(axis=1) < 200).sum()))  # dark text pixels

    # The sandbox asks the model's face; faked there, the test needs no numba.
    monkeypatch.setattr(sim_core.model, "compile_status", lambda: "needs-compile")
    monkeypatch.setattr(sim_core.model, "warm_up", warm_up)
    make_app(tmp_path, engine="auto")  # the plain engine never loads the kernel
    assert len(seen) == 1 and seen[0] > 100


def click(app: SandboxApp, pos: tuple[int, int], frames: int = 3) -> None:
    post(pygame.MOUSEMOTION, pos=pos, rel=(0, 0), buttons=(0, 0, 0))
    app.frame()
    post(pygame.MOUSEBUTTONDOWN, pos=pos, button=1)
    app.frame()
    post(pygame.MOUSEBUTTONUP, pos=pos, button=1)
    for _ in range(frames):
        app.frame()


def test_panel_apply_and_dialog_buttons_work_through_mouse_clicks(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x, y - 80)])
    settle(app)
    app.panel.entries["alpha"].set_text("0.3")
    click(app, app.panel.apply_button.rect.center)
    assert app.dialogs.dialog is not None and app.session.params.alpha == 0.5
    cancel = app.dialogs.dialog.cancel_button.rect.center
    click(app, cancel)
    assert app.dialogs.dialog is None and app.session.params.alpha == 0.5
    assert app.panel.entries["alpha"].get_text() == "0.5"  # the panel shows what is in force again
    app.panel.entries["alpha"].set_text("0.3")
    click(app, app.panel.apply_button.rect.center)
    click(app, app.dialogs.dialog.confirm_button.rect.center)  # type: ignore[union-attr]
    assert app.dialogs.dialog is None and app.session.params.alpha == 0.3
    assert len(app.session.history) == 1
    replay = run_scene(app.session.recorded_scene(), engine="plain")
    assert np.array_equal(replay.state.positions, app.session.state.positions)


def test_command_line_runs_frames_and_refuses_to_hang_without_a_screen(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import main

    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    state = ["--state-file", str(tmp_path / "state.json"), "--save", str(tmp_path / "x.session.json")]
    assert main.main(["sandbox", str(FIG2A), "--frames", "3", *state]) == 0
    assert main.main(["sandbox", str(FIG2A), *state]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1 and "--frames" in err
    assert main.main(["sandbox", str(FIG2A), "--frames", "3", "--save", str(tmp_path / "no" / "x.json")]) == 2


def test_unwritable_save_is_a_message_not_a_crash(tmp_path: Path) -> None:
    app = make_app(tmp_path, save_path=tmp_path / "gone" / "x.session.json")
    assert app.save() is None and "not saved" in app.message


def test_scene_picker_opens_the_clicked_scene(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    menu = app.panel.scene_menu
    click(app, menu.rect.center)
    items = menu.current_state.options_selection_list.item_list  # type: ignore[union-attr]
    pick = next(i for i in items if i["text"] == "fig3b")
    click(app, pick["button_element"].rect.center, frames=6)
    assert app.file_state.scene_path == SCENES / "fig3b.json"
    assert app.session.scene.name == load_scene(SCENES / "fig3b.json").name


def test_screenshots_option_naming_a_file_is_refused_at_start_up(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import main

    a_file = tmp_path / "shots.png"
    a_file.write_bytes(b"not a folder")
    for shots in (a_file, a_file / "sub"):
        args = ["sandbox", str(FIG2A), "--frames", "1", "--screenshots", str(shots)]
        assert main.main([*args, "--state-file", str(tmp_path / "state.json")]) == 2
        err = capsys.readouterr().err
        assert err.startswith("error: command line: --screenshots") and err.count("\n") == 1
        assert "is a file" in err
    assert a_file.read_bytes() == b"not a folder"
