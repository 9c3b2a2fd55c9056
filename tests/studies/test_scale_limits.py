"""Issue 11's scale cases, as rules checked at their edges (timings are in bench/bench_scale.py)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import main
from headless.commands.import_track import catch_up_step
from sim_core.errors import InputError
from sim_core.files.scene import load_scene
from sim_core.files.track_csv import Track
from sim_core.model.path import StressPath
from sim_core.studies import metrics
from sim_core.studies.budget import (
    COMMAND_OVERHEAD,
    DEFAULT_MAX_WORK,
    FILE_COST,
    RUN_OVERHEAD,
    STEP_OVERHEAD,
    check_budget,
    scene_work,
)
from tests.conftest import SCENES

FIG2A = SCENES / "fig2a.json"


def walk(start: tuple[float, float], track: Track, steps: tuple[int, ...] | None, step_um: float, limit: int):
    """The model's own step-by-step walk (sim_core.model.path), the reference for the closed form."""
    path = StressPath(start, step_um)
    for k, xy in enumerate(track.xy_um):
        path.add(xy, steps[k] if steps else 0)
    n = 0
    while not path.reached_end(n):
        if n >= limit:
            return None
        n += 1
        path.advance(n)
    return n


points = st.tuples(st.floats(-30, 30), st.floats(-30, 30))


@pytest.mark.slow  # walks generated tracks step by step
@settings(max_examples=300, derandomize=True, deadline=None)
@given(
    st.lists(points, min_size=1, max_size=8),
    st.one_of(st.none(), st.lists(st.integers(0, 80), min_size=8, max_size=8)),
    st.sampled_from([0.1, 0.5, 1.0, 2.5, 7.0]),
    st.sampled_from([3, 40, 100_000]),
)
def test_catch_up_step_in_closed_form_equals_the_step_by_step_walk(xy, steps, step_um, limit) -> None:
    track = Track(tuple(float(k) for k in range(len(xy))), tuple(xy), tuple(range(len(xy))))
    known = tuple(sorted(steps)[: len(xy)]) if steps else None
    got = catch_up_step(np.zeros(2), track, known, step_um, limit)
    assert got == walk((0.0, 0.0), track, known, step_um, limit)


def test_catch_up_step_of_a_million_rows_is_immediate() -> None:
    import time

    n = 1_000_000
    xy = tuple((150.0, 10.0 + 50.0 * k / (n - 1)) for k in range(n))
    track = Track(tuple(float(k) for k in range(n)), xy, tuple(range(n)))
    steps = tuple(k * 10 for k in range(n))  # 1,000 s at dt 0.1 s: the point waits for every row
    t0 = time.perf_counter()
    # 50 um at 2.5 um per step is 20 steps; the last row is known after step 9,999,990.
    assert catch_up_step(np.array([150.0, 10.0]), track, steps, 2.5, 100_000_000) == 9_999_991
    assert time.perf_counter() - t0 < 5.0  # (the walk took rows x steps: minutes)


def _spiral(n: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 20, n)
    line = np.column_stack((np.cos(t) * t * 10, np.sin(3 * t) * 50 + rng.normal(0, 0.1, n)))
    line[n // 3] += 500  # a spike: two segments far longer than the rest
    line[n // 2] = line[n // 2 - 1]  # a zero-length segment
    return line


@pytest.mark.parametrize(("n", "m"), [(3000, 400), (20_001, 60)])
def test_the_kd_tree_path_gives_the_brute_force_distances_bit_for_bit(
    n: int, m: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    line = _spiral(n)
    p = np.random.default_rng(1).uniform(-250, 250, (m, 2))
    p[:5] = line[[0, 7, n // 3, n // 2, -1]]  # on vertices, on the spike, on the zero-length segment
    assert m * (n - 1) > metrics.BRUTE_FORCE_PAIRS  # the tree path runs
    fast = metrics.point_to_polyline(p, line)
    monkeypatch.setattr(metrics, "BRUTE_FORCE_PAIRS", 10**12)
    assert np.array_equal(fast, metrics.point_to_polyline(p, line))
    assert (fast[:5] < 1e-12).all()  # a vertex's projection may round by an ulp


def test_fig2a_work_is_worked_out_by_hand() -> None:
    # 140 um at rest length 5 um: 29 points; substeps 10; the stress end travels 50 um at
    # 25 um/s x 0.1 s = 2.5 um per step: 20 steps.
    assert scene_work(load_scene(FIG2A)) == 20 * (29 * 10 + STEP_OVERHEAD) + RUN_OVERHEAD


def test_the_budget_refuses_just_above_its_value_and_accepts_it() -> None:
    scene = load_scene(FIG2A)
    work = COMMAND_OVERHEAD + scene_work(scene) + (4 + 2 * len(scene.pushes)) * FILE_COST
    assert check_budget([scene], "s.json", budget=work) == work
    with pytest.raises(InputError, match="beyond the budget"):
        check_budget([scene], "s.json", budget=work - 1)
    assert DEFAULT_MAX_WORK >= 1e10


def test_max_work_flag_raises_and_lowers_the_budget(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = str(tmp_path / "out")
    # Fig. 2A's replay: the command, 20 steps x 3290 visits, one run, 4 + 2 files.
    work = COMMAND_OVERHEAD + 65800 + RUN_OVERHEAD + 6 * FILE_COST
    assert main.main(["--max-work", str(work - 1), "replay", str(FIG2A), "--out", out]) == 2
    err = capsys.readouterr().err
    assert f"beyond the budget of {work - 1:.3g}" in err and "--max-work" in err
    assert main.main(["--max-work", str(work), "replay", str(FIG2A), "--out", out, "--engine", "plain"]) == 0


@pytest.mark.parametrize(
    "model",
    [
        {"max_steps": 100_000_000, "release": 100_000_000},
        {"speed_um_per_s": 1e-300, "max_steps": 100_000_000},
        {"substeps": 100_000, "rest_length_um": 0.0014},
    ],
    ids=["release 1e8", "speed 1e-300", "1e5 points x 1e5 substeps"],
)
def test_the_issues_hour_long_runs_are_refused_up_front(
    model: dict[str, float], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    model = dict(model)  # the parameter itself is shared by every run of the test in this process
    data = json.loads(FIG2A.read_text())
    if "release" in model:
        data["pushes"][0]["release_step"] = model.pop("release")
    data["model"].update(model)
    path = tmp_path / "slow.json"
    path.write_text(json.dumps(data))
    assert main.main(["replay", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {path}: the estimated work is over") and "--max-work" in err


def test_the_input_size_cap_at_its_edge(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    size = FIG2A.stat().st_size
    out = str(tmp_path / "out")
    mb = size / 1e6
    assert (
        main.main(["--max-input-mb", repr(mb), "replay", str(FIG2A), "--out", out, "--engine", "plain"]) == 0
    )
    capsys.readouterr()
    smaller = repr((size - 1) / 1e6)
    assert main.main(["--max-input-mb", smaller, "replay", str(FIG2A), "--out", out]) == 2
    assert f"expected a scene file (JSON) of at most {(size - 1) / 1e6:g} MB" in capsys.readouterr().err


def _track_text(rows: int, bad_line: int | None = None, bad: str = "") -> str:
    lines = ["time_s,x_um,y_um"]
    for k in range(rows):
        lines.append(f"{k * 0.5!r},{150 + k * 0.01!r},{10 + k * 0.02!r}")
    if bad_line is not None:
        lines[bad_line - 1] = bad
    return "\n".join(lines) + "\n"


def test_the_vectorised_track_reader_reads_what_the_row_reader_reads(monkeypatch: pytest.MonkeyPatch) -> None:
    from sim_core.files import track_csv

    text = _track_text(200) + "# a comment\n\n" + "100.5,1e2,-3.5E-1\n"
    fast = track_csv.parse_track(text, "t.csv")
    monkeypatch.setattr(track_csv, "_plain_track", lambda rows, col: None)
    assert fast == track_csv.parse_track(text, "t.csv")
    assert fast.lines[-1] == 204


@pytest.mark.parametrize(
    ("bad", "expected"),
    [
        ("50,1_000,3", "line 80, column x_um: expected a number, got '1_000'"),
        ("50,nan,3", "line 80, column x_um: expected a finite number"),
        ("1.0,150,3", "line 80, column time_s: expected time to increase"),
        ("50,150", "line 80, column y_um: expected a number, found an empty field"),
    ],
)
def test_a_bad_row_in_a_long_track_is_named_as_before(bad: str, expected: str) -> None:
    from sim_core.files.track_csv import parse_track

    with pytest.raises(InputError, match=expected.replace("(", r"\(")):
        parse_track(_track_text(200, 80, bad), "t.csv")


def test_long_point_lists_in_one_pass_check_every_point() -> None:
    from sim_core.files.scene import scene_from_dict

    data = json.loads(FIG2A.read_text())
    data["pushes"][0]["stress"][0]["path_um"] = [[150 + k * 0.001, 60.0] for k in range(100)]
    scene = scene_from_dict(data, "s.json")
    assert scene.pushes[0].stress[0].path_um[99] == (150 + 99 * 0.001, 60.0)
    field = r"pushes\[0\]\.stress\[0\]\.path_um\[70\]\[1\]: "
    for bad, expected in ((True, "expected a number, got a bool"), (2e9, "expected a coordinate"), ("1", "")):
        data["pushes"][0]["stress"][0]["path_um"][70] = [150.0, bad]
        with pytest.raises(InputError, match=field + expected):
            scene_from_dict(data, "s.json")


def test_a_scene_with_many_waypoints_is_written_compact_and_loads_back(tmp_path: Path) -> None:
    from sim_core.files.scene import COMPACT_ABOVE_POINTS, save_scene

    data = json.loads(FIG2A.read_text())
    data["pushes"][0]["stress"][0]["path_um"] = [
        [150.0, 10 + k * 1e-3] for k in range(COMPACT_ABOVE_POINTS + 1)
    ]
    path = tmp_path / "big.json"
    from sim_core.files.scene import scene_from_dict

    scene = scene_from_dict(data, "big.json")
    save_scene(scene, path)
    assert path.read_text().count("\n") == 1
    assert load_scene(path) == scene
