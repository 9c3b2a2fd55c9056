"""Sweeps with the reading as a swept value: ``--param reading=follow,net``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import main
from sim_core.files.scene import load_scene
from sim_core.model.runner import run_scene
from tests.conftest import SCENES

FIG2A = SCENES / "fig2a.json"


@pytest.mark.slow  # a whole sweep
def test_reading_swept_with_alpha(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    args = ["sweep", str(FIG2A), "--param", "reading=net,follow", "--param", "alpha=0.2:0.5:2"]
    assert main.main([*args, "--out", str(out), "--workers", "1"]) == 0
    doc = json.loads((out / "sweep.json").read_text())
    grid = [v["values"] for v in doc["variants"]]
    assert grid == [{"reading": r, "alpha": a} for r in ("net", "follow") for a in (0.2, 0.5)]
    scene = load_scene(FIG2A)
    for v in doc["variants"]:
        direct = run_scene(scene.with_params(scene.params.with_changes(**v["values"])), engine="plain")
        assert np.array_equal(np.array(v["final_um"]["robot"]), direct.final_points()["robot"])
    assert (out / "overlay.png").stat().st_size > 0
    header = (out / "shapes.csv").read_text().splitlines()[1]
    assert header.startswith("0,net,0.2,robot,0,")


@pytest.mark.parametrize(
    ("params", "says"),
    [
        (["reading=follow,bogus"], "expected names from follow, two-sided, net, got 'bogus'"),
        (["reading=net,net"], "expected each reading once"),
        (["reading=follow,net", "alpha=0.4:0.9:2"], "zig-zag"),
    ],
)
def test_bad_reading_sweeps_refused_in_one_line(
    params: list[str], says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "sweep"
    args = ["sweep", str(FIG2A)]
    for p in params:
        args += ["--param", p]
    assert main.main([*args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert says in err and err.count("\n") == 1
    assert not out.exists()
