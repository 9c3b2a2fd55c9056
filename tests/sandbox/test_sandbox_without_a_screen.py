"""The sandbox where there is no screen: a clear refusal, and ``--frames N`` that leaves files."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pygame

from sim_core.files.scene import load_scene
from tests.conftest import ROOT, SCENES

FIG2A = SCENES / "fig2a.json"


def _no_screen_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env.pop("SDL_VIDEODRIVER", None)
    env.pop("SDL_VIDEO_DRIVER", None)
    return env


def test_no_display_and_no_driver_is_one_line_and_exit_2(tmp_path: Path) -> None:
    state = tmp_path / "state.json"
    cmd = [sys.executable, str(ROOT / "main.py"), "sandbox", str(FIG2A), "--state-file", str(state)]
    done = subprocess.run(cmd, env=_no_screen_env(), capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: sandbox: no screen found")
    assert "--frames" in lines[0] and "replay" in lines[0]
    assert list(tmp_path.iterdir()) == []  # nothing written, not even the state file


def test_frames_without_a_screen_leave_the_last_frame_and_the_session(tmp_path: Path) -> None:
    shot, save = tmp_path / "last.png", tmp_path / "mine.session.json"
    cmd = [sys.executable, str(ROOT / "main.py"), "sandbox", str(FIG2A), "--frames", "2",
           "--state-file", str(tmp_path / "state.json"), "--shot", str(shot), "--save", str(save),
           "--size", "800x600", "--no-recover"]  # fmt: skip
    env = _no_screen_env()
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    image = pygame.image.load(str(shot))
    assert image.get_size() == (800, 600)  # the whole window
    saved, scene = load_scene(save), load_scene(FIG2A)
    assert len(saved.pushes) == 0  # no push was made in two frames
    assert saved.name == scene.name and saved.params == scene.params


def test_shot_needs_frames_and_an_existing_folder(tmp_path: Path) -> None:
    import main

    os.environ["SDL_VIDEODRIVER"] = "dummy"
    base = ["sandbox", str(FIG2A), "--state-file", str(tmp_path / "state.json")]
    assert main.main([*base, "--shot", str(tmp_path / "a.png")]) == 2
    assert main.main([*base, "--frames", "1", "--shot", str(tmp_path / "no" / "a.png")]) == 2
    assert not (tmp_path / "a.png").exists()
