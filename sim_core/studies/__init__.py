"""Studies on top of the model: shape distances, planning, fitting, sweeps of
variants, reading-against-rod comparisons, the work budget and the engine choice.

The face of the room: front ends import from here.
"""

from __future__ import annotations

from .batch import param_variants, run_variant, run_variants
from .budget import (
    Cost,
    check_budget,
    check_cost,
    fit_cost,
    max_work,
    plan_cost,
    refuse_over_budget,
    replay_cost,
    run_cost,
    scene_work,
    video_cost,
)
from .compare import Comparison, compare, parse_readings, rod_for
from .engine_choice import (
    COMPILED_FROM_VISITS,
    KNOWN_ENGINES,
    choose_engine,
    estimated_plan_visits,
    estimated_visits,
)
from .fit import fit
from .metrics import ShapeDistance, combine, point_to_polyline, shape_distance
from .plan import PlanOptions, PlanResult, default_driven, live_distance, plan
from .plan_setup import parse_driven, plan_starts

__all__ = [
    "COMPILED_FROM_VISITS",
    "KNOWN_ENGINES",
    "Comparison",
    "Cost",
    "PlanOptions",
    "PlanResult",
    "ShapeDistance",
    "check_budget",
    "check_cost",
    "choose_engine",
    "combine",
    "compare",
    "default_driven",
    "estimated_plan_visits",
    "estimated_visits",
    "fit",
    "fit_cost",
    "live_distance",
    "max_work",
    "param_variants",
    "parse_driven",
    "parse_readings",
    "plan",
    "plan_cost",
    "plan_starts",
    "point_to_polyline",
    "refuse_over_budget",
    "replay_cost",
    "rod_for",
    "run_cost",
    "run_variant",
    "run_variants",
    "scene_work",
    "shape_distance",
    "video_cost",
]
