"""Shift+L, "plan again from here": a plan toward the target from the rod ghost's shape.

Driven by posted key and mouse events on the real sandbox (SDL dummy driver).
The plan must be the one :func:`sim_core.studies.plan` makes from the ghost's
shape (not from the live model's shape, nor from the initial state), must leave
the pushes made alone, must be drawn over the ghost, and every refusal must say
why on the status line.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pygame
import pytest

from sandbox import rod_ghost
from sandbox.app import SandboxApp
from sim_core.model import ChainState
from sim_core.studies import PlanOptions, StartedScene, default_driven, plan
from tests.conftest import SCENES
from tests.sandbox.test_sandbox_driven_by_posted_events import drag, key, make_app, point_px, settle
from tests.sandbox.test_sandbox_rod_ghost import catch_up

U_SCENE = SCENES / "fig4b-U.json"
EVALUATIONS = 40


def plan_colour_pixels(app: SandboxApp) -> int:
    app.hud.draw()
    pixels = pygame.surfarray.pixels3d(app.screen)
    want = rod_ghost.PLAN_COLOUR
    hit = (pixels[:, :, 0] == want[0]) & (pixels[:, :, 1] == want[1]) & (pixels[:, :, 2] == want[2])
    return int(np.count_nonzero(hit))


def pull_tip(app: SandboxApp) -> None:
    """One push: the U scene's free end dragged 60 px up (the rod and the model then differ)."""
    n = len(app.session.state.positions)
    x, y = point_px(app, n - 1)
    drag(app, (x, y), [(x, y - 20 * k) for k in range(1, 4)])
    settle(app)


def wait_for_plan(app: SandboxApp, timeout_s: float = 120.0) -> list[str]:
    """Frames until the planner is done; the status lines drawn meanwhile."""
    lines, t0 = [], time.perf_counter()
    while app.play_state.planner is not None:
        assert time.perf_counter() - t0 < timeout_s, "the plan did not finish"
        app.frame()
        lines.append(app.status_lines()[0])
    return lines


@pytest.mark.slow  # plans to a letter
def test_shift_l_plans_from_the_rod_ghosts_shape_and_draws_the_path_over_it(tmp_path: Path) -> None:
    app = make_app(tmp_path, scene=U_SCENE, target="U", plan_evaluations=EVALUATIONS)
    pull_tip(app)
    key(app, pygame.K_m)
    catch_up(app)
    ghost = app.session_state.rod_ghost
    start = ghost.state.positions.copy()
    # The two shapes differ, so a plan from the model's shape would be another plan.
    assert np.abs(start - app.session.state.positions).max() > 1.0
    history = [e.spec for e in app.session.history]
    assert plan_colour_pixels(app) == 0

    key(app, pygame.K_l, pygame.KMOD_SHIFT)
    assert app.play_state.planner is not None
    lines = wait_for_plan(app)
    assert any("(from the rod ghost's shape; Esc cancels)" in line for line in lines[:-1])

    # The pushes made stay, nothing is played back, the model did not move.
    assert [e.spec for e in app.session.history] == history and app.play_state.playback is None
    scene = app.session.scene
    targets = app.session_state.targets.targets  # type: ignore[union-attr]
    g = ghost.state
    started = StartedScene.of(scene, ChainState(start, g.rest_um, g.pinned, g.robots))
    direct = plan(
        started,
        targets,
        PlanOptions(driven=default_driven(started, targets), evaluations=EVALUATIONS, engine="plain"),
    )
    want = [
        np.array([start[g.robot(s.robot).start + s.index], *s.path_um])
        for p in direct.scene.pushes
        for s in p.stress
    ]
    assert len(ghost.plan_paths) == len(want) >= 1
    for got, expected in zip(ghost.plan_paths, want):
        assert np.array_equal(got, expected)  # the same plan, from the ghost's points, to the last bit
    length = sum(float(np.hypot(*np.diff(p, axis=0).T).sum()) for p in want)
    d = direct.distance
    assert app.message == (
        f"planned again from the rod ghost's shape: {len(direct.scene.pushes)} push(es), "
        f"path {length:.0f} um (dark teal); the model predicts mean {d.mean_um:.2f} um "
        f"({d.mean_pct:.2f} %) from the target"
    )
    assert plan_colour_pixels(app) > 20

    # Undo changes the pushes: the ghost restarts and the stale path goes.
    key(app, pygame.K_z, pygame.KMOD_CTRL)
    app.frame()
    assert ghost.plan_paths == [] and plan_colour_pixels(app) == 0


def test_shift_l_without_a_target_says_so_and_plans_nothing(tmp_path: Path) -> None:
    app = make_app(tmp_path)  # Fig. 2A, no --target
    key(app, pygame.K_m)
    catch_up(app)
    key(app, pygame.K_l, pygame.KMOD_SHIFT)
    assert app.play_state.planner is None
    assert app.message.startswith("no target to plan for: start with --target")


def test_shift_l_with_the_ghost_hidden_says_to_show_it(tmp_path: Path) -> None:
    app = make_app(tmp_path, scene=U_SCENE, target="U")
    key(app, pygame.K_l, pygame.KMOD_SHIFT)
    assert app.play_state.planner is None
    assert app.message == "no rod ghost to plan from: press M to show it, then Shift+L"
    # Shown, then hidden again: still refused (the hidden ghost's shape is not planned from).
    key(app, pygame.K_m)
    catch_up(app)
    key(app, pygame.K_m)
    key(app, pygame.K_l, pygame.KMOD_SHIFT)
    assert app.play_state.planner is None and "press M" in app.message


def test_shift_l_while_the_ghost_is_still_making_the_pushes_waits_for_it(tmp_path: Path) -> None:
    app = make_app(tmp_path, scene=U_SCENE, target="U")
    pull_tip(app)
    # M and Shift+L in the same frame: the ghost has not taken a single rod step yet.
    pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=pygame.K_m, mod=0, unicode="", scancode=0))
    key(app, pygame.K_l, pygame.KMOD_SHIFT)
    ghost = app.session_state.rod_ghost
    assert ghost._done != [e.spec for e in app.session.history]  # it is behind the pushes
    assert app.play_state.planner is None
    assert app.message == "the rod ghost is still moving: plan again once it has made every push"
