"""Planning: the letters P, K, U reached, replayed from the written scene file; constraints; bad targets."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import main
from sim_core.files.csv_shapes import read_shapes
from sim_core.files.scene import load_scene
from sim_core.files.targets import match_targets
from sim_core.model.runner import run_scene
from sim_core.studies.metrics import scene_distance
from sim_core.studies.plan import Driven, PlanOptions, live_distance, plan, robot_lengths
from tests.conftest import ROOT, SCENES

# every test plans a letter from the command line
pytestmark = pytest.mark.slow

TARGETS = ROOT / "assets" / "targets"
BUDGET = "150"


def replayed_distance(plan_json: Path, target_csv: Path):
    """Distance of the plan's final shape to the target, replayed on the plain engine."""
    scene = load_scene(plan_json)
    final = run_scene(scene, engine="plain").final_points()
    shapes = read_shapes(target_csv)
    if list(shapes) == [""]:
        shapes = {scene.robots[0].name: shapes[""]}
    return scene_distance(final, shapes, robot_lengths(scene))


@pytest.fixture(scope="module")
def p_plan(tmp_path_factory) -> Path:
    """The P plan made by the command line, as a user runs it."""
    out = tmp_path_factory.mktemp("plan-P")
    cmd = [sys.executable, str(ROOT / "main.py"), "plan", "--scene", str(SCENES / "fig4b-P.json")]
    # The default 400 evaluations: under net (the shipped reading) 150 reach only 3.26 % on the P,
    # 400 reach 2.64 % (tests/commands/test_plan_command_under_net.py pins it).
    cmd += ["--target", "P", "--out", str(out), "--driven", "robot:-1"]
    env = dict(os.environ, SDL_VIDEODRIVER="dummy")
    done = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "plan: mean distance" in done.stdout
    return out


def test_plan_for_p_is_within_3_percent_replayed_from_its_file(p_plan: Path) -> None:
    total, _ = replayed_distance(p_plan / "plan.json", TARGETS / "P.csv")
    assert total.mean_pct < 3.0
    report = json.loads((p_plan / "plan-report.json").read_text())
    # The report states what the replay gives (same model; engines agree to 1e-9 um).
    assert abs(report["distance"]["mean_pct"] - total.mean_pct) < 1e-3
    assert report["distance"]["mean_pct"] <= report["first_guess"]["distance"]["mean_pct"]
    for name in ("plan.png", "plan.svg"):
        assert (p_plan / name).stat().st_size > 1000


def test_p_plan_drives_only_the_magnetized_end(p_plan: Path) -> None:
    scene = load_scene(p_plan / "plan.json")
    assert [(s.robot, s.index) for push in scene.pushes for s in push.stress] == [("robot", 38)]


def test_plan_for_u_is_within_3_percent(tmp_path: Path) -> None:
    args = ["plan", "--scene", str(SCENES / "fig4b-U.json"), "--target", "U", "--out", str(tmp_path)]
    status = main.main([*args, "--evaluations", BUDGET])
    assert status == 0
    total, _ = replayed_distance(tmp_path / "plan.json", TARGETS / "U.csv")
    assert total.mean_pct < 3.0
    # By default both ends of the robot are driven.
    scene = load_scene(tmp_path / "plan.json")
    assert sorted(s.index for s in scene.pushes[0].stress) == [0, 39]


def test_plan_for_k_is_within_5_percent_for_each_robot(tmp_path: Path) -> None:
    driven = ["right:0", "right:14", "right:16", "right:30"]
    args = ["plan", "--scene", str(SCENES / "fig4b-K.json"), "--target", "K", "--out", str(tmp_path)]
    args += [x for d in driven for x in ("--driven", d)] + ["--evaluations", BUDGET]
    assert main.main(args) == 0
    total, per = replayed_distance(tmp_path / "plan.json", TARGETS / "K.csv")
    assert total.mean_pct < 5.0
    # Not only thanks to the straight left robot, which is its target already.
    assert per["right"].mean_pct < 5.0


def test_waypoints_stay_in_the_region_and_counts_are_kept(tmp_path: Path) -> None:
    # (A region starting with a negative number is given as --region=..., as argparse needs.)
    region = (-5.0, 95.0, 45.0, 200.0)
    args = ["plan", "--scene", str(SCENES / "fig4b-P.json"), "--target", "P", "--out", str(tmp_path)]
    args += [
        "--driven",
        "robot:-1",
        "--region=" + ",".join(map(str, region)),
        "--pushes",
        "2",
        "--waypoints",
        "4",
    ]
    assert main.main([*args, "--evaluations", "40"]) == 0
    scene = load_scene(tmp_path / "plan.json")
    assert len(scene.pushes) == 2
    for push in scene.pushes:
        (stress,) = push.stress
        path = np.asarray(stress.path_um)
        assert len(path) == 4
        assert np.all(path >= region[:2]) and np.all(path <= region[2:])


def test_planning_is_deterministic() -> None:
    scene = load_scene(SCENES / "fig4b-P.json")
    target = {"robot": read_shapes(TARGETS / "P.csv")[""]}
    options = PlanOptions(driven=(Driven("robot", 38),), evaluations=30, engine="plain")
    a, b = plan(scene, target, options), plan(scene, target, options)
    assert a.scene.pushes == b.scene.pushes
    assert a.distance == b.distance


BAD_TARGETS = {
    "one-point.csv": ("x_um,y_um\n1,2\n", "line 2"),
    "nan.csv": ("x_um,y_um\n0,0\n1,nan\n2,2\n", "line 3"),
    "text.csv": ("x_um,y_um\n0,0\none,2\n", "line 3"),
    "no-header.txt": ("this is a note about a P, not a shape\n", "line 1"),
    "binary.csv": (b"\x89PNG\r\n\x1a\n\x00\x00", "binary"),
}


@pytest.mark.parametrize("name", sorted(BAD_TARGETS))
def test_bad_targets_give_one_line_naming_file_and_line(tmp_path: Path, capsys, name: str) -> None:
    content, where = BAD_TARGETS[name]
    path = tmp_path / name
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    out = tmp_path / "out"
    status = main.main(
        ["plan", "--scene", str(SCENES / "fig4b-P.json"), "--target", str(path), "--out", str(out)]
    )
    err = capsys.readouterr().err.strip()
    assert status == 2
    assert len(err.splitlines()) == 1 and err.startswith("error: ")
    assert str(path) in err and where in err
    assert not out.exists()


def test_bad_target_exits_2_from_the_command_line(tmp_path: Path) -> None:
    path = tmp_path / "short.csv"
    path.write_text("x_um,y_um\n5,5\n")
    cmd = [sys.executable, str(ROOT / "main.py"), "plan", "--scene", str(SCENES / "fig4b-P.json")]
    done = subprocess.run(
        [*cmd, "--target", str(path), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert "short.csv: line 2: the shape has only 1 point" in done.stderr


def test_unknown_target_name_and_bad_driven_point(tmp_path: Path, capsys) -> None:
    scene = str(SCENES / "fig4b-P.json")
    assert main.main(["plan", "--scene", scene, "--target", "Q", "--out", str(tmp_path)]) == 2
    assert "expected a CSV file or one of K, P, U" in capsys.readouterr().err
    args = ["plan", "--scene", scene, "--target", "P", "--out", str(tmp_path), "--driven", "robot:99"]
    assert main.main(args) == 2
    assert "--driven" in capsys.readouterr().err


def test_a_target_without_robot_column_needs_a_one_robot_scene(tmp_path: Path, capsys) -> None:
    path = tmp_path / "one.csv"
    path.write_text("x_um,y_um\n0,0\n0,50\n")
    args = [
        "plan",
        "--scene",
        str(SCENES / "fig4b-K.json"),
        "--target",
        str(path),
        "--out",
        str(tmp_path / "o"),
    ]
    assert main.main(args) == 2
    assert "expected a robot column" in capsys.readouterr().err


def test_live_distance_of_the_initial_k_scene() -> None:
    # What the sandbox shows before planning: the left bar is on its target,
    # the straight right robot is far from the folded K arms.
    scene = load_scene(SCENES / "fig4b-K.json")
    targets = match_targets(read_shapes(TARGETS / "K.csv"), scene, "K.csv")
    total, per = live_distance(scene.initial_state(), targets)
    assert per["left"].mean_um < 1e-9
    assert per["right"].mean_pct > 20
    assert abs(total.mean_um - per["right"].mean_um / 2) < 1e-9
