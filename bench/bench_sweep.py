"""A 1,000-variant threshold sweep of the Fig. 2A scene: wall time on this machine.

Run from the project folder: ``python bench/bench_sweep.py [--variants N]``.
Prints the wall time of :func:`sim_core.studies.batch.run_variants` with worker
processes (worker start-up included; each chunk batched), with one process (batched),
of the variants one at a time (``run_variant``, the path before batching) and with a
thread pool (the alternative the kernel's ``nogil`` would allow), checks that all give
the same shapes in the same order, and
times the whole ``main.py sweep`` command (interpreter start, imports, files
and the figure included). Target: process pool < 2 s for 1,000 variants.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from machine import ROOT, describe, usable_cores

from sim_core.files import load_scene
from sim_core.studies import param_variants, run_scene_variants, run_variant, run_variants

SCENE = ROOT / "assets" / "scenes" / "fig2a.json"
LOW, HIGH = 0.01, 0.30


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", type=int, default=1000)
    args = parser.parse_args()
    print(describe())
    from sim_core import model as engines

    engines.warm_up()
    scene = load_scene(SCENE)
    values = np.linspace(LOW, HIGH, args.variants)
    variants = param_variants(scene, [{"threshold": float(v)} for v in values])
    print(f"\n{args.variants} variants of {SCENE.name}: threshold {LOW}..{HIGH}, {usable_cores()} cores\n")

    def timed(label: str, fn) -> list:  # type: ignore[no-untyped-def]
        times, out = [], None
        for _ in range(3):
            t0 = time.perf_counter()
            out = fn()
            times.append(time.perf_counter() - t0)
        print(f"{label:<44} best {min(times):6.3f} s   first {times[0]:6.3f} s")
        return out  # type: ignore[return-value]

    pooled = timed("run_variants, process pool (all cores)", lambda: run_variants(variants))
    serial = timed("run_variants, one process (batched)", lambda: run_variants(variants, workers=1))
    batched = timed("run_scene_variants (batched, no chunks)", lambda: run_scene_variants(variants))
    alone = timed("one at a time (run_variant)", lambda: [run_variant(v, k) for k, v in enumerate(variants)])
    with ThreadPoolExecutor(max_workers=usable_cores()) as threads:
        threaded = timed(
            "thread pool (GIL-bound around the kernel)",
            lambda: list(threads.map(lambda iv: run_variant(iv[1], iv[0]), enumerate(variants))),
        )
    same = all(
        a.index == b.index == c.index == i
        and np.array_equal(a.final["robot"], b.final["robot"])
        and np.array_equal(a.final["robot"], c.final["robot"])
        for i, (a, b, c) in enumerate(zip(pooled, serial, threaded))
    ) and all(
        a.final["robot"].tobytes() == b.final["robot"].tobytes() == c.final["robot"].tobytes()  # type: ignore[union-attr]
        and a.steps == b.steps == c.steps
        for a, b, c in zip(serial, batched, alone)
    )
    steps = sum(sum(r.steps) for r in serial)
    print(f"identical results in input order: {same}; {steps} time steps in all")

    _time_command(args.variants)


def _time_command(count: int) -> None:
    """Time the whole ``main.py sweep`` command over ``count`` thresholds (start-up and outputs included)."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [
            sys.executable,
            "main.py",
            "sweep",
            str(SCENE.relative_to(ROOT)),
            "--param",
            f"threshold={LOW}:{HIGH}:{count}",
            "--out",
            out,
        ]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        status = "ok" if proc.returncode == 0 else f"exit {proc.returncode}: {proc.stderr.strip()}"
        print(f"{'whole command (start, sweep, CSV, JSON, PNG)':<44} {wall:11.3f} s   ({status})")
        print("  " + " ".join(["python", *cmd[1:-1], "DIR"]))


if __name__ == "__main__":
    main()
