"""The sandbox's background image, calibration and hand tracing, driven by posted events."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pygame
import pytest

from observe import synth
from observe.pixels import PixelMap
from sandbox.app import AppOptions, SandboxApp
from sim_core.files.scene import load_scene, save_scene, scene_from_dict
from tests.builders import scene_dict

S = 0.5
ROWS, COLS = 200, 320


def scene_file(tmp: Path) -> Path:
    data = scene_dict([{"polyline_um": [[20, 20], [140, 20]]}], pushes=None)
    path = tmp / "s.json"
    save_scene(scene_from_dict(data, str(path)), path)
    return path


def image_file(tmp: Path) -> Path:
    """A dark image, one bright filament along y = 60 um from x = 30 to 130 um, and a 50 px
    scale bar's ends at pixels (200, 180) and (250, 180)."""
    m = PixelMap(S, ROWS)
    line = m.to_px(np.array([[30.0, 60.0], [130.0, 60.0]]))
    img = synth.render((ROWS, COLS), [line], synth.Look(debris=0, scale_bar_um=0, contrast=0.8), S)
    path = tmp / "bg.png"
    synth.write_png(path, img)  # PNG: no scale tags
    return path


def make_app(tmp: Path, **changes: object) -> SandboxApp:
    opts = {
        "screenshots": tmp / "shots",
        "save_path": tmp / "mine.session.json",
        "state_file": tmp / "state.json",
        "show_help": False,
        "recover": False,
        "engine": "plain",
        **changes,
    }
    app = SandboxApp(scene_file(tmp), AppOptions(**opts))  # type: ignore[arg-type]
    pygame.event.clear()
    app.play_state.paused = True
    app.frame()
    return app


def key(app: SandboxApp, code: int, text: str = "") -> None:
    pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=code, mod=0, unicode=text, scancode=0))
    pygame.event.post(pygame.event.Event(pygame.KEYUP, key=code, mod=0, unicode=text, scancode=0))
    app.frame()


def click(app: SandboxApp, pos: tuple[float, float]) -> None:
    p = (round(pos[0]), round(pos[1]))
    pygame.event.post(pygame.event.Event(pygame.MOUSEBUTTONDOWN, pos=p, button=1))
    pygame.event.post(pygame.event.Event(pygame.MOUSEBUTTONUP, pos=p, button=1))
    app.frame()


def brightness(app: SandboxApp, xy_um: tuple[float, float]) -> int:
    x, y = app.view.to_px(np.asarray(xy_um))
    return sum(app.screen.get_at((round(x), round(y)))[:3])


def test_background_aligned_in_um_with_opacity_and_toggle(tmp_path: Path) -> None:
    app = make_app(tmp_path, background=str(image_file(tmp_path)), um_per_px=S)
    app.view.center_um, app.view.px_per_um = (80.0, 60.0), 4.0
    app.frame()
    on, off = brightness(app, (80.0, 60.0)), brightness(app, (80.0, 70.0))
    assert on > off + 150  # the filament shows where its um say (the dark ground 10 um beside it)
    key(app, pygame.K_COMMA)
    assert app.image_tools.background.opacity == pytest.approx(0.6)
    key(app, pygame.K_PERIOD)
    key(app, pygame.K_PERIOD)
    assert app.image_tools.background.opacity == pytest.approx(0.8)
    key(app, pygame.K_b)
    assert not app.image_tools.background.visible
    assert brightness(app, (80.0, 70.0)) > off + 300  # the sandbox's pale ground again
    app.window.alive = False


def test_calibration_sets_and_saves_um_per_px(tmp_path: Path) -> None:
    app = make_app(tmp_path, background=str(image_file(tmp_path)))  # no scale: 1 um per px assumed
    bg = app.image_tools.background
    assert bg.pixel_map.um_per_px == 1.0
    app.view.center_um, app.view.px_per_um = (160.0, 100.0), 2.0  # the whole 320 x 200 um image
    key(app, pygame.K_c)
    for col in (200.0, 250.0):  # the ends of a bar 50 image px long
        click(app, app.view.to_px(bg.pixel_map.to_um(np.array([col, 180.0]))))
    for ch in "12.5":
        key(app, pygame.K_PERIOD if ch == "." else getattr(pygame, f"K_{ch}"), ch)
    key(app, pygame.K_RETURN)
    assert bg.pixel_map.um_per_px == pytest.approx(12.5 / 50, rel=0.02)  # clicks land on whole screen px
    saved = load_scene(tmp_path / "mine.session.json")
    assert saved.image is not None and saved.image["um_per_px"] == pytest.approx(0.25, rel=0.02)
    assert saved.image["path"] == "bg.png" and saved.image["size_px"] == [COLS, ROWS]
    # ...and the commands use it for a file without tags (the PNG has none).
    from observe.scale import resolve_um_per_px

    s, source = resolve_um_per_px("bg.png", None, None, "none", saved)
    assert s == saved.image["um_per_px"] and "image record" in source
    app.window.alive = False


def test_trace_tool_places_a_robot_along_clicks(tmp_path: Path) -> None:
    app = make_app(tmp_path, background=str(image_file(tmp_path)), um_per_px=S)
    key(app, pygame.K_a)
    clicks = [(30.0, 60.0), (60.0, 61.0), (95.0, 60.0), (130.0, 60.0)]
    for xy in clicks:
        click(app, app.view.to_px(np.asarray(xy)))
    key(app, pygame.K_BACKSPACE)  # drops the last click
    click(app, app.view.to_px(np.asarray(clicks[-1])))
    key(app, pygame.K_RETURN)
    names = [r.name for r in app.session.scene.robots]
    assert names == ["robot", "traced"]
    poly = np.asarray(app.session.scene.robots[1].polyline_um)
    tol = 1.0 / app.view.px_per_um  # a click lands on a whole screen pixel
    assert np.allclose(poly, clicks, atol=tol)
    assert app.session.state.robot("traced").count > 2
    app.window.alive = False


def test_escape_cancels_and_keys_pass_through_without_a_tool(tmp_path: Path) -> None:
    app = make_app(tmp_path)  # no background at all
    key(app, pygame.K_b)
    assert "no background image" in app.message
    key(app, pygame.K_a)
    click(app, (100, 100))
    key(app, pygame.K_ESCAPE)
    assert app.image_tools.mode is None and len(app.session.scene.robots) == 1
    app.window.alive = False


def test_scene_recorded_image_is_the_default_background(tmp_path: Path) -> None:
    import main

    img = image_file(tmp_path)
    traced = tmp_path / "traced.json"
    assert main.main(["trace", str(img), "--out", str(traced), "--um-per-px", str(S)]) == 0
    opts = {"save_path": tmp_path / "m.json", "state_file": tmp_path / "st.json", "show_help": False}
    app = SandboxApp(traced, AppOptions(recover=False, engine="plain", **opts))  # type: ignore[arg-type]
    bg = app.image_tools.background
    assert bg is not None and bg.pixel_map.um_per_px == S and bg.scale_source == "the scene's image record"
    app.window.alive = False


def test_bad_background_is_a_one_line_error(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import main

    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not an image")
    assert main.main(["sandbox", str(scene_file(tmp_path)), "--background", str(bad), "--frames", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: {bad}: cannot decode the image") and "\n" not in err


def test_video_background_follows_the_model_time(tmp_path: Path) -> None:
    frames = [np.full((ROWS, COLS), 20 * (k + 1), dtype=np.uint8) for k in range(6)]
    synth.write_tiff_stack(tmp_path / "v.tif", np.stack(frames), S, fps=10)  # one frame per 0.1 s step
    app = make_app(tmp_path, background=str(tmp_path / "v.tif"))
    bg = app.image_tools.background
    assert bg.frames is not None and bg.frame_index == 0
    app.play_state.paused = False
    end = app.view.to_px(app.session.state.positions[-1])
    pygame.event.post(
        pygame.event.Event(pygame.MOUSEBUTTONDOWN, pos=(round(end[0]), round(end[1])), button=1)
    )
    for k in range(3):  # drag up: one model step per frame
        pos = (round(end[0]), round(end[1]) - 20 * (k + 1))
        pygame.event.post(pygame.event.Event(pygame.MOUSEMOTION, pos=pos, rel=(0, -20), buttons=(1, 0, 0)))
        app.frame()
    steps = app.session.drag.run.steps
    assert steps >= 2 and bg.frame_index == min(5, steps)
    app.window.alive = False
