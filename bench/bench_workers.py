"""How pool workers should start: forked from a parent that loaded the kernel, or from a clean one.

Run from the project folder: ``python bench/bench_workers.py [--runs 3] [--workers 2]``.
Each way runs in a fresh interpreter (as a command would) that imports the model, starts
``--workers`` worker processes and has each run one Fig. 2A replay with the compiled
engine (so every worker needs numba and the kernel), then stops. The ways:

- ``fork-warm``: the parent loads the compiled kernel first, then forks (today's pool:
  the workers inherit the loaded kernel);
- ``fork-cold``: the parent forks without having loaded it; each worker loads it;
- ``forkserver``: workers forked from a fork server that has imported only the kernel
  module (``set_forkserver_preload``), so the parent's other imports are not copied;
- ``spawn``: each worker a fresh interpreter that imports everything itself.

Printed per way: median wall time of the whole process (start to last result) and median
CPU time: user + system of the process and of each worker up to its last task, as the
workers report it (a fork server's workers are not the process's children, so the
kernel's own count of children would miss them; the fork server's own import is not
counted), with the load.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import resource
import statistics
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor

from machine import ROOT, describe

WAYS = ("fork-warm", "fork-cold", "forkserver", "spawn")
KERNEL = "sim_core.model.readings.net_kernel"


def replay_task(seed: int) -> tuple[int, int, float]:
    """One Fig. 2A replay with the compiled engine (the worker loads the kernel if it has not):
    its steps, this worker's process id and its CPU time so far, s."""
    from sim_core.files import load_scene
    from sim_core.model import run_scene

    scene = load_scene(ROOT / "assets" / "scenes" / "fig2a.json")
    steps = sum(p.steps for p in run_scene(scene, engine="compiled").pushes) + 0 * seed
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return steps, os.getpid(), usage.ru_utime + usage.ru_stime


def run_way(way: str, workers: int) -> None:
    """The measured process: start ``workers`` workers the way ``way`` says and run one task each."""
    from sim_core.model import warm_up

    if way == "fork-warm":
        warm_up()
    method = "fork" if way.startswith("fork-") else way
    context = multiprocessing.get_context(method)
    if method == "forkserver":
        context.set_forkserver_preload([KERNEL])
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        done = list(pool.map(replay_task, range(workers)))
    assert len({steps for steps, _, _ in done}) == 1, done
    worker_cpu: dict[int, float] = {}
    for _, pid, cpu in done:  # a worker that ran two tasks reports its total twice
        worker_cpu[pid] = max(cpu, worker_cpu.get(pid, 0.0))
    usage = resource.getrusage(resource.RUSAGE_SELF)
    print(usage.ru_utime + usage.ru_stime + sum(worker_cpu.values()))


def timed(way: str, workers: int, runs: int) -> tuple[float, float]:
    """Median wall and CPU time of ``runs`` fresh processes running ``way`` (one untimed first), s."""
    cmd = [sys.executable, __file__, "--way", way, "--workers", str(workers)]
    walls, cpus = [], []
    for k in range(runs + 1):
        t0 = time.perf_counter()
        done = subprocess.run(cmd, check=True, cwd=ROOT, capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if k:
            walls.append(wall)
            cpus.append(float(done.stdout.split()[-1]))
    return statistics.median(walls), statistics.median(cpus)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--way", choices=WAYS, help=argparse.SUPPRESS)  # the measured child process
    args = parser.parse_args()
    if args.way:
        run_way(args.way, args.workers)
        return
    print(describe())
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"load:    {load:.2f} (1-minute average at the start)\n")
    print(f"{'way':<12} {'wall s':>7} {'cpu s':>7}   ({args.workers} workers, median of {args.runs})")
    available = multiprocessing.get_all_start_methods()
    for way in WAYS:
        if (way.startswith("fork-") and "fork" not in available) or (
            not way.startswith("fork-") and way not in available
        ):
            print(f"{way:<12} not available here")
            continue
        wall, cpu = timed(way, args.workers, args.runs)
        print(f"{way:<12} {wall:7.2f} {cpu:7.2f}", flush=True)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(f"\nload at the end: {load:.2f}")


if __name__ == "__main__":
    main()
