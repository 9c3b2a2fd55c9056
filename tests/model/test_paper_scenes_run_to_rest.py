"""The paper's scenes load and run to a stationary end under every reading."""

from __future__ import annotations

import pytest

from sim_core.model.params import READINGS
from sim_core.model.runner import run_scene
from tests.builders import shipped_scene
from tests.conftest import SCENES


@pytest.mark.parametrize("reading", READINGS)
@pytest.mark.parametrize("path", sorted(SCENES.glob("*.json")), ids=lambda p: p.stem)
def test_paper_scene_runs_stationary(path, reading):
    # Under follow and two-sided Fig. 2B's alpha 0.9 is the paper's; under net its shipped stand-in.
    result = run_scene(shipped_scene(path.stem, reading))
    assert result.pushes, "every paper scene has at least one push"
    assert result.converged, [(p.steps, p.reason) for p in result.pushes]
