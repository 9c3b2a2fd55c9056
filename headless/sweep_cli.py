"""``python main.py sweep SCENE.json --param NAME=START:STOP:COUNT [...] --out DIR``.

Runs the scene once per point of the parameter grid (the product of every
``--param``, each ``COUNT`` evenly spaced values from ``START`` to ``STOP``
inclusive) on all cores (:func:`sim_core.batch.run_variants`) and writes to
``DIR``:

- ``shapes.csv``: the final shape of every variant, one row per point
  (``variant, <params...>, robot, point, x_um, y_um``);
- ``sweep.json``: the grid, and per variant its values, steps, stop reasons
  and final shape;
- ``overlay.png``: one line per variant (at most a dozen representative ones per panel),
  as the paper's Fig. 2B-D;
- ``summary.png``: far end, active points and peak curvature against the swept parameter.

A progress bar is shown on stderr when it is a terminal.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sim_core.atomic import atomic_write_text
from sim_core.batch import VariantResult, default_workers, param_variants, run_variants
from sim_core.errors import InputError, ParamError
from sim_core.params import PARAM_NAMES, READINGS
from sim_core.scene import Scene, load_scene, scene_from_dict

from .progress import ProgressBar
from .suggest import did_you_mean

INT_PARAMS = ("substeps", "max_steps")
SWEEPABLE = PARAM_NAMES
"""Every model parameter; ``reading`` takes a list of names (``reading=follow,net``)."""
MAX_VARIANTS = 100_000
"""More variants than this is almost surely a typo in COUNT (and would fill memory)."""
MAX_POINTS = 2_000_000
"""At most this many points in all final shapes together (about 100 MB of CSV)."""


@dataclass(frozen=True)
class ParamRange:
    """One ``--param``: a model parameter and the values it takes."""

    text: str
    name: str
    values: tuple[float | int | str, ...]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scene", help="scene file (JSON)")
    parser.add_argument(
        "--param",
        action="append",
        required=True,
        metavar="NAME=START:STOP:COUNT",
        help=f"a model parameter and COUNT evenly spaced values, ends included; repeat for a grid. "
        f"NAME is one of {', '.join(SWEEPABLE)}; the reading takes names: reading=NAME,NAME (e.g. "
        f"reading={','.join(READINGS)})",
    )
    parser.add_argument(
        "--out", required=True, metavar="DIR", help="folder for shapes.csv, sweep.json, overlay.png"
    )
    parser.add_argument(
        "--workers", type=int, default=None, metavar="N", help="worker processes (default: all usable cores)"
    )


def parse_param(text: str) -> ParamRange:
    """Parse ``NAME=START:STOP:COUNT``; raise :class:`InputError` naming the problem."""
    where = f"--param {text}"
    name, eq, spec = text.partition("=")
    name = name.strip()
    if not eq:
        raise InputError(where, "", "expected NAME=START:STOP:COUNT")
    if name not in SWEEPABLE:
        hint = did_you_mean(name, SWEEPABLE)
        raise InputError(where, "NAME", f"expected one of {', '.join(SWEEPABLE)}, got {name!r}{hint}")
    if name == "reading":
        return _parse_readings(text, where, spec)
    parts = spec.split(":")
    if len(parts) != 3:
        raise InputError(where, "", "expected NAME=START:STOP:COUNT (three values after '=')")
    ends = []
    for label, raw in zip(("START", "STOP"), parts[:2]):
        try:
            value = float(raw)
        except ValueError:
            raise InputError(where, label, f"expected a number, got {raw.strip()!r}") from None
        if not math.isfinite(value):
            raise InputError(where, label, f"expected a finite number, got {raw.strip()!r}")
        ends.append(value)
    try:
        count = int(parts[2])
    except ValueError:
        raise InputError(where, "COUNT", f"expected a whole number >= 1, got {parts[2].strip()!r}") from None
    if count < 1:
        raise InputError(where, "COUNT", f"expected a whole number >= 1, got {count}")
    if count > MAX_VARIANTS:
        raise InputError(where, "COUNT", f"expected at most {MAX_VARIANTS}, got {count}")
    start, stop = ends
    if count == 1 and stop != start:
        raise InputError(
            where, "STOP", f"with COUNT 1 expected STOP equal to START ({start:g}), got {stop:g}"
        )
    values: list[float | int] = [float(v) for v in np.linspace(start, stop, count)]
    if name in INT_PARAMS:
        if any(abs(v - round(v)) > 1e-9 for v in values):
            raise InputError(
                where, "", f"{name} takes whole numbers; choose START, STOP and COUNT that give them"
            )
        values = [round(v) for v in values]
    return ParamRange(text=text, name=name, values=tuple(values))


def _parse_readings(text: str, where: str, spec: str) -> ParamRange:
    """``reading=NAME,NAME,...``: distinct reading names, in the order given."""
    names = [n.strip() for n in spec.split(",")]
    for n in names:
        if n not in READINGS:
            raise InputError(where, "reading", f"expected names from {', '.join(READINGS)}, got {n!r}")
    if len(set(names)) != len(names):
        raise InputError(where, "reading", "expected each reading once")
    return ParamRange(text=text, name="reading", values=tuple(names))


def check_values(scene: Scene, ranges: list[ParamRange]) -> None:
    """Every value must be valid for the model on this scene (one-line error otherwise).

    A rest length changes how many points each robot has, so the scene's point
    indices (stress points, pins) are checked again for each swept rest length.
    """
    seen: set[str] = set()
    for r in ranges:
        where = f"--param {r.text}"
        if r.name in seen:
            raise InputError(where, "NAME", f"{r.name} is swept twice; give each parameter once")
        seen.add(r.name)
        for v in r.values:
            try:
                (variant,) = param_variants(scene, [{r.name: v}])
            except ParamError as err:
                raise err.at(where) from None
            if r.name == "rest_length_um":
                try:
                    scene_from_dict(variant.to_dict(), scene.source or scene.name)
                except InputError as err:
                    raise InputError(
                        where, r.name, f"{v:g} does not fit the scene ({err.field}: {err.expected})"
                    ) from None


def build_grid(ranges: list[ParamRange]) -> list[dict[str, float | int | str]]:
    """The product of the ranges, the first ``--param`` varying slowest."""
    total = math.prod(len(r.values) for r in ranges)
    if total > MAX_VARIANTS:
        raise InputError("--param", "", f"the grid has {total} variants; expected at most {MAX_VARIANTS}")
    return [
        dict(zip((r.name for r in ranges), combo)) for combo in itertools.product(*(r.values for r in ranges))
    ]


def check_size(scene: Scene, ranges: list[ParamRange], variants: int) -> None:
    """Refuse a sweep whose shapes would not fit in memory and files comfortably."""
    rests = next((r.values for r in ranges if r.name == "rest_length_um"), (scene.params.rest_length_um,))
    finest = scene.with_params(scene.params.with_changes(rest_length_um=min(rests)))
    total = variants * len(finest.initial_state().positions)
    if total > MAX_POINTS:
        raise InputError(
            "--param",
            "",
            f"{variants} variants of this scene hold {total:,} points in all; expected at most "
            f"{MAX_POINTS:,} (fewer values, or split the sweep)",
        )


def _num(v: float | int | str) -> str:
    return repr(v) if isinstance(v, float) else str(v)


def shapes_csv(grid: list[dict[str, float | int | str]], results: list[VariantResult]) -> str:
    """One row per point of every variant's final shape."""
    names = list(grid[0]) if grid else []
    lines = [",".join(["variant", *names, "robot", "point", "x_um", "y_um"])]
    for g, res in zip(grid, results):
        head = [str(res.index), *(_num(g[n]) for n in names)]
        for robot, pts in res.final.items():
            for i, (x, y) in enumerate(pts.tolist()):
                lines.append(",".join([*head, _csv_cell(robot), str(i), repr(x), repr(y)]))
    return "\n".join(lines) + "\n"


def _csv_cell(text: str) -> str:
    if any(c in text for c in ',"\n\r'):
        return '"' + text.replace('"', '""') + '"'
    return text


def sweep_json(
    scene: Scene,
    ranges: list[ParamRange],
    grid: list[dict[str, float | int | str]],
    results: list[VariantResult],
) -> str:
    """The grid and every variant's outcome as JSON text."""
    doc: dict[str, Any] = {
        "format": "mfcr-sweep",
        "version": 1,
        "scene": scene.source,
        "scene_name": scene.name,
        "params": [{"name": r.name, "values": list(r.values), "arg": r.text} for r in ranges],
        "variants": [
            {
                "index": res.index,
                "values": g,
                "converged": res.converged,
                "steps": list(res.steps),
                "reasons": list(res.reasons),
                "final_um": {name: pts.tolist() for name, pts in res.final.items()},
            }
            for g, res in zip(grid, results)
        ],
    }
    return json.dumps(doc, separators=(",", ":")) + "\n"


def run(args: argparse.Namespace) -> int:
    """Run the grid of variants, write the files, print a summary; return the exit status."""
    from headless.staging import check_out_given, check_writable_dir, staged_dir

    check_out_given(args.out)
    scene = load_scene(args.scene)
    ranges = [parse_param(t) for t in args.param]
    check_values(scene, ranges)
    grid = build_grid(ranges)
    check_size(scene, ranges, len(grid))
    if args.workers is not None and args.workers < 1:
        raise InputError("--workers", "", f"expected a whole number >= 1, got {args.workers}")
    out = Path(args.out)
    check_writable_dir(out)  # before the grid runs: a bad folder fails at once
    try:
        variants = param_variants(scene, grid)
    except ParamError as err:  # checked above; kept so a model rule added later still gives one line
        raise err.at("--param") from None
    from sim_core.budget import check_budget

    check_budget(variants, f"{args.scene} x {len(variants)} variants")
    bar = ProgressBar()
    try:
        results = run_variants(variants, workers=args.workers or default_workers(), on_progress=bar)
    finally:
        bar.close()
    from headless.sweep_figure import overlay_figure, save_overlay
    from headless.sweep_summary import write_summary

    initial = {r.name: p for r, p in zip(scene.initial_state().robots, _initial_points(scene))}
    swept = ", ".join(f"{r.name} {_num(r.values[0])}..{_num(r.values[-1])}" for r in ranges)
    # Staged like the replay: DIR only ever holds a complete set of files.
    with staged_dir(out) as tmp:
        atomic_write_text(tmp / "shapes.csv", shapes_csv(grid, results))
        atomic_write_text(tmp / "sweep.json", sweep_json(scene, ranges, grid, results))
        fig = overlay_figure(
            initial, [r.final for r in results], grid, [r.name for r in ranges], f"{scene.name}: {swept}"
        )
        save_overlay(tmp / "overlay.png", fig)
        write_summary(tmp / "summary.png", variants, results, grid, [r.name for r in ranges])
    stuck = sum(not r.converged for r in results)
    note = f" ({stuck} not converged: step limit)" if stuck else ""
    files = ", ".join(str(out / f) for f in ("shapes.csv", "sweep.json", "overlay.png", "summary.png"))
    count = f"{len(results)} variant" + ("" if len(results) == 1 else "s")
    print(f"{count}{note}; wrote {files}")
    return 0


def _initial_points(scene: Scene) -> list[np.ndarray]:
    state = scene.initial_state()
    return [state.points(r.name).copy() for r in state.robots]
