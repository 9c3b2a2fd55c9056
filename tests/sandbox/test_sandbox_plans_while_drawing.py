"""Planning to the target from inside the sandbox, driven by posted events (SDL dummy driver).

The plan runs in a worker thread while frames keep being drawn; it must be
the plan :func:`sim_core.studies.plan.plan` makes for the same scene, target and
budget, and its playback (time step by time step) must leave the positions a
headless run of the saved scene gives, to the last bit.
"""

from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np
import pygame
import pytest

from sandbox.app import SandboxApp
from sandbox.target import load_target
from sim_core.files.scene import load_scene
from sim_core.model.runner import run_scene
from sim_core.studies.plan import PlanOptions, default_driven, live_distance, plan
from tests.conftest import SCENES
from tests.sandbox.test_sandbox_driven_by_posted_events import click, key, make_app

U_SCENE = SCENES / "fig4b-U.json"
EVALUATIONS = 12
PROGRESS = re.compile(r"Planning\.\.\. (\d+)/(\d+) model runs, best (\d+\.\d+) um")
HUD_DISTANCE = re.compile(r"target: mean (\d+\.\d+) µm \((\d+\.\d+) %\), max (\d+\.\d+) µm")


def plan_frames(app: SandboxApp, timeout_s: float = 60.0) -> list[str]:
    """Run frames until the worker's plan has arrived; return the status lines drawn meanwhile."""
    lines = []
    t0 = time.perf_counter()
    while app.play_state.planner is not None:
        assert time.perf_counter() - t0 < timeout_s, "the plan did not finish"
        app.frame()
        lines.append(app.status_lines()[0])
    return lines


@pytest.mark.slow  # plans to a letter
def test_plan_key_plans_in_the_background_then_plays_the_cli_plan_back_visibly(tmp_path: Path) -> None:
    app = make_app(tmp_path, scene=U_SCENE, target="U", plan_evaluations=EVALUATIONS)
    initial = app.session.state.positions.copy()
    assert len(app.session.redo_stack) == 1  # the scene file's own push
    key(app, pygame.K_l)
    assert app.dialogs.dialog is not None and app.play_state.planner is None, "replacing pushes asks first"
    app.confirm()
    assert app.play_state.planner is not None
    lines = plan_frames(app)
    # The window kept drawing while the planner worked, and said how far it was.
    progress = [m for m in map(PROGRESS.search, lines) if m]
    assert len(lines) >= 3 and progress
    assert int(progress[-1].group(1)) > 0 and "from the initial state" in lines[-2]

    scene = load_scene(U_SCENE).with_pushes(())
    targets = load_target("U", scene)
    direct = plan(
        scene,
        targets,
        PlanOptions(driven=default_driven(scene, targets), evaluations=EVALUATIONS, engine="plain"),
    )
    s = app.session
    assert list(reversed(s.redo_stack)) == list(direct.scene.pushes)  # the same plan, to the last bit
    # It starts from the initial state; the frame the plan arrived in took its first time step.
    playback = app.play_state.playback
    assert playback is not None and playback.run is not None and playback.run.steps == 1
    assert np.array_equal(playback.before.positions, initial) and not s.history  # type: ignore[union-attr]

    # Played back step by step, not jumped to the end.
    frames = 0
    midway = False
    while app.play_state.playback is not None:
        app.frame()
        frames += 1
        run = app.play_state.playback.run if app.play_state.playback is not None else None
        if run is not None and run.steps > 1:
            midway = True
            assert app.status_lines()[0].startswith("playing the plan: push 1/1")
            assert f"push steps {run.steps} |" in app.status_lines()[1]
            assert app.render_frame().target is not None
        assert frames < 5000
    steps = s.history[0].steps
    assert midway and frames + 1 == steps  # one time step per frame (the first in the arrival frame)
    final = s.state.positions.copy()
    assert np.array_equal(final, direct.final_points["robot"])

    # The HUD shows the planner's own distance.
    shown = HUD_DISTANCE.search(app.status_lines()[1])
    d = live_distance(s.state, targets)[0]
    assert shown is not None
    assert shown.groups() == (f"{d.mean_um:.2f}", f"{d.mean_pct:.1f}", f"{d.max_um:.1f}")
    assert abs(d.mean_um - direct.distance.mean_um) < 1e-12

    # Saved, the plan replays headless to the same positions; undo and redo step through it.
    key(app, pygame.K_s, pygame.KMOD_CTRL)
    saved = load_scene(app.file_state.save_path)
    assert saved.pushes == direct.scene.pushes
    assert np.array_equal(run_scene(saved, engine="plain").state.positions, final)
    key(app, pygame.K_z, pygame.KMOD_CTRL)
    assert np.array_equal(s.state.positions, initial)
    key(app, pygame.K_y, pygame.KMOD_CTRL)
    assert np.array_equal(s.state.positions, final)


def test_esc_cancels_the_plan_and_keeps_the_pushes(tmp_path: Path) -> None:
    app = make_app(tmp_path, scene=U_SCENE, target="U", plan_evaluations=400)
    pushes = list(app.session.redo_stack)
    click(app, next(b for b, a in app.panel.buttons.items() if a == "plan").rect.center, frames=2)
    assert app.dialogs.dialog is not None
    click(app, app.dialogs.dialog.confirm_button.rect.center)
    assert app.play_state.planner is not None, "the panel's Plan to target button starts the plan"
    job = app.play_state.planner
    assert app.panel.plan_button.text == "Cancel plan"
    key(app, pygame.K_ESCAPE)
    assert app.window.alive, "Esc while planning cancels the plan, not the sandbox"
    plan_frames(app)
    assert job.cancelled and job.count < 400
    assert app.play_state.playback is None and app.session.redo_stack == pushes and "cancelled" in app.message
    assert app.panel.plan_button.text == "Plan to target"


@pytest.mark.slow  # plans to a letter
def test_no_target_is_refused_pushes_wait_while_planning_playback_steps_and_undoes(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    key(app, pygame.K_l)
    assert app.play_state.planner is None and "--target" in app.message

    app = make_app(tmp_path, scene=U_SCENE, target="U", plan_evaluations=EVALUATIONS)
    key(app, pygame.K_l)
    app.confirm()
    key(app, pygame.K_y, pygame.KMOD_CTRL)  # redo while planning: refused, said on screen
    assert not app.session.history and "planning" in app.message
    plan_frames(app)
    playback = app.play_state.playback
    assert playback is not None and playback.run is not None
    initial = playback.before.positions.copy()  # type: ignore[union-attr]
    key(app, pygame.K_SPACE)  # pause and single steps work on the playback as on a drag
    steps = playback.run.steps
    key(app, pygame.K_o)
    assert playback.run.steps == steps + 1
    key(app, pygame.K_z, pygame.KMOD_CTRL)  # undo takes back the planned push in progress
    assert app.play_state.playback is None and not app.session.history
    assert np.array_equal(app.session.state.positions, initial)
    planned = app.session.recorded_scene().with_pushes(list(reversed(app.session.redo_stack)))
    key(app, pygame.K_y, pygame.KMOD_CTRL)
    assert np.array_equal(app.session.state.positions, run_scene(planned, engine="plain").state.positions)


def test_bad_plan_budget_is_a_one_line_error(capsys: pytest.CaptureFixture[str]) -> None:
    import main

    args = ["sandbox", str(U_SCENE), "--target", "U", "--plan-evaluations", "-1", "--frames", "1"]
    assert main.main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--plan-evaluations" in err and ">= 0" in err
