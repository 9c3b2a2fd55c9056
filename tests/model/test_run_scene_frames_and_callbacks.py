"""What a caller of ``run_scene`` and ``PushRun`` gets besides the final shape: frames only when
asked for (one per time step, the last the final shape), the frame callback once per step, under
the spring-chain readings and the rod reading alike; a kernel passed as a function is the one used;
the rod reading is refused by ``PushRun`` with a message naming the class that runs it."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from sim_core.files.scene import load_scene, scene_from_dict
from sim_core.model.push import PushRun
from sim_core.model.readings.sweeps import relax_plain
from sim_core.model.runner import run_scene
from sim_core.model.specs import Scene
from tests.builders import scene_dict, shipped_scene
from tests.conftest import SCENES


def small_scene(reading: str) -> Scene:
    """A 20 um robot at rest 10 um (3 points), pinned at its base, its tip pulled 5 um up."""
    model: dict[str, Any] = {"reading": reading, "rest_length_um": 10.0, "speed_um_per_s": 25.0, "dt_s": 0.1}
    if reading == "rod":
        model["rod"] = {"bending_stiffness_nN_um2": 1000.0}
    return scene_from_dict(
        scene_dict(
            [{"name": "r", "polyline_um": [[0.0, 0.0], [20.0, 0.0]], "pinned": [0]}],
            [{"stress": [{"robot": "r", "index": 2, "path_um": [[20.0, 5.0]]}]}],
            name=f"small-{reading}",
            model=model,
        )
    )


@pytest.mark.parametrize("reading", ["follow", "net", "rod"])
def test_frames_and_callback_once_per_step(reading: str) -> None:
    seen: list[tuple[int, int, list[list[float]]]] = []
    result = run_scene(
        small_scene(reading),
        keep_frames=True,
        on_frame=lambda i, step, pos: seen.append((i, step, pos.tolist())),
        engine="plain",  # the rod reading has its own solver and ignores it
    )
    push = result.pushes[0]
    assert push.steps >= 2  # 5 um at 2.5 um per step
    assert push.frames is not None and len(push.frames) == push.steps
    assert np.array_equal(push.frames[-1], push.final)
    assert [(i, step) for i, step, _ in seen] == [(0, n) for n in range(1, push.steps + 1)]
    assert seen[-1][2] == push.final.tolist()


@pytest.mark.parametrize("reading", ["follow", "rod"])
def test_no_frames_unless_asked(reading: str) -> None:
    assert run_scene(small_scene(reading), engine="plain").pushes[0].frames is None


def test_push_run_keeps_no_frames_by_default() -> None:
    scene = load_scene(SCENES / "fig2a.json")
    run = PushRun.from_spec(scene.initial_state(), scene.params, scene.pushes[0], engine="plain")
    assert run.run().frames is None


def test_kernel_passed_as_a_function_is_used() -> None:
    """A caller's own kernel (here the plain one, counted) runs every step, with the same result."""
    calls: list[int] = []

    def counted(positions: np.ndarray, plan: Any, alpha: float, substeps: int) -> None:
        calls.append(substeps)
        relax_plain(positions, plan, alpha, substeps)

    scene = shipped_scene("fig2a", "follow")  # relax_plain is the sweep readings' kernel, not net's
    mine = PushRun.from_spec(scene.initial_state(), scene.params, scene.pushes[0], engine=counted).run()
    ref = PushRun.from_spec(scene.initial_state(), scene.params, scene.pushes[0], engine="plain").run()
    assert len(calls) == mine.steps == ref.steps
    assert np.array_equal(mine.final, ref.final)


def test_push_run_refuses_the_rod_reading() -> None:
    scene = small_scene("rod")
    refused = r"^the rod reading runs as sim_core\.rod\.push\.RodPushRun, not PushRun$"
    with pytest.raises(ValueError, match=refused):
        PushRun.from_spec(scene.initial_state(), scene.params, scene.pushes[0])
