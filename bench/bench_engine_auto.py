"""Where ``--engine auto`` should switch from the plain path to the compiled kernel.

Run from the project folder: ``python bench/bench_engine_auto.py [--runs 3] [--reading R]
[--sizes 100,500]``. For straight robots of growing length (the scenes of ``bench_engine.py``) it
times the whole ``main.py replay`` command in a fresh process with
``--engine plain`` and with ``--engine compiled`` (median of ``--runs``; one
untimed run first so numba's disk cache and the OS file cache are warm),
prints each scene's estimated point visits
(:func:`sim_core.studies.engine_choice.estimated_visits`) next to both times, and the
visits where the compiled kernel starts to win: the measured crossover that
:data:`sim_core.studies.engine_choice.COMPILED_FROM_VISITS` is set from. ``--reading``
replays the scenes under another reading: the plain paths differ (``net`` is NumPy over
all points at once, ``follow`` and ``two-sided`` a Python loop over the points), so each
reading has its own crossover. Times are median wall and median CPU (user + system of
the process: what an idle core needs, less sensitive to other jobs on a shared machine).
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_engine import straight_robot_scene
from machine import ROOT, describe

from sim_core.files import scene_to_json
from sim_core.studies import COMPILED_FROM_VISITS, estimated_visits

SIZES = (100, 500, 1000, 2000, 4000, 8000)


def replay_seconds(scene_file: Path, engine: str, runs: int, out: Path) -> tuple[float, float]:
    """Median wall time and median CPU time of ``main.py replay`` in a fresh process, s."""
    cmd = [
        sys.executable,
        str(ROOT / "main.py"),
        "replay",
        str(scene_file),
        "--out",
        str(out),
        "--engine",
        engine,
    ]
    env = dict(os.environ, SDL_VIDEODRIVER="dummy")
    subprocess.run(cmd, check=True, capture_output=True, env=env)
    times, cpus = [], []
    for _ in range(runs):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, env=env)
        times.append(time.perf_counter() - t0)
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    return statistics.median(times), statistics.median(cpus)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--reading", default="follow", help="the reading the scenes are replayed under")
    parser.add_argument("--sizes", default=",".join(map(str, SIZES)), help="robot sizes, points")
    parser.add_argument("--cpu", action="store_true", help="fit the lines through CPU times, not wall")
    args = parser.parse_args()
    print(describe())
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load:    {load:.2f} (1-minute average at the start); reading {args.reading}")
    header = f"{'points':>7} {'est. visits':>12} {'plain s':>8} {'compiled s':>11}  faster"
    print(f"\n{header}   cpu: plain compiled")
    rows: list[tuple[int, float, float]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in (int(k) for k in args.sizes.split(",")):
            base = straight_robot_scene(n)
            scene = dataclasses.replace(base, params=dataclasses.replace(base.params, reading=args.reading))
            path = Path(tmp) / f"straight-{n}.json"
            path.write_text(scene_to_json(scene), encoding="utf-8")
            visits = estimated_visits(scene)
            plain, plain_cpu = replay_seconds(path, "plain", args.runs, Path(tmp) / "out")
            compiled, compiled_cpu = replay_seconds(path, "compiled", args.runs, Path(tmp) / "out")
            faster = "compiled" if compiled < plain else "plain"
            rows.append((visits, plain_cpu, compiled_cpu) if args.cpu else (visits, plain, compiled))
            print(
                f"{n:>7} {visits:>12,} {plain:>8.3f} {compiled:>11.3f}  {faster:<8} "
                f"{plain_cpu:>10.3f} {compiled_cpu:>8.3f}",
                flush=True,
            )
    # Straight lines through the points (time = start-up + cost per visit); single
    # runs are noisy on a shared machine, the fitted lines much less so.
    v = np.array([r[0] for r in rows], dtype=float)
    b_plain, a_plain = np.polyfit(v, [r[1] for r in rows], 1)
    b_comp, a_comp = np.polyfit(v, [r[2] for r in rows], 1)
    print(f"\nplain:    {a_plain:.3f} s + {b_plain * 1e6:.3f} us per visit")
    print(f"compiled: {a_comp:.3f} s + {b_comp * 1e6:.3f} us per visit")
    if b_plain > b_comp:
        print(f"crossover: {(a_comp - a_plain) / (b_plain - b_comp):,.0f} estimated visits")
    print(f"sim_core.studies.engine_choice.COMPILED_FROM_VISITS = {COMPILED_FROM_VISITS:,}")
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load at the end: {load:.2f}; fitted through {'CPU' if args.cpu else 'wall'} times")


if __name__ == "__main__":
    main()
