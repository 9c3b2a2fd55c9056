"""``python main.py plan --scene SCENE.json --target TARGET.csv|P|K|U --out DIR``.

Finds pushes (which points, along which paths) whose predicted final shape
is close to the target, under the given constraints, and writes into DIR:
plan.json (a scene file with the planned pushes: replay it with
``main.py replay`` or open it in the sandbox), plan-report.json (the
distance reached, the first guess, evaluations, time) and plan.png/.svg (the
figure). Files are built in a temporary folder and moved in at the end, so
bad input leaves DIR as it was.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from headless.cli.skeleton import begin, describe
from sim_core import InputError, add_number
from sim_core.files import load_targets, resolve_target_path
from sim_core.model import READINGS, Scene
from sim_core.studies import parse_driven, plan_starts

if TYPE_CHECKING:  # matplotlib loads only when a figure is drawn
    from matplotlib.figure import Figure

    from sim_core.studies import Driven, PlanOptions, PlanResult

WHERE = "command line"
PLAN_GUESS_RUNS = 16
"""About how many first-guess runs come before the optimiser's budget (for the engine choice)."""

EPILOG = """\
target: a CSV file with header x_um,y_um (rows in order along the shape), or
  the name of a file in assets/targets/ (P, K, U: the letters of the paper's
  Fig. 4B, for the scenes assets/scenes/fig4b-*.json). For several robots add
  a robot column naming the robot of each row (see assets/targets/K.csv);
  robots without rows have no target and are not measured.

distance: mean and maximum closest-point distance between the predicted and
  the target shape, both ways (see README, "Planning and calibration").

files written:
  plan.json          the scene with the planned pushes (replayable)
  plan-report.json   distance reached (um and % of the robot's length), per
                     robot, first guess, evaluations, time, the options used
  plan.png/.svg      target, planned paths and predicted shape
  waypoints.csv      the farthest-travelling stress point's path as
                     time_s,x_um,y_um at the scene's speed (import-track reads it)

exit status: 0 planned, 2 bad input (one-line error; DIR left as it was)
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The plan command's options."""
    describe(parser, EPILOG)
    parser.add_argument(
        "--scene", required=True, metavar="SCENE.json", help="the robots to shape (its pushes are replaced)"
    )
    parser.add_argument("--target", required=True, metavar="TARGET", help="target CSV, or P, K or U")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    parser.add_argument(
        "--driven",
        action="append",
        metavar="ROBOT:INDEX",
        help="a point that may be driven (repeat for several; INDEX from 0, negative from the end; "
        "default: both ends of every robot whose target differs from its shape); "
        "every push drives all of them",
    )
    add_number(parser, "--pushes", default=1, metavar="N", help="number of pushes (default 1)")
    add_number(parser, "--waypoints", default=6, metavar="W", help="waypoints per path (default 6)")
    parser.add_argument(
        "--region",
        metavar="XMIN,YMIN,XMAX,YMAX",
        help="box (um) the waypoints stay in (default: around robots and target, widened by half a robot); "
        "write --region=-10,0,50,200 when XMIN is negative",
    )
    parser.add_argument(
        "--reading", choices=READINGS, help="model reading to plan with (default: the scene's)"
    )
    add_number(
        parser,
        "--evaluations",
        default=400,
        metavar="N",
        help=(
            "model runs for the optimiser after the first guesses "
            "(default 400; 0: first guesses only; the report counts both)"
        ),
    )
    parser.add_argument("--engine", default="auto", help="relaxation engine (default auto)")


def parse_region(value: str | None) -> tuple[float, float, float, float] | None:
    """``XMIN,YMIN,XMAX,YMAX`` in um, or None."""
    if value is None:
        return None
    parts = value.split(",")
    try:
        nums = [float(p) for p in parts]
    except ValueError:
        nums = []
    if len(nums) != 4 or not all(np.isfinite(nums)):
        raise InputError(WHERE, "--region", f"expected four numbers XMIN,YMIN,XMAX,YMAX (um), got {value!r}")
    x0, y0, x1, y1 = nums
    if not (x0 < x1 and y0 < y1):
        raise InputError(WHERE, "--region", f"expected XMIN < XMAX and YMIN < YMAX, got {value!r}")
    return (x0, y0, x1, y1)


def run(args: argparse.Namespace) -> int:
    """Plan, write the files, print a summary; return the exit status."""
    begin(args, engine=True)
    scene, targets, options = _inputs(args)
    result = _plan(scene, targets, options)
    figures = _write_files(args, scene, targets, result, options.driven)
    d = result.distance
    print(
        f"plan: mean distance {d.mean_um:.2f} um ({d.mean_pct:.2f} % of the robot's length), "
        f"max {d.max_um:.2f} um ({d.max_pct:.2f} %); first guess ({result.first_guess[0]}) "
        f"{result.first_guess[1].mean_pct:.2f} %; {result.evaluations} model runs, {result.seconds:.1f} s"
    )
    print(f"files in {args.out}: plan.json, plan-report.json, waypoints.csv, {', '.join(figures)}")
    sys.stdout.flush()
    return 0


def _inputs(args: argparse.Namespace) -> tuple[Scene, dict[str, np.ndarray], PlanOptions]:
    """The scene, its targets and the planner's options; the work refused up front if over budget."""
    from headless.output.staging import check_writable_dir
    from sim_core.files import load_scene, resolve_scene_path
    from sim_core.studies import (
        PlanOptions,
        check_cost,
        choose_engine,
        default_driven,
        estimated_plan_visits,
        plan_cost,
    )

    pushes, evaluations = args.pushes, args.evaluations
    region = parse_region(args.region)
    check_writable_dir(Path(args.out))
    args.scene = str(resolve_scene_path(args.scene, "--scene"))  # a shipped scene by name
    scene = load_scene(args.scene, args.max_input_mb)
    if args.reading:
        scene = scene.with_params(scene.params.with_changes(reading=args.reading))
    targets = load_targets(args.target, scene, args.max_input_mb)
    driven = parse_driven(args.driven, scene) if args.driven else default_driven(scene, targets)
    if not driven:
        raise InputError(args.target, "", "the target is the robots' present shape already; nothing to plan")
    runs = evaluations + PLAN_GUESS_RUNS
    rows = sum(len(t) for t in targets.values())
    check_cost(plan_cost(scene, pushes, runs, rows, guesses=PLAN_GUESS_RUNS), args.scene, args.max_work)
    options = PlanOptions(
        driven=driven,
        pushes=pushes,
        waypoints=args.waypoints,
        region=region,
        evaluations=evaluations,
        # auto: plain unless the model runs (the budget and the first guesses) add up to large work.
        engine=choose_engine(args.engine, estimated_plan_visits(scene, pushes) * runs),
    )
    return scene, targets, options


def _plan(scene: Scene, targets: dict[str, np.ndarray], options: PlanOptions) -> PlanResult:
    """The plan, with a progress line on stderr."""
    from headless.cli.progress import Progress
    from sim_core.studies import plan

    progress = Progress()
    try:
        return plan(
            scene,
            targets,
            options,
            progress=lambda n, budget, best: progress.update(
                f"plan: model run {n}/{budget}, best {best:.2f} um"
            ),
        )
    finally:
        progress.close()


def _write_files(
    args: argparse.Namespace,
    scene: Scene,
    targets: dict[str, np.ndarray],
    result: PlanResult,
    driven: Sequence[Driven],
) -> list[str]:
    """plan.json, plan-report.json, waypoints.csv and the figure, moved into ``--out`` at once;
    return the figure files' names."""
    from headless.output.staging import staged_dir
    from headless.reports.shape_figures import plan_figure
    from sim_core.files import atomic_write_text, save_scene

    planned = _planned_scene(scene, result, args.target)
    report = plan_report(args, scene, result, driven, (args.pushes, args.waypoints, args.evaluations))
    title = _title(scene, result, args.target)
    with staged_dir(Path(args.out), owner="plan") as tmp:
        save_scene(planned, tmp / "plan.json")
        atomic_write_text(tmp / "plan-report.json", json.dumps(report, indent=2) + "\n")
        starts = _write_waypoints(tmp / "waypoints.csv", planned)
        fig = plan_figure(planned, targets, starts, result.final_points, title)
        return save_figure_files(fig, tmp / "plan")


def _write_waypoints(path: Path, planned: Scene) -> list[np.ndarray]:
    """Write waypoints.csv (the farthest-travelling stress point's path, ``time_s,x_um,y_um``);
    return the state at the start of each push (the figure draws the paths from them)."""
    from headless.reports.loop_out import longest_stress_paths, waypoints_csv_text
    from sim_core.files import atomic_write_text

    starts = plan_starts(planned)
    state = planned.initial_state()
    places = [
        [start[state.robot(s.robot).start + (s.index or 0)] for s in push.stress]
        for push, start in zip(planned.pushes, starts)
    ]
    paths = longest_stress_paths(planned.pushes, places)
    atomic_write_text(path, waypoints_csv_text(paths, planned.params.speed_um_per_s))
    return starts


def _planned_scene(scene: Scene, result: PlanResult, target: str) -> Scene:
    """The planned pushes on the scene's robots, named and described for plan.json."""
    planned = result.scene
    return Scene(
        params=planned.params,
        robots=planned.robots,
        pushes=planned.pushes,
        name=f"{scene.name}-plan",
        description=f"Pushes planned by main.py plan toward the target {target} (mean distance "
        f"{result.distance.mean_um:.2f} um, {result.distance.mean_pct:.2f} % of the robot's length).",
        material=planned.material,
        view=planned.view,
    )


def plan_report(
    args: argparse.Namespace,
    scene: Scene,
    result: PlanResult,
    driven: Sequence[Driven],
    sizes: tuple[int, int, int],
) -> dict[str, Any]:
    """What plan-report.json holds; ``sizes`` is (pushes, waypoints, evaluation budget)."""
    pushes, waypoints, evaluations = sizes
    return {
        "scene": str(args.scene),
        "target": str(resolve_target_path(args.target)),
        "reading": scene.params.reading,
        "distance": result.distance.to_dict(),
        "per_robot": {k: v.to_dict() for k, v in result.per_robot.items()},
        "first_guess": {"kind": result.first_guess[0], "distance": result.first_guess[1].to_dict()},
        "evaluations": result.evaluations,
        "seconds": round(result.seconds, 3),
        "options": {
            "driven": [f"{d.robot}:{d.index}" for d in driven],
            "pushes": pushes,
            "waypoints": waypoints,
            "region_um": list(result.region),
            "evaluation_budget": evaluations,
        },
    }


def _title(scene: Scene, result: PlanResult, target: str) -> str:
    from headless.reports.figure import UM_LABEL

    d = result.distance
    um = UM_LABEL
    title = (
        f"{scene.name} -> {Path(target).stem}: mean {d.mean_um:.2f} {um} ({d.mean_pct:.2f} %), "
        f"max {d.max_um:.2f} {um} ({d.max_pct:.2f} %)"
    )
    if len(result.per_robot) > 1:
        title += "\n" + ", ".join(f"{n}: mean {r.mean_pct:.2f} %" for n, r in result.per_robot.items())
    return title


def save_figure_files(fig: Figure, base: Path) -> list[str]:
    """Save the figure as PNG and SVG."""
    from headless.reports.figure import save_figure

    return save_figure(fig, base, formats=("png", "svg"))
