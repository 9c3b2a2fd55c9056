"""``python main.py compare VIDEO --scene SCENE.json --out DIR``: prediction against observation.

Replays the scene's pushes in step with the video's time
(:mod:`observe.compare`), traces the robots in every frame and writes into
DIR (staged, moved in when complete): compare.mp4 and compare.gif (frames
with the predicted chain, stress path and roles drawn on top, and the traced
centreline), at-<t>s.png for the chosen times, distance.csv, distance.png and
compare.json.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from headless.cli.skeleton import begin, describe
from sim_core import InputError, add_number

if TYPE_CHECKING:
    import pygame

    from draw.view import View
    from observe.compare import Step
    from observe.pixels import PixelMap
    from observe.video import Video
    from sim_core.model import SceneResult

from headless.cli.options import add_scale_arguments, parse_xy

EPILOG = """\
time: frame k is at k / fps s (fps from --fps or the video); the model's step n at
  --start-s + n * dt_s. Each frame is compared with the last model state at or
  before its time (the initial state before --start-s, the final one after the end).
  The video must last until the model's last step. --trace-every K measures
  every K-th frame (and the last) only; the video still shows every frame.

distance (per frame, sim_core/studies/metrics.py): the symmetric mean closest-point distance
  and the Hausdorff distance between the predicted chain and the centreline traced
  in the frame, in um and as % of the robot's length; several robots combined
  (length-weighted mean, max of the maxima).

files: compare.mp4, compare.gif, at-<t>s.png, distance.csv
  (frame,time_s,step,mean_um,max_um,mean_pct,max_pct), distance.png, compare.json
exit status: 0 written, 2 bad input (one-line error; DIR left as it was)
"""

GIF_FRAMES = 80
GIF_WIDTH_PX = 400


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The compare command's options."""
    describe(parser, EPILOG)
    parser.add_argument("video", metavar="VIDEO", help="MP4/AVI, TIFF stack or folder of numbered images")
    parser.add_argument(
        "--scene", required=True, metavar="SCENE.json", help="robots and pushes seen in the video"
    )
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder (created if missing)")
    add_scale_arguments(parser)
    add_number(parser, "--fps", help="frames per second (default: the video's own)")
    add_number(parser, "--start-s", default=0.0, metavar="T", help="video time of the model's start")
    parser.add_argument("--at", metavar="T1,T2,...", help="times (s) for PNGs (default: first, middle, last)")
    add_number(
        parser,
        "--trace-every",
        default=1,
        metavar="K",
        help="trace and measure every K-th frame only (default 1: all; tracing is the slow part)",
    )
    parser.add_argument("--engine", default="auto", help="relaxation engine (default auto)")


def parse_times(text: str | None, duration_s: float) -> list[float]:
    """``--at`` as times in s within the video, or first/middle/last."""
    if text is None:
        return [0.0, duration_s / 2, duration_s]
    out = []
    for part in text.split(","):
        try:
            t = float(part)
        except ValueError:
            raise InputError(
                "command line", "--at", f"expected times in s like 0.5,1.0, got {part!r}"
            ) from None
        if not (math.isfinite(t) and 0 <= t <= duration_s + 1e-9):
            raise InputError(
                "command line", "--at", f"expected times within the video, 0..{duration_s:g} s, got {t!r}"
            )
        out.append(t)
    return out


def run(args: argparse.Namespace) -> int:
    """Compare and write the files; return the exit status."""
    from headless.cli.headless_env import init_headless_display
    from headless.output.staging import staged_dir
    from observe.compare import check_long_enough, timeline
    from observe.pixels import PixelMap
    from observe.scale import resolve_um_per_px, scene_pixel_map
    from observe.video import frame_rate, open_video
    from sim_core.files import load_scene, resolve_scene_path
    from sim_core.model import run_scene

    begin(args, sdl=True, engine=True)
    args.scene = str(resolve_scene_path(args.scene, "--scene"))  # a shipped scene by name
    scene = load_scene(args.scene, args.max_input_mb)
    video = open_video(args.video, args.max_input_mb)
    s, source = resolve_um_per_px(args.video, args.um_per_px, video.um_per_px, video.scale_source, scene)
    fps = frame_rate(video, args.fps)
    rows = video.shape[0]
    pixel_map = scene_pixel_map(scene, s, rows)
    if args.origin_um:
        pixel_map = PixelMap(s, rows, parse_xy(args.origin_um, "--origin-um"))
    at = parse_times(args.at, (video.n_frames - 1) / fps)
    from sim_core.studies import COMPARE_FRAME_COST, check_cost, video_cost

    cost = video_cost(video.n_frames, scene, files=5 + len(at), frame_cost=COMPARE_FRAME_COST)
    check_cost(cost, args.video, args.max_work)
    result = run_scene(scene, keep_frames=True, engine=args.engine)
    steps = timeline(result)
    dt = scene.params.dt_s
    check_long_enough(args.video, video.n_frames, fps, args.start_s, steps, dt)
    init_headless_display()
    with staged_dir(Path(args.out), owner="compare") as tmp:
        rows_out, files = write_all(
            tmp, video, fps, pixel_map, result, steps, at, args.start_s, args.trace_every
        )
        summary = _summary(args, rows_out, s, source, fps, video.n_frames, len(steps) - 1, dt, files)
        (tmp / "compare.json").write_text(json.dumps(summary, indent=2) + "\n")
    means = [r["mean_um"] for r in rows_out]
    print(
        f"{args.video}: {video.n_frames} frames at {fps:g} fps, {s:g} um/px ({source}); "
        f"model {len(steps) - 1} steps of {dt:g} s"
    )
    print(
        f"shape distance, mean over frames: {float(np.mean(means)):.4g} um "
        f"({float(np.mean([r['mean_pct'] for r in rows_out])):.3g} % of the robot length); "
        f"worst Hausdorff {max(r['max_um'] for r in rows_out):.4g} um"
    )
    print(f"wrote {args.out}: {', '.join([*files, 'compare.json'])}")
    return 0


def write_all(
    tmp: Path,
    video: Video,
    fps: float,
    pixel_map: PixelMap,
    result: SceneResult,
    steps: list[Step],
    at: list[float],
    start_s: float,
    trace_every: int = 1,
) -> tuple[list[dict[str, Any]], list[str]]:
    """Go through the video once: trace, measure, draw, encode. Returns the distance rows and file names."""
    from headless.reports.compare_video import Mp4Writer, image_view, zoom_for
    from headless.reports.frames import write_gif
    from headless.reports.snapshots import save_png

    rows_px, cols_px = video.shape
    zoom = zoom_for(cols_px)
    frame = _FrameDrawer(
        video, pixel_map, result, steps, start_s, image_view(pixel_map, cols_px, rows_px, zoom)
    )
    at_frames = {min(video.n_frames - 1, round(t * fps)): t for t in at}
    stride = max(1, -(-video.n_frames // GIF_FRAMES))
    gif: list[pygame.Surface] = []
    rows: list[dict[str, Any]] = []
    files = ["compare.mp4", "compare.gif"]
    mp4 = Mp4Writer(tmp / "compare.mp4", frame.view.size_px, fps)
    try:
        for k, grey in video.frames():
            measured = k % trace_every == 0 or k == video.n_frames - 1
            surface, row = frame.draw(k, k / fps, grey, zoom, measured)
            if row is not None:
                rows.append(row)
            mp4.add(surface)
            if k % stride == 0 or k == video.n_frames - 1:
                gif.append(_gif_frame(surface))
            if k in at_frames:
                name = f"at-{at_frames[k]:g}s.png"
                save_png(tmp / name, surface)
                files.append(name)
    except BaseException:
        mp4.abandon()
        raise
    mp4.close()
    write_gif(tmp / "compare.gif", gif, stride / fps)
    (tmp / "distance.csv").write_text(_distance_csv(rows))
    _plot(tmp / "distance.png", rows)
    return rows, [*files, "distance.csv", "distance.png"]


class _FrameDrawer:
    """One video frame with the model state of its time drawn over it (and, when measured,
    the traced centreline and the distance between them)."""

    def __init__(
        self,
        video: Video,
        pixel_map: PixelMap,
        result: SceneResult,
        steps: list[Step],
        start_s: float,
        view: View,
    ) -> None:
        from headless.reports.snapshots import stress_paths

        self.video, self.pixel_map, self.result, self.steps = video, pixel_map, result, steps
        self.start_s, self.view = start_s, view
        self.paths = [stress_paths(result, k) for k in range(len(result.pushes))]

    def draw(
        self, k: int, t: float, grey: np.ndarray, zoom: int, measured: bool
    ) -> tuple[pygame.Surface, dict[str, Any] | None]:
        """Frame ``k`` at ``t`` s drawn; its distance row when ``measured``, else None."""
        from headless.reports.compare_video import draw_overlay, frame_surface
        from observe.compare import frame_distance, step_at
        from observe.shapes import observed_shapes
        from sim_core.model import classify

        result, scene = self.result, self.result.scene
        n = step_at(t, self.start_s, scene.params.dt_s, len(self.steps))
        step = self.steps[n]
        row = None
        observed: dict[str, np.ndarray] = {}
        title = f"t = {t:.2f} s   model step {n}   not traced"
        if measured:
            observed = observed_shapes(grey, scene, self.pixel_map, f"{self.video.path} frame {k}")
            total, _ = frame_distance(result, step.positions, observed)
            row = {"frame": k, "time_s": t, "step": n, **total.to_dict()}
            title = (
                f"t = {t:.2f} s   model step {n}   "
                f"mean distance {total.mean_um:.3g} um ({total.mean_pct:.2g} %)"
            )
        roles = None
        if step.push >= 0:
            push = result.pushes[step.push]
            roles, _ = classify(result.state, push.start, step.positions, push.stress, scene.params.threshold)
        surface = frame_surface(grey, self.view, zoom)
        path = self.paths[step.push] if step.push >= 0 else []
        draw_overlay(surface, self.view, result.state.robots, step.positions, roles, path, observed, title)
        return surface, row


def _gif_frame(surface: pygame.Surface) -> pygame.Surface:
    """The frame at most GIF_WIDTH_PX wide (the GIF is a preview; the MP4 has full size)."""
    import pygame

    w, h = surface.get_size()
    if w <= GIF_WIDTH_PX:
        return surface.copy()
    return pygame.transform.smoothscale(surface, (GIF_WIDTH_PX, round(h * GIF_WIDTH_PX / w)))


def _distance_csv(rows: list[dict[str, Any]]) -> str:
    lines = ["frame,time_s,step,mean_um,max_um,mean_pct,max_pct"]
    for r in rows:
        lines.append(
            f"{r['frame']},{r['time_s']:.9g},{r['step']},{r['mean_um']:.6g},{r['max_um']:.6g},"
            f"{r['mean_pct']:.6g},{r['max_pct']:.6g}"
        )
    return "\n".join(lines) + "\n"


def _plot(path: Path, rows: list[dict[str, Any]]) -> None:
    from headless.reports.distance_figure import distance_figure
    from headless.reports.figure import save_figure

    save_figure(distance_figure(rows), path.with_suffix(""), formats=("png",))


def _summary(
    args: argparse.Namespace,
    rows: list[dict[str, Any]],
    s: float,
    source: str,
    fps: float,
    n_frames: int,
    n_steps: int,
    dt: float,
    files: list[str],
) -> dict[str, Any]:
    means = np.array([r["mean_um"] for r in rows])
    worst = max(rows, key=lambda r: r["max_um"])
    return {
        "video": str(args.video),
        "scene": str(args.scene),
        "um_per_px": s,
        "scale_from": source,
        "fps": fps,
        "frames": n_frames,
        "start_s": args.start_s,
        "model_steps": n_steps,
        "dt_s": dt,
        "robot_length_um": rows[0]["robot_length_um"],
        "mean_distance_um": float(means.mean()),
        "mean_distance_pct": float(np.mean([r["mean_pct"] for r in rows])),
        "final_mean_distance_um": rows[-1]["mean_um"],
        "worst_hausdorff_um": worst["max_um"],
        "worst_hausdorff_at_s": worst["time_s"],
        "files": [*files, "compare.json"],
    }
