"""Studies on top of the model: shape distances, planning, fitting, sweeps of
variants, reading-against-rod comparisons, the work budget and the engine choice.

The face of the room: front ends import from here. Only the work budget and the engine
choice load with it (every command asks them first, replay nothing else); a name of the
other modules loads its module on first use (PEP 562 ``__getattr__``), so a replay does not
pay for the planner, the fitter, the closed loop and the process pools (about a tenth of a
Fig. 2A replay's start-up, ``python -X importtime``).
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any

from .budget import (
    COMPARE_FRAME_COST,
    DEFAULT_MAX_WORK,
    POOL_OVERHEAD,
    ROD_STEP_COST,
    SYNTH_FRAME_COST,
    VISITS_PER_S,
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
from .engine_choice import (
    BATCHED_COMPILED_FROM_VISITS,
    COMPILED_FROM_VISITS,
    KNOWN_ENGINES,
    choose_batch_engine,
    choose_engine,
    estimated_plan_visits,
    estimated_visits,
)

if TYPE_CHECKING:  # the lazy names, for the type checker and the layer test
    from .batch import (
        VariantError,
        VariantResult,
        param_variants,
        run_param_variants,
        run_scene_variants,
        run_variant,
        run_variants,
        warm_up_batched,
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
    from .fit import (
        ALPHA_GRID,
        THRESHOLD_GRID,
        FitResult,
        ReadingFit,
        evaluate,
        evaluate_batch,
        fit,
        measured_rows,
        shapes_after_pushes,
    )
    from .metrics import ShapeDistance, combine, measured_shapes, point_to_polyline, shape_distance
    from .plan import Driven, PlanOptions, PlanResult, default_driven, live_distance, plan
    from .plan_setup import parse_driven, plan_starts

_LAZY: dict[str, str] = {
    **dict.fromkeys(
        (
            "VariantError",
            "VariantResult",
            "param_variants",
            "run_param_variants",
            "run_scene_variants",
            "run_variant",
            "run_variants",
            "warm_up_batched",
        ),
        "batch",
    ),
    **dict.fromkeys(
        (
            "LoopResult",
            "LoopRound",
            "LoopSettings",
            "ObserveFn",
            "OpenLoop",
            "Plant",
            "StartedScene",
            "first_segment",
            "observe_exact",
            "path_length",
            "run_loop",
        ),
        "closed_loop",
    ),
    **dict.fromkeys(("Comparison", "compare", "parse_readings", "rod_for"), "compare"),
    **dict.fromkeys(("FitResult", "ReadingFit", "fit", "measured_rows"), "fit"),
    # fit's candidate evaluation and grids, for bench/bench_fit_batch.py
    **dict.fromkeys(
        ("ALPHA_GRID", "THRESHOLD_GRID", "evaluate", "evaluate_batch", "shapes_after_pushes"), "fit"
    ),
    **dict.fromkeys(("ShapeDistance", "combine", "point_to_polyline", "shape_distance"), "metrics"),
    **dict.fromkeys(("measured_shapes",), "metrics"),
    **dict.fromkeys(
        ("Driven", "PlanOptions", "PlanResult", "default_driven", "live_distance", "plan"), "plan"
    ),
    **dict.fromkeys(("parse_driven", "plan_starts"), "plan_setup"),
}
"""Name -> the module of this room that defines it, imported when the name is first asked for."""


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


class _Face(types.ModuleType):
    """This package's module type: importing a submodule binds it as an attribute of its
    package, and ``plan``, ``fit`` and ``compare`` are both submodules and this face's
    functions; the face's name must win, as it did when the face imported them eagerly."""

    def __setattr__(self, name: str, value: Any) -> None:
        if name in _LAZY and isinstance(value, types.ModuleType):
            return
        super().__setattr__(name, value)


sys.modules[__name__].__class__ = _Face

__all__ = [
    "ALPHA_GRID",
    "BATCHED_COMPILED_FROM_VISITS",
    "COMPARE_FRAME_COST",
    "COMPILED_FROM_VISITS",
    "DEFAULT_MAX_WORK",
    "KNOWN_ENGINES",
    "POOL_OVERHEAD",
    "ROD_STEP_COST",
    "SYNTH_FRAME_COST",
    "THRESHOLD_GRID",
    "VISITS_PER_S",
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
    "VariantError",
    "VariantResult",
    "check_budget",
    "check_cost",
    "choose_batch_engine",
    "choose_engine",
    "combine",
    "compare",
    "default_driven",
    "estimated_plan_visits",
    "estimated_visits",
    "evaluate",
    "evaluate_batch",
    "first_segment",
    "fit",
    "fit_cost",
    "live_distance",
    "loop_cost",
    "measured_rows",
    "measured_shapes",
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
    "run_param_variants",
    "run_scene_variants",
    "run_variant",
    "run_variants",
    "scene_work",
    "shape_distance",
    "shapes_after_pushes",
    "video_cost",
    "warm_up_batched",
]
