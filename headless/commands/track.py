"""``python main.py track VIDEO --scene SCENE.json --point X_UM,Y_UM --out TRACK.csv``.

Follows the stress point through a video (:mod:`observe.track`) and writes
the ``time_s,x_um,y_um`` CSV that ``import-track`` reads (plus the frame
number and match quality); ``--shapes-every K`` also writes the traced
centrelines of every K-th frame as observed-shape CSVs that ``fit`` reads.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from headless.cli.skeleton import begin, describe
from sim_core import InputError, add_number

if TYPE_CHECKING:
    from observe.pixels import PixelMap
    from observe.track import TrackResult
    from observe.video import Video
    from sim_core.model import Scene

from headless.cli.options import add_scale_arguments, parse_xy

ON_ROBOT_PX = 5.0
"""--point must lie within this many pixels of a robot of the scene."""
END_PX = 4.0
"""...and within this many pixels of a robot's end it is tracked as that end."""

EPILOG = f"""\
the point: X_UM,Y_UM in the scene's coordinates, within {ON_ROBOT_PX:g} px of a robot of the
  scene, in frame --start-frame (default 0). Within {END_PX:g} px of a robot's end it is
  tracked as that end (traced to sub-pixel in every frame); elsewhere by template
  matching alone, which needs a distinctive feature there (a bead, a probe tip).

lost: the match quality (normalised cross-correlation, -1..1) below --min-quality
  (default 0.5), or the point at the image edge. Tracking stops there; the command
  says at which frame and time and writes nothing, or with --keep-partial writes
  the rows it has and exits with status 1.

scale: --um-per-px, else the video's TIFF tags, else the scene's image record;
  the origin is the scene's image record (or --origin-um). Time: an MP4/AVI's own
  timestamps; a folder's file numbered N at (N - N0) / fps (a missing file shifts
  no later one; gaps are warned about on one line); a TIFF stack's frame k at k / fps;
  --fps overrides the file's rate (and an MP4's timestamps with k / fps).

files: TRACK.csv  time_s,x_um,y_um,frame,quality (one row per frame)
       with --shapes-every K: SHAPES_DIR/frame-NNNNN.csv  robot,x_um,y_um per traced frame
exit status: 0 tracked to the end, 1 lost and --keep-partial, 2 bad input or lost
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The track command's options."""
    describe(parser, EPILOG)
    parser.add_argument("video", metavar="VIDEO", help="MP4/AVI, TIFF stack or folder of numbered images")
    parser.add_argument("--scene", required=True, metavar="SCENE.json", help="the robots seen in the video")
    parser.add_argument("--point", required=True, metavar="X_UM,Y_UM", help="the point to follow, um")
    parser.add_argument("--out", required=True, metavar="TRACK.csv", help="track CSV to write (atomic)")
    add_scale_arguments(parser)
    add_number(parser, "--fps", help="frames per second (default: the video's own)")
    add_number(parser, "--start-frame", default=0, metavar="K", help="frame the point is in")
    add_number(parser, "--min-quality", default=0.5, metavar="Q", help="lost below this")
    parser.add_argument("--keep-partial", action="store_true", help="if lost, write the rows tracked so far")
    add_number(
        parser, "--shapes-every", metavar="K", help="also trace every K-th frame's centrelines for fit"
    )
    parser.add_argument(
        "--shapes-dir",
        metavar="DIR",
        help="folder for the traced shapes (default: TRACK-shapes beside --out)",
    )


def run(args: argparse.Namespace) -> int:
    """Track the point and write the CSV(s); return the exit status."""
    from observe.track import track_point
    from observe.video import open_video
    from sim_core.files import check_out_file, load_scene, resolve_scene_path

    begin(args, out_what="a CSV file path")
    check_out_file(args.out)  # a link, FIFO, device or folder there is refused before any work
    point = parse_xy(args.point, "--point")
    args.scene = str(resolve_scene_path(args.scene, "--scene"))  # a shipped scene by name
    scene = load_scene(args.scene, args.max_input_mb)
    video = open_video(args.video, args.max_input_mb)
    _check_work(args, video)
    fps, clock, pixel_map = _frame_geometry(args, video, scene)
    start_px = check_point(point, pixel_map, (video.shape[1], video.shape[0]))
    is_end = on_robot(point, scene, pixel_map.um_per_px, args.scene)

    shapes: dict[int, dict[str, np.ndarray]] = {}
    frames = video.frames(args.start_frame)
    if args.shapes_every:
        frames = _tracing(frames, args.shapes_every, shapes, scene, pixel_map, args.video)
    try:
        result = track_point(frames, start_px, min_quality=args.min_quality, end=is_end)
    except ValueError as err:
        raise InputError("command line", "--point", str(err)) from None
    status = _lost_status(args, result, clock)
    times = clock[np.asarray(result.frames, dtype=np.intp)]
    xy_um = pixel_map.to_um(result.xy_px)
    _write(args, times, xy_um, result.frames, result.quality, shapes)
    dist = float(np.hypot(*(xy_um[-1] - xy_um[0])))
    print(
        f"{args.video}: tracked {len(result.frames)} frames ({times[0]:g} .. {times[-1]:g} s"
        + (f" at {fps:g} fps) " if fps else ", the video's own timestamps) ")
        + f"as {'a robot end' if is_end else 'a template'}; moved {dist:.4g} um; "
        f"lowest match quality {float(result.quality.min()):.2f}"
    )
    print(f"wrote {args.out}" + (f" and {len(shapes)} traced shape(s)" if args.shapes_every else ""))
    return status


def _check_work(args: argparse.Namespace, video: Video) -> None:
    """Refuse up front a video whose decoding and files (the track, one shape file per traced
    frame) exceed --max-work."""
    from sim_core.studies import check_cost, video_cost

    shape_files = (video.n_frames // args.shapes_every + 1) if args.shapes_every else 0
    check_cost(video_cost(video.n_frames, files=1 + shape_files), args.video, args.max_work)


def _frame_geometry(
    args: argparse.Namespace, video: Video, scene: Scene
) -> tuple[float | None, np.ndarray, PixelMap]:
    """The stated frame rate (None: the video's own timestamps), every frame's time (s) and
    the pixel <-> um map (scale from the options, the video or the scene; --origin-um wins
    over the scene's origin); --start-frame checked against the video's length."""
    from observe.pixels import PixelMap
    from observe.scale import resolve_um_per_px, scene_pixel_map

    s, _ = resolve_um_per_px(args.video, args.um_per_px, video.um_per_px, video.scale_source, scene)
    fps, clock = _clock(video, args.fps)
    rows = video.shape[0]
    pixel_map = scene_pixel_map(scene, s, rows)
    if args.origin_um:
        pixel_map = PixelMap(s, rows, parse_xy(args.origin_um, "--origin-um"))
    if not 0 <= args.start_frame < video.n_frames:
        raise InputError(
            args.video, "--start-frame", f"expected a frame 0..{video.n_frames - 1}, got {args.start_frame}"
        )
    return fps, clock, pixel_map


def _lost_status(args: argparse.Namespace, result: TrackResult, clock: np.ndarray) -> int:
    """0 if the point was tracked to the end; 1 if lost and --keep-partial (warned on stderr);
    :class:`InputError` if lost without it, or if fewer than 2 frames were tracked."""
    status = 0
    if result.lost_at is not None:
        message = (
            f"lost the point at frame {result.lost_at} (t = {clock[result.lost_at]:.6g} s): match quality "
            f"{result.lost_quality:.2f} below {args.min_quality:g} (or at the image edge); "
            f"tracked frames {result.frames[0]}..{result.frames[-1]}"
        )
        if not args.keep_partial:
            raise InputError(args.video, "", message + "; nothing written (give --keep-partial to keep them)")
        print(f"warning: {args.video}: {message}; writing what was tracked", file=sys.stderr)
        status = 1
    if len(result.frames) < 2:
        raise InputError(args.video, "", "fewer than 2 frames tracked; a track needs at least 2 rows")
    return status


def _clock(video: Video, fps_arg: float | None) -> tuple[float | None, np.ndarray]:
    """The stated rate (None: the video's own timestamps rule) and every frame's time, s;
    a gap in the times is warned about on one line of stderr."""
    from observe.video import frame_rate, gap_warning, video_times

    fps = frame_rate(video, fps_arg) if fps_arg is not None or video.pts_s is None else video.fps
    clock = video_times(video, fps_arg)
    warning = gap_warning(video, clock, fps_arg)
    if warning:
        print(warning, file=sys.stderr)
    return fps, clock


def check_point(
    point: tuple[float, float], pixel_map: PixelMap, size: tuple[int, int]
) -> tuple[float, float]:
    """``point`` (um) as pixels; :class:`InputError` if outside the image."""
    col, row = pixel_map.to_px(np.asarray(point))
    cols, rows = size
    if not (0 <= col <= cols - 1 and 0 <= row <= rows - 1):
        lo = pixel_map.to_um(np.array([0.0, rows - 1.0]))
        hi = pixel_map.to_um(np.array([cols - 1.0, 0.0]))
        raise InputError(
            "command line",
            "--point",
            f"({point[0]:g}, {point[1]:g}) um is outside the {cols} x {rows} px image, which spans "
            f"x {lo[0]:g}..{hi[0]:g} um and y {lo[1]:g}..{hi[1]:g} um",
        )
    return float(col), float(row)


def on_robot(point: tuple[float, float], scene: Scene, um_per_px: float, scene_path: str) -> bool:
    """Check that ``point`` is on a robot of the scene; True if it is at a robot's end."""
    from sim_core.studies import point_to_polyline

    p = np.asarray(point, dtype=np.float64)
    best, name, at_end = math.inf, "", False
    for r in scene.robots:
        poly = np.asarray(r.polyline_um)
        d = float(point_to_polyline(p[None, :], poly)[0])
        if d < best:
            ends = min(np.hypot(*(poly[0] - p)), np.hypot(*(poly[-1] - p)))
            best, name, at_end = d, r.name, ends <= END_PX * um_per_px
    if best > ON_ROBOT_PX * um_per_px:
        raise InputError(
            "command line",
            "--point",
            f"({point[0]:g}, {point[1]:g}) um is {best:.4g} um from the nearest robot ({name!r}) of "
            f"{scene_path}; expected a point on a robot (within {ON_ROBOT_PX:g} px = "
            f"{ON_ROBOT_PX * um_per_px:.4g} um)",
        )
    return at_end


def _tracing(
    frames: Iterator[tuple[int, np.ndarray]],
    every: int,
    shapes: dict[int, dict[str, np.ndarray]],
    scene: Scene,
    pixel_map: PixelMap,
    where: str,
) -> Iterator[tuple[int, np.ndarray]]:
    """Pass the frames on, tracing every ``every``-th one into ``shapes`` (one decode for both)."""
    from observe.shapes import observed_shapes

    for k, grey in frames:
        if k % every == 0:
            shapes[k] = observed_shapes(grey, scene, pixel_map, f"{where} frame {k}")
        yield k, grey


def _write(
    args: argparse.Namespace,
    times: np.ndarray,
    xy_um: np.ndarray,
    frames: list[int],
    quality: np.ndarray,
    shapes: dict[int, dict[str, np.ndarray]],
) -> None:
    """The track CSV and (staged as one folder) the traced shapes."""

    from headless.output.staging import staged_dir

    lines = ["time_s,x_um,y_um,frame,quality"]
    for t, (x, y), k, q in zip(times, xy_um, frames, quality):
        lines.append(f"{t:.9g},{x:.6f},{y:.6f},{k},{q:.4f}")
    text = "\n".join(lines) + "\n"
    if shapes:
        out = Path(args.out)
        folder = Path(args.shapes_dir) if args.shapes_dir else out.with_name(out.stem + "-shapes")
        with staged_dir(folder, owner="track-shapes", option="--shapes-dir") as tmp:
            for k, per in shapes.items():
                (tmp / f"frame-{k:05d}.csv").write_text(shapes_csv(per))
            _atomic_csv(args.out, text)
    else:
        _atomic_csv(args.out, text)


def _atomic_csv(path: str, text: str) -> None:
    from sim_core.files import atomic_write_text

    try:
        atomic_write_text(path, text)
    except OSError as err:
        raise InputError(path, "--out", f"cannot write the track: {err.strerror}") from None


def shapes_csv(shapes: dict[str, np.ndarray]) -> str:
    """Observed shapes as the CSV ``fit --observed`` reads: ``robot,x_um,y_um`` in polyline order."""
    lines = ["robot,x_um,y_um"]
    for name, pts in shapes.items():
        lines.extend(f"{name},{x:.6f},{y:.6f}" for x, y in np.asarray(pts, dtype=np.float64))
    return "\n".join(lines) + "\n"
