"""``python main.py compare VIDEO --scene SCENE.json --out DIR``: prediction against observation.

Replays the scene's pushes in step with the video's time
(:mod:`observe.compare`), follows the robots from frame to frame
(:mod:`observe.follow`: each frame's centreline starts from the previous one;
a frame is traced from scratch only where that fails) and writes into DIR
(staged, moved in when complete): compare.mp4 (frames with the predicted
chain, stress path and roles drawn on top, and the traced centreline),
at-<t>s.png for the chosen times, distance.csv, distance.png and
compare.json; compare.gif with ``--gif``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import threading
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from headless.cli.skeleton import begin, describe
from sim_core import InputError, add_number

if TYPE_CHECKING:
    import pygame

    from draw.view import View
    from headless.reports.compare_video import HudLayout
    from observe.compare import Coverage, Step
    from observe.pixels import PixelMap
    from observe.video import Video
    from sim_core.model import Scene, SceneResult

from headless.cli.options import add_scale_arguments, parse_xy

EPILOG = """\
time: each frame at its own time (an MP4/AVI's timestamps, a folder's file numbers
  over --fps, a TIFF stack's k / fps; --fps overrides the file's); the model's step n
  at --start-s + n * dt_s. Each frame is compared with the last model state at or
  before its time (the initial state before --start-s, the final one after the end).
  A video that ends before the pushes is compared over the time both cover, and the
  output says so. --trace-every K measures every K-th frame (and the last) only;
  the video still shows every frame.

distance (per frame, sim_core/studies/metrics.py): the symmetric mean closest-point distance
  and the Hausdorff distance between the predicted chain and the centreline traced
  in the frame, in um and as % of the robot's length; several robots combined
  (length-weighted mean, max of the maxima).

files: compare.mp4, at-<t>s.png, distance.csv
  (frame,time_s,step,mean_um,max_um,mean_pct,max_pct), distance.png, compare.json;
  with --gif also compare.gif (a smaller preview)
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
    parser.add_argument("--gif", action="store_true", help="also write compare.gif (a preview; slower)")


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


@dataclass
class _Inputs:
    """What the comparison works on, checked before anything is written."""

    scene: Scene
    video: Video
    um_per_px: float
    scale_from: str
    fps: float
    times: np.ndarray
    pixel_map: PixelMap
    at: list[float]
    result: SceneResult
    steps: list[Step]
    coverage: Coverage


def _inputs(args: argparse.Namespace) -> _Inputs:
    """Load, check and run everything the comparison needs; :class:`InputError` if unusable."""
    from observe.compare import coverage, timeline
    from observe.pixels import PixelMap
    from observe.scale import resolve_um_per_px, scene_pixel_map
    from observe.video import frame_rate, gap_warning, open_video, video_times
    from sim_core.files import load_scene, resolve_scene_path
    from sim_core.model import run_scene
    from sim_core.studies import COMPARE_FRAME_COST, check_cost, choose_engine, estimated_visits, video_cost

    args.scene = str(resolve_scene_path(args.scene, "--scene"))  # a shipped scene by name
    scene = load_scene(args.scene, args.max_input_mb)
    video = open_video(args.video, args.max_input_mb)
    s, source = resolve_um_per_px(args.video, args.um_per_px, video.um_per_px, video.scale_source, scene)
    times = video_times(video, args.fps)
    own = args.fps is None and video.pts_s is not None
    usual = float(np.median(np.diff(times))) if len(times) > 1 else 0.0
    fps = (video.fps or (1.0 / usual if usual > 0 else 1.0)) if own else frame_rate(video, args.fps)
    pixel_map = scene_pixel_map(scene, s, video.shape[0])
    if args.origin_um:
        pixel_map = PixelMap(s, video.shape[0], parse_xy(args.origin_um, "--origin-um"))
    at = parse_times(args.at, float(times[-1]))
    files = 4 + len(at) + (1 if args.gif else 0)
    cost = video_cost(video.n_frames, scene, files=files, frame_cost=COMPARE_FRAME_COST)
    check_cost(cost, args.video, args.max_work)
    warning = gap_warning(video, times, args.fps)
    if warning:
        print(warning, file=sys.stderr)
    # A small run relaxes on the plain engine: compiling the kernel would cost more than it saves.
    result = run_scene(scene, keep_frames=True, engine=choose_engine(args.engine, estimated_visits(scene)))
    steps = timeline(result)
    cover = coverage(args.video, times, usual if own else 1.0 / fps, args.start_s, steps, scene.params.dt_s)
    return _Inputs(scene, video, s, source, fps, times, pixel_map, at, result, steps, cover)


def run(args: argparse.Namespace) -> int:
    """Compare and write the files; return the exit status."""
    from headless.cli.headless_env import init_headless_display
    from headless.output.staging import staged_dir

    begin(args, sdl=True, engine=True)
    got = _inputs(args)
    init_headless_display()
    with staged_dir(Path(args.out), owner="compare") as tmp:
        rows_out, files, extra = write_all(tmp, got, args.start_s, args.trace_every, args.gif)
        summary = _summary(args, got, rows_out, files)
        summary.update(extra)
        (tmp / "compare.json").write_text(json.dumps(summary, indent=2) + "\n")
    means = [r["mean_um"] for r in rows_out]
    dt = got.scene.params.dt_s
    print(
        f"{args.video}: {got.video.n_frames} frames at {got.fps:g} fps, {got.um_per_px:g} um/px "
        f"({got.scale_from}); model {len(got.steps) - 1} steps of {dt:g} s; {got.coverage.sentence()}"
    )
    print(
        f"shape distance, mean over frames: {float(np.mean(means)):.4g} um "
        f"({float(np.mean([r['mean_pct'] for r in rows_out])):.3g} % of the robot length); "
        f"worst Hausdorff {max(r['max_um'] for r in rows_out):.4g} um; "
        f"{extra['frames_followed']} frames followed, {extra['frames_retraced']} traced from scratch"
    )
    print(f"wrote {args.out}: {', '.join([*files, 'compare.json'])}")
    return 0


def _at_frames(times: np.ndarray, at: list[float]) -> dict[int, float]:
    """Frame index for each ``--at`` time: the last frame at or before it."""
    return {max(0, int(np.searchsorted(times, t + 1e-9, side="right")) - 1): t for t in at}


def write_all(
    tmp: Path, got: _Inputs, start_s: float, trace_every: int = 1, gif_wanted: bool = False
) -> tuple[list[dict[str, Any]], list[str], dict[str, Any]]:
    """Go through the video once: follow, measure, draw, encode. Returns the distance rows,
    the file names and what the summary adds (the HUD's boxes, frames followed and traced)."""
    from headless.reports.compare_video import Mp4Writer, image_view, zoom_for
    from headless.reports.snapshots import save_png

    video = got.video
    rows_px, cols_px = video.shape
    zoom = zoom_for(cols_px)
    frame = _FrameDrawer(got, start_s, image_view(got.pixel_map, cols_px, rows_px, zoom), zoom)
    at_frames = _at_frames(got.times, got.at)
    stride = max(1, -(-video.n_frames // GIF_FRAMES))
    gif: list[pygame.Surface] = []
    rows: list[dict[str, Any]] = []
    files = ["compare.mp4"] + (["compare.gif"] if gif_wanted else [])
    mp4 = Mp4Writer(tmp / "compare.mp4", frame.view.size_px, got.fps)
    figure_modules: threading.Thread | None = None
    try:
        for k, grey in video.frames():
            measured = k % trace_every == 0 or k == video.n_frames - 1
            surface, row = frame.draw(k, float(got.times[k]), grey, measured)
            if figure_modules is None:  # after the first frame, whose trace has made its own imports
                figure_modules = _import_figure_modules_meanwhile()
            if row is not None:
                rows.append(row)
            mp4.add(surface)
            if gif_wanted and (k % stride == 0 or k == video.n_frames - 1):
                gif.append(_gif_frame(surface))
            if k in at_frames:
                name = f"at-{at_frames[k]:g}s.png"
                save_png(tmp / name, surface)
                files.append(name)
    except BaseException:
        mp4.abandon()
        raise
    mp4.close()
    if gif_wanted:
        from headless.reports.frames import write_gif

        write_gif(tmp / "compare.gif", gif, stride / got.fps)
    (tmp / "distance.csv").write_text(_distance_csv(rows))
    if figure_modules is not None:
        figure_modules.join()
    _plot(tmp / "distance.png", rows)
    return rows, [*files, "distance.csv", "distance.png"], frame.summary()


class _FrameDrawer:
    """One video frame with the model state of its time drawn over it (and, when measured,
    the followed centreline and the distance between them); the HUD placed on the first frame."""

    def __init__(self, got: _Inputs, start_s: float, view: View, zoom: int) -> None:
        from headless.reports.snapshots import stress_paths
        from observe.follow import ShapeFollower

        self.got, self.start_s, self.view, self.zoom = got, start_s, view, zoom
        self.paths = [stress_paths(got.result, k) for k in range(len(got.result.pushes))]
        self.follower = ShapeFollower(got.scene, got.pixel_map, got.video.path)
        self.layout: HudLayout | None = None

    def draw(
        self, k: int, t: float, grey: np.ndarray, measured: bool
    ) -> tuple[pygame.Surface, dict[str, Any] | None]:
        """Frame ``k`` at ``t`` s drawn; its distance row when ``measured``, else None."""
        from headless.reports.compare_video import draw_overlay, frame_surface
        from observe.compare import frame_distance, step_at
        from sim_core.model import classify

        result, scene = self.got.result, self.got.result.scene
        n = step_at(t, self.start_s, scene.params.dt_s, len(self.got.steps))
        step = self.got.steps[n]
        row = None
        observed: dict[str, np.ndarray] = {}
        title = f"t = {t:.2f} s   model step {n}   not traced"
        if measured:
            observed = self.follower.shapes(grey, k)
            total, _ = frame_distance(result, step.positions, observed)
            row = {"frame": k, "time_s": t, "step": n, **total.to_dict()}
            title = (
                f"t = {t:.2f} s   step {n}   mean {total.mean_um:.3g} \u00b5m   "
                f"Hausdorff {total.max_um:.3g} \u00b5m"
            )
        if self.layout is None:
            self.layout = self._place(grey, observed)
        roles = None
        if step.push >= 0:
            push = result.pushes[step.push]
            roles, _ = classify(result.state, push.start, step.positions, push.stress, scene.params.threshold)
        surface = frame_surface(grey, self.view, self.zoom)
        path = self.paths[step.push] if step.push >= 0 else []
        draw_overlay(
            surface, self.view, result.state.robots, step.positions, roles, path, observed, title, self.layout
        )
        return surface, row

    def _place(self, grey: np.ndarray, observed: dict[str, np.ndarray]) -> HudLayout:
        """The HUD's corners, once: clear of the burned-in overlays and of the robot (every
        predicted state, at most 400 of them, and the first frame's traced centreline)."""
        from headless.reports.compare_video import burned_in_boxes, hud_layout

        steps = self.got.steps
        picked = [*steps[:: max(1, len(steps) // 400)], steps[-1]]
        pts = [self.view.to_px(st.positions) for st in picked]
        pts += [self.view.to_px(line) for line in observed.values()]
        longest = f"t = {float(self.got.times[-1]):.2f} s   step {len(steps)}   mean 00.00 \u00b5m   "
        longest += "Hausdorff 000.0 \u00b5m"
        return hud_layout(
            self.view.size_px, burned_in_boxes(grey, self.zoom), np.vstack(pts).astype(float), longest
        )

    def summary(self) -> dict[str, Any]:
        """The HUD's boxes (surface px: left, top, right, bottom) and how the frames were measured."""
        layout = self.layout
        return {
            "hud_zoom": self.zoom,
            "title_box_px": list(layout.title) if layout else None,
            "legend_box_px": list(layout.legend) if layout else None,
            "frames_followed": self.follower.followed,
            "frames_retraced": self.follower.retraced,
        }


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


def _import_figure_modules_meanwhile() -> threading.Thread:
    """distance.png's modules (matplotlib: about a second of imports) loaded on a thread while the
    frames go through: the main thread waits on ffmpeg's pipes (decoding, encoding) often enough
    to leave it the time, so the imports come off the end of the command. A failed import is
    left to the main thread, which makes the same import and reports it."""

    def load() -> None:
        try:
            import matplotlib.backends.backend_agg  # noqa: F401

            import headless.reports.distance_figure  # noqa: F401
        except Exception:
            pass  # the main thread's own import says what went wrong

    thread = threading.Thread(target=load, name="figure imports", daemon=True)
    thread.start()
    return thread


def _plot(path: Path, rows: list[dict[str, Any]]) -> None:
    from headless.reports.distance_figure import distance_figure
    from headless.reports.figure import save_figure

    save_figure(distance_figure(rows), path.with_suffix(""), formats=("png",))


def _clock(video: Video, fps_arg: float | None) -> str:
    """Where the frames' times came from, for ``compare.json``."""
    if video.pts_s is not None and fps_arg is None:
        return "the video's own timestamps"
    return "file numbers / fps" if video.kind == "folder" else "frame index / fps"


def _summary(
    args: argparse.Namespace, got: _Inputs, rows: list[dict[str, Any]], files: list[str]
) -> dict[str, Any]:
    means = np.array([r["mean_um"] for r in rows])
    worst = max(rows, key=lambda r: r["max_um"])
    return {
        "video": str(args.video),
        "scene": str(args.scene),
        "um_per_px": got.um_per_px,
        "scale_from": got.scale_from,
        "fps": got.fps,
        "frame_times": _clock(got.video, args.fps),
        "frames": got.video.n_frames,
        "start_s": args.start_s,
        "model_steps": len(got.steps) - 1,
        "dt_s": got.scene.params.dt_s,
        **got.coverage.to_dict(),
        "compared": got.coverage.sentence(),
        "robot_length_um": rows[0]["robot_length_um"],
        "mean_distance_um": float(means.mean()),
        "mean_distance_pct": float(np.mean([r["mean_pct"] for r in rows])),
        "final_mean_distance_um": rows[-1]["mean_um"],
        "worst_hausdorff_um": worst["max_um"],
        "worst_hausdorff_at_s": worst["time_s"],
        "files": [*files, "compare.json"],
    }
