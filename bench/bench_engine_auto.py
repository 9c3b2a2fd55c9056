"""Where ``--engine auto`` should switch from the plain path to the compiled kernel.

Run from the project folder: ``python bench/bench_engine_auto.py [--runs 3]``.
For straight robots of growing length (the scenes of ``bench_engine.py``) it
times the whole ``main.py replay`` command in a fresh process with
``--engine plain`` and with ``--engine compiled`` (median of ``--runs``; one
untimed run first so numba's disk cache and the OS file cache are warm),
prints each scene's estimated point visits
(:func:`sim_core.studies.engine_choice.estimated_visits`) next to both times, and the
visits where the compiled kernel starts to win: the measured crossover that
:data:`sim_core.studies.engine_choice.COMPILED_FROM_VISITS` is set from.
"""

from __future__ import annotations

import argparse
import os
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


def replay_seconds(scene_file: Path, engine: str, runs: int, out: Path) -> float:
    """Median wall time of ``main.py replay`` in a fresh process, s."""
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
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, env=env)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    print(describe())
    print(f"\n{'points':>7} {'est. visits':>12} {'plain s':>8} {'compiled s':>11}  faster")
    rows: list[tuple[int, float, float]] = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in SIZES:
            scene = straight_robot_scene(n)
            path = Path(tmp) / f"straight-{n}.json"
            path.write_text(scene_to_json(scene), encoding="utf-8")
            visits = estimated_visits(scene)
            plain = replay_seconds(path, "plain", args.runs, Path(tmp) / "out")
            compiled = replay_seconds(path, "compiled", args.runs, Path(tmp) / "out")
            faster = "compiled" if compiled < plain else "plain"
            rows.append((visits, plain, compiled))
            print(f"{n:>7} {visits:>12,} {plain:>8.3f} {compiled:>11.3f}  {faster}")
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


if __name__ == "__main__":
    main()
