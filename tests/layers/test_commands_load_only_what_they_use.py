"""A command pays only for what it uses: heavy libraries load only on the paths that need them,
and ``--engine auto`` picks the plain path for small work (the rule in sim_core.studies.engine_choice)."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

from sim_core.files.scene import load_scene
from sim_core.studies.engine_choice import COMPILED_FROM_VISITS, choose_engine, estimated_visits
from tests.conftest import ROOT, SCENES

HEAVY = (
    "numba",
    "scipy",
    "matplotlib",
    "pygame_gui",
    "dask",
    "distributed",
    "skimage",
    "imageio",
    "tifffile",
)
FIG2A = str(SCENES / "fig2a.json")


STUDIES_NOT_FOR_REPLAY = (
    "sim_core.studies.plan",
    "sim_core.studies.fit",
    "sim_core.studies.closed_loop",
    "sim_core.studies.batch",
    "sim_core.studies.compare",
    "sim_core.execution",
    "multiprocessing",
    "concurrent.futures",
)
"""What a replay never uses: the planner, the fitter, the loop, the sweeps and the process pools
(the studies face loads them on first use of one of their names)."""


def heavy_modules_after(*argv: str, watch: tuple[str, ...] = HEAVY) -> tuple[int, list[str]]:
    """Run ``main.main(argv)`` in a fresh interpreter; its exit status and which of the modules
    ``watch`` (default: the heavy libraries) it loaded."""
    code = (
        "import json, sys\n"
        f"sys.path.insert(0, {str(ROOT)!r})\n"
        "import main\n"
        f"rc = main.main({list(argv)!r})\n"
        f"print(json.dumps([rc, sorted(m for m in {watch!r} if m in sys.modules)]))\n"
    )
    env = dict(os.environ, SDL_VIDEODRIVER="dummy")
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    rc, loaded = json.loads(done.stdout.strip().splitlines()[-1])
    return rc, loaded


def test_small_replay_without_figure_loads_no_heavy_library(tmp_path: Path) -> None:
    rc, loaded = heavy_modules_after("replay", FIG2A, "--out", str(tmp_path / "out"))
    assert rc == 0
    assert loaded == []


def test_replay_loads_no_planner_fitter_or_process_pool(tmp_path: Path) -> None:
    out = str(tmp_path / "out")
    rc, loaded = heavy_modules_after("replay", FIG2A, "--out", out, watch=STUDIES_NOT_FOR_REPLAY)
    assert rc == 0
    assert loaded == []


def test_studies_face_names_load_their_modules_on_first_use() -> None:
    # Fresh interpreter: the face alone loads no planner; asking for a name loads its module,
    # and plan / fit / compare stay the face's functions even after their modules are imported
    # directly (the import system binds a submodule as an attribute of its package).
    code = (
        "import sys, types\n"
        f"sys.path.insert(0, {str(ROOT)!r})\n"
        "import sim_core.studies as face\n"
        "assert 'sim_core.studies.plan' not in sys.modules\n"
        "import sim_core.studies.plan, sim_core.studies.fit, sim_core.studies.compare\n"
        "from sim_core.studies import plan, fit, compare, PlanOptions\n"
        "assert not any(isinstance(f, types.ModuleType) for f in (plan, fit, compare))\n"
        "assert plan is sys.modules['sim_core.studies.plan'].plan\n"
        "assert face.fit is sys.modules['sim_core.studies.fit'].fit\n"
        "assert 'plan' in dir(face) and 'run_loop' in face.__all__\n"
        "try:\n"
        "    face.no_such_name\n"
        "except AttributeError as err:\n"
        "    assert 'no_such_name' in str(err)\n"
        "else:\n"
        "    raise SystemExit('no AttributeError')\n"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


@pytest.mark.slow  # a fresh interpreter loading matplotlib or numba
def test_replay_with_figure_loads_matplotlib_only(tmp_path: Path) -> None:
    rc, loaded = heavy_modules_after("replay", FIG2A, "--out", str(tmp_path / "out"), "--figure")
    assert rc == 0
    assert loaded == ["matplotlib"]


@pytest.mark.slow  # a fresh interpreter loading matplotlib or numba
def test_compiled_engine_asked_for_loads_numba(tmp_path: Path) -> None:
    rc, loaded = heavy_modules_after("replay", FIG2A, "--out", str(tmp_path / "out"), "--engine", "compiled")
    assert rc == 0
    assert "numba" in loaded
    assert "matplotlib" not in loaded


@pytest.mark.slow  # a fresh interpreter running the sandbox
def test_small_sandbox_frame_loads_neither_numba_nor_scipy(tmp_path: Path) -> None:
    rc, loaded = heavy_modules_after(
        "sandbox", FIG2A, "--frames", "1", "--state-file", str(tmp_path / "s.json")
    )
    assert rc == 0
    assert loaded == ["pygame_gui"]


def test_estimated_visits_of_fig2a_by_hand() -> None:
    # 29 points (140 um at 5 um), 10 sub-steps; the stress end walks 50 um at
    # 25 um/s x 0.1 s = 2.5 um per step: 20 steps (the budget's count, one estimate for both).
    scene = load_scene(FIG2A)
    assert estimated_visits(scene) == 29 * 10 * math.ceil(50 / 2.5)


def test_auto_rule_switches_exactly_at_the_crossover(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("sim_core.studies.engine_choice.kernel_loaded", lambda: False)
    assert choose_engine("auto", COMPILED_FROM_VISITS - 1) == "plain"
    assert choose_engine("auto", COMPILED_FROM_VISITS) == "auto"
    # The user's choice is never overridden.
    assert choose_engine("compiled", 0) == "compiled"
    assert choose_engine("plain", 10 * COMPILED_FROM_VISITS) == "plain"


def test_auto_keeps_the_kernel_once_it_is_loaded(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("sim_core.studies.engine_choice.kernel_loaded", lambda: True)
    assert choose_engine("auto", 1) == "auto"


def test_sandbox_auto_is_plain_below_its_live_threshold(monkeypatch: pytest.MonkeyPatch) -> None:
    from sandbox import cli

    scene = load_scene(FIG2A)  # 29 points x 10 sub-steps = 290 visits per time step
    monkeypatch.setattr(cli, "LIVE_COMPILED_FROM", 291)
    assert cli.sandbox_engine("auto", scene) == "plain"
    monkeypatch.setattr(cli, "LIVE_COMPILED_FROM", 290)
    assert cli.sandbox_engine("auto", scene) == "auto"
    assert cli.sandbox_engine("compiled", scene) == "compiled"


def test_estimated_planner_run_of_fig4b_p_by_hand() -> None:
    from sim_core.studies.engine_choice import estimated_plan_visits

    # 39 points (190 um at 5 um), 10 sub-steps, a path as long as the robot at 2.5 um
    # per step: 76 steps, plus one; per push.
    scene = load_scene(SCENES / "fig4b-P.json")
    assert estimated_plan_visits(scene, 1) == 39 * 10 * 77
    assert estimated_plan_visits(scene, 2) == 2 * 39 * 10 * 77


@pytest.mark.slow  # a fresh interpreter running compare on a generated MP4
def test_compare_of_an_mp4_loads_no_tiff_reader_no_compiler_no_cluster(tmp_path: Path) -> None:
    # compare needs scipy and scikit-image (the first frame's trace, the following) and
    # matplotlib (distance.png); an MP4 needs no tifffile, a 2-step push no numba, no GIF no imageio.
    import numpy as np

    from observe import synth
    from observe.pixels import PixelMap
    from sim_core.files.scene import save_scene, scene_from_dict
    from tests.builders import scene_dict

    data = scene_dict(
        [{"name": "robot", "polyline_um": [[20, 40], [100, 40]]}],
        [{"stress": [{"index": 16, "path_um": [[100, 45]]}]}],
        image={"path": "v.mp4", "um_per_px": 0.5, "origin_um": [0, 0], "size_px": [240, 160]},
    )
    scene = tmp_path / "scene.json"
    save_scene(scene_from_dict(data, str(scene)), scene)
    m = PixelMap(0.5, 160)
    line = m.to_px(np.array([[20.0, 40.0], [100.0, 40.0]]))
    frames = synth.render_video((160, 240), [[line]] * 5, synth.Look(debris=2, scale_bar_um=20), 0.5)
    synth.write_mp4(tmp_path / "v.mp4", frames, fps=10)
    rc, loaded = heavy_modules_after(
        "compare", str(tmp_path / "v.mp4"), "--scene", str(scene), "--out", str(tmp_path / "out")
    )
    assert rc == 0
    assert loaded == ["matplotlib", "scipy", "skimage"]


TRACE_NEVER_LOADS = (
    *(m for m in HEAVY if m not in ("scipy", "skimage", "tifffile")),
    "scipy.signal",
    "scipy.stats",
    "skimage.measure._regionprops",
    "skimage.filters.thresholding",
    "pygame",
    "sim_core.studies.fit",
    "sim_core.studies.plan",
)
"""What ``trace`` of a TIFF does without: only scipy.ndimage (and the sparse graphs), the
skeleton from scikit-image and the TIFF reader (an end's erfc fit loads scipy.optimize); no
regionprops (its convex hulls import scipy.spatial a second way), no thresholds module."""


@pytest.mark.slow  # a fresh interpreter tracing a generated TIFF
def test_trace_of_a_tiff_loads_no_optimizer_no_compiler_no_drawing(tmp_path: Path) -> None:
    from observe import synth

    line = synth.arc((120.0, 200.0), 90.0, 30.0, 150.0)
    synth.write_tiff(tmp_path / "m.tif", synth.render((200, 240), [line], synth.Look(bits=16), 0.5, 1), 0.5)
    rc, loaded = heavy_modules_after(
        "trace", str(tmp_path / "m.tif"), "--out", str(tmp_path / "s.json"), watch=TRACE_NEVER_LOADS
    )
    assert rc == 0
    assert loaded == []


@pytest.mark.parametrize(
    ("reading", "crossover"),
    [("net", 2_400_000), ("follow", 2_200_000), ("two-sided", 2_200_000), ("rod", COMPILED_FROM_VISITS)],
)
def test_auto_switches_at_its_readings_own_crossover(
    monkeypatch: pytest.MonkeyPatch, reading: str, crossover: int
) -> None:
    # Each reading's plain kernel has its own cost per estimated visit, so its own crossover
    # (measured by bench/bench_engine_auto.py --cpu --reading R; the rod runs its own solver).
    monkeypatch.setattr("sim_core.studies.engine_choice.kernel_loaded", lambda: False)
    assert choose_engine("auto", crossover - 1, reading) == "plain"
    assert choose_engine("auto", crossover, reading) == "auto"
    assert choose_engine("plain", 10 * crossover, reading) == "plain"


def test_auto_without_a_known_reading_keeps_the_general_crossover(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("sim_core.studies.engine_choice.kernel_loaded", lambda: False)
    for reading in (None, "no-such-reading"):
        assert choose_engine("auto", COMPILED_FROM_VISITS - 1, reading) == "plain"
        assert choose_engine("auto", COMPILED_FROM_VISITS, reading) == "auto"


def test_long_follow_robot_compiles_and_fig2a_stays_plain(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("sim_core.studies.engine_choice.kernel_loaded", lambda: False)
    # 2,000 points x 10 sub-steps x (four 30 um pushes at 2.5 um per step: 12 steps each, two
    # drags of sqrt(20^2 + 100^2) = 101.98 um: 41 steps each) = 2.6 million visits under
    # follow: over follow's 2.2 million, under the general 3 million it used to be held to.
    long = load_scene(ROOT / "bench" / "scenes" / "long-robot-2000.json")
    assert estimated_visits(long) == 2000 * 10 * (4 * 12 + 2 * 41)
    assert choose_engine("auto", estimated_visits(long), long.params.reading) == "auto"
    fig2a = load_scene(FIG2A)
    assert choose_engine("auto", estimated_visits(fig2a), fig2a.params.reading) == "plain"
