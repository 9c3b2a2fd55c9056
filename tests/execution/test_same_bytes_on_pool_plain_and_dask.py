"""Sweeps and fits give the same bytes wherever they run: the process pool, one process on the
plain path, a Dask LocalCluster of 1 and of 2 worker processes; and the faults of a cluster
(a worker killed mid-sweep, an unreachable scheduler, bad input found on a worker).

LocalCluster start-up costs seconds, so the two clusters are shared by the whole module.
"""

from __future__ import annotations

import importlib.util
import json
import os
import signal
import time
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

import main
from headless.commands.sweep import parse_param
from headless.runs.sweep_study import run_study
from sim_core.execution.executors import Executor, Where
from sim_core.files.csv_shapes import NO_ROBOT
from sim_core.files.scene import load_scene, scene_from_dict
from sim_core.studies.fit import shapes_after_pushes
from tests.builders import scene_dict
from tests.conftest import SCENES, shapes_to_csv

if importlib.util.find_spec("distributed") is None:  # found, not imported: only the tests using it load it
    pytest.skip("could not import 'distributed'", allow_module_level=True)
if TYPE_CHECKING:
    import distributed

FIG2A = SCENES / "fig2a.json"
GRID = ["--param", "threshold=0.05:0.25:4", "--param", "alpha=0.3:0.5:2", "--param", "rest_length_um=5:7:2"]


def start_cluster(workers: int) -> distributed.LocalCluster:
    import distributed

    return distributed.LocalCluster(
        n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=40
    )


@pytest.fixture(scope="module")
def cluster2() -> Iterator[str]:
    with start_cluster(2) as cluster:
        yield cluster.scheduler_address


@pytest.fixture(scope="module")
def cluster1() -> Iterator[str]:
    with start_cluster(1) as cluster:
        yield cluster.scheduler_address


def folder_bytes(folder: Path, drop_seconds: bool = False) -> dict[str, bytes]:
    out = {}
    for path in sorted(folder.iterdir()):
        data = path.read_bytes()
        if drop_seconds and path.name == "fit.json":
            doc = json.loads(data)
            doc.pop("seconds")  # wall time, the one thing that may differ
            data = json.dumps(doc).encode()
        out[path.name] = data
    return out


def sweep(out: Path, *extra: str) -> int:
    return main.main(["sweep", str(FIG2A), *GRID, "--out", str(out), *extra])


@pytest.mark.slow  # starts Dask worker processes
def test_sweep_bytes_are_the_same_everywhere(tmp_path: Path, cluster1: str, cluster2: str) -> None:
    runs = {
        "pool": ["--workers", "2"],
        "plain": ["--workers", "1", "--engine", "plain"],
        "dask-1": ["--scheduler", cluster1],
        "dask-2": ["--scheduler", cluster2],
    }
    files = {}
    for name, extra in runs.items():
        assert sweep(tmp_path / name, *extra) == 0
        files[name] = folder_bytes(tmp_path / name)
    names = {"results.csv", "shapes.csv", "sweep.json", "overlay.png", "summary.png", ".mfcr-outputs.json"}
    assert set(files["pool"]) == names
    for name in runs:
        assert files[name] == files["pool"], name
    rows = files["pool"]["results.csv"].decode().splitlines()
    assert len(rows) == 1 + 16  # a header and one row per variant of the 4 x 2 x 2 grid
    assert rows[0].startswith("variant,threshold,alpha,rest_length_um,converged,steps,reasons,tip_x_um")


@pytest.mark.slow  # starts Dask worker processes
def test_a_local_cluster_started_by_the_command_gives_the_same_bytes(tmp_path: Path) -> None:
    assert sweep(tmp_path / "pool", "--workers", "2") == 0
    assert sweep(tmp_path / "local", "--scheduler", "local", "--workers", "1") == 0
    assert folder_bytes(tmp_path / "local") == folder_bytes(tmp_path / "pool")


FIT_SCENE = scene_dict(
    [{"name": "robot", "polyline_um": [[0, 0], [100, 0]]}],
    [
        {"stress": [{"index": 20, "path_um": [[100, 30]]}]},
        {"stress": [{"index": 5, "path_um": [[25, -15]]}]},
    ],
    name="two-pushes",
    model={"reading": "follow", "alpha": 0.5, "threshold": 0.05},
)


@pytest.mark.slow  # starts Dask worker processes
def test_fit_bytes_are_the_same_everywhere(tmp_path: Path, cluster1: str, cluster2: str) -> None:
    scene = scene_from_dict(FIT_SCENE)
    truth = scene.with_params(scene.params.with_changes(alpha=0.35, threshold=0.08))
    observed = []
    for k, shapes in enumerate(shapes_after_pushes(truth, engine="plain")):
        path = tmp_path / f"observed-{k}.csv"
        path.write_text(shapes_to_csv({NO_ROBOT: shapes["robot"]}))
        observed += ["--observed", str(path)]
    scene_path = tmp_path / "scene.json"
    scene_path.write_text(json.dumps(FIT_SCENE))
    base = ["fit", "--scene", str(scene_path), *observed, "--reading", "follow", "--evaluations", "10"]
    runs = {
        "pool": ["--workers", "2"],
        "plain": ["--workers", "1", "--engine", "plain"],
        "dask-1": ["--scheduler", cluster1],
        "dask-2": ["--scheduler", cluster2],
    }
    files = {}
    for name, extra in runs.items():
        assert main.main([*base, "--out", str(tmp_path / name), *extra]) == 0
        files[name] = folder_bytes(tmp_path / name, drop_seconds=True)
    assert {"fit.json", "fitted-scene.json", "fit.png", "fit.svg"} <= set(files["pool"])
    for name in runs:
        assert files[name] == files["pool"], name


@pytest.mark.slow  # starts Dask worker processes
def test_a_worker_killed_mid_sweep_still_gives_the_same_bytes(tmp_path: Path, cluster2: str) -> None:
    scene = load_scene(FIG2A)
    ranges = [parse_param("threshold=0.05:0.3:160")]
    clean = tmp_path / "clean"
    run_study(scene, ranges, clean, where=Where(workers=1), engine="plain")

    import distributed

    client = distributed.Client(cluster2)
    pids = sorted(client.run(os.getpid).values())
    killed: list[int] = []

    def kill_one(done: int, total: int) -> None:
        # After the first chunk, while the others are queued or running: kill a worker
        # process outright (no clean-up, as a node that crashes).
        if not killed and done < total:
            os.kill(pids[0], signal.SIGKILL)
            killed.append(pids[0])

    faulty = tmp_path / "faulty"
    where = Where(scheduler=cluster2, workers=2)
    with Executor(where) as ex:
        run_study(scene, ranges, faulty, where=where, engine="plain", on_progress=kill_one, executor=ex)
    assert killed
    deadline = time.monotonic() + 30
    while len(client.run(os.getpid)) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)  # the nanny restarts the worker; leave the cluster whole for other tests
    new_pids = set(client.run(os.getpid).values())
    client.close()
    assert pids[0] not in new_pids  # the worker really died
    assert folder_bytes(faulty) == folder_bytes(clean)


def test_an_unreachable_scheduler_is_one_line_and_exit_2_within_the_timeout(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    t0 = time.monotonic()
    status = sweep(out, "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "1")
    elapsed = time.monotonic() - t0
    assert status == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    reached = "error: command line: --scheduler tcp://127.0.0.1:9: no Dask scheduler reachable within 1 s"
    assert err.startswith(reached)
    assert not out.exists()
    # It gave up after its 1 s, not after the 10 s default (the slack is for importing Dask).
    assert elapsed < 8


BAD_SCENE = scene_dict(
    [{"name": "robot", "polyline_um": [[0, 0], [100, 0]]}],
    # At 5 um the two stress points are the points at 50 and 55 um; at 10 um both are
    # the point at 50 um (53 is 3 um from it, 7 um from 60), so that push cannot start.
    [
        {"stress": [{"near_um": [50, 0], "path_um": [[50, 20]]}, {"near_um": [53, 0], "path_um": [[60, 20]]}]}
    ],
    name="two-near-points",
    model={"reading": "follow"},
)


@pytest.mark.slow  # starts Dask worker processes
@pytest.mark.parametrize("on_dask", [False, True])
def test_bad_input_found_on_a_worker_is_that_variants_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], cluster2: str, on_dask: bool
) -> None:
    scene_path = tmp_path / "scene.json"
    scene_path.write_text(json.dumps(BAD_SCENE))
    where = ["--scheduler", cluster2] if on_dask else ["--workers", "2"]
    out = tmp_path / "out"
    args = ["sweep", str(scene_path), "--param", "rest_length_um=5:10:2", "--out", str(out), *where]
    assert main.main(args) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert err.startswith("error: variant 1 (rest_length_um=10.0):")
    assert "pushes[0].stress" in err
    assert not out.exists()
