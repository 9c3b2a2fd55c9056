"""Frame time of the sandbox during a scripted drag, under the SDL dummy driver.

For straight robots of 3 mm, 10 mm and 50 mm at the 5 um rest length (601,
2,001 and 10,001 points) it opens the real sandbox, grabs the free end and
drags it with posted mouse events, one motion per frame, for a fixed number
of frames, and reports the median and 95th-percentile time of a whole frame
(events, engine steps, drawing, UI) plus the engine's share. Targets: median
< 16 ms at 600 points (issue 4); < 16 ms at 10,000 points once the compiled
kernel exists (issue 5).

    SDL_VIDEODRIVER=dummy python bench/bench_sandbox.py [--frames 120] [--steps-per-frame 1]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import pygame  # noqa: E402

from sandbox.app import AppOptions, SandboxApp  # noqa: E402

LENGTHS_UM = (3_000.0, 10_000.0, 50_000.0)


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> str:
    return (
        f"CPU: {cpu_model()} ({os.cpu_count()} logical cores); {platform.system()} {platform.release()}\n"
        f"Python {platform.python_version()}, numpy {np.__version__}, pygame-ce {pygame.version.ver}, "
        f"pygame_gui {metadata.version('pygame_gui')}"
    )


def scene_file(folder: Path, length_um: float) -> Path:
    path = folder / f"line-{int(length_um)}um.json"
    scene = {
        "format": "mfcr-scene",
        "version": 1,
        "name": f"line-{int(length_um)}um",
        "model": {"rest_length_um": 5.0},
        "robots": [{"name": "robot", "polyline_um": [[0, 0], [length_um, 0]], "pinned": [0]}],
    }
    path.write_text(json.dumps(scene))
    return path


def bench_one(path: Path, frames: int, steps_per_frame: int, engine: str, tmp: Path) -> dict[str, float]:
    app = SandboxApp(
        path,
        AppOptions(
            screenshots=tmp,
            save_path=tmp / "bench.session.json",
            state_file=tmp / "state.json",
            show_help=False,
            recover=False,
            engine=engine,
            steps_per_frame=steps_per_frame,
        ),
    )
    pygame.event.clear()
    app.frame()
    n = len(app.session.state.positions)
    x, y = app.view.to_px(app.session.state.positions[-1])
    pygame.event.post(pygame.event.Event(pygame.MOUSEBUTTONDOWN, pos=(round(x), round(y)), button=1))
    app.frame()
    times, engine_ms = [], []
    for k in range(frames):
        # Sweep the cursor up and back in a slow arc, as a user would.
        pos = (round(x - 2 * k), round(y - 3 * k))
        pygame.event.post(pygame.event.Event(pygame.MOUSEMOTION, pos=pos, rel=(-2, -3), buttons=(1, 0, 0)))
        t0 = time.perf_counter()
        app.frame()
        times.append((time.perf_counter() - t0) * 1000.0)
        engine_ms.append(app.play_state.engine_ms)
    assert app.session.running and app.session.push_steps() >= frames * steps_per_frame
    pygame.event.post(pygame.event.Event(pygame.MOUSEBUTTONUP, pos=pos, button=1))
    app.frame()
    return {
        "points": n,
        "median": statistics.median(times),
        "p95": float(np.percentile(times, 95)),
        "engine_median": statistics.median(engine_ms),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--steps-per-frame", type=int, default=1)
    parser.add_argument("--engine", default="auto")
    lengths = ",".join(str(int(v)) for v in LENGTHS_UM)
    parser.add_argument("--lengths", default=lengths, help="robot lengths, um, comma-separated")
    args = parser.parse_args()
    print("command:", " ".join([Path(sys.executable).name, *sys.argv]))
    print(machine())
    try:
        from sim_core import model as kernel

        print("compiled kernel:", kernel.compile_status())
    except ImportError:
        print("compiled kernel: not present (plain engine)")
    print(f"engine {args.engine}, {args.steps_per_frame} time step(s)/frame, {args.frames} frames of drag")
    print(f"{'points':>7} {'median ms':>10} {'p95 ms':>8} {'engine median ms':>17}  target")
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for length in (float(v) for v in args.lengths.split(",")):
            r = bench_one(scene_file(tmp, length), args.frames, args.steps_per_frame, args.engine, tmp)
            verdict = "median < 16 ms: " + ("yes" if r["median"] < 16 else "NO")
            row = f"{r['points']:>7} {r['median']:>10.2f} {r['p95']:>8.2f} {r['engine_median']:>17.2f}"
            print(f"{row}  {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
