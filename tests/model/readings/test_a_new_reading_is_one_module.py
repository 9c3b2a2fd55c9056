"""A reading is a plug-in: one registered at run time is offered everywhere, no project file changed.

The plug-in here is ``frozen``: a reading under which no free point ever moves (its kernel
does nothing), so every answer is known by hand: after a push the chain is exactly its
initial state except the stress point, which sits at the end of its path. It limits alpha
to 0.25 so that the sandbox's alpha slider shows the reading's own limit.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import main
from sim_core import InputError
from sim_core.files.scene import load_scene, scene_from_dict
from sim_core.model.chain import ChainState, RobotSlice
from sim_core.model.params import ModelParams
from sim_core.model.readings import registry
from sim_core.model.runner import run_scene

FROZEN_ALPHA_MAX = 0.25


@dataclass(frozen=True)
class FrozenPlan:
    """Nothing to update: the frozen reading's plan only remembers how many stress points it had."""

    stress: int


def plan_frozen(
    state: ChainState, stress: Sequence[int], threshold: float
) -> tuple[FrozenPlan, tuple[RobotSlice, ...]]:
    robots = tuple(r for r in state.robots if any(r.start <= s < r.stop for s in stress))
    return FrozenPlan(len(stress)), robots


CALLS: list[int] = []


def relax_frozen(positions: np.ndarray, plan: FrozenPlan, alpha: float, substeps: int) -> None:
    CALLS.append(substeps)  # proves the kernel ran; it moves nothing


FROZEN = registry.ChainReading(
    name="frozen",
    description="points never move (a test plug-in)",
    alpha_max=FROZEN_ALPHA_MAX,
    plan=plan_frozen,
    plain=relax_frozen,
)


def scene_data(reading: str = "frozen", alpha: float = 0.2) -> dict[str, object]:
    """A straight robot (0,0)-(40,0), rest 5 um (9 points), its end moved to (40, 7)."""
    return {
        "format": "mfcr-scene",
        "version": 1,
        "name": "frozen-door",
        "model": {"reading": reading, "rest_length_um": 5.0, "alpha": alpha, "threshold": 0.05},
        "robots": [{"name": "r", "polyline_um": [[0, 0], [40, 0]], "pinned": []}],
        "pushes": [{"stress": [{"robot": "r", "index": 8, "path_um": [[40, 7]]}]}],
    }


@pytest.fixture
def frozen() -> Iterator[registry.ChainReading[FrozenPlan]]:
    """The frozen reading registered for one test, and gone again after it."""
    registry.register(FROZEN)
    CALLS.clear()
    try:
        yield FROZEN
    finally:
        registry.unregister(FROZEN.name)


def test_a_registered_reading_runs_a_scene(frozen: registry.ChainReading[FrozenPlan]) -> None:
    result = run_scene(scene_from_dict(scene_data()))
    final = result.final_points()["r"]
    expected = np.array([[5.0 * k, 0.0] for k in range(9)])
    expected[8] = (40.0, 7.0)  # 7 um at 2.5 um per step: steps 1-3; nothing else moves
    assert np.array_equal(final, expected)
    push = result.pushes[0]
    # Step 3 puts the stress point at the end; step 4 moves nothing: the fixed point.
    assert (push.steps, push.reason) == (4, "fixed_point")
    assert CALLS == [10, 10, 10, 10]  # the reading's own kernel, N = 10 sub-steps each step


def test_a_registered_reading_is_offered_with_its_alpha_limit(
    frozen: registry.ChainReading[FrozenPlan],
) -> None:
    assert registry.chain_names() == ("follow", "two-sided", "net", "frozen")
    assert ModelParams(reading="frozen", alpha=FROZEN_ALPHA_MAX).alpha == FROZEN_ALPHA_MAX
    with pytest.raises(ValueError, match=r"^alpha: expected alpha <= 0.25 under reading frozen, got 0.3$"):
        ModelParams(reading="frozen", alpha=0.3)


def test_a_registered_reading_joins_a_sweep(
    frozen: registry.ChainReading[FrozenPlan], tmp_path: Path
) -> None:
    scene_file = tmp_path / "door.json"
    scene_file.write_text(json.dumps(scene_data(reading="follow")))
    out = tmp_path / "sweep"
    args = ["sweep", str(scene_file), "--param", "reading=follow,frozen", "--out", str(out), "--workers", "1"]
    assert main.main(args) == 0
    doc = json.loads((out / "sweep.json").read_text())
    assert [v["values"] for v in doc["variants"]] == [{"reading": "follow"}, {"reading": "frozen"}]
    frozen_final = np.array(doc["variants"][1]["final_um"]["r"])
    assert np.array_equal(frozen_final[:8], [[5.0 * k, 0.0] for k in range(8)])  # nothing followed
    follow_final = np.array(doc["variants"][0]["final_um"]["r"])
    assert follow_final[7, 1] > 1.0  # under follow the neighbour did follow: the readings differ


def test_the_sandbox_picker_offers_it_and_the_alpha_slider_stops_at_its_limit(
    frozen: registry.ChainReading[FrozenPlan], tmp_path: Path
) -> None:
    from tests.sandbox.test_sandbox_driven_by_posted_events import make_app

    scene_file = tmp_path / "door.json"
    scene_file.write_text(json.dumps(scene_data()))
    app = make_app(tmp_path, scene=scene_file)
    menu = app.panel.reading_menu
    assert [o[0] for o in menu.options_list] == ["follow", "two-sided", "net", "frozen"]
    assert menu.selected_option[0] == "frozen"
    alpha = next(s for s, name in app.panel.sliders.sliders.items() if name == "alpha")
    assert alpha.value_range == (0.01, FROZEN_ALPHA_MAX)


def test_the_net_alpha_slider_stops_at_half(tmp_path: Path) -> None:
    from tests.sandbox.test_sandbox_driven_by_posted_events import make_app

    scene_file = tmp_path / "net.json"
    scene_file.write_text(json.dumps(scene_data(reading="net", alpha=0.5)))
    app = make_app(tmp_path, scene=scene_file)
    alpha = next(s for s, name in app.panel.sliders.sliders.items() if name == "alpha")
    assert alpha.value_range == (0.01, 0.5)
    assert alpha.get_current_value() == 0.5


def test_a_second_reading_of_the_same_name_is_refused(frozen: registry.ChainReading[FrozenPlan]) -> None:
    with pytest.raises(ValueError, match=r"^a reading named 'frozen' is already registered$"):
        registry.register(FROZEN)
    for taken in registry.names():  # the shipped ones too: a plug-in cannot replace them
        with pytest.raises(ValueError, match="already registered"):
            twin = registry.ChainReading(name=taken, description="", plan=plan_frozen, plain=relax_frozen)
            registry.register(twin)
    assert registry.get("follow") is not FROZEN


@pytest.mark.parametrize(
    ("alpha_max", "name"), [(0.0, "x"), (1.5, "x"), (0.5, ""), (0.5, "a,b"), (0.5, " a")]
)
def test_a_reading_with_a_bad_limit_or_name_is_refused(alpha_max: float, name: str) -> None:
    bad = registry.ChainReading(
        name=name, description="", alpha_max=alpha_max, plan=plan_frozen, plain=relax_frozen
    )
    with pytest.raises(ValueError):
        registry.register(bad)
    assert name not in registry.names()


def test_an_unknown_reading_in_a_scene_file_lists_the_registered_ones(tmp_path: Path) -> None:
    path = tmp_path / "bogus.json"
    path.write_text(json.dumps(scene_data(reading="bogus")))
    with pytest.raises(InputError) as err:
        load_scene(path)
    assert str(err.value) == (
        f"{path}: model.reading: expected one of follow, two-sided, net, rod, got 'bogus'"
    )
    assert "\n" not in str(err.value)


def test_an_unknown_reading_error_lists_a_registered_plug_in(
    frozen: registry.ChainReading[FrozenPlan], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bogus.json"
    path.write_text(json.dumps(scene_data(reading="bogus")))
    assert main.main(["replay", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "model.reading: expected one of follow, two-sided, net, rod, frozen, got 'bogus'" in err
    assert err.count("\n") == 1


def test_the_rod_runs_through_the_registry_and_the_model_room_never_imports_it() -> None:
    """The runner starts the rod's push by asking the registry; no module of sim_core/model
    imports sim_core.rod when it runs (the registry loads the rod's module by name; a type
    named for the checker only, under ``if TYPE_CHECKING``, is no import at run time)."""
    import ast

    from sim_core.model.readings.registry import PushReading

    assert isinstance(registry.get("rod"), PushReading)
    model_room = Path(__file__).resolve().parents[1] / "sim_core" / "model"
    for source in model_room.rglob("*.py"):
        tree = ast.parse(source.read_text())
        for guard in [n for n in ast.walk(tree) if isinstance(n, ast.If)]:
            if isinstance(guard.test, ast.Name) and guard.test.id == "TYPE_CHECKING":
                guard.body = []
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.module:
                assert not node.module.startswith("sim_core.rod"), source
            if isinstance(node, ast.Import):
                assert not any(a.name.startswith("sim_core.rod") for a in node.names), source


@pytest.mark.parametrize("name", ["follow", "two-sided", "net", "frozen"])
def test_alpha_is_accepted_up_to_the_readings_limit_exactly(
    name: str, frozen: registry.ChainReading[FrozenPlan]
) -> None:
    """The limit each reading registers (1, 1, 0.5, 0.25) is the edge ModelParams applies."""
    limit = {"follow": 1.0, "two-sided": 1.0, "net": 0.5, "frozen": FROZEN_ALPHA_MAX}[name]
    assert registry.get(name).alpha_max == limit
    assert ModelParams(reading=name, alpha=limit).alpha == limit
    with pytest.raises(ValueError, match=r"^alpha: expected"):
        ModelParams(reading=name, alpha=float(np.nextafter(limit, 2.0)))
