"""Microscopy commands on generated data: trace, track and the compare video, timed.

Run from the project folder: ``python bench/bench_observe.py [--frames N] [--before DIR]``.
Targets (issues 13 and 22): ``trace`` of a 2048 x 2048 16-bit image < 1 s (in process, and
the ``trace`` command as a whole process); ``track``
over 1,000 frames of 512 x 512 < 10 s (decoding the MP4 included); compare's
video written at >= 100 frames per second (drawing and encoding; the per-frame
tracing that compare also does is timed on its own line). Issue 22: the whole
``compare`` command, a fresh process from start to exit (imports, the model run,
decoding, following the robot, drawing, encoding, every file), at >= 30 frames
per second on 640 x 480 frames of one robot; ``--before DIR`` times the same
command of another checkout (say the main branch) on the same video.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from machine import describe

from observe import synth
from observe.images import to_grey
from observe.trace import find_filaments
from observe.track import track_point
from observe.video import open_video


def best_of(n: int, fn: Callable[[], object]) -> float:
    """Fastest of ``n`` runs, s (the least disturbed by the other work on a shared machine)."""
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def cpu_of_best(n: int, fn: Callable[[], object]) -> tuple[float, float]:
    """Fastest of ``n`` runs: (wall s, CPU s of this process and its finished children). CPU
    seconds move much less than the wall clock with the load of a shared machine."""
    best = (float("inf"), float("inf"))
    for _ in range(n):
        c0, t0 = cpu_s(), time.perf_counter()
        fn()
        best = min(best, (time.perf_counter() - t0, cpu_s() - c0), key=lambda wc: wc[1])
    return best


def bench_trace() -> tuple[float, float]:
    shape = (2048, 2048)
    truth = synth.arc((1024.0, 1700.0), 800.0, 20.0, 160.0)
    img = synth.render(shape, [truth], synth.Look(bits=16, debris=30, scale_bar_um=100), 0.25, 1)
    grey, _ = to_grey(img, "bench")
    found = find_filaments(grey)
    assert len(found.filaments) == 1
    from sim_core.studies import shape_distance

    assert shape_distance(found.filaments[0].centreline_px, truth, 1.0).mean_um < 0.5
    return cpu_of_best(3, lambda: find_filaments(grey))


def bench_trace_process() -> tuple[float, float]:
    """``main.py trace`` of a 2048 x 2048 16-bit TIFF (faint vignetted filament, debris, a 100 um
    bar) as a whole process, start-up and imports included: fastest of 3, s."""
    import os
    import subprocess
    import sys

    root = Path(__file__).resolve().parent.parent
    truth = synth.arc((1024.0, 1700.0), 800.0, 20.0, 160.0)
    look = synth.Look(bits=16, debris=30, scale_bar_um=100, vignette=0.7, contrast=0.08)
    with tempfile.TemporaryDirectory() as tmp:
        tif = Path(tmp) / "big.tif"
        synth.write_tiff(tif, synth.render((2048, 2048), [truth], look, 0.25, 1), 0.25)
        argv = [sys.executable, "main.py", "trace", str(tif), "--out", str(Path(tmp) / "s.json")]
        env = {**os.environ, "SDL_VIDEODRIVER": "dummy", "SDL_AUDIODRIVER": "dummy"}

        def run() -> None:
            done = subprocess.run(argv, cwd=root, env=env, capture_output=True, text=True)
            assert done.returncode == 0 and "1 robot(s)" in done.stdout, done.stderr

        return cpu_of_best(3, run)


def make_video(path: Path, n: int) -> np.ndarray:
    """A 512 x 512 video whose filament end moves 0.3 px per frame (shifted copies, fresh noise)."""
    import imageio_ffmpeg

    rows = cols = 512
    line = np.array([[100.0, 256.0], [300.0, 256.0]])
    base = synth.render((rows, cols), [line], synth.Look(debris=10, read_noise=0), 0.5, 0).astype(np.float64)
    rng = np.random.default_rng(0)
    w = imageio_ffmpeg.write_frames(str(path), (cols, rows), fps=30, pix_fmt_in="gray", macro_block_size=2)
    w.send(None)
    ends = []
    for k in range(n):
        dx, dy = 60 * np.sin(k / 200), 40 * np.sin(k / 130)
        shifted = np.roll(base, (round(dy), round(dx)), axis=(0, 1))
        frame = np.clip(shifted + rng.normal(0, 3, shifted.shape), 0, 255).astype(np.uint8)
        w.send(np.ascontiguousarray(frame))
        ends.append((300 + round(dx), 256 + round(dy)))
    w.close()
    return np.asarray(ends, dtype=np.float64)


def bench_track(n: int) -> tuple[float, float, float]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "v.mp4"
        ends = make_video(path, n)
        video = open_video(path)
        t0 = time.perf_counter()
        for _ in video.frames():
            pass
        decode = time.perf_counter() - t0
        t0 = time.perf_counter()
        result = track_point(video.frames(), tuple(ends[0]), end=True)
        total = time.perf_counter() - t0
        assert result.lost_at is None, result.lost_at
        rms = float(np.sqrt(((result.xy_px - ends) ** 2).sum(axis=1).mean()))
        return total, decode, rms


def cpu_s() -> float:
    """CPU time of this process and its finished children (ffmpeg), s."""
    import resource

    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def bench_compare_video(n: int) -> tuple[float, float, float]:
    """Frames per second of compare's drawing + MP4 encoding (wall clock, and per CPU second
    of this process and ffmpeg, which does not depend on what else the machine runs), and
    frames per second of its per-frame tracing."""
    from headless.cli.headless_env import init_headless_display

    init_headless_display()
    from headless.reports.compare_video import Mp4Writer, draw_overlay, frame_surface, image_view, zoom_for
    from observe.pixels import PixelMap
    from sim_core.model import RobotSlice

    rows, cols = 512, 512
    pm = PixelMap(0.5, rows)
    line = np.array([[100.0, 256.0], [300.0, 256.0]])
    grey, _ = to_grey(synth.render((rows, cols), [line], synth.Look(), 0.5, 0), "bench")
    pts = pm.to_um(synth.dense(line, 10.0))
    robots = [RobotSlice("robot", 0, len(pts))]
    roles = np.zeros(len(pts), dtype=np.int64)
    zoom = zoom_for(cols)
    view = image_view(pm, cols, rows, zoom)
    with tempfile.TemporaryDirectory() as tmp:
        mp4 = Mp4Writer(Path(tmp) / "c.mp4", view.size_px, 30)
        c0 = cpu_s()
        t0 = time.perf_counter()
        for k in range(n):
            surface = frame_surface(grey, view, zoom)
            draw_overlay(surface, view, robots, pts, roles, [pts[-3:]], {"robot": pts}, f"frame {k}")
            mp4.add(surface)
        mp4.close()
        draw_fps = n / (time.perf_counter() - t0)
        cpu_fps = n / (cpu_s() - c0)
    m = max(5, n // 10)
    t0 = time.perf_counter()
    for _ in range(m):
        find_filaments(grey)
    trace_fps = m / (time.perf_counter() - t0)
    return draw_fps, cpu_fps, trace_fps


def compare_inputs(tmp: Path, n: int) -> tuple[Path, Path]:
    """A 640 x 480 MP4 at 30 fps of ``n`` frames filming one 160 um robot pushed 30 um (the model's
    own states; the push ends within the video), and its scene file."""
    from observe.pixels import PixelMap
    from sim_core.files import load_scene, save_scene, scene_from_dict
    from sim_core.model import run_scene

    s, rows, cols, fps = 0.5, 480, 640, 30.0
    data = {
        "format": "mfcr-scene",
        "version": 1,
        "name": "bench",
        "robots": [{"name": "robot", "polyline_um": [[40, 120], [200, 120]]}],
        "pushes": [{"stress": [{"index": 32, "path_um": [[200, 150]]}]}],
        "image": {"path": "v.mp4", "um_per_px": s, "origin_um": [0, 0], "size_px": [cols, rows]},
    }
    scene_path = tmp / "scene.json"
    save_scene(scene_from_dict(data, str(scene_path)), scene_path)
    scene = load_scene(scene_path)
    result = run_scene(scene, keep_frames=True)
    assert result.pushes[0].frames is not None
    states = [result.initial, *result.pushes[0].frames]
    m = PixelMap(s, rows)
    lines = [[m.to_px(states[min(len(states) - 1, int(k / fps / scene.params.dt_s))])] for k in range(n)]
    frames = synth.render_video((rows, cols), lines, synth.Look(scale_bar_um=50), s)
    synth.write_mp4(tmp / "v.mp4", frames, fps)
    return tmp / "v.mp4", scene_path


def bench_compare_command(n: int, roots: list[Path]) -> list[tuple[float, float]]:
    """Wall-clock frames per second of the whole ``compare`` command (a fresh process) in each
    checkout of ``roots`` on one video, and its CPU seconds (process and children)."""
    import os
    import resource
    import subprocess
    import sys

    out = []
    with tempfile.TemporaryDirectory() as tmp:
        video, scene = compare_inputs(Path(tmp), n)
        for k, root in enumerate(roots):
            # --max-work: the before checkout priced a compare frame at 0.5 s and refuses 300 of them.
            cmd = [
                sys.executable,
                "main.py",
                "--max-work",
                "1e12",
                "compare",
                str(video),
                "--scene",
                str(scene),
            ]
            cmd += ["--out", str(Path(tmp) / f"out{k}")]
            env = dict(os.environ, SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy")
            before = resource.getrusage(resource.RUSAGE_CHILDREN)
            t0 = time.perf_counter()
            done = subprocess.run(cmd, cwd=root, env=env, capture_output=True, text=True, check=False)
            if done.returncode != 0:
                raise SystemExit(f"compare failed in {root}: {done.stderr.strip()}")
            wall = time.perf_counter() - t0
            after = resource.getrusage(resource.RUSAGE_CHILDREN)
            cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
            out.append((n / wall, cpu))
            print(f"  load average after the run in {root}: {os.getloadavg()[0]:.1f}")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--frames", type=int, default=1000, help="frames for track (default 1000)")
    parser.add_argument("--compare-frames", type=int, default=300, help="frames for compare (default 300)")
    parser.add_argument("--before", type=Path, help="another checkout to time compare in (e.g. main)")
    parser.add_argument("--only-compare", action="store_true", help="time the compare command only")
    parser.add_argument("--trace-only", action="store_true", help="only the two trace lines")
    args = parser.parse_args()
    print(describe())
    import os

    print(f"load average before: {os.getloadavg()[0]:.1f} (1 min)")
    roots = [Path(__file__).resolve().parents[1], *([args.before] if args.before else [])]
    rates = [] if args.trace_only else bench_compare_command(args.compare_frames, roots)
    for root, (fps, cpu) in zip(roots, rates):
        print(
            f"compare command, {args.compare_frames} frames of 640 x 480 MP4, one robot, end to end "
            f"({root}): {fps:.1f} frames/s wall clock, {cpu:.1f} CPU s (target >= 30 frames/s)"
        )
    if args.only_compare:
        return
    t, c = bench_trace()
    print(
        f"trace, 2048 x 2048 16-bit, one filament + 30 debris + scale bar: {t:.3f} s in process, "
        f"{c:.3f} CPU s"
    )
    t, c = bench_trace_process()
    print(
        f"trace command, 2048 x 2048 16-bit TIFF, faint, vignette 0.7: {t:.3f} s whole process, "
        f"{c:.3f} CPU s (< 1 s)"
    )
    if args.trace_only:
        return
    total, decode, rms = bench_track(args.frames)
    print(
        f"track, {args.frames} frames of 512 x 512 MP4: {total:.2f} s (target < 10 s; decoding alone "
        f"{decode:.2f} s); end error {rms:.2f} px RMS"
    )
    draw_fps, cpu_fps, trace_fps = bench_compare_video(200)
    print(
        f"compare video, 512 x 512 frames, overlay drawn + H.264: {draw_fps:.0f} frames/s wall clock, "
        f"{cpu_fps:.0f} frames per CPU second (target >= 100); "
        f"tracing each 512 x 512 frame: {trace_fps:.0f} frames/s"
    )


if __name__ == "__main__":
    main()
