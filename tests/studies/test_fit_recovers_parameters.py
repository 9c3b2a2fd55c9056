"""Calibration: parameters recovered from shapes the model made, honesty about what is not identifiable.

The test scene is chosen so that the shapes do pin the parameters down. A
straight 100 um robot gets three pushes: its end is pulled 30 um up, a point
near the other end 15 um down, and a middle point up and along. Under the
two-sided reading the stretched springs next to each stress point lie on a
straight segment, so one push alone fixes only how many points moved, and
alpha and the threshold trade off along a valley. Three pushes of different
size and direction cut that valley: on a 23 x 21 grid around alpha = 0.35,
threshold = 0.08 no pair further than 10 % in alpha or 0.01 in threshold
comes within 0.049 um of the observed shapes (measured while writing this
test). Under the follow reading the final spring lengths set the robot's
length, so the threshold is identifiable, but alpha only changes how far the
chain lags while it moves, which leaves the final shape nearly unchanged.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import main
from sim_core.files.csv_shapes import NO_ROBOT
from sim_core.files.scene import scene_from_dict
from sim_core.studies.fit import fit, shapes_after_pushes
from tests import builders
from tests.builders import scene_dict
from tests.conftest import SCENES, shapes_to_csv

TRUE_ALPHA, TRUE_THRESHOLD = 0.35, 0.08

SCENE = scene_dict(
    [{"name": "robot", "polyline_um": [[0, 0], [100, 0]]}],
    [
        {"stress": [{"index": 20, "path_um": [[100, 30]]}]},
        {"stress": [{"index": 5, "path_um": [[25, -15]]}]},
        {"stress": [{"index": 12, "path_um": [[60, 20], [70, 25]]}]},
    ],
    name="three-pushes",
    model={"reading": "follow", "alpha": 0.5, "threshold": 0.05},
)


def observed_with(reading: str):
    scene = scene_from_dict(SCENE)
    truth = scene.with_params(
        scene.params.with_changes(reading=reading, alpha=TRUE_ALPHA, threshold=TRUE_THRESHOLD)
    )
    return scene, shapes_after_pushes(truth, engine="plain")


@pytest.mark.slow  # a whole calibration search
def test_two_sided_fit_recovers_alpha_and_threshold() -> None:
    scene, observed = observed_with("two-sided")
    result = fit(scene, observed, readings=("follow", "two-sided"), evaluations=40)
    assert result.best.reading == "two-sided"
    assert abs(result.best.params["alpha"] - TRUE_ALPHA) <= 0.1 * TRUE_ALPHA
    assert abs(result.best.params["threshold"] - TRUE_THRESHOLD) <= 0.01
    assert result.best.distance_um < 0.05 < result.before_um
    assert all(p.identifiable for p in result.best.profiles)


@pytest.mark.slow  # a whole calibration search
def test_follow_fit_recovers_the_threshold_and_says_alpha_is_not_identifiable() -> None:
    scene, observed = observed_with("follow")
    result = fit(scene, observed, readings=("follow",), evaluations=40)
    profiles = {p.name: p for p in result.best.profiles}
    assert abs(result.best.params["threshold"] - TRUE_THRESHOLD) <= 0.01
    assert profiles["threshold"].identifiable
    assert not profiles["alpha"].identifiable
    lo, hi = profiles["alpha"].consistent
    assert lo <= TRUE_ALPHA <= hi


@pytest.mark.slow  # a whole calibration search
def test_fit_command_writes_its_report(tmp_path: Path, capsys) -> None:
    _, observed = observed_with("follow")
    paths = []
    for k, shapes in enumerate(observed):
        path = tmp_path / f"observed-{k + 1}.csv"
        path.write_text(shapes_to_csv({NO_ROBOT: shapes["robot"]}))
        paths.append(path)
    scene_path = tmp_path / "scene.json"
    scene_path.write_text(json.dumps(SCENE))
    out = tmp_path / "fit"
    args = [
        "fit",
        "--scene",
        str(scene_path),
        "--out",
        str(out),
        "--reading",
        "follow",
        "--evaluations",
        "30",
    ]
    assert main.main(args + [x for p in paths for x in ("--observed", str(p))]) == 0
    report = json.loads((out / "fit.json").read_text())
    assert report["compared"] == "after each push"
    assert report["after"]["mean_um"] < report["before"]["mean_um"]
    assert abs(report["best"]["threshold"] - TRUE_THRESHOLD) <= 0.01
    assert report["fits"][0]["parameters"]["alpha"]["identifiable"] is False
    assert "alpha" in capsys.readouterr().out
    fitted = json.loads((out / "fitted-scene.json").read_text())
    assert fitted["model"]["threshold"] == report["best"]["threshold"]
    assert (out / "fit.png").stat().st_size > 1000


def test_fit_rejects_a_wrong_number_of_observed_shapes(tmp_path: Path, capsys) -> None:
    path = tmp_path / "o.csv"
    path.write_text("x_um,y_um\n0,0\n10,0\n")
    args = ["fit", "--scene", str(SCENES / "fig3b.json"), "--out", str(tmp_path / "o")]
    assert main.main([*args, "--observed", str(path), "--observed", str(path)]) == 2
    err = capsys.readouterr().err
    assert "expected 1 observed shape or one per push (3), got 2" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow  # a whole calibration search
def test_fit_is_never_worse_than_the_scenes_own_parameters() -> None:
    # Observed shapes made by the scene itself: its parameters fit exactly, and a
    # search over shortened runs once preferred alpha 0.556, 0.002 um worse.
    scene = builders.shipped_scene("fig3b", "follow")  # the search below is under follow
    observed = shapes_after_pushes(scene)
    result = fit(scene, observed, readings=("follow",), evaluations=120)
    assert result.before_um < 1e-9
    assert result.best.distance_um <= result.before_um
    assert result.best.params == {"alpha": scene.params.alpha, "threshold": scene.params.threshold}
