"""The sweep's tidy table and its streamed files: one row per variant with every parameter and
measure, the grid computed per index, chunks merged in order, Parquet only where pyarrow is."""

from __future__ import annotations

import csv
import importlib.util
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

import main
from headless.commands.sweep import parse_param
from headless.runs import sweep_study
from headless.runs.sweep_study import MEASURES, Grid, chunk_bounds, run_study
from sim_core.execution.executors import Where
from sim_core.files.scene import load_scene
from sim_core.model.runner import run_scene
from tests.conftest import SCENES

FIG2A = SCENES / "fig2a.json"


def test_grid_point_is_the_product_with_the_first_parameter_slowest() -> None:
    ranges = [
        parse_param("alpha=0.2:0.4:3"),
        parse_param("threshold=0.1:0.2:2"),
        parse_param("substeps=5:10:2"),
    ]
    grid = Grid(ranges)
    assert len(grid) == 12
    # Index 7 = 1 * (2 * 2) + 1 * 2 + 1: alpha[1], threshold[1], substeps[1].
    assert grid.point(7) == {"alpha": 0.30000000000000004, "threshold": 0.2, "substeps": 10}
    assert grid.point(0) == {"alpha": 0.2, "threshold": 0.1, "substeps": 5}
    assert grid.point(11) == {"alpha": 0.4, "threshold": 0.2, "substeps": 10}


def test_chunks_cover_every_variant_once_and_stay_bounded() -> None:
    for total in (1, 7, 8, 9, 10_000, 1_000_001):
        bounds = chunk_bounds(total, 2)
        assert bounds[0][0] == 0 and bounds[-1][1] == total
        assert all(a < b and b - a <= sweep_study.CHUNK_MAX for a, b in bounds)
        assert all(b == a2 for (_, b), (a2, _) in itertools.pairwise(bounds))
    assert len(chunk_bounds(8, 2)) == 8  # at least 4 chunks per worker when there are enough variants


@pytest.mark.slow  # a whole sweep
def test_results_table_has_one_row_per_variant_with_params_and_measures(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    grid_args = [
        "--param",
        "alpha=0.3:0.5:2",
        "--param",
        "threshold=0.05:0.2:2",
        "--param",
        "rest_length_um=5:10:2",
    ]
    assert main.main(["sweep", str(FIG2A), *grid_args, "--out", str(out), "--workers", "1"]) == 0
    with (out / "results.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 8
    assert list(rows[0]) == [
        "variant",
        "alpha",
        "threshold",
        "rest_length_um",
        "converged",
        "steps",
        "reasons",
        *MEASURES,
    ]
    scene = load_scene(FIG2A)
    for row in rows:
        values = {"alpha": float(row["alpha"]), "threshold": float(row["threshold"])}
        values["rest_length_um"] = float(row["rest_length_um"])
        variant = scene.with_params(scene.params.with_changes(**values))
        direct = run_scene(variant, engine="plain")
        final = direct.final_points()["robot"]
        start = direct.initial
        moved = np.sqrt(((final - start) ** 2).sum(axis=1))
        assert float(row["tip_x_um"]) == final[-1, 0] and float(row["tip_y_um"]) == final[-1, 1]
        assert float(row["tip_moved_um"]) == moved[-1]
        assert float(row["max_moved_um"]) == moved.max()
        assert math.isclose(float(row["mean_moved_um"]), moved.mean(), rel_tol=0, abs_tol=1e-12)
        assert int(row["steps"]) == sum(p.steps for p in direct.pushes)
        assert row["converged"] == str(direct.converged)
    # The stress end is dragged to (150, 60): the tip ends there in every variant (hand check).
    assert {(r["tip_x_um"], r["tip_y_um"]) for r in rows} == {("150.0", "60.0")}
    # No pyarrow here: no Parquet file, and no error about it.
    if importlib.util.find_spec("pyarrow") is None:
        assert not (out / "results.parquet").exists()


def test_parquet_table_equals_the_csv_where_pyarrow_is_installed(tmp_path: Path) -> None:
    pytest.importorskip("pyarrow")
    import pyarrow.csv as pa_csv
    import pyarrow.parquet as pq

    out = tmp_path / "sweep"
    assert main.main(["sweep", str(FIG2A), "--param", "threshold=0.05:0.2:5", "--out", str(out)]) == 0
    assert pq.read_table(out / "results.parquet").equals(pa_csv.read_csv(out / "results.csv"))


def test_many_small_chunks_give_the_same_bytes_as_one(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scene = load_scene(FIG2A)
    ranges = [parse_param("threshold=0.05:0.3:23")]
    run_study(scene, ranges, tmp_path / "one", where=Where(workers=1), engine="plain")
    monkeypatch.setattr(sweep_study, "CHUNK_MAX", 2)  # 12 chunks, the last one short
    run_study(scene, ranges, tmp_path / "many", where=Where(workers=2), engine="plain")
    for name in ("results.csv", "shapes.csv", "sweep.json"):
        assert (tmp_path / "many" / name).read_bytes() == (tmp_path / "one" / name).read_bytes()
    assert not (tmp_path / "many" / ".parts").exists()
    doc = json.loads((tmp_path / "one" / "sweep.json").read_text())
    assert [v["index"] for v in doc["variants"]] == list(range(23))


@pytest.mark.slow  # a whole sweep
def test_no_shapes_writes_the_table_and_json_without_points(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    assert (
        main.main(["sweep", str(FIG2A), "--param", "threshold=0.05:0.2:3", "--no-shapes", "--out", str(out)])
        == 0
    )
    names = sorted(p.name for p in out.iterdir())
    assert names == [".mfcr-outputs.json", "overlay.png", "results.csv", "summary.png", "sweep.json"]
    doc = json.loads((out / "sweep.json").read_text())
    assert all("final_um" not in v for v in doc["variants"])


def test_json_head_written_in_blocks_is_exactly_what_json_dumps_writes() -> None:
    import io

    scene = load_scene(FIG2A)
    ranges = [parse_param("threshold=0.01:0.3:25001"), parse_param("substeps=5:10:2")]
    out = io.StringIO()
    sweep_study._write_json_head(out, scene, ranges)
    doc = {
        "format": "mfcr-sweep",
        "version": 1,
        "scene": scene.source,
        "scene_name": scene.name,
        "params": [{"name": r.name, "values": list(r.values), "arg": r.text} for r in ranges],
        "variants": [],
    }
    assert out.getvalue() + "]}" == json.dumps(doc, separators=(",", ":"))
