"""The paper's scenes load and run to a stationary end under every reading."""

from __future__ import annotations

import pytest

from sim_core.files.scene import load_scene
from sim_core.model.params import READINGS
from sim_core.model.runner import run_scene
from tests.conftest import SCENES


@pytest.mark.parametrize("reading", READINGS)
@pytest.mark.parametrize("path", sorted(SCENES.glob("*.json")), ids=lambda p: p.stem)
def test_paper_scene_runs_stationary(path, reading):
    scene = load_scene(path)
    if reading == "net" and scene.params.alpha > 0.5:
        # net refuses alpha > 0.5 (docs/model.md, 3a); the 2N-sub-step stand-in runs instead
        scene = scene.with_params(scene.params.with_changes(alpha=scene.params.alpha / 2, substeps=20))
    result = run_scene(scene.with_params(scene.params.with_changes(reading=reading)))
    assert result.pushes, "every paper scene has at least one push"
    assert result.converged, [(p.steps, p.reason) for p in result.pushes]
