"""What result.json says about a rod push (in process): the rod block, the Newton
iterations, the failed step and each probe's force, named by robot and index."""

from __future__ import annotations

import numpy as np

from headless.reports.export import result_to_dict, rod_push_summary
from sim_core.files.scene import scene_from_dict
from sim_core.model.chain import ChainState
from sim_core.model.runner import run_scene
from sim_core.rod.push import RodPushResult
from tests.builders import scene_dict

ROD = {"bending_stiffness_nN_um2": 2.0}


def two_robot_rod_scene():
    # robot "s" comes second: its point 2 is flat index 5 + 2 = 7 of the state
    return scene_from_dict(
        scene_dict(
            [
                {"name": "r", "polyline_um": [[0, 0], [20, 0]], "pinned": [0]},
                {"name": "s", "polyline_um": [[0, 30], [10, 30]], "pinned": [0]},
            ],
            [{"stress": [{"robot": "s", "index": 2, "path_um": [[10, 33]]}], "label": "lift"}],
            model={"reading": "rod", "rod": ROD},
        )
    )


def test_a_rod_push_reports_its_solver_and_the_probe_force() -> None:
    result = run_scene(two_robot_rod_scene())
    out = result_to_dict(result)
    assert out["model"]["rod"] == ROD and out["model"]["reading"] == "rod"
    (push,) = out["pushes"]
    rod = push["rod"]
    assert set(rod) == {"newton_iterations", "failed_step", "probe_forces"}
    assert rod["failed_step"] == 0 and push["reason"] == "equilibrium"
    assert len(rod["newton_iterations"]) == push["steps"] and all(n >= 1 for n in rod["newton_iterations"])
    (probe,) = rod["probe_forces"]
    assert (probe["robot"], probe["index"]) == ("s", 2)
    # At rest the probe's force is balanced by the pin of robot s alone (no load elsewhere).
    reactions = result.pushes[0].reactions
    assert probe["force_nN"] == [float(v) for v in reactions[7]]
    assert np.allclose(reactions[7], -reactions[5], atol=1e-9) and np.abs(reactions[7]).max() > 0.1
    assert all(type(v) is float for v in probe["force_nN"])


def test_a_geometric_reading_has_no_rod_entries() -> None:
    data = scene_dict(
        [{"polyline_um": [[0, 0], [20, 0]]}],
        [{"stress": [{"index": 4, "path_um": [[20, 5]]}]}],
    )
    out = result_to_dict(run_scene(scene_from_dict(data)))
    assert "rod" not in out["model"] and "rod" not in out["pushes"][0]


def test_a_push_that_failed_before_any_force_reports_no_probe_forces() -> None:
    state = ChainState.from_polylines([("r", [(0, 0), (20, 0)], [0])], 5.0)
    zeros = np.zeros((5, 2))
    push = RodPushResult(
        3,
        "not_converged",
        (4,),
        zeros,
        zeros,
        np.zeros(5, dtype=np.int8),
        [],
        newton_iterations=[5, 40],
        failed_step=2,
    )
    assert rod_push_summary(state, push) == {
        "newton_iterations": [5, 40],
        "failed_step": 2,
        "probe_forces": [],
    }
    push.reactions = np.array([[1.5, -2.0], [0, 0], [0, 0], [0, 0], [-1.5, 2.0]])
    assert rod_push_summary(state, push)["probe_forces"] == [
        {"robot": "r", "index": 4, "force_nN": [-1.5, 2.0]}
    ]
