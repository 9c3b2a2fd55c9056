"""Batch runs and the ``sweep`` command: files, figure, order, errors."""

from __future__ import annotations

import contextlib
import csv
import io
import itertools
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib import image

import main
from headless.cli.progress import ProgressBar
from sim_core.errors import InputError
from sim_core.files.scene import load_scene
from sim_core.model.runner import run_scene
from sim_core.model.specs import PushSpec, StressSpec
from sim_core.studies.batch import SERIAL_BELOW, param_variants, run_variants
from tests.conftest import ROOT, SCENES, push_variants

FIG2A = SCENES / "fig2a.json"


@pytest.mark.slow  # a whole sweep in a subprocess
def test_sweep_command_writes_shapes_json_and_figure(tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    proc = subprocess.run(
        [
            sys.executable,
            "main.py",
            "sweep",
            str(FIG2A),
            "--param",
            "threshold=0.05:0.25:3",
            "--param",
            "alpha=0.3:0.5:2",
            "--out",
            str(out),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "sweep [" not in proc.stderr  # no progress bar when stderr is not a terminal

    doc = json.loads((out / "sweep.json").read_text())
    grid = [v["values"] for v in doc["variants"]]
    # The grid product, first --param slowest.
    thresholds = [float(t) for t in np.linspace(0.05, 0.25, 3)]
    assert grid == [{"threshold": t, "alpha": a} for t in thresholds for a in (0.3, 0.5)]
    assert all(v["converged"] for v in doc["variants"])

    with (out / "shapes.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    scene = load_scene(FIG2A)
    n_points = len(scene.initial_state().positions)
    assert len(rows) == 6 * n_points
    assert list(rows[0]) == ["variant", "threshold", "alpha", "robot", "point", "x_um", "y_um"]

    # Variant 3 equals a direct run with its parameters, to the last bit (in both files).
    values = doc["variants"][3]["values"]
    direct = run_scene(scene.with_params(scene.params.with_changes(**values)), engine="plain")
    want = direct.final_points()["robot"]
    got_csv = np.array([[float(r["x_um"]), float(r["y_um"])] for r in rows if r["variant"] == "3"])
    assert np.array_equal(got_csv, want)
    assert np.array_equal(np.array(doc["variants"][3]["final_um"]["robot"]), want)
    # Different parameters really give different shapes.
    assert not np.array_equal(np.array(doc["variants"][0]["final_um"]["robot"]), want)

    img = image.imread(out / "overlay.png")
    assert img.shape[0] > 200 and img.shape[1] > 300
    assert img[..., :3].std() > 0.01  # not a blank canvas


@pytest.mark.parametrize(
    ("param", "says"),
    [
        ("speed=1:2:3", "NAME"),
        ("reading=1:2:2", "expected names from follow, two-sided, net"),
        ("threshold=a:0.2:3", "START"),
        ("threshold=0.1:inf:3", "STOP"),
        ("threshold=0.1:0.2:0", "COUNT"),
        ("threshold=0.1:0.2:2.5", "COUNT"),
        ("threshold=0.1:0.2", "NAME=START:STOP:COUNT"),
        ("threshold", "NAME=START:STOP:COUNT"),
        ("threshold=0.1:0.2:1", "STOP"),
        ("alpha=0.5:1.5:3", "alpha"),
        ("threshold=-0.1:0.1:3", "threshold"),
        ("substeps=1:2:3", "whole numbers"),
        ("threshold=0.01:0.3:90000", "points in all"),
    ],
)
def test_bad_param_is_one_line_and_exit_2(
    param: str, says: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    code = main.main(["sweep", str(FIG2A), "--param", param, "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: command line: --param")
    assert says in lines[0]
    assert not out.exists()


def test_same_param_twice_and_a_rest_length_that_breaks_the_scene(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    args = [
        "sweep",
        str(FIG2A),
        "--param",
        "alpha=0.2:0.4:2",
        "--param",
        "alpha=0.5:0.6:2",
        "--out",
        str(out),
    ]
    assert main.main(args) == 2
    assert "swept twice" in capsys.readouterr().err
    # Fig. 3C pushes point index 33; at a 20 um rest length the robot has only 15 points.
    args = ["sweep", str(SCENES / "fig3c.json"), "--param", "rest_length_um=5:20:2", "--out", str(out)]
    assert main.main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "rest_length_um" in err and "index" in err
    assert not out.exists()


def test_bad_param_through_the_real_command_has_no_traceback(tmp_path: Path) -> None:
    proc = subprocess.run(
        [
            sys.executable,
            "main.py",
            "sweep",
            str(FIG2A),
            "--param",
            "nope=1:2:3",
            "--out",
            str(tmp_path / "o"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr


def _pushes_to(y_values: list[float]) -> list[list[PushSpec]]:
    return [
        [
            PushSpec(
                stress=(StressSpec(robot="robot", near_um=(150.0, 10.0), path_um=((150.0 - 0.3 * y, y),)),)
            )
        ]
        for y in y_values
    ]


def test_batch_results_are_in_input_order_and_equal_direct_runs() -> None:
    scene = load_scene(FIG2A)
    ys = [float(y) for y in np.linspace(15.0, 60.0, SERIAL_BELOW + 13)]
    variants = push_variants(scene, _pushes_to(ys))
    seen: list[int] = []
    pooled = run_variants(variants, workers=2, on_progress=lambda done, total: seen.append(done))
    serial = run_variants(variants, workers=1)
    assert [r.index for r in pooled] == list(range(len(variants)))
    assert seen[-1] == len(variants) and seen == sorted(seen)
    for k in (0, 17, len(variants) - 1):
        direct = run_scene(variants[k], engine="plain").final_points()["robot"]
        assert np.array_equal(pooled[k].final["robot"], direct)
        assert np.array_equal(serial[k].final["robot"], direct)
    assert all(np.array_equal(a.final["robot"], b.final["robot"]) for a, b in zip(pooled, serial))
    # Each variant's stress end reached its own target.
    ends = [r.final["robot"][-1] for r in pooled]
    assert np.allclose([e[1] for e in ends], ys)


def test_a_variant_that_cannot_start_is_reported_from_a_worker() -> None:
    scene = load_scene(FIG2A)
    pushes = _pushes_to([float(y) for y in np.linspace(15.0, 60.0, SERIAL_BELOW + 2)])
    same = StressSpec(robot="robot", index=3, path_um=((20.0, 30.0),))
    pushes[SERIAL_BELOW] = [PushSpec(stress=(same, same))]  # two stress points on one point
    with pytest.raises(InputError, match=r"pushes\[0\]\.stress"):
        run_variants(push_variants(scene, pushes), workers=2)


@pytest.mark.slow  # a whole sweep in a subprocess
@pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs a pseudo-terminal")
def test_the_real_command_shows_a_progress_bar_on_a_terminal(tmp_path: Path) -> None:
    master, slave = os.openpty()
    try:
        proc = subprocess.run(
            [
                sys.executable,
                "main.py",
                "sweep",
                str(FIG2A),
                "--param",
                "alpha=0.2:0.5:60",
                "--out",
                str(tmp_path),
            ],
            cwd=ROOT,
            stderr=slave,
            stdout=subprocess.PIPE,
            timeout=120,
        )
        os.close(slave)
        seen = b""
        with contextlib.suppress(OSError):  # EIO once the terminal has no writer left
            while chunk := os.read(master, 4096):
                seen += chunk
    finally:
        os.close(master)
    assert proc.returncode == 0
    assert b"60/60 variants" in seen and b"sweep [" in seen


def test_param_variants_reject_unknown_names_and_bad_values() -> None:
    scene = load_scene(FIG2A)
    with pytest.raises(KeyError):
        param_variants(scene, [{"speed": 2.0}])
    with pytest.raises(ValueError, match="alpha"):
        param_variants(scene, [{"alpha": 0.0}])


def test_progress_bar_only_on_a_terminal() -> None:
    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    tty, pipe = Tty(), io.StringIO()
    for stream in (tty, pipe):
        bar = ProgressBar(stream)
        for done in range(0, 101, 10):
            bar(done, 100)
        bar.close()
    assert pipe.getvalue() == ""
    text = tty.getvalue()
    assert "100/100 variants" in text and "#" * ProgressBar.WIDTH in text and text.endswith("\n")


def test_one_variant_is_singular(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main.main(["sweep", str(FIG2A), "--param", "alpha=0.5:0.5:1", "--out", str(tmp_path / "o")]) == 0
    assert capsys.readouterr().out.startswith("1 variant; wrote ")


def _overlay(scene_path: Path, ranges: dict[str, list[float]]):
    from headless.reports.sweep_figure import overlay_figure

    scene = load_scene(scene_path)
    names = list(ranges)
    grid = [dict(zip(names, combo)) for combo in itertools.product(*ranges.values())]
    finals = [
        run_scene(scene.with_params(scene.params.with_changes(**g)), engine="plain").final_points()
        for g in grid
    ]
    initial = {r.name: scene.initial_state().points(r.name) for r in scene.initial_state().robots}
    return overlay_figure(initial, finals, grid, names, "test")


@pytest.mark.slow  # a whole sweep with its figure
def test_multi_parameter_overlay_is_a_grid_of_panels_with_a_legend_inside_the_figure() -> None:
    from headless.reports.figure import UM_LABEL

    ranges = {"alpha": [0.2, 0.35, 0.5], "threshold": [0.05, 0.175, 0.3], "rest_length_um": [5.0, 15.0]}
    plot = _overlay(FIG2A, ranges)
    panels = plot.panels
    # Rows: threshold values, columns: rest lengths; one shared scale.
    assert len({round(p.box.x0, 6) for p in panels}) == 2 and len({round(p.box.y0, 6) for p in panels}) == 3
    assert len(panels) == 6 and len({p.xlim for p in panels}) == 1 and len({p.ylim for p in panels}) == 1
    assert [p.title for p in panels[:2]] == ["threshold = 5 %, rest length = 5 \u00b5m",
                                             "threshold = 5 %, rest length = 15 \u00b5m"]  # fmt: skip
    assert [p.xlabel for p in panels] == ["", "", "", "", f"x ({UM_LABEL})", f"x ({UM_LABEL})"]
    assert [p.ylabel for p in panels] == [f"y ({UM_LABEL})", ""] * 3
    assert plot.height < 1.2 * plot.width  # not one tall column
    (legend,) = plot.legends
    texts = [t.text for _, t in legend.entries]
    assert texts == ["\u03b1 = 0.2", "\u03b1 = 0.35", "\u03b1 = 0.5", "initial shape"]  # in words (issue 14)
    box = legend.box
    assert box.x0 >= 0 and box.x1 <= plot.width and box.y0 >= 0 and box.y1 <= plot.height


def test_one_parameter_overlay_keeps_every_line_visible() -> None:
    from headless.reports.sweep_figure import INITIAL_COLOUR

    plot = _overlay(FIG2A, {"threshold": [0.1, 0.2, 0.3]})
    (panel,) = plot.panels
    lines = [s for s in panel.series if s.joined and s.colour != INITIAL_COLOUR]
    widths = [s.width for s in lines]
    # Drawn first value first, widest first: each later line on top is thinner.
    assert widths == sorted(widths, reverse=True) and widths[0] >= 2 * widths[-1]
    for rgb in (s.colour for s in lines):
        luminance = (0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]) / 255
        assert luminance < 0.75  # no pale yellow on white
    assert "initial shape" in [t.text for _, t in plot.legends[0].entries]


def test_an_output_folder_under_a_file_fails_before_the_grid_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    blocker = tmp_path / "notes.txt"
    blocker.write_text("a file the user made")
    status = main.main(
        ["sweep", str(FIG2A), "--param", "threshold=0.05:0.3:3", "--out", str(blocker / "out")]
    )
    err = capsys.readouterr().err
    assert status == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert blocker.read_text() == "a file the user made"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]  # no staging folder left
