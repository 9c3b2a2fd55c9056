"""The sandbox's rod ghost (key M): off at start, the rod's shape for the session's pushes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pygame

from sandbox import rod_ghost
from sim_core.files.assets import REFERENCE_ROD
from sim_core.model.params import ModelParams
from sim_core.model.runner import run_scene
from sim_core.rod.params import rod_from_dict
from tests.conftest import SCENES
from tests.sandbox.test_sandbox_driven_by_posted_events import drag, key, make_app, point_px, settle


def catch_up(app, frames: int = 500) -> None:
    ghost = app.session_state.rod_ghost
    for _ in range(frames):
        app.frame()
        if ghost._run is None and len(ghost._done) == len(app.session.history):
            return
    raise AssertionError("the ghost did not catch up")


def orange_pixels(app) -> int:
    app.hud.draw()
    pixels = pygame.surfarray.pixels3d(app.screen)
    hit = (pixels[:, :, 0] == rod_ghost.COLOUR[0]) & (pixels[:, :, 1] == rod_ghost.COLOUR[1])
    return int(np.count_nonzero(hit & (pixels[:, :, 2] == rod_ghost.COLOUR[2])))


def test_ghost_is_off_at_start_and_shows_the_rods_shape_of_the_pushes(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    assert not app.session_state.rod_ghost.visible and orange_pixels(app) == 0
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x, y - 30 * k) for k in range(1, 5)])
    settle(app)
    key(app, pygame.K_m)
    assert app.session_state.rod_ghost.visible and "rod ghost" in app.message
    catch_up(app)
    expected = run_scene(
        app.session.recorded_scene().with_rod(rod_from_dict(json.loads(REFERENCE_ROD.read_text())))
    )
    assert np.array_equal(app.session_state.rod_ghost.state.positions, expected.state.positions)
    # Mechanics and the geometric prediction differ: the ghost is not the live shape.
    assert np.abs(app.session_state.rod_ghost.state.positions - app.session.state.positions).max() > 1.0
    assert orange_pixels(app) > 50
    key(app, pygame.K_m)
    assert not app.session_state.rod_ghost.visible and orange_pixels(app) == 0


def test_ghost_follows_a_live_drag_and_restarts_on_undo(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    key(app, pygame.K_m)
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x, y - 40 * k) for k in range(1, 4)])
    settle(app)
    catch_up(app)
    lifted = app.session_state.rod_ghost.state.positions[n - 1]
    assert np.array_equal(lifted, app.session.state.positions[n - 1])  # its stress point ended there too
    key(app, pygame.K_z, pygame.KMOD_CTRL)
    app.frame()
    assert app.session_state.rod_ghost._done == [] and np.array_equal(
        app.session_state.rod_ghost.state.positions, app.session.state.positions
    )


def test_a_rod_scene_runs_live_under_follow_with_its_rod_as_the_ghost(tmp_path: Path) -> None:
    data = json.loads((SCENES / "fig2a.json").read_text())
    data["model"]["reading"] = "rod"
    data["model"]["rod"] = {"bending_stiffness_nN_um2": 50.0, "mu": 1.0, "normal_load_nN_per_um": 1.0}
    path = tmp_path / "fig2a-rod.json"
    path.write_text(json.dumps(data))
    app = make_app(tmp_path, path)
    assert app.session.params.reading == ModelParams().reading  # the default geometric reading
    assert app.session_state.rod_ghost.visible and app.session_state.rod_ghost.rod.bending_stiffness == 50.0
