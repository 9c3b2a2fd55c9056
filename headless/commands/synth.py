"""``python main.py synth SCENE.json --out VIDEO``: a generated microscope video of a scene's run.

For trying trace, track and compare without microscopy (the project ships
none): the scene is run (with ``--set`` overriding model parameters, so the
"observed" robot can behave differently from the prediction) and each
frame's chain is rendered by :mod:`observe.synth` as a filament seen
through a microscope (blur, noise, uneven light, debris, a scale bar).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from headless.cli.skeleton import begin, describe
from sim_core import InputError, add_number

if TYPE_CHECKING:
    from sim_core.model import Scene

EPILOG = """\
frame: the image's bottom-left pixel is at (0, 0) um when every point of the run
  is at x, y >= --margin-um; otherwise the origin is moved and printed (give it to
  the other commands as --origin-um). Frame k shows the model state at k / fps s.
formats: .mp4/.avi (8-bit H.264; no scale tags: give --um-per-px to trace),
  .tif (ImageJ stack with scale and frame interval), or a folder name without a
  suffix (numbered PNGs).
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The synth command's options."""
    describe(parser, EPILOG)
    parser.add_argument("scene", metavar="SCENE.json", help="scene whose run is filmed")
    parser.add_argument("--out", required=True, metavar="VIDEO", help="video.mp4, stack.tif or a folder")
    add_number(parser, "--um-per-px", default=0.5, metavar="S", help="pixel size (default 0.5)")
    add_number(parser, "--fps", help="frames per second (default 1 / dt_s)")
    add_number(parser, "--hold-s", default=0.5, metavar="T", help="film on after the end (0.5 s)")
    add_number(parser, "--margin-um", default=10.0, metavar="UM", help="space around the robot (10)")
    parser.add_argument(
        "--set", action="append", default=[], metavar="NAME=VALUE", help="model parameter of the filmed run"
    )
    parser.add_argument("--dark", action="store_true", help="dark filament on a bright ground")
    add_number(parser, "--bits", default=8, help="8 or 16 bits (TIFF, PNG)")
    add_number(parser, "--seed", default=0, help="noise seed (default 0)")


def overrides(items: list[str]) -> dict[str, float | str]:
    """``--set name=value`` pairs as a dict for the scene's model section."""
    from sim_core.model import PARAM_NAMES

    out: dict[str, float | str] = {}
    for item in items:
        name, eq, value = item.partition("=")
        if not eq or name not in PARAM_NAMES:
            raise InputError(
                "command line", "--set", f"expected NAME=VALUE with NAME one of {', '.join(PARAM_NAMES)}"
            )
        if name == "reading":
            out[name] = value
            continue
        try:
            out[name] = int(value) if name in ("substeps", "max_steps") else float(value)
        except ValueError:
            raise InputError(
                "command line", "--set", f"expected a number for {name}, got {value!r}"
            ) from None
    return out


def run(args: argparse.Namespace) -> int:
    """Run the scene, film it, write the video; return the exit status."""
    from observe import synth
    from observe.compare import step_at, timeline
    from observe.pixels import PixelMap
    from sim_core.files import check_out_file, load_scene, resolve_scene_path, scene_from_dict
    from sim_core.model import run_scene

    begin(args, out_what="a video path")
    if Path(args.out).suffix:  # a video file (a name without a suffix is a folder of PNGs)
        check_out_file(args.out)
    args.scene = str(resolve_scene_path(args.scene))  # a shipped scene by name
    scene = load_scene(args.scene, args.max_input_mb)
    data = scene.to_dict()
    data["model"].update(overrides(args.set))
    filmed = scene_from_dict(data, f"{args.scene} (with --set)")
    from sim_core.studies import SYNTH_FRAME_COST, check_cost, video_cost

    _check_budget_before_run(args, filmed)
    result = run_scene(filmed, keep_frames=True)
    steps = timeline(result)
    dt = filmed.params.dt_s
    fps = args.fps if args.fps is not None else 1.0 / dt
    if not (math.isfinite(fps) and 0 < fps <= 1e4):
        raise InputError("command line", "--fps", f"expected 0 < fps <= 10000, got {fps!r}")
    duration = (len(steps) - 1) * dt + args.hold_s
    n_frames = math.floor(duration * fps + 1e-9) + 1
    if n_frames > 100_000:
        raise InputError(
            "command line", "--fps", f"the video would have {n_frames} frames; expected at most 100000"
        )
    folder = Path(args.out).suffix == ""
    cost = video_cost(n_frames, filmed, files=n_frames if folder else 1, frame_cost=SYNTH_FRAME_COST)
    check_cost(cost, args.scene, args.max_work)
    allpts = np.concatenate([st.positions for st in steps])
    s, margin = args.um_per_px, args.margin_um
    lo = np.minimum(allpts.min(axis=0) - margin, 0.0)
    origin = (float(lo[0]), float(lo[1]))
    hi = allpts.max(axis=0) + margin
    cols = 2 * math.ceil((hi[0] - origin[0]) / s / 2)
    rows = 2 * math.ceil((hi[1] - origin[1]) / s / 2)
    if cols * rows > 4096 * 4096:
        raise InputError(
            "command line", "--um-per-px", f"the frames would be {cols} x {rows} px; give a larger S"
        )
    pixel_map = PixelMap(s, rows, origin)
    look = synth.Look(bright=not args.dark, bits=args.bits, scale_bar_um=_bar_um(cols * s))
    look = replace(look, bar_corner=synth.free_corner((rows, cols), pixel_map.to_px(allpts), s, look))
    frames = []
    for k in range(n_frames):
        step = steps[step_at(k / fps, 0.0, dt, len(steps))]
        lines = [pixel_map.to_px(step.positions[r.start : r.stop]) for r in result.state.robots]
        frames.append(synth.render((rows, cols), lines, look, s, args.seed + k))
    _write(Path(args.out), frames, s, fps)
    print(f"wrote {args.out}: {n_frames} frames of {cols} x {rows} px at {fps:g} fps, {s:g} um/px")
    if origin != (0.0, 0.0):
        o = f"{origin[0]:g},{origin[1]:g}"
        print(f"the bottom-left pixel is at ({o}) um: give the other commands --origin-um {o}")
    return 0


def _check_budget_before_run(args: argparse.Namespace, filmed: Scene) -> None:
    """Price the video before the run, on the budget's own step count (the run then gives
    the exact count, checked again); refuse it above ``--max-work``."""
    from sim_core.studies import SYNTH_FRAME_COST, check_budget, check_cost, run_cost, video_cost

    hold = max(0.0, args.hold_s) if math.isfinite(args.hold_s) else 0.0
    fps_guess = args.fps if args.fps is not None else 1.0 / filmed.params.dt_s
    if math.isfinite(fps_guess) and 0 < fps_guess <= 1e4:
        steps_est = run_cost(filmed).steps
        frames_est = math.floor((steps_est * filmed.params.dt_s + hold) * fps_guess + 1e-9) + 1
        folder_est = Path(args.out).suffix == ""
        guess = video_cost(
            frames_est, filmed, files=frames_est if folder_est else 1, frame_cost=SYNTH_FRAME_COST
        )
        check_cost(guess, args.scene, args.max_work)
    else:
        check_budget([filmed], args.scene, args.max_work)  # the frame rate is refused after the run


def _bar_um(width_um: float) -> float:
    """A round scale-bar length near a fifth of the frame."""
    from draw.view import nice_step

    return nice_step(width_um / 6)


def _write(out: Path, frames: list[np.ndarray], s: float, fps: float) -> None:
    from headless.output.staging import staged_dir
    from observe import synth

    suffix = out.suffix.lower()
    try:
        if suffix in (".mp4", ".avi", ".mov", ".mkv"):
            synth.write_mp4(out, frames, fps)
        elif suffix in (".tif", ".tiff"):
            synth.write_tiff_stack(out, np.stack(frames), s, fps)
        elif suffix == "":
            with staged_dir(out, owner="synth") as tmp:
                for k, f in enumerate(frames):
                    synth.write_png(tmp / f"frame-{k:05d}.png", f)
        else:
            raise InputError(str(out), "--out", "expected a .mp4, .avi, .tif file or a folder name")
    except OSError as err:
        raise InputError(str(out), "--out", f"cannot write: {err.strerror}") from None
