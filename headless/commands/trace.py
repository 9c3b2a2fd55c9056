"""``python main.py trace IMAGE --out SCENE.json``: a scene whose robots are the filaments of an image.

Thin: reads the arguments, calls :mod:`observe` and writes the scene. See
:mod:`observe.trace` for the method and the rule that decides what is a
filament.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any

from headless.cli.options import add_scale_arguments, parse_xy
from headless.cli.skeleton import begin, describe
from sim_core import InputError, add_number

if TYPE_CHECKING:
    import numpy as np

    from observe.pixels import PixelMap
    from observe.trace import TraceResult
    from sim_core.model import ModelParams

EPILOG = """\
what becomes a robot:
  a connected region (of the flattened image: uneven light and noise taken
  out) whose longest skeleton path is at least --min-length-px long (default
  40), of median contrast-to-noise at least 1, at least 5 times longer than it
  is wide, not drawn at the image's full-scale value and not running along the
  image border. Several
  filaments: one robot each, named by position left to right (left, right;
  left, middle, right; f1, f2, ...), or --pick N for one of them. Crossing
  filaments are paired straight across (two robots); a curl, loop or spiral
  stays one robot. A filament leaving the image ends at the border: trace
  warns, and the scene's description notes it (its true end is not seen).

scale bars and their text are recognised by shape (a straight, axis-aligned
  bar of constant width with square ends) and never become robots;
  --scale-bar-um 50 takes the um per px from the bar (50 um over its length).
  no filament: exit 2 naming the best candidate's contrast-to-noise.
  --preview PNG draws every candidate with its verdict (written even then).

scale: --scale-bar-um, else --um-per-px, else the TIFF's resolution tags (ImageJ or standard);
  pixel (col, row) is at x = origin_x + col * s, y = origin_y + (rows - 1 - row) * s
  (y up; --origin-um is the bottom-left pixel's centre, default 0,0).

exit status: 0 written, 2 bad input (one-line error; nothing written)
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The trace command's options."""
    describe(parser, EPILOG)
    parser.add_argument("image", metavar="IMAGE", help="image (PNG, JPEG, TIFF) or video (with --frame)")
    parser.add_argument("--out", required=True, metavar="SCENE.json", help="scene file to write (atomic)")
    add_scale_arguments(parser)
    add_number(parser, "--frame", default=0, metavar="K", help="frame of a video to trace (default 0)")
    add_number(parser, "--pick", metavar="N", help="only the N-th filament, left to right (1-based)")
    parser.add_argument("--one", action="store_true", help="expect exactly one filament (error if several)")
    parser.add_argument(
        "--polarity",
        choices=("auto", "bright", "dark"),
        default="auto",
        help="bright filament on dark ground, or dark on bright (default: auto)",
    )
    add_number(
        parser, "--min-length-px", default=40.0, metavar="PX", help="shortest filament, px (default 40)"
    )
    add_number(
        parser,
        "--scale-bar-um",
        metavar="UM",
        help="the burned-in scale bar's length in um: the um per px from it (instead of --um-per-px)",
    )
    parser.add_argument(
        "--preview",
        metavar="PNG",
        help="also write the image with every candidate and its verdict (robot, scale bar, rejected)",
    )
    add_number(
        parser,
        "--rest-length-um",
        metavar="UM",
        help="the scene's model.rest_length_um (default: the model's 5 um)",
    )


def run(args: argparse.Namespace) -> int:
    """Trace the image and write the scene; return the exit status."""
    from observe.candidates import pick, robot_names
    from observe.pixels import PixelMap
    from observe.scale import resolve_um_per_px
    from observe.trace import find_filaments
    from observe.video import open_video

    _check_outputs(args)
    origin = parse_xy(args.origin_um, "--origin-um") if args.origin_um else (0.0, 0.0)
    video = open_video(args.image, args.max_input_mb)
    if args.scale_bar_um is None:
        s, source = resolve_um_per_px(args.image, args.um_per_px, video.um_per_px, video.scale_source)
    grey = video.frame(args.frame)
    result = find_filaments(grey, args.polarity, args.min_length_px)
    if args.scale_bar_um is not None:
        s, source = _scale_from_bar(result, args)
    pixel_map = PixelMap(s, grey.shape[0], origin)
    if args.preview:
        _preview(args.preview, grey, result, s)
    chosen = pick(result, args.image, args.pick, args.one, pixel_map)
    names = robot_names(len(chosen))
    where = f"{Path(args.image).name}" + (f" frame {args.frame}" if video.n_frames > 1 else "")
    cut = _border_notes(names, chosen)
    description = f"traced from {where} at {s:g} um/px ({source})" + "".join(f"; {n}" for n in cut)
    n_robots = _write_scene(args, names, chosen, pixel_map, grey.shape, description)
    _print_summary(args, grey.shape, (s, source), result, names, chosen, pixel_map)
    print(f"wrote {args.out}: {n_robots} robot(s)")
    for note in cut:
        print(f"warning: {note}", file=sys.stderr)
    return 0


def _check_outputs(args: argparse.Namespace) -> None:
    """The shared start-up, then a link, FIFO, device or folder at --out or --preview refused
    before any work."""
    from sim_core.files import check_out_file

    begin(args, out_what="a scene file path")
    check_out_file(args.out)
    if args.preview:
        check_out_file(args.preview)


def _write_scene(
    args: argparse.Namespace,
    names: list[str],
    chosen: list[Any],
    pixel_map: PixelMap,
    shape: tuple[int, ...],
    description: str,
) -> int:
    """The chosen filaments as the robots of a scene, checked to load back and written
    atomically to --out; return the number of robots. ``shape`` is the image's (rows, cols)."""
    from observe.scale import image_record
    from sim_core.files import save_scene, scene_from_dict
    from sim_core.model import ModelParams, RobotSpec, Scene

    rows, cols = shape
    params = ModelParams() if args.rest_length_um is None else _params(args.rest_length_um)
    robots = tuple(
        RobotSpec(
            name, tuple((round(float(x), 4), round(float(y), 4)) for x, y in pixel_map.to_um(c.centreline_px))
        )
        for name, c in zip(names, chosen)
    )
    scene = Scene(
        params=params,
        robots=robots,
        name=Path(args.image).stem,
        description=description,
        image=image_record(args.image, args.out, pixel_map, (cols, rows)),
    )
    scene = scene_from_dict(scene.to_dict(), args.out)  # what we write must load back
    try:
        save_scene(scene, args.out)
    except OSError as err:
        raise InputError(args.out, "--out", f"cannot write the scene: {err.strerror}") from None
    return len(robots)


def _print_summary(
    args: argparse.Namespace,
    shape: tuple[int, ...],
    scale: tuple[float, str],
    result: TraceResult,
    names: list[str],
    chosen: list[Any],
    pixel_map: PixelMap,
) -> None:
    """What was found, on stdout: the image and its scale, scale bars, each robot's length and
    centre (um), and the rejected candidates counted by reason."""
    rows, cols = shape
    s, source = scale
    print(f"{args.image}: {cols} x {rows} px, {s:g} um/px ({source}), {result.polarity} filament(s)")
    for bar in result.bars:
        print(f"  scale bar: {bar.length_px:.1f} px ({bar.length_px * s:.4g} um), not a robot")
    for name, c in zip(names, chosen):
        x, y = pixel_map.to_um(c.centreline_px).mean(axis=0)
        print(f"  robot {name!r}: {c.length_px * s:.4g} um long, centre ({x:.4g}, {y:.4g}) um")
    if result.rejected:
        reasons: dict[str, int] = {}
        for c in result.rejected:
            key = c.reason.split(" (")[0] if "aspect" not in c.reason else "round (debris)"
            reasons[key] = reasons.get(key, 0) + 1
        print("  ignored: " + ", ".join(f"{n} {r}" for r, n in reasons.items()))


def _border_notes(names: list[str], chosen: list[Any]) -> list[str]:
    """One note per robot that leaves the image: which end of its polyline lies on the border."""
    notes = []
    for name, c in zip(names, chosen):
        if c.border_ends:
            which = " and ".join(("first point", "last point")[e] for e in c.border_ends)
            notes.append(f"robot {name!r} leaves the image at its {which}: its true end is not seen")
    return notes


def _scale_from_bar(result: TraceResult, args: argparse.Namespace) -> tuple[float, str]:
    from observe.scale import check_um_per_px
    from observe.scale_bar import um_per_px_from_bar

    check_um_per_px(args.um_per_px)
    return um_per_px_from_bar(result.bars, args.scale_bar_um, args.um_per_px, args.image)


def _preview(path: str, grey: np.ndarray, result: TraceResult, um_per_px: float) -> None:
    """The preview picture, written before the filaments are picked: it shows why none was."""
    from observe.candidates import robot_names
    from observe.preview import write_preview

    try:
        write_preview(path, grey, result, robot_names(len(result.filaments)), um_per_px)
    except OSError as err:
        raise InputError(path, "--preview", f"cannot write the preview: {err.strerror}") from None


def _params(rest_length_um: float) -> ModelParams:
    from sim_core.model import ModelParams

    try:
        return ModelParams(rest_length_um=rest_length_um)
    except ValueError as err:
        raise InputError(
            "command line", "--rest-length-um", str(err).partition(": ")[2] or str(err)
        ) from None
