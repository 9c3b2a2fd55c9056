"""Plain path against the compiled kernel on the Fig. 3C scene and on 3 mm / 10 mm robots.

Run from the project folder: ``python bench/bench_engine.py`` (``--quick`` skips
the 10 mm robot's plain run, the slow one). For each scene it runs every push
with both engines in this process and prints:

- kernel time: wall time spent inside the relaxation calls, and the ratio
  plain / compiled (the issue's ">= 50x" target);
- run time: wall time of the whole ``run_scene`` (path advance, stationarity
  checks, roles included), and that ratio;
- point visits per second of the kernel on one core (plan rows x sub-steps x
  time steps / kernel time; the ">= 50 M/s" target);
- peak memory: traced Python/NumPy allocations of one compiled run
  (tracemalloc, measured in a separate run so it does not slow the timed ones)
  and the process's peak resident size;
- the largest difference between the two engines' final points (must be <= 1e-9 um).
"""

from __future__ import annotations

import argparse
import resource
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from machine import describe

from sim_core.files import load_scene, scene_from_dict
from sim_core.model import Scene, compile_status, get_engine, relax_plain, run_scene, warm_up

MODEL = {"reading": "follow", "rest_length_um": 5.0, "alpha": 0.5, "threshold": 0.05, "substeps": 10}


def straight_robot_scene(points: int, lift_um: float = 30.0) -> Scene:
    """A straight robot of ``points`` points 5 um apart, pushed as in Fig. 3C (a, b up,
    c between them down) and then dragged sideways at its free end."""
    length = 5.0 * (points - 1)
    a, b, c = round(0.6 * (points - 1)), round(0.4 * (points - 1)), round(0.5 * (points - 1))

    def push(index: int, dy: float) -> dict:
        x = 5.0 * index
        return {"stress": [{"robot": "robot", "index": index, "path_um": [[x, dy]]}]}

    data = {
        "format": "mfcr-scene",
        "version": 1,
        "name": f"straight-{length / 1000:g}mm",
        "model": MODEL,
        "robots": [{"name": "robot", "polyline_um": [[0.0, 0.0], [length, 0.0]]}],
        "pushes": [
            push(a, lift_um),
            push(b, lift_um),
            push(c, -lift_um),
            {"stress": [{"robot": "robot", "index": points - 1, "path_um": [[length - 20.0, 100.0]]}]},
        ],
    }
    return scene_from_dict(data, data["name"])


@dataclass
class Timing:
    kernel_s: float = 0.0
    visits: int = 0
    calls: int = 0


def timed(fn: Callable[..., None], t: Timing) -> Callable[..., None]:
    def relax(positions: np.ndarray, plan: Any, alpha: float, substeps: int) -> None:
        t0 = time.perf_counter()
        fn(positions, plan, alpha, substeps)
        t.kernel_s += time.perf_counter() - t0
        t.visits += len(plan) * substeps
        t.calls += 1

    return relax


def measure(scene: Scene, fn: Callable[..., None], repeats: int) -> tuple[Timing, float, np.ndarray]:
    """Best of ``repeats``: (kernel timing, whole-run wall time, final positions)."""
    best: tuple[Timing, float, np.ndarray] | None = None
    for _ in range(repeats):
        t = Timing()
        t0 = time.perf_counter()
        result = run_scene(scene, engine=timed(fn, t))
        wall = time.perf_counter() - t0
        if best is None or t.kernel_s < best[0].kernel_s:
            best = (t, wall, result.state.positions.copy())
    assert best is not None
    return best


def traced_peak_mb(scene: Scene, fn: Callable[..., None]) -> float:
    tracemalloc.start()
    run_scene(scene, engine=fn)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip the 10 mm robot's plain run")
    args = parser.parse_args()
    print(describe())
    t0 = time.perf_counter()
    status = compile_status()
    warm_up()
    print(f"kernel:  {status} before start; ready in {time.perf_counter() - t0:.2f} s")
    compiled = get_engine("compiled", MODEL["reading"])

    scenes = [
        # The shipped scene names net; this table times the follow kernels, so it says so here.
        ("Fig. 3C (285 um)", as_reading(load_scene("assets/scenes/fig3c.json"), MODEL["reading"])),
        ("3 mm robot", straight_robot_scene(600)),
        ("10 mm robot", straight_robot_scene(2000)),
    ]
    head = (
        f"{'scene':<17} {'points':>6} {'pushes':>6} {'steps':>6} {'visits':>10} "
        f"{'plain kern s':>12} {'comp kern s':>11} {'kern x':>7} {'plain run s':>11} {'comp run s':>10} "
        f"{'run x':>6} {'comp M visits/s':>15} {'plain M/s':>9} {'peak MB':>7} {'max diff um':>11}"
    )
    print()
    print(head)
    for label, scene in scenes:
        fast, fast_wall, fast_pos = measure(scene, compiled, repeats=10)
        points = len(fast_pos)
        result = run_scene(scene)
        steps = sum(p.steps for p in result.pushes)
        peak = traced_peak_mb(scene, compiled)
        if args.quick and points >= 2000:
            print(
                f"{label:<17} {points:>6} {len(scene.pushes):>6} {steps:>6} {fast.visits:>10} (no plain run)"
            )
            continue
        slow, slow_wall, slow_pos = measure(scene, relax_plain, repeats=3)
        assert slow.visits == fast.visits
        diff = float(np.abs(slow_pos - fast_pos).max())
        print(
            f"{label:<17} {points:>6} {len(scene.pushes):>6} {steps:>6} {fast.visits:>10} "
            f"{slow.kernel_s:>12.3f} {fast.kernel_s:>11.4f} {slow.kernel_s / fast.kernel_s:>7.0f} "
            f"{slow_wall:>11.3f} {fast_wall:>10.4f} {slow_wall / fast_wall:>6.0f} "
            f"{fast.visits / fast.kernel_s / 1e6:>15.0f} {slow.visits / slow.kernel_s / 1e6:>9.2f} "
            f"{peak:>7.1f} {diff:>11.1e}"
        )
    net_rows()
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB on Linux
    print(f"\npeak resident size of this process: {rss_mb:.0f} MB (Python, NumPy, numba, LLVM included)")


def as_reading(scene: Scene, reading: str) -> Scene:
    """``scene`` under ``reading`` (every other parameter kept)."""
    return scene.with_params(scene.params.with_changes(reading=reading))


def as_net(scene: Scene) -> Scene:
    return as_reading(scene, "net")


def net_rows() -> None:
    """The net reading (sim_core/model/readings/net.py): time steps to stationary and visits per second.

    Its plain kernel is NumPy (one array operation for all points), so it is run on every scene."""
    from sim_core.model import relax_net_plain

    scenes = [
        ("Fig. 2A (140 um)", as_net(load_scene("assets/scenes/fig2a.json"))),
        ("Fig. 3C (285 um)", as_net(load_scene("assets/scenes/fig3c.json"))),
        ("3 mm robot", as_net(straight_robot_scene(600))),
    ]
    print("\nnet reading")
    print(
        f"{'scene':<17} {'points':>6} {'steps per push':>22} {'reasons':>18} {'visits':>10} "
        f"{'comp M visits/s':>15} {'plain M/s':>9} {'kern x':>7} {'max diff um':>11}"
    )
    for label, scene in scenes:
        fast, _, fast_pos = measure(scene, get_engine("compiled", "net"), repeats=5)
        result = run_scene(scene)
        steps = ",".join(str(p.steps) for p in result.pushes)
        reasons = ",".join(sorted({p.reason for p in result.pushes}))
        slow, _, slow_pos = measure(scene, relax_net_plain, repeats=2)
        diff = float(np.abs(slow_pos - fast_pos).max())
        print(
            f"{label:<17} {len(fast_pos):>6} {steps:>22} {reasons:>18} {fast.visits:>10} "
            f"{fast.visits / fast.kernel_s / 1e6:>15.0f} {slow.visits / slow.kernel_s / 1e6:>9.2f} "
            f"{slow.kernel_s / fast.kernel_s:>7.0f} {diff:>11.1e}"
        )


if __name__ == "__main__":
    main()
