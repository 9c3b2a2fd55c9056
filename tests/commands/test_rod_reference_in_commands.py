"""The rod reference in the pipeline: replay, --compare, fit against the rod, bad input."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import main
from sim_core.errors import InputError
from sim_core.files.assets import REFERENCE_ROD
from sim_core.files.scene import load_scene, save_scene, scene_from_dict, scene_from_text
from sim_core.model.params import READINGS
from sim_core.model.runner import run_scene
from sim_core.rod.params import rod_from_dict
from sim_core.studies.compare import compare
from sim_core.studies.metrics import shape_distance
from tests.builders import shipped_scene
from tests.conftest import SCENES

ROD = {"bending_stiffness_nN_um2": 1000.0, "friction_law": "coulomb", "mu": 0.5, "normal_load_nN_per_um": 2.0}


def rod_scene_file(tmp_path: Path, name: str = "fig2a", rod: dict | None = None, **model) -> Path:
    data = json.loads((SCENES / f"{name}.json").read_text())
    data["model"]["reading"] = "rod"
    data["model"]["rod"] = dict(ROD if rod is None else rod)
    data["model"].update(model)
    path = tmp_path / f"{name}-rod.json"
    path.write_text(json.dumps(data))
    return path


def test_replay_under_rod_writes_the_usual_files(tmp_path, capsys):
    scene = rod_scene_file(tmp_path)
    out = tmp_path / "out"
    assert main.main(["replay", str(scene), "--out", str(out)]) == 0
    result = json.loads((out / "result.json").read_text())
    assert result["model"]["reading"] == "rod"
    assert result["model"]["rod"] == ROD
    assert result["pushes"][0]["reason"] == "equilibrium"
    assert result["pushes"][0]["stationary"] is True
    final = load_scene(scene)
    expected = run_scene(final).state.positions
    with open(out / "final.csv") as fh:
        rows = list(csv.DictReader(fh))
    got = np.array([[float(r["x_um"]), float(r["y_um"])] for r in rows])
    assert np.array_equal(got, expected)
    assert {"push-01.png", "final.png", "push-01.csv"} <= {p.name for p in out.iterdir()}


@pytest.mark.slow  # rod runs and fits from the command line
def test_compare_table_matches_the_metric_on_each_readings_shapes(tmp_path, capsys):
    """compare.csv: per push and geometric reading, the shape distance to the rod's shape,
    checked against the reading's and the rod's own final.csv."""
    rod_file = tmp_path / "rod.json"
    rod_file.write_text(json.dumps(ROD))
    out = tmp_path / "cmp"
    code = main.main(
        ["replay", str(SCENES / "fig2a.json"), "--out", str(out), "--compare", "rod", "--rod", str(rod_file)]
    )
    assert code == 0
    with open(out / "compare.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["reading"] for r in rows] == list(READINGS)  # every geometric reading, in order

    def final(reading):
        with open(out / reading / "final.csv") as fh:
            return np.array([[float(r["x_um"]), float(r["y_um"])] for r in csv.DictReader(fh)])

    rod = final("rod")
    for row in rows:
        d = shape_distance(final(row["reading"]), rod, 140.0)
        assert float(row["mean_um"]) == pytest.approx(d.mean_um, rel=1e-12)
        assert float(row["hausdorff_um"]) == pytest.approx(d.max_um, rel=1e-12)
        assert float(row["mean_pct"]) == pytest.approx(100 * d.mean_um / 140.0, rel=1e-12)
        assert d.max_um >= d.mean_um > 0
    summary = json.loads((out / "compare.json").read_text())
    assert summary["rod"] == ROD and summary["converged"] == {**dict.fromkeys(READINGS, True), "rod": True}
    assert (out / "compare.png").stat().st_size > 0 and (out / "compare.svg").stat().st_size > 0


@pytest.mark.slow  # rod runs and fits from the command line
def test_compare_list_and_the_scenes_own_rod_block(tmp_path, capsys):
    out = tmp_path / "cmp"
    scene = rod_scene_file(tmp_path, "fig3b")
    assert main.main(["replay", str(scene), "--out", str(out), "--compare", "follow,rod"]) == 0
    with open(out / "compare.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["push"], r["reading"]) for r in rows] == [("1", "follow"), ("2", "follow"), ("3", "follow")]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--compare", "follow"], "--compare: expected a list that holds 'rod'"),
        (["--compare", "rod,bogus"], "--compare: expected readings from"),
        (["--compare", "rod"], "model.rod: comparing with the rod needs its parameters"),
        (["--rod", "x.json"], "--rod: only used with --compare"),
    ],
)
def test_compare_bad_options_are_one_line_errors(tmp_path, capsys, args, message):
    out = tmp_path / "cmp"
    assert main.main(["replay", str(SCENES / "fig2a.json"), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not out.exists()


@pytest.mark.slow  # rod runs and fits from the command line
def test_fit_a_geometric_reading_to_the_rods_shapes(tmp_path, capsys):
    """observed = the rod's output: fit follow's alpha and threshold to it; the fit is never
    worse than the scene's own parameters."""
    out = tmp_path / "rod"
    assert main.main(["replay", str(rod_scene_file(tmp_path)), "--out", str(out)]) == 0
    fit_out = tmp_path / "fit"
    # The scene under follow, so that "the scene's own parameters" are follow's too (the shipped
    # file names net, and fit reports "before" under the scene's own reading).
    follow_scene = tmp_path / "fig2a-follow.json"
    save_scene(shipped_scene("fig2a", "follow"), follow_scene)
    code = main.main(
        [
            "fit",
            "--scene",
            str(follow_scene),
            "--observed",
            str(out / "final.csv"),
            "--out",
            str(fit_out),
            "--reading",
            "follow",
            "--evaluations",
            "10",
        ]
    )
    assert code == 0
    report = json.loads((fit_out / "fit.json").read_text())
    assert report["after"]["mean_um"] <= report["before"]["mean_um"]


# ---- bad input


def _rod_text(rod, reading="rod") -> str:
    data = json.loads((SCENES / "fig2a.json").read_text())
    data["model"]["reading"] = reading
    if rod is not None:
        data["model"]["rod"] = rod
    return json.dumps(data)


@pytest.mark.parametrize(
    ("rod", "reading", "field", "expected"),
    [
        ({"bending_stiffness_nN_um2": 0.0}, "rod", "model.rod.bending_stiffness_nN_um2", "expected EI > 0"),
        ({"bending_stiffness_nN_um2": -1.0}, "rod", "model.rod.bending_stiffness_nN_um2", "expected EI > 0"),
        (
            {"youngs_modulus_pa": 0.0, "cross_section": {"diameter_um": 5}},
            "rod",
            "model.rod.youngs_modulus_pa",
            "expected E > 0",
        ),
        (
            {"bending_stiffness_nN_um2": 1.0, "mu": -0.1, "normal_load_nN_per_um": 1.0},
            "rod",
            "model.rod.mu",
            "expected a friction coefficient >= 0",
        ),
        (
            {"bending_stiffness_nN_um2": 1.0, "mu": 0.1, "normal_load_nN_per_um": -1.0},
            "rod",
            "model.rod.normal_load_nN_per_um",
            "expected a load per length >= 0",
        ),
        ({"bending_stiffness_nN_um2": 1.0, "mu": 0.1}, "rod", "model.rod.normal_load_nN_per_um", "required"),
        (
            {"bending_stiffness_nN_um2": 1.0, "friction_law": "viscous"},
            "rod",
            "model.rod.friction_law",
            "coulomb",
        ),
        ({"bending_stiffness_nN_um2": 1.0}, "follow", "model.rod", 'a rod block needs model.reading "rod"'),
        (None, "rod", "model.rod", 'required with model.reading "rod"'),
        (
            {"bending_stiffness_nN_um2": 1.0, "max_iterations": 0},
            "rod",
            "model.rod.max_iterations",
            "1..100000",
        ),
        ({"youngs_modulus_pa": 1e6}, "rod", "model.rod.cross_section", "required with youngs_modulus_pa"),
        (
            {"bending_stiffness_nN_um2": 1.0, "cross_section": {"width_um": 1}},
            "rod",
            "model.rod.cross_section.thickness_um",
            "",
        ),
    ],
)
def test_bad_rod_blocks_name_the_field(rod, reading, field, expected):
    with pytest.raises(InputError) as err:
        scene_from_text(_rod_text(rod, reading), "s.json")
    text = str(err.value)
    assert text.startswith(f"s.json: {field}") and expected in text and "\n" not in text


def test_edge_values_are_accepted():
    """mu = 0 and a zero load are allowed (no friction); EI just above zero too."""
    rod = rod_from_dict({"bending_stiffness_nN_um2": 1e-300, "mu": 0.0, "normal_load_nN_per_um": 0.0})
    assert rod.friction_per_length == 0.0
    assert rod_from_dict(
        {"youngs_modulus_pa": 2e6, "cross_section": {"width_um": 2, "thickness_um": 1}}
    ).bending_stiffness == pytest.approx(2e6 * (1 * 8 / 12) * 1e-3)


def test_solver_that_does_not_converge_exits_1_and_writes_results(tmp_path, capsys):
    """A Newton limit of 1 iteration cannot reach equilibrium: reported not converged (exit 1),
    the files are written, the run stops (no hang)."""
    scene = rod_scene_file(tmp_path, rod={**ROD, "max_iterations": 1})
    out = tmp_path / "out"
    assert main.main(["replay", str(scene), "--out", str(out)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "the rod's equilibrium did not converge at step 1 within model.rod.max_iterations = 1" in err[0]
    result = json.loads((out / "result.json").read_text())
    assert result["converged"] is False and result["pushes"][0]["reason"] == "not_converged"
    assert result["pushes"][0]["steps"] == 1


def test_geometric_push_refuses_the_rod_reading():
    from sim_core.model.push import PushRun

    scene = scene_from_dict(json.loads(_rod_text(ROD)))
    with pytest.raises(ValueError, match="RodPushRun"):
        PushRun(scene.initial_state(), scene.params, [28])


def test_compare_library_distances_are_zero_for_the_rod_itself():
    """Sanity of the comparison: the rod compared with its own run is at distance 0."""
    scene = load_scene(SCENES / "fig2a.json")
    rod = rod_from_dict(ROD)
    c = compare(scene, ["follow"], rod)
    own = shape_distance(c.results["rod"].state.positions, c.results["rod"].state.positions, 140.0)
    assert own.mean_um < 1e-12 and own.max_um < 1e-12
    assert c.rows[0].distance.mean_um > 0


def test_rod_option_takes_a_name_from_the_assets_and_reports_a_bad_file(tmp_path, capsys):
    out = tmp_path / "cmp"
    args = ["replay", str(SCENES / "fig2a.json"), "--out", str(out), "--compare", "follow,rod"]
    assert main.main([*args, "--rod", "reference"]) == 0
    assert json.loads((out / "compare.json").read_text())["rod"] == json.loads(REFERENCE_ROD.read_text())
    bad = tmp_path / "bad-rod.json"
    bad.write_text(json.dumps({"bending_stiffness_nN_um2": -5}))
    capsys.readouterr()
    assert main.main([*args, "--rod", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err == f"error: {bad}: bending_stiffness_nN_um2: expected EI > 0 (nN um^2), got -5\n"


def test_compare_names_a_reading_that_refuses_the_scenes_alpha(tmp_path, capsys):
    """net takes alpha <= 0.5 only: comparing the alpha 0.9 scene says so and how to leave it out."""
    out = tmp_path / "cmp"
    paper = tmp_path / "fig2b-alpha-0.9.json"  # the paper's alpha 0.9 (it ships as net's stand-in)
    save_scene(shipped_scene("fig2b-alpha-0.9", "follow"), paper)
    args = ["replay", str(paper), "--out", str(out), "--compare", "rod"]
    assert main.main([*args, "--rod", "reference"]) == 2
    err = capsys.readouterr().err
    assert "model.alpha: under reading net: expected alpha <= 0.5" in err
    assert "(--compare follow,two-sided,rod)" in err and err.count("\n") == 1
    assert not out.exists()
