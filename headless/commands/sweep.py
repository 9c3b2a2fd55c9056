"""``python main.py sweep SCENE.json --param NAME=START:STOP:COUNT [...] --out DIR``.

Runs the scene once per point of the parameter grid (the product of every
``--param``, each ``COUNT`` evenly spaced values from ``START`` to ``STOP``
inclusive) and writes to ``DIR`` (see :mod:`headless.runs.sweep_study`):
``results.csv`` (one row per variant: parameters and measures; and
``results.parquet`` when pyarrow is installed), ``shapes.csv`` (every final
point; not with ``--no-shapes``), ``sweep.json`` and ``overlay.png`` (as the
paper's Fig. 2B-D: at most a dozen representative variants per panel, chosen
from at most 1,000 evenly spaced ones).

Where it runs: local worker processes (``--workers N``, default all usable
cores), a Dask LocalCluster (``--scheduler local --workers N``) or a Dask
cluster (``--scheduler tcp://HOST:PORT``, see docs/cluster.md). The files are
byte-identical whichever is used. Results stream to disk in chunks, so memory
stays flat up to millions of variants; the folder is replaced only when
everything is written (Ctrl+C or a lost scheduler leave it as it was).
``summary.png`` shows the far end's displacement, the active points and the peak
curvature against the first swept parameter (from the variants the overlay draws).

A progress bar is shown on stderr when it is a terminal.
"""

from __future__ import annotations

import argparse
import itertools
import math
import threading
from pathlib import Path

import numpy as np

from headless.cli.progress import ProgressBar
from headless.cli.skeleton import begin
from headless.cli.suggest import did_you_mean
from headless.cli.where_options import add_where_arguments, where_from_args
from headless.runs.sweep_study import Grid, ParamRange, StudyResult
from sim_core import InputError, ParamError
from sim_core.files import load_scene, resolve_scene_path, scene_from_dict
from sim_core.model import PARAM_NAMES, Scene, reading_names
from sim_core.studies import DEFAULT_MAX_WORK, param_variants

CHECKED_VALUES = 1000
"""Values of one range checked up front at most (ends included; see check_values)."""
INT_PARAMS = ("substeps", "max_steps")
SWEEPABLE = PARAM_NAMES
"""Every model parameter; ``reading`` takes a list of names (``reading=follow,net``)."""
MAX_VARIANTS = 10_000_000
"""More variants than this is almost surely a typo in COUNT."""
MAX_POINTS = 2_000_000
"""At most this many points in all final shapes together (about 100 MB of CSV);
beyond it ``--no-shapes`` writes the table and the JSON without the shapes."""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scene", help="scene file (JSON)")
    parser.add_argument(
        "--param",
        action="append",
        required=True,
        metavar="NAME=START:STOP:COUNT",
        help=f"a model parameter and COUNT evenly spaced values, ends included; repeat for a grid. "
        f"NAME is one of {', '.join(SWEEPABLE)}; the reading takes names: reading=NAME,NAME (e.g. "
        f"reading={','.join(reading_names())})",
    )
    parser.add_argument(
        "--out", required=True, metavar="DIR", help="folder for results.csv, shapes.csv, sweep.json, ..."
    )
    add_where_arguments(parser)
    parser.add_argument(
        "--no-shapes", action="store_true", help="do not write every final point (shapes.csv, JSON final_um)"
    )
    parser.add_argument(
        "--engine", default="auto", metavar="auto|plain|compiled", help="relaxation engine (default auto)"
    )


def _param_error(param: str, field: str, expected: str) -> InputError:
    """A bad ``--param NAME=...`` (``param``) in the option style: ``command line: --param ...: field:``."""
    return InputError("command line", f"{param}: {field}" if field else param, expected)


def parse_param(text: str) -> ParamRange:
    """Parse ``NAME=START:STOP:COUNT``; raise :class:`InputError` naming the problem."""
    where = f"--param {text}"
    name, eq, spec = text.partition("=")
    name = name.strip()
    if not eq:
        raise _param_error(where, "", "expected NAME=START:STOP:COUNT")
    if name not in SWEEPABLE:
        hint = did_you_mean(name, SWEEPABLE)
        raise _param_error(where, "NAME", f"expected one of {', '.join(SWEEPABLE)}, got {name!r}{hint}")
    if name == "reading":
        return _parse_readings(text, where, spec)
    parts = spec.split(":")
    if len(parts) != 3:
        raise _param_error(where, "", "expected NAME=START:STOP:COUNT (three values after '=')")
    ends = []
    for label, raw in zip(("START", "STOP"), parts[:2]):
        try:
            value = float(raw)
        except ValueError:
            raise _param_error(where, label, f"expected a number, got {raw.strip()!r}") from None
        if not math.isfinite(value):
            raise _param_error(where, label, f"expected a finite number, got {raw.strip()!r}")
        ends.append(value)
    try:
        count = int(parts[2])
    except ValueError:
        raise _param_error(
            where, "COUNT", f"expected a whole number >= 1, got {parts[2].strip()!r}"
        ) from None
    if count < 1:
        raise _param_error(where, "COUNT", f"expected a whole number >= 1, got {count}")
    if count > MAX_VARIANTS:
        raise _param_error(where, "COUNT", f"expected at most {MAX_VARIANTS}, got {count}")
    start, stop = ends
    if count == 1 and stop != start:
        raise _param_error(
            where, "STOP", f"with COUNT 1 expected STOP equal to START ({start:g}), got {stop:g}"
        )
    values: list[float | int] = [float(v) for v in np.linspace(start, stop, count)]
    if name in INT_PARAMS:
        if any(abs(v - round(v)) > 1e-9 for v in values):
            raise _param_error(
                where, "", f"{name} takes whole numbers; choose START, STOP and COUNT that give them"
            )
        values = [round(v) for v in values]
    return ParamRange(text=text, name=name, values=tuple(values))


def _parse_readings(text: str, where: str, spec: str) -> ParamRange:
    """``reading=NAME,NAME,...``: distinct reading names, in the order given."""
    names = [n.strip() for n in spec.split(",")]
    known = reading_names()  # asked now: a reading registered at run time is offered too
    for n in names:
        if n not in known:
            raise _param_error(where, "reading", f"expected names from {', '.join(known)}, got {n!r}")
    if len(set(names)) != len(names):
        raise _param_error(where, "reading", "expected each reading once")
    return ParamRange(text=text, name="reading", values=tuple(names))


def check_values(scene: Scene, ranges: list[ParamRange]) -> None:
    """Every value must be valid for the model on this scene (one-line error otherwise).

    A rest length changes how many points each robot has, so the scene's point
    indices (stress points, pins) are checked again for each swept rest length.
    Every model rule on a parameter is a range (and the points of a robot fall
    as its rest length grows), so the ends of a range decide; a long range is
    checked at its ends and :data:`CHECKED_VALUES` evenly spaced values
    between, and a value missed would still be reported, in one line, by the
    worker that runs it.
    """
    seen: set[str] = set()
    for r in ranges:
        where = f"--param {r.text}"
        if r.name in seen:
            raise _param_error(where, "NAME", f"{r.name} is swept twice; give each parameter once")
        seen.add(r.name)
        step = max(1, len(r.values) // CHECKED_VALUES)
        for v in (*r.values[::step], r.values[-1]):
            try:
                (variant,) = param_variants(scene, [{r.name: v}])
            except ParamError as err:
                raise err.at("command line", f"{where}: ") from None
            if r.name == "rest_length_um":
                try:
                    scene_from_dict(variant.to_dict(), scene.source or scene.name)
                except InputError as err:
                    raise _param_error(
                        where, r.name, f"{v:g} does not fit the scene ({err.field}: {err.expected})"
                    ) from None


def build_grid(ranges: list[ParamRange]) -> Grid:
    """The product of the ranges, the first ``--param`` varying slowest (computed per index)."""
    grid = Grid(ranges)
    if len(grid) > MAX_VARIANTS:
        raise InputError(
            "command line", "--param", f"the grid has {len(grid)} variants; expected at most {MAX_VARIANTS}"
        )
    return grid


def check_size(scene: Scene, ranges: list[ParamRange], variants: int) -> None:
    """Refuse a sweep whose shapes would not fit in memory and files comfortably."""
    rests = next((r.values for r in ranges if r.name == "rest_length_um"), (scene.params.rest_length_um,))
    finest = scene.with_params(scene.params.with_changes(rest_length_um=min(rests)))
    total = variants * len(finest.initial_state().positions)
    if total > MAX_POINTS:
        raise InputError(
            "command line",
            "--param",
            f"{variants} variants of this scene hold {total:,} points in all; expected at most "
            f"{MAX_POINTS:,} (fewer values, split the sweep, or --no-shapes)",
        )


def run(args: argparse.Namespace) -> int:
    """Run the grid of variants, write the files, print a summary; return the exit status."""
    from headless.output.staging import check_writable_dir, staged_dir
    from headless.runs.sweep_study import run_study
    from sim_core.studies import choose_batch_engine, choose_engine, estimated_visits

    begin(args, engine=True)
    where = where_from_args(args)
    args.scene = str(resolve_scene_path(args.scene))  # a shipped scene by name
    scene = load_scene(args.scene, args.max_input_mb)
    ranges = [parse_param(t) for t in args.param]
    check_values(scene, ranges)
    grid = build_grid(ranges)
    if not args.no_shapes:
        check_size(scene, ranges, len(grid))
    out = Path(args.out)
    check_writable_dir(out)  # before the grid runs: a bad folder fails at once
    batched = args.engine != "plain" and len(grid) >= BATCHED_FROM
    what = f"{args.scene} x {len(grid)} variants"
    check_sweep_budget(scene, ranges, len(grid), what, args.max_work, batched=batched)
    # auto: the compiled kernel when the work per worker outweighs loading it; a grid of
    # BATCHED_FROM variants or more runs batched (without the one-at-a-time path's Python per time
    # step, which the visit estimate leaves out): in NumPy while the whole grid is small, compiled
    # past that (or for a reading without a NumPy batch).
    visits = estimated_visits(scene) * len(grid)
    per_worker = visits // where.parallel_workers()
    if len(grid) >= BATCHED_FROM:
        engine = choose_batch_engine(args.engine, visits, _readings(scene, ranges))
    else:
        engine = choose_engine(args.engine, per_worker)
    # The figures' libraries (pygame and draw.plot: about 0.1 s) load while the workers run the variants.
    preload = threading.Thread(target=_load_figure_modules, daemon=True)
    bar = ProgressBar()
    # Staged like the replay: DIR only ever holds a complete set of files.
    with staged_dir(out, owner="sweep") as tmp:
        try:
            study = run_study(
                scene,
                ranges,
                tmp,
                where=where,
                engine=engine,
                shapes=not args.no_shapes,
                on_progress=bar,
                on_started=preload.start,
            )
        finally:
            bar.close()
        if preload.is_alive():
            preload.join()
        _write_figures(tmp, scene, ranges, grid, study)
    files = [*study.files, "overlay.png", "summary.png"]
    note = f" ({study.stuck} not converged: step limit)" if study.stuck else ""
    count = f"{study.total} variant" + ("" if study.total == 1 else "s")
    print(f"{count}{note}; wrote {', '.join(str(out / f) for f in files)}")
    return 0


def _write_figures(tmp: Path, scene: Scene, ranges: list[ParamRange], grid: Grid, study: StudyResult) -> None:
    """overlay.png and summary.png, from the variants the study kept for drawing."""
    from headless.reports.sweep_figure import overlay_figure, save_overlay

    initial = {r.name: p for r, p in zip(scene.initial_state().robots, _initial_points(scene))}
    from headless.reports.sweep_summary import param_range_text

    swept = ", ".join(param_range_text(r.name, list(r.values)) for r in ranges)
    shown = sorted(study.kept)
    title = f"{scene.name}: {swept}"
    if study.keep_every > 1:
        title += f" (every {study.keep_every}th of {study.total:,} variants drawn)"
    fig = overlay_figure(
        initial,
        [study.kept[i] for i in shown],
        [grid.point(i) for i in shown],
        [r.name for r in ranges],
        title,
    )
    save_overlay(tmp / "overlay.png", fig)
    from headless.reports.sweep_summary import write_summary

    points = [grid.point(i) for i in shown]
    finals = [study.kept[i] for i in shown]
    names = [r.name for r in ranges]
    write_summary(tmp / "summary.png", param_variants(scene, points), finals, points, names)


def _readings(scene: Scene, ranges: list[ParamRange]) -> list[str]:
    """Every reading the sweep's variants use (a ``reading`` range's values, else the scene's)."""
    for r in ranges:
        if r.name == "reading":
            return [str(v) for v in r.values]
    return [scene.params.reading]


BATCHED_FROM = 16
"""Variants from which ``--engine auto`` takes the compiled, batched path whatever the visit
estimate: one-at-a-time plain runs cost about 0.2 ms of Python per variant and time step."""

BATCHED_RUN_WORK = 50_000
"""A batched variant's own work besides its visits, in visits (about 0.17 ms at the budget's
rate: its parameters checked and its rows formatted; measured 0.1-0.2 ms idle on Fig. 2A)."""

SWEEP_FILES = 6
"""summary.csv, sweep.json, shapes.csv, overlay.png, summary.png, the manifest."""


def check_sweep_budget(
    scene: Scene,
    ranges: list[ParamRange],
    variants: int,
    what: str,
    budget: float = DEFAULT_MAX_WORK,
    *,
    batched: bool = False,
) -> None:
    """Refuse a sweep whose estimated work is beyond ``budget`` visits (:mod:`sim_core.studies.budget`).

    The grid is never built as scenes (it may hold millions), so the work is
    that of its heaviest corner (every range at one of its ends: the work
    grows or falls along each parameter) times the number of variants. A ``batched`` sweep
    has no Python per time step and :data:`BATCHED_RUN_WORK` per variant instead of a run's.
    """
    from sim_core.studies import POOL_OVERHEAD, Cost, check_cost, run_cost

    ends = [(r.values[0], r.values[-1]) for r in ranges]
    corners = [dict(zip((r.name for r in ranges), combo)) for combo in itertools.product(*ends)]
    heaviest = max((run_cost(v) for v in param_variants(scene, corners)), key=lambda c: c.work())
    if batched:
        heaviest = Cost(visits=heaviest.visits, files=heaviest.files, overhead=BATCHED_RUN_WORK)
    # Each variant is a model run and a row of the summary; the study's files are a handful.
    check_cost(heaviest.times(variants) + Cost(files=SWEEP_FILES, overhead=POOL_OVERHEAD), what, budget)


def _load_figure_modules() -> None:
    import headless.reports.sweep_figure  # noqa: F401


def _initial_points(scene: Scene) -> list[np.ndarray]:
    state = scene.initial_state()
    return [state.points(r.name).copy() for r in state.robots]
