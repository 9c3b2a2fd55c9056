"""``python main.py loop --scene SCENE.json --target TARGET --out DIR``: shape a robot in closed loop.

Each round plans the remaining pushes under the model from the shape observed
now, carries out the first planned push (or its first ``--segment-um``) on the
plant (the rod reference by default, or any reading), observes the result
(``--observe exact`` or a traced micrograph) and stops within ``--tolerance``
or after ``--rounds``. The open-loop baseline (the first plan carried out
whole) runs in the same command. Files are built beside DIR and moved in at
the end, so bad input leaves DIR as it was.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from headless.cli.skeleton import begin, describe
from sim_core import InputError, add_number
from sim_core.model import READINGS

WHERE = "command line"
OBSERVE = ("exact", "microscope")

EPILOG = """\
target: a CSV file with header x_um,y_um, or P, K or U (as `plan` takes it).

plant: rod (the rod reference; --rod names a shipped rod or a rod JSON file)
  or a reading (follow, net, two-sided) standing in for the real robot.

files written:
  rounds.csv      per round: pushes and path length so far, distance of the
                  observed shape to the target (mean, max; um and %), of the
                  plant's own shape, the prediction error (model against the
                  observed shape), seconds, the alpha and threshold planned
                  with and, with --refit, what the fit found
  loop.json       the settings, how the loop ended, the open-loop baseline
                  and each round's refit
  executed.json   the pushes carried out, as a scene under the plant (replay it)
  waypoints.csv   the stress point's path as time_s,x_um,y_um at the scene's speed
  loop.png        distance per round (closed and open loop); target, open-loop
                  end and closed-loop end side by side
  loop.mp4        a frame per round: the observed shape (over its micrograph
                  with --observe microscope), the target and the next push

exit status: 0 done, 2 bad input (one-line error; DIR left as it was)
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The loop command's options."""
    describe(parser, EPILOG)
    parser.add_argument("--scene", required=True, metavar="SCENE.json", help="the robots to shape")
    parser.add_argument("--target", required=True, metavar="TARGET", help="target CSV, or P, K or U")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    parser.add_argument(
        "--reading", choices=READINGS, help="model reading to plan with (default: the scene's)"
    )
    parser.add_argument("--plant", default="rod", help="what is pushed: rod (default) or a reading")
    parser.add_argument(
        "--rod", default="reference", metavar="NAME", help="the plant's rod (default reference)"
    )
    parser.add_argument(
        "--observe", default="exact", choices=OBSERVE, help="how the plant is seen (default exact)"
    )
    add_number(
        parser, "--tolerance", default=2.0, metavar="PCT", help="stop within this mean distance, % of length"
    )
    add_number(parser, "--rounds", default=6, metavar="N", help="most rounds (default 6)")
    add_number(
        parser, "--segment-um", metavar="UM", help="path carried out per round (default: the whole push)"
    )
    add_number(parser, "--pushes", default=1, metavar="N", help="pushes of the whole plan (default 1)")
    add_number(parser, "--waypoints", default=6, metavar="W", help="waypoints per path (default 6)")
    add_number(
        parser, "--evaluations", default=120, metavar="N", help="optimiser runs per plan (default 120)"
    )
    add_number(parser, "--um-per-px", default=0.5, metavar="S", help="microscope pixel size (default 0.5)")
    add_number(parser, "--noise", default=0.01, metavar="SIGMA", help="microscope read noise (default 0.01)")
    add_number(parser, "--seed", default=0, metavar="N", help="microscope noise seed (default 0)")
    parser.add_argument("--engine", default="auto", help="relaxation engine (default auto)")
    parser.add_argument(
        "--refit",
        action="store_true",
        help="re-calibrate the model's alpha and threshold on every observation so far before each re-plan",
    )


def run(args: argparse.Namespace) -> int:
    """Close the loop, write the files, print a summary; return the exit status."""
    from headless.cli.progress import Progress
    from headless.output.staging import check_writable_dir, staged_dir
    from headless.reports.loop_out import write_loop_files
    from sim_core.studies import run_loop

    begin(args, engine=True)
    check_writable_dir(Path(args.out))
    scene, plant, targets, settings = _setup(args)
    observe, scope = _observer(args, scene, targets)
    progress = Progress()
    try:
        result = run_loop(
            scene,
            targets,
            plant,
            observe,
            settings,
            on_round=lambda r: progress.update(
                f"loop: round {r.round}, {r.observed.mean_pct:.2f} %", force=True
            ),
        )
    finally:
        progress.close()
    with staged_dir(Path(args.out), owner="loop") as tmp:
        files = write_loop_files(tmp, plant.scene, result, _settings_record(args), args.target)
        files += _figure(tmp, result, scene.name, args.target)
        from headless.reports.loop_video import write_loop_video

        frames, extent = (scope.frames, scope.extent_um()) if scope is not None else ([], None)
        files.append(write_loop_video(tmp / "loop.mp4", result, frames, extent))
    last, open_loop = result.rounds[-1], result.open_loop
    print(
        f"loop: {last.round} rounds ({result.stopped}), mean distance {last.true.mean_um:.2f} um "
        f"({last.true.mean_pct:.2f} %); open loop {open_loop.true.mean_um:.2f} um "
        f"({open_loop.true.mean_pct:.2f} %)"
    )
    print(f"files in {args.out}: {', '.join(files)}")
    sys.stdout.flush()
    return 0


def _figure(folder: Path, result: Any, name: str, target: str) -> list[str]:
    """loop.png: distance per round, and the target beside the open- and closed-loop ends."""
    from headless.reports.figure import save_figure
    from headless.reports.loop_figure import loop_figure

    last, open_loop = result.rounds[-1].true, result.open_loop.true
    title = (
        f"{name} -> {Path(target).stem}: closed loop {last.mean_pct:.2f} % in {result.rounds[-1].round} "
        f"rounds ({result.stopped}), open loop {open_loop.mean_pct:.2f} % of the robot's length"
    )
    return save_figure(loop_figure(result, title), folder / "loop", formats=("png",))


def _setup(args: argparse.Namespace) -> tuple[Any, Any, Any, Any]:
    """The model scene, the plant, the targets and the loop's settings, every input checked."""
    from headless.runs.loop_run import check_reachable, plant_scene
    from sim_core.files import load_scene, load_targets, resolve_scene_path
    from sim_core.studies import (
        LoopSettings,
        PlanOptions,
        Plant,
        check_cost,
        choose_engine,
        default_driven,
        estimated_plan_visits,
        loop_cost,
    )

    args.scene = str(resolve_scene_path(args.scene, "--scene"))
    scene = load_scene(args.scene, args.max_input_mb)
    if args.reading:
        scene = scene.with_params(scene.params.with_changes(reading=args.reading))
    plant = plant_scene(scene, args.plant, args.rod, args.max_input_mb)
    targets = load_targets(args.target, scene, args.max_input_mb)
    check_reachable(scene, targets, args.target)
    driven = default_driven(scene, targets)
    if not driven:
        raise InputError(args.target, "", "the target is the robots' present shape already; nothing to plan")
    runs = args.evaluations + 16
    rows = sum(len(t) for t in targets.values())
    cost = loop_cost(scene, args.rounds, runs, rows, pushes=args.pushes, rod=args.plant == "rod")
    check_cost(cost, args.scene, args.max_work)
    engine = choose_engine(args.engine, estimated_plan_visits(scene, args.pushes) * runs)
    options = PlanOptions(
        driven=driven,
        pushes=args.pushes,
        waypoints=args.waypoints,
        evaluations=args.evaluations,
        engine=engine,
    )
    settings = LoopSettings(options, args.tolerance, args.rounds, args.segment_um, refit=args.refit)
    return scene, Plant(plant, engine=engine), targets, settings


def _observer(args: argparse.Namespace, scene: Any, targets: Any) -> tuple[Any, Any]:
    """The observation and the microscope behind it (None for ``exact``)."""
    from headless.runs.loop_run import microscope_for, observer

    scope = None
    if args.observe == "microscope":
        scope = microscope_for(scene, targets, args.um_per_px, args.noise, args.seed)
    return observer(args.observe, scope), scope


def _settings_record(args: argparse.Namespace) -> dict[str, Any]:
    """The options as loop.json records them."""
    keys = (
        "scene",
        "target",
        "reading",
        "plant",
        "rod",
        "observe",
        "tolerance",
        "rounds",
        "segment_um",
        "pushes",
        "waypoints",
        "evaluations",
        "um_per_px",
        "noise",
        "seed",
        "engine",
        "refit",
    )
    return {k: getattr(args, k) for k in keys}
