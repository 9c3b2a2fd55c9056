"""Fitting the rest length too: it is searched from half to twice the scene's own.

The observed shape is the scene's own prediction, so the scene's parameters
fit it exactly and the fit may not end worse; the rest length's profile runs
over its whole search range, 2.5 um to 10 um for the scene's 5 um.
"""

from __future__ import annotations

import pytest

from sim_core.files.scene import scene_from_dict
from sim_core.studies.fit import fit, shapes_after_pushes
from tests.builders import scene_dict


@pytest.mark.slow  # a whole calibration search
def test_rest_length_is_fitted_over_half_to_twice_the_scenes() -> None:
    scene = scene_from_dict(
        scene_dict(
            [{"name": "r", "polyline_um": [[0, 0], [20, 0]]}],
            [{"stress": [{"robot": "r", "near_um": [20, 0], "path_um": [[20, 8]]}]}],
            name="rest",
            model={"reading": "follow", "rest_length_um": 5.0, "alpha": 0.5, "threshold": 0.05},
        )
    )
    observed = shapes_after_pushes(scene)
    seen: list[int] = []
    result = fit(
        scene,
        observed,
        fit_rest_length=True,
        readings=("follow",),
        evaluations=5,
        engine="plain",
        progress=lambda count, _: seen.append(count),
    )
    # The progress count of model runs moves forward with every searched run (the scene's
    # own run, not a search, is run 1; later full-length runs are counted but not shown).
    assert seen[0] == 2 and all(isinstance(c, int) for c in seen)
    assert seen == sorted(set(seen))
    assert set(result.best.params) == {"alpha", "threshold", "rest_length_um"}
    assert result.before_um == pytest.approx(0.0, abs=1e-9)
    assert result.best.distance_um <= result.before_um + 1e-12
    (rest,) = [p for p in result.best.profiles if p.name == "rest_length_um"]
    assert (min(rest.values), max(rest.values)) == (2.5, 10.0)
