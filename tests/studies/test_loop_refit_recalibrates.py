"""``loop --refit``: the model is re-calibrated on every observation so far before each re-plan.

The plant is the follow reading at alpha 0.3 and the model the same reading at
alpha 0.5: the refit must find the plant's alpha and plan with it. When plant
and model agree the model must be left as it is (no drift to another alpha
that fits as well). The adoption margin is checked at its edge by hand.
"""

from __future__ import annotations

import csv
import io
import math

import pytest

from headless.reports.loop_out import loop_json, rounds_csv_text
from sim_core.model.runner import run_scene
from sim_core.model.specs import PushSpec, StressSpec
from sim_core.studies.closed_loop import LoopSettings, Plant, observe_exact, run_loop
from sim_core.studies.loop_refit import adopts, refit_model
from sim_core.studies.plan import PlanOptions, default_driven
from tests.builders import robot, scene

MODEL = {"reading": "follow", "speed_um_per_s": 25.0, "dt_s": 0.1, "alpha": 0.5}
MODEL_SCENE = scene([robot([[0, 0], [0, 40]], "r")], model=MODEL)
"""A 40 um robot along x = 0 (9 points at 5 um), follow at alpha 0.5."""
PLANT_SCENE = MODEL_SCENE.with_params(MODEL_SCENE.params.with_changes(alpha=0.3))
PUSHES = [
    PushSpec(stress=(StressSpec("r", ((10.0, 38.0), (20.0, 30.0)), index=8),)),
    PushSpec(stress=(StressSpec("r", ((25.0, 20.0),), index=8),)),
]


def observed_after_each(s):
    result = run_scene(s.with_pushes(PUSHES), engine="plain")
    return [{"r": p.final[0:9].copy()} for p in result.pushes]


# every test fits the model (hundreds of model runs): seconds each
pytestmark = pytest.mark.slow


def test_refit_takes_the_plants_alpha_when_plant_and_model_differ():
    model, refit = refit_model(MODEL_SCENE, PUSHES, observed_after_each(PLANT_SCENE), engine="plain")
    assert refit.adopted and refit.before_um > 0.01  # alpha 0.5 misses the plant by > 0.01 um
    assert refit.alpha == pytest.approx(0.3, abs=0.02) and refit.after_um < 1e-6
    assert model.params.alpha == refit.alpha and model.params.threshold == refit.threshold
    assert model.params.reading == "follow" and MODEL_SCENE.params.alpha == 0.5  # a new scene


def test_refit_leaves_the_model_when_plant_and_model_agree():
    model, refit = refit_model(MODEL_SCENE, PUSHES, observed_after_each(MODEL_SCENE), engine="plain")
    assert not refit.adopted and refit.before_um < 1e-9
    assert model is MODEL_SCENE


def test_refit_needs_one_observation_per_push():
    with pytest.raises(ValueError, match="one observation per push"):
        refit_model(MODEL_SCENE, PUSHES, observed_after_each(MODEL_SCENE)[:1])
    with pytest.raises(ValueError, match="one observation per push"):
        refit_model(MODEL_SCENE, [], [])


def test_the_adoption_margin_at_its_edge():
    # before 1 um: the fit must reach below 1 - (0.1 * 1 + 0.001) = 0.899 um.
    edge = 1.0 - (0.1 * 1.0 + 0.001)
    assert not adopts(1.0, edge)
    assert adopts(1.0, math.nextafter(edge, 0.0))
    # A perfect model (0 um) keeps its values even against an equally perfect fit.
    assert not adopts(0.0, 0.0) and not adopts(1e-15, 0.0)
    assert adopts(0.0012, 0.0)  # 1.2 nm off, beaten by all of it: more than 0.1 * 0.0012 + 0.001 um


def test_the_loop_plans_its_second_round_with_the_refitted_alpha_and_records_it():
    driven = default_driven(MODEL_SCENE, {"r": observed_after_each(MODEL_SCENE)[0]["r"]})
    target = observed_after_each(MODEL_SCENE)[-1]
    options = PlanOptions(driven=driven, pushes=2, evaluations=30, engine="plain")
    # 5 um of path per round, so round 2 still has a gain to plan for (else it stops: no_gain).
    settings = LoopSettings(options, tolerance_pct=0.0, rounds=2, segment_um=5.0, refit=True)
    res = run_loop(MODEL_SCENE, target, Plant(PLANT_SCENE, engine="plain"), observe_exact, settings)
    assert len(res.rounds) == 3, res.stopped  # round 0, 1, 2
    one, two = res.rounds[1], res.rounds[2]
    assert one.refit is None and one.model_params == (0.5, MODEL_SCENE.params.threshold)  # nothing seen yet
    assert two.refit is not None and two.refit.adopted
    assert two.model_params == (two.refit.alpha, two.refit.threshold)
    assert two.refit.alpha == pytest.approx(0.3, abs=0.02)
    # The refitted model predicts the plant: round 1 (alpha 0.5) missed it, round 2 does not.
    assert one.prediction_error.mean_um > 0.01 and two.prediction_error.mean_um < 1e-9
    table = list(csv.DictReader(io.StringIO(rounds_csv_text(res))))
    assert [row["refit_adopted"] for row in table] == ["", "", "1"]
    assert float(table[2]["refit_alpha"]) == two.refit.alpha == float(table[2]["model_alpha"])
    assert float(table[1]["model_alpha"]) == 0.5
    refits = loop_json({}, res)["refits"]
    assert refits == [{"round": 2, **two.refit.record()}]
