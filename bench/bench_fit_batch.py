"""``fit``'s candidate grid batched against one candidate at a time, in one process: CPU s.

Run from the project folder: ``python bench/bench_fit_batch.py [--scene fig2a]``. The observed
shape is the scene's own prediction at alpha 0.3, threshold 0.12 after its last push; the
candidates are fit's coarse grid (alpha up to 0.5 under ``net`` x the threshold grid). Prints
the CPU time of :func:`sim_core.studies.fit.evaluate_batch` (batched where the engine has a
batched push) and of :func:`sim_core.studies.fit.evaluate` run on each candidate, twice each,
after loading the compiled kernels once.
"""

from __future__ import annotations

import argparse
import resource

from machine import ROOT, describe

from sim_core.files import load_scene
from sim_core.studies import (
    ALPHA_GRID,
    THRESHOLD_GRID,
    evaluate,
    evaluate_batch,
    measured_shapes,
    shapes_after_pushes,
)


def cpu_s() -> float:
    """User + system CPU time of this process, s."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="fig2a", help="a shipped scene's name (default fig2a)")
    args = parser.parse_args()
    print(describe())
    scene = load_scene(ROOT / "assets" / "scenes" / f"{args.scene}.json")
    seen = scene.with_params(scene.params.with_changes(alpha=0.3, threshold=0.12))
    observed = [measured_shapes(shapes_after_pushes(seen)[-1])]
    batch = [
        scene.params.with_changes(alpha=a, threshold=t)
        for a in ALPHA_GRID
        if a <= 0.5
        for t in THRESHOLD_GRID
    ]
    evaluate_batch(scene, observed, "auto", batch[:2])  # load the kernels before timing
    for _ in range(2):
        for label, run in (
            ("one at a time", lambda: [evaluate(scene, observed, "auto", p, True) for p in batch]),
            ("batched", lambda: evaluate_batch(scene, observed, "auto", batch)),
        ):
            start = cpu_s()
            run()
            print(f"{args.scene}: {len(batch)} candidates {label}: {cpu_s() - start:.3f} CPU s")


if __name__ == "__main__":
    main()
