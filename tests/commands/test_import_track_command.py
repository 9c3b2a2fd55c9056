"""``main.py import-track``: a tracked stress point (CSV) becomes a push of a scene."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import main
from sim_core.errors import InputError
from sim_core.files.scene import load_scene, save_scene
from sim_core.files.track_csv import read_track
from sim_core.model.runner import run_scene
from tests import builders
from tests.conftest import ROOT, SCENES

# Times chosen by hand: with dt_s = 0.1 they were measured after 0, 0, 1, 2, 3, 4, 10
# and 20 time steps (0.3 / 0.1 is 2.9999999999999996 in floats and must still be step 3).
TIMES = [0.0, 0.05, 0.1, 0.25, 0.3, 0.42, 1.0, 2.0]
STEPS = [0, 0, 1, 2, 3, 4, 10, 20]


def run_main(*args: str | Path) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k not in ("SDL_VIDEODRIVER", "DISPLAY")}
    return subprocess.run(
        [sys.executable, "main.py", *map(str, args)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def slow_track(path: Path) -> list[tuple[float, float]]:
    """A tracker-style export (extra columns, shuffled order) of the Fig. 2A stress end
    moving on from (150.4, 59.8) to (150.4, 70) in 2 s (5 um/s, slower than the model's 25)."""
    points = [(150.4, 59.8 + 10.2 * t / 2.0) for t in TIMES]
    lines = ["frame, y_um,quality,time_s, x_um"]
    lines += [f"{k},{y!r},0.9,{t!r},{x!r}" for k, (t, (x, y)) in enumerate(zip(TIMES, points))]
    path.write_text("\n".join(lines) + "\n")
    return points


@pytest.mark.slow  # import and replay in subprocesses
def test_import_track_appends_a_timed_push_that_replays(tmp_path):
    track = tmp_path / "track.csv"
    points = slow_track(track)
    new = tmp_path / "new.json"
    proc = run_main("import-track", track, "--scene", SCENES / "fig2a.json", "--out", new)
    assert proc.returncode == 0, proc.stderr
    scene = load_scene(new)
    original = load_scene(SCENES / "fig2a.json")
    assert scene.pushes[:-1] == original.pushes
    push = scene.pushes[-1]
    (stress,) = push.stress
    # After push 1 the pushed end sits at (150, 60): the point nearest the first tracked position.
    assert (stress.robot, stress.index) == ("robot", 28)
    assert stress.path_um == tuple(points)
    assert stress.path_steps == tuple(STEPS)
    assert push.release_step == STEPS[-1]

    out = tmp_path / "replay"
    proc = run_main("replay", new, "--out", out)
    assert proc.returncode == 0, proc.stderr
    result = json.loads((out / "result.json").read_text())
    expected = run_scene(scene)
    assert result["final_um"]["robot"] == expected.final_points()["robot"].tolist()
    # Measured timing: the stress point cannot finish before the last measurement.
    assert result["pushes"][1]["steps"] > STEPS[-1]
    assert result["pushes"][1]["stress"] == [{"robot": "robot", "index": 28}]


@pytest.mark.slow  # import and replay in subprocesses
def test_geometry_timing_runs_at_model_speed(tmp_path):
    track = tmp_path / "track.csv"
    points = slow_track(track)
    new = tmp_path / "new.json"
    # under follow the chain is still as soon as the point stops, so the push's steps are the
    # path's own (net goes on relaxing for tens of steps after it, whatever the timing)
    follow = tmp_path / "fig2a-follow.json"
    save_scene(builders.shipped_scene("fig2a", "follow"), follow)
    proc = run_main("import-track", track, "--scene", follow, "--out", new, "--timing", "geometry")
    assert proc.returncode == 0, proc.stderr
    push = load_scene(new).pushes[-1]
    assert push.stress[0].path_steps is None and push.release_step == 0
    assert push.stress[0].path_um == tuple(points)
    # 10.2 um at 2.5 um per step: far fewer steps than the 2 s the track took.
    assert run_scene(load_scene(new)).pushes[-1].steps < STEPS[-1]


@pytest.mark.slow  # import and replay in subprocesses
def test_robot_option_picks_the_point_on_that_robot(tmp_path):
    track = tmp_path / "track.csv"
    track.write_text("time_s,x_um,y_um\n0,0,100\n0.5,-5,100\n")
    new = tmp_path / "new.json"
    scene_path = SCENES / "fig4b-K.json"
    proc = run_main("import-track", track, "--scene", scene_path, "--out", new, "--robot", "right")
    assert proc.returncode == 0, proc.stderr
    stress = load_scene(new).pushes[-1].stress[0]
    assert stress.robot == "right"
    state = run_scene(load_scene(scene_path)).state
    pts = state.points("right")
    free = ~state.pinned[state.robot("right").start : state.robot("right").stop]
    dist = np.hypot(pts[:, 0] - 0, pts[:, 1] - 100)
    dist[~free] = np.inf
    assert stress.index == int(np.argmin(dist))


BAD_TRACKS = {
    "missing-column": ("time_s,x_um,quality\n0,1,2\n1,2,3\n", "line 1 (header): ", "missing y_um"),
    "text": ("time_s,x_um,y_um\n0,1,2\n0.1,abc,3\n", "line 3, column x_um: ", "expected a number, got 'abc'"),
    "nan": ("time_s,x_um,y_um\n0,1,2\n0.1,2,nan\n", "line 3, column y_um: ", "expected a finite number"),
    "time": (
        "time_s,x_um,y_um\n0,1,2\n0.1,2,3\n0.1,3,4\n",
        "line 4, column time_s: ",
        "expected time to increase",
    ),
    "one-row": ("time_s,x_um,y_um\n0,1,2\n", "rows: ", "expected at least 2 tracked rows"),
    "huge-x": ("time_s,x_um,y_um\n0,1,2\n0.1,1e300,3\n", "line 3, column x_um: ", "within +-1e+09 um"),
    "huge-field": ("time_s,x_um,y_um\n0,1,2\n1,2," + "9" * 200_000 + "\n", "line 3: ", "expected CSV text"),
    "huge-time": ("time_s,x_um,y_um\n0,1,2\n1e300,2,3\n", "line 3, column time_s: ", "within +-1e+09 s"),
    "empty": ("", "line 1: ", "expected a header row"),
}


def _check_error(proc: subprocess.CompletedProcess[str], where: Path, field: str, expected: str) -> None:
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    _check_error_line(proc.stderr, where, field, expected)


def _check_error_line(stderr: str, where: Path, field: str, expected: str) -> None:
    assert "Traceback" not in stderr
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert lines[0].startswith(f"error: {where}: {field}"), lines[0]
    assert expected in lines[0], lines[0]


@pytest.mark.parametrize("kind", sorted(BAD_TRACKS))
def test_bad_track_exits_2_and_leaves_the_output_alone(tmp_path, kind, capsys):
    # In this process (the command's main, as main.py calls it): what is checked is the
    # reader's refusal and the untouched output, not the process boundary, which
    # test_bad_scene_and_unwritable_output crosses for the same error path.
    text, field, expected = BAD_TRACKS[kind]
    track = tmp_path / "track.csv"
    track.write_text(text)
    new = tmp_path / "new.json"
    new.write_text("earlier content")
    capsys.readouterr()
    argv = ["import-track", str(track), "--scene", str(SCENES / "fig2a.json"), "--out", str(new)]
    assert main.main(argv) == 2
    _check_error_line(capsys.readouterr().err, track, field, expected)
    assert new.read_text() == "earlier content"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["new.json", "track.csv"]


@pytest.mark.slow  # import and replay in subprocesses
def test_bad_scene_and_unwritable_output(tmp_path):
    track = tmp_path / "track.csv"
    slow_track(track)
    data = json.loads((SCENES / "fig2a.json").read_text())
    data["version"] = 2
    scene = tmp_path / "old.json"
    scene.write_text(json.dumps(data))
    proc = run_main("import-track", track, "--scene", scene, "--out", tmp_path / "new.json")
    _check_error(proc, scene, "version: ", "expected 1, got 2")

    blocker = tmp_path / "a-file"
    blocker.write_text("")
    out = blocker / "new.json"
    proc = run_main("import-track", track, "--scene", SCENES / "fig2a.json", "--out", out)
    _check_error(proc, out, "--out: ", "cannot write")

    proc = run_main(
        "import-track", track, "--scene", SCENES / "fig2a.json", "--out", tmp_path / "n.json", "--robot", "x"
    )
    assert proc.returncode == 2 and "--robot" in proc.stderr and "Traceback" not in proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file", "old.json", "track.csv"]


@pytest.mark.parametrize(
    ("content", "expected"),
    [
        ("time_s,x_um,y_um\n0,1,2\n1,2,3\n".encode("utf-16"), "found UTF-16: save it as UTF-8"),
        ("time_s,x_um,y_um,note\n0,1,2,caf\u00e9\n1,2,3,x\n".encode("latin-1"), "line 2: expected a CSV"),
        (b"\x89PNG\r\n\x1a\n\x00\x00", "found binary data"),
    ],
    ids=["utf-16", "latin-1", "binary"],
)
def test_a_track_in_another_encoding_is_named_as_such(tmp_path, content, expected):
    track = tmp_path / "track.csv"
    track.write_bytes(content)
    with pytest.raises(InputError) as err:
        read_track(track)
    assert str(err.value).startswith(f"{track}: ") and expected in str(err.value), str(err.value)
