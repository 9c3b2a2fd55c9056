"""Where a batched sweep under ``net`` should switch from the NumPy batch to the compiled one.

Run from the project folder: ``python bench/bench_batch_crossover.py [--runs 3]
[--counts 1000,3000,10000,30000]``. For Fig. 2A with ``count`` thresholds from 0.05 to 0.3 it
runs :func:`sim_core.studies.run_scene_variants` (one batched call per push) in a fresh process,
once with ``"plain"`` (the NumPy batch, :mod:`sim_core.model.readings.net_batch_plain`) and once
with ``"compiled"``, and
prints the CPU seconds of that call (median of ``--runs``; one untimed run first so numba's disk
cache is warm). The compiled time includes importing numba and loading the kernel from its cache,
which a fresh ``main.py sweep`` pays and the NumPy batch does not; the scene is loaded and the
variants built before the clock starts (the same for both). The last column is the estimated
point visits (:func:`sim_core.studies.engine_choice.estimated_visits` times the count): the
crossover in those units is what :data:`sim_core.studies.engine_choice.BATCHED_COMPILED_FROM_VISITS`
is set from. CPU time, not wall: the machine is shared.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys

from machine import ROOT, describe

CHILD = """
import json, sys, time
import numpy as np
from sim_core.files import load_scene
from sim_core.studies import param_variants, run_scene_variants
scene = load_scene(sys.argv[1])
count, engine = int(sys.argv[2]), sys.argv[3]
variants = param_variants(scene, [{"threshold": float(t)} for t in np.linspace(0.05, 0.3, count)])
begin = time.process_time()
run_scene_variants(variants, engine=engine)
print(json.dumps(time.process_time() - begin))
"""


def batch_cpu_s(count: int, engine: str) -> float:
    """CPU seconds of one batched run of ``count`` Fig. 2A variants in a fresh process."""
    scene = str(ROOT / "assets" / "scenes" / "fig2a.json")
    argv = [sys.executable, "-c", CHILD, scene, str(count), engine]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    done = subprocess.run(argv, cwd=ROOT, env=env, capture_output=True, text=True, check=True)
    return float(json.loads(done.stdout.strip().splitlines()[-1]))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--counts", default="1000,3000,10000,30000")
    args = parser.parse_args()
    from sim_core.files import load_scene
    from sim_core.studies import BATCHED_COMPILED_FROM_VISITS, estimated_visits

    print(describe())
    print(f"load average: {os.getloadavg()}")
    per_variant = estimated_visits(load_scene(ROOT / "assets" / "scenes" / "fig2a.json"))
    batch_cpu_s(16, "compiled")  # numba's cache warm
    print(f"{'variants':>9} {'numpy CPU s':>12} {'compiled CPU s':>15} {'est. visits':>12}")
    for count in (int(c) for c in args.counts.split(",")):
        plain = statistics.median(batch_cpu_s(count, "plain") for _ in range(args.runs))
        compiled = statistics.median(batch_cpu_s(count, "compiled") for _ in range(args.runs))
        print(f"{count:>9,} {plain:>12.2f} {compiled:>15.2f} {count * per_variant:>12,}")
    print(f"now: BATCHED_COMPILED_FROM_VISITS = {BATCHED_COMPILED_FROM_VISITS:,}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
