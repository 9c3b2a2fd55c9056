"""``main.py loop``: its files, the rod plant against the open loop, the microscope against exact
observation, and bad input in one line with exit 2."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import main
from sim_core.files.scene import load_scene
from sim_core.model.runner import run_scene
from sim_core.model.specs import PushSpec, StressSpec
from sim_core.studies.metrics import scene_distance
from sim_core.studies.plan import robot_lengths
from tests.builders import robot, scene_dict, write_scene

MODEL = {"reading": "follow", "speed_um_per_s": 25.0, "dt_s": 0.1}
SPEED = 25.0
STRAIGHT_POINTS = {0: np.array([0.0, 0.0]), 8: np.array([0.0, 40.0])}
"""The ends of the 40 um robot: the points plan drives."""

# every test closes a loop (plans, plant runs): seconds each
pytestmark = pytest.mark.slow


# Session scope, though only this file uses it: a module fixture would put all 13 tests in one
# xdist group (tests/conftest.py), but only the five reading ``rod_run`` need to share a worker;
# the other eight (a loop each) then spread, and a worker that draws one of them pays this one
# short model run again (well under a second).
@pytest.fixture(scope="session")
def inputs(tmp_path_factory) -> tuple[Path, Path]:
    """A 40 um straight robot and, as its target, the shape the model gives it by one drag."""
    from sim_core.files.scene import scene_from_dict

    folder = tmp_path_factory.mktemp("loop-inputs")
    data = scene_dict([robot([[0, 0], [0, 40]], "r")], model=MODEL, name="short")
    scene_file = write_scene(folder / "short.json", data)
    bend = PushSpec(stress=(StressSpec("r", ((10.0, 38.0), (20.0, 30.0)), index=8),))
    final = run_scene(scene_from_dict(data).with_pushes([bend])).final_points()["r"]
    target = folder / "target.csv"
    target.write_text("x_um,y_um\n" + "".join(f"{float(x)!r},{float(y)!r}\n" for x, y in final))
    return scene_file, target


def loop(inputs, out: Path, *extra: str) -> int:
    scene_file, target = inputs
    argv = ["loop", "--scene", str(scene_file), "--target", str(target), "--out", str(out)]
    return main.main([*argv, "--evaluations", "30", "--engine", "plain", *extra])


def rows(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def rod_run(inputs, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("loop-rod") / "out"
    assert loop(inputs, out, "--tolerance", "1", "--rounds", "4") == 0
    return out


def test_the_rod_plant_never_ends_farther_than_the_open_loop(rod_run):
    report = json.loads((rod_run / "loop.json").read_text())
    closed, open_loop = report["result"]["true"]["mean_um"], report["open_loop"]["true"]["mean_um"]
    assert closed <= open_loop + 1e-9
    assert report["settings"]["plant"] == "rod"


def test_rounds_csv_starts_at_round_0_and_counts_pushes(rod_run):
    table = rows(rod_run / "rounds.csv")
    assert [int(r["round"]) for r in table] == list(range(len(table)))
    assert table[0]["pushes"] == "0" and table[0]["prediction_mean_um"] == ""
    assert all(int(r["pushes"]) == int(r["round"]) for r in table)
    assert (rod_run / "loop.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    import imageio_ffmpeg

    from headless.reports.loop_video import HOLD_FRAMES

    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(rod_run / "loop.mp4"))
    assert frames == HOLD_FRAMES * len(table)  # a frame per round, round 0 included
    for r in table:
        assert float(r["mean_pct"]) == pytest.approx(100 * float(r["mean_um"]) / 40.0)


def test_executed_scene_replays_to_the_last_rounds_true_distance(rod_run, inputs):
    executed = load_scene(rod_run / "executed.json")
    assert executed.params.reading == "rod"
    final = run_scene(executed).final_points()
    from sim_core.files.csv_shapes import read_shapes

    target = {"r": read_shapes(inputs[1])[""]}
    d = scene_distance(final, target, robot_lengths(executed))[0]
    assert d.mean_um == pytest.approx(float(rows(rod_run / "rounds.csv")[-1]["true_mean_um"]), abs=1e-9)


def test_waypoints_are_timed_at_the_scenes_speed(rod_run):
    table = rows(rod_run / "waypoints.csv")
    assert list(table[0]) == ["time_s", "x_um", "y_um"]
    t = np.array([float(r["time_s"]) for r in table])
    xy = np.array([[float(r["x_um"]), float(r["y_um"])] for r in table])
    assert t[0] == 0.0
    np.testing.assert_allclose(np.diff(t), np.hypot(*np.diff(xy, axis=0).T) / SPEED, rtol=1e-9)


def test_import_track_reads_the_waypoints_back_as_a_push(rod_run, inputs, tmp_path):
    new = tmp_path / "new.json"
    argv = ["import-track", str(rod_run / "waypoints.csv"), "--scene", str(inputs[0]), "--out", str(new)]
    assert main.main(argv) == 0
    path = load_scene(new).pushes[-1].stress[0].path_um
    table = rows(rod_run / "waypoints.csv")
    assert path[-1] == pytest.approx((float(table[-1]["x_um"]), float(table[-1]["y_um"])))


def test_microscope_without_noise_gives_the_rounds_of_exact_observation(inputs, tmp_path):
    common = ("--plant", "follow", "--tolerance", "0", "--rounds", "2")
    assert loop(inputs, tmp_path / "exact", *common) == 0
    assert (
        loop(
            inputs,
            tmp_path / "scope",
            *common,
            "--observe",
            "microscope",
            "--noise",
            "0",
            "--um-per-px",
            "0.25",
        )
        == 0
    )
    exact, scope = rows(tmp_path / "exact" / "rounds.csv"), rows(tmp_path / "scope" / "rounds.csv")
    assert len(exact) == len(scope)
    for a, b in zip(exact, scope):
        # Tracing a clean micrograph at 0.25 um per px finds the centreline within two pixels.
        assert float(b["mean_um"]) == pytest.approx(float(a["mean_um"]), abs=0.5)
        assert float(b["true_mean_um"]) == pytest.approx(float(a["true_mean_um"]), abs=0.5)


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        (("--plant", "rubber"), ["--plant", "expected rod or one of", "'rubber'"]),
        (("--rounds", "0"), ["--rounds"]),
        (("--tolerance", "-1"), ["--tolerance"]),
    ],
)
def test_bad_options_one_line_exit_2(inputs, tmp_path, capsys, extra, words):
    assert loop(inputs, tmp_path / "out", *extra) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and all(w in err for w in words)
    assert not (tmp_path / "out").exists()


def test_a_target_longer_than_the_robot_can_stretch_is_refused(inputs, tmp_path, capsys):
    scene_file, _ = inputs
    long = tmp_path / "long.csv"
    long.write_text("x_um,y_um\n0,0\n0,42.1\n")  # 40 um robot, threshold 0.05: at most 42 um
    argv = ["loop", "--scene", str(scene_file), "--target", str(long), "--out", str(tmp_path / "out")]
    assert main.main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "cannot reach" in err and "42.1 um" in err


def test_reach_at_its_exact_edge(inputs):
    from headless.runs.loop_run import check_reachable
    from sim_core.errors import InputError

    scene = load_scene(inputs[0])
    check_reachable(scene, {"r": np.array([[0.0, 0.0], [0.0, 42.0]])}, "t")  # 40 x 1.05: allowed
    with pytest.raises(InputError):
        check_reachable(scene, {"r": np.array([[0.0, 0.0], [0.0, np.nextafter(42.0, 43.0)]])}, "t")


def test_plan_writes_the_farthest_stress_points_path_as_timed_waypoints(inputs, tmp_path):
    scene_file, target = inputs
    out = tmp_path / "plan"
    argv = ["plan", "--scene", str(scene_file), "--target", str(target), "--out", str(out)]
    assert main.main([*argv, "--evaluations", "2", "--engine", "plain"]) == 0
    planned = load_scene(out / "plan.json")
    table = rows(out / "waypoints.csv")
    xy = np.array([[float(r["x_um"]), float(r["y_um"])] for r in table])
    t = np.array([float(r["time_s"]) for r in table])
    paths = {s.index: s.path_um for s in planned.pushes[0].stress}
    start = STRAIGHT_POINTS[next(i for i, p in paths.items() if tuple(xy[-1]) == pytest.approx(p[-1]))]
    np.testing.assert_allclose(xy[0], start)  # the path starts at the driven point
    np.testing.assert_allclose(np.diff(t), np.hypot(*np.diff(xy, axis=0).T) / SPEED, rtol=1e-9)
    # It is the driven point that travels farther.
    travel = {
        i: np.hypot(*np.diff(np.vstack([STRAIGHT_POINTS[i], p]), axis=0).T).sum() for i, p in paths.items()
    }
    assert t[-1] * SPEED == pytest.approx(max(travel.values()))


def test_refit_is_recorded_per_round_in_rounds_csv_and_loop_json(inputs, tmp_path):
    """``--refit`` (a net model, a follow plant): from round 2 each row carries the fit, and
    loop.json lists the same numbers; without it the columns stay empty."""
    out = tmp_path / "refit"
    extra = ("--plant", "follow", "--reading", "net", "--segment-um", "5")
    extra += ("--tolerance", "0", "--rounds", "2")
    assert loop(inputs, out, *extra, "--refit") == 0
    table, report = rows(out / "rounds.csv"), json.loads((out / "loop.json").read_text())
    assert report["settings"]["refit"] is True and len(table) == 3, report["result"]["stopped"]
    assert [r["refit_adopted"] for r in table[:2]] == ["", ""] and table[2]["refit_adopted"] in ("0", "1")
    (fitted,) = report["refits"]
    assert fitted["round"] == 2 and float(table[2]["refit_alpha"]) == fitted["alpha"]
    assert float(table[2]["refit_before_um"]) == fitted["before_um"]
    planned_with = fitted["alpha"] if fitted["adopted"] else float(table[1]["model_alpha"])
    assert float(table[2]["model_alpha"]) == planned_with
    plain = tmp_path / "plain"
    assert loop(inputs, plain, *extra) == 0
    assert all(r["refit_alpha"] == "" for r in rows(plain / "rounds.csv"))
    assert json.loads((plain / "loop.json").read_text())["refits"] == []
