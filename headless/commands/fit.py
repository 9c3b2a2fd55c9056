"""``python main.py fit --scene SCENE.json --observed OBSERVED.csv --out DIR``.

Fits the model reading, alpha and the threshold (and with
--fit-rest-length the rest length) so that the scene's pushes predict the
observed shape(s). Writes into DIR: fit.json (fitted values per reading,
distances before and after, which parameters the shapes pin down),
fitted-scene.json (the scene with the best parameters) and fit.png/.svg.
Files are built in a temporary folder and moved in at the end.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from headless.cli.skeleton import begin, describe
from headless.cli.where_options import add_where_arguments, where_from_args
from sim_core import InputError, add_number
from sim_core.model import READINGS
from sim_core.studies import ShapeDistance

if TYPE_CHECKING:
    import numpy as np
    from matplotlib.figure import Figure

    from sim_core.execution import Where
    from sim_core.model import Scene
    from sim_core.studies import FitResult, ReadingFit

WHERE = "command line"

EPILOG = """\
observed: a CSV with header x_um,y_um (rows in order along the robot), plus a
  robot column when the scene has several robots (see assets/targets/K.csv).
  One --observed file is compared with the shape after the last push; several
  are one per push, in order, and are fitted together.

A parameter is reported as not identifiable when shapes predicted over a wide
range of its values fit the observations equally well (within 0.05 um + 10 %
of the best distance); its fitted value is then not meaningful.

files written:
  fit.json            fitted values per reading, best reading, distances before
                      and after (um and % of the robot's length), profiles
  fitted-scene.json   the scene with the best fitted parameters
  fit.png/.svg        observed shapes and predictions before and after

exit status: 0 fitted, 2 bad input (one-line error; DIR left as it was)
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The fit command's options."""
    describe(parser, EPILOG)
    parser.add_argument(
        "--scene", required=True, metavar="SCENE.json", help="robots and pushes that were observed"
    )
    parser.add_argument(
        "--observed",
        required=True,
        action="append",
        metavar="OBSERVED.csv",
        help="observed shape (repeat: one per push)",
    )
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    parser.add_argument("--fit-rest-length", action="store_true", help="fit the rest length too")
    parser.add_argument(
        "--reading", choices=READINGS, help="fit under this reading only (default: try every reading)"
    )
    add_number(
        parser, "--evaluations", default=120, metavar="N", help="simplex budget per reading (default 120)"
    )
    parser.add_argument("--engine", default="auto", help="relaxation engine (default auto)")
    add_where_arguments(parser)


GRID_AND_PROFILE_RUNS = 500
"""About how many model runs a reading's grids and profiles add to the simplex budget
(for the engine choice only)."""


def _distance(d: ShapeDistance) -> dict[str, float]:
    return d.to_dict()


def _mean_pct(distances: list[ShapeDistance]) -> float:
    return sum(d.mean_pct for d in distances) / len(distances)


def run(args: argparse.Namespace) -> int:
    """Fit, write the files, print a summary; return the exit status."""
    from headless.output.staging import check_writable_dir, staged_dir
    from headless.reports.figure import save_figure
    from sim_core.files import atomic_write_text, save_scene

    begin(args, engine=True)
    where = where_from_args(args)
    check_writable_dir(Path(args.out))
    scene, observed = _inputs(args)
    result = _fit(args, scene, observed, where)
    best = result.best
    fitted = scene.with_params(scene.params.with_changes(reading=best.reading, **best.params))
    fig = _figure(scene, observed, result)
    with staged_dir(Path(args.out), owner="fit") as tmp:
        atomic_write_text(
            tmp / "fit.json", json.dumps(fit_report(args, scene, observed, result), indent=2) + "\n"
        )
        save_scene(fitted, tmp / "fitted-scene.json")
        figures = save_figure(fig, tmp / "fit", formats=("png", "svg"))
    _print_summary(result)
    print(f"files in {args.out}: fit.json, fitted-scene.json, {', '.join(figures)}")
    return 0


def _inputs(args: argparse.Namespace) -> tuple[Scene, list[dict[str, np.ndarray]]]:
    """The scene and the observed shapes (one, or one per push); :class:`InputError` if they do not fit."""
    from sim_core.files import check_option_file, load_scene, load_targets, resolve_scene_path

    args.scene = str(resolve_scene_path(args.scene, "--scene"))  # a shipped scene by name
    scene = load_scene(args.scene, args.max_input_mb)
    if not scene.pushes:
        raise InputError(str(args.scene), "pushes", "expected at least one push to fit to")
    if len(args.observed) not in (1, len(scene.pushes)):
        raise InputError(
            WHERE,
            "--observed",
            f"expected 1 observed shape or one per push ({len(scene.pushes)}), got {len(args.observed)}",
        )
    for path in args.observed:  # a file, not a shipped target's name; a folder is said to be one
        check_option_file(path, "--observed", "an observed shape (CSV file)", args.max_input_mb)
    return scene, [load_targets(path, scene, args.max_input_mb) for path in args.observed]


def _fit(
    args: argparse.Namespace, scene: Scene, observed: list[dict[str, np.ndarray]], where: Where
) -> FitResult:
    """Run the fit where the options say, with a progress line."""
    from headless.cli.progress import Progress
    from sim_core.execution import Executor
    from sim_core.studies import choose_engine, estimated_visits, fit

    readings = (args.reading,) if args.reading else READINGS
    runs = len(readings) * (args.evaluations + GRID_AND_PROFILE_RUNS)
    from sim_core.studies import Cost, check_cost, fit_cost, measured_rows

    # A 10^5-row curve is resampled once, then each run measures at most MAX_SAMPLES rows of it.
    per_run, once = measured_rows(observed)
    check_cost(fit_cost(scene, runs, per_run) + Cost(rows=once), args.scene, args.max_work)
    engine = choose_engine(args.engine, estimated_visits(scene) * runs // where.parallel_workers())
    progress = Progress()
    try:
        with Executor(where) as executor:
            return fit(
                scene,
                observed,
                fit_rest_length=args.fit_rest_length,
                readings=readings,
                evaluations=args.evaluations,
                engine=engine,
                progress=lambda n, v: progress.update(f"fit: model run {n}, last {v:.3f} um"),
                executor=executor,
            )
    finally:
        progress.close()


def fit_report(
    args: argparse.Namespace, scene: Scene, observed: list[dict[str, np.ndarray]], result: FitResult
) -> dict[str, Any]:
    """What fit.json holds: the scene's parameters, distances before and after, every reading's fit."""
    best = result.best
    return {
        "scene": str(args.scene),
        "observed": [str(p) for p in args.observed],
        "compared": "after the last push" if len(observed) == 1 else "after each push",
        "scene_parameters": {
            "reading": scene.params.reading,
            "alpha": scene.params.alpha,
            "threshold": scene.params.threshold,
            "rest_length_um": scene.params.rest_length_um,
        },
        "before": {"mean_um": result.before_um, "per_push": [_distance(d) for d in result.before_per_push]},
        "best": {"reading": best.reading, **best.params},
        "after": {"mean_um": best.distance_um, "per_push": [_distance(d) for d in best.per_push]},
        "fits": [_reading_fit(f) for f in result.fits],
        "seconds": round(result.seconds, 3),
    }


def _reading_fit(f: ReadingFit) -> dict[str, Any]:
    return {
        "reading": f.reading,
        "params": f.params,
        "mean_um": f.distance_um,
        "per_push": [_distance(d) for d in f.per_push],
        "evaluations": f.evaluations,
        "parameters": {
            p.name: {
                "value": f.params[p.name],
                "consistent_range": list(p.consistent),
                "identifiable": bool(p.identifiable),
                "profile": {"values": p.values, "mean_um": p.distances_um},
            }
            for p in f.profiles
        },
    }


def _figure(scene: Scene, observed: list[dict[str, np.ndarray]], result: FitResult) -> Figure:
    """Observed shapes with the predictions before and after the fit."""
    from headless.reports.figure import UM_LABEL
    from headless.reports.shape_figures import fit_figure
    from headless.reports.sweep_summary import param_value_text

    best = result.best
    titles = [
        f"{'after push ' + str(k + 1) if len(observed) > 1 else 'final shape'}: "
        f"{result.before_per_push[k].mean_um:.2f} -> {best.per_push[k].mean_um:.2f} {UM_LABEL}"
        for k in range(len(observed))
    ]
    initial = scene.initial_state()
    names = list(observed[0])
    shaky = {p.name for p in best.profiles if not p.identifiable}
    params_text = ", ".join(
        param_value_text(k, v) + (" (not identifiable)" if k in shaky else "") for k, v in best.params.items()
    )
    return fit_figure(
        observed,
        [{n: s[n] for n in names} for s in result.predicted_before],
        [{n: s[n] for n in names} for s in result.predicted_after],
        {n: initial.points(n) for n in names},
        titles,
        f"{scene.name}: fitted {best.reading}, {params_text}",
    )


def _print_summary(result: FitResult) -> None:
    best = result.best
    print(
        f"fit: best reading {best.reading}; mean distance {result.before_um:.3f} um "
        f"({_mean_pct(result.before_per_push):.2f} %) with the scene's parameters -> "
        f"{best.distance_um:.3f} um ({_mean_pct(best.per_push):.2f} %) fitted"
    )
    for f in result.fits:
        print(f"  {f.reading}: mean {f.distance_um:.3f} um")
        for p in f.profiles:
            lo, hi = p.consistent
            state = "identifiable" if p.identifiable else "NOT identifiable from these shapes"
            value = f.params[p.name]
            # The threshold also in %, as fit.png's title gives it.
            pct = f" = {value * 100:.4g} %" if p.name == "threshold" else ""
            print(
                f"    {p.name} = {value:.4g}{pct} "
                f"(fits within tolerance for {lo:.4g}..{hi:.4g}; {state})"
            )
