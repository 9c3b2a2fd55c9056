"""Studies on top of the model: shape distances, planning, fitting, sweeps of
variants, reading-against-rod comparisons, the work budget and the engine choice.

The face of the room: front ends import from here.
"""

from __future__ import annotations

from .batch import VariantResult, param_variants, run_variant, run_variants
from .budget import (
    COMPARE_FRAME_COST,
    DEFAULT_MAX_WORK,
    POOL_OVERHEAD,
    SYNTH_FRAME_COST,
    Cost,
    check_budget,
    check_cost,
    fit_cost,
    loop_cost,
    plan_cost,
    refuse_over_budget,
    replay_cost,
    run_cost,
    scene_work,
    video_cost,
)
from .closed_loop import (
    LoopResult,
    LoopRound,
    LoopSettings,
    ObserveFn,
    OpenLoop,
    Plant,
    StartedScene,
    first_segment,
    observe_exact,
    path_length,
    run_loop,
)
from .compare import Comparison, compare, parse_readings, rod_for
from .engine_choice import (
    COMPILED_FROM_VISITS,
    KNOWN_ENGINES,
    choose_engine,
    estimated_plan_visits,
    estimated_visits,
)
from .fit import FitResult, ReadingFit, fit, measured_rows
from .metrics import ShapeDistance, combine, point_to_polyline, shape_distance
from .plan import Driven, PlanOptions, PlanResult, default_driven, live_distance, plan
from .plan_setup import parse_driven, plan_starts

__all__ = [
    "COMPARE_FRAME_COST",
    "COMPILED_FROM_VISITS",
    "DEFAULT_MAX_WORK",
    "KNOWN_ENGINES",
    "POOL_OVERHEAD",
    "SYNTH_FRAME_COST",
    "Comparison",
    "Cost",
    "Driven",
    "FitResult",
    "LoopResult",
    "LoopRound",
    "LoopSettings",
    "ObserveFn",
    "OpenLoop",
    "PlanOptions",
    "PlanResult",
    "Plant",
    "ReadingFit",
    "ShapeDistance",
    "StartedScene",
    "VariantResult",
    "check_budget",
    "check_cost",
    "choose_engine",
    "combine",
    "compare",
    "default_driven",
    "estimated_plan_visits",
    "estimated_visits",
    "first_segment",
    "fit",
    "fit_cost",
    "live_distance",
    "loop_cost",
    "measured_rows",
    "observe_exact",
    "param_variants",
    "parse_driven",
    "parse_readings",
    "path_length",
    "plan",
    "plan_cost",
    "plan_starts",
    "point_to_polyline",
    "refuse_over_budget",
    "replay_cost",
    "rod_for",
    "run_cost",
    "run_loop",
    "run_variant",
    "run_variants",
    "scene_work",
    "shape_distance",
    "video_cost",
]
