"""Studies on top of the model: shape distances, planning, fitting, sweeps of
variants, reading-against-rod comparisons, the work budget and the engine choice.

The face of the room: front ends import from here.
"""

from __future__ import annotations

from .batch import VariantResult, param_variants, run_variant, run_variants
from .budget import DEFAULT_MAX_WORK, check_budget, refuse_over_budget, scene_work
from .compare import Comparison, compare, parse_readings, rod_for
from .engine_choice import (
    COMPILED_FROM_VISITS,
    KNOWN_ENGINES,
    choose_engine,
    estimated_plan_visits,
    estimated_visits,
)
from .fit import FitResult, ReadingFit, fit
from .metrics import ShapeDistance, combine, point_to_polyline, shape_distance
from .plan import Driven, PlanOptions, PlanResult, default_driven, live_distance, plan
from .plan_setup import parse_driven, plan_starts

__all__ = [
    "COMPILED_FROM_VISITS",
    "DEFAULT_MAX_WORK",
    "KNOWN_ENGINES",
    "Comparison",
    "Driven",
    "FitResult",
    "PlanOptions",
    "PlanResult",
    "ReadingFit",
    "ShapeDistance",
    "VariantResult",
    "check_budget",
    "choose_engine",
    "combine",
    "compare",
    "default_driven",
    "estimated_plan_visits",
    "estimated_visits",
    "fit",
    "live_distance",
    "param_variants",
    "parse_driven",
    "parse_readings",
    "plan",
    "plan_starts",
    "point_to_polyline",
    "refuse_over_budget",
    "rod_for",
    "run_variant",
    "run_variants",
    "scene_work",
    "shape_distance",
]
