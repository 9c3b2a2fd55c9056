"""The compiled whole push against the compiled kernel stepped from Python, in one process.

Run from the project folder: ``python bench/bench_whole_push.py [--repeats 20]``.
For each shipped reading on the Fig. 2A scene, on the Fig. 2B scene at alpha 0.2
under ``two-sided`` (a push of 1,197 time steps) and on the 2,000-point robot, it
runs each push (a) with ``PushRun.step`` called until done (one kernel call per time
step: what the sandbox does) and (b) with ``PushRun.run`` (the whole push: one
compiled call for the time-step loop), checks that both give the same final
positions, steps and reasons, and prints the best CPU time per scene run of each
(numba's cache loaded first; CPU time, since the machine is shared).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np
from machine import ROOT, describe

from sim_core.files import load_scene
from sim_core.model import PushRun, Scene, warm_up

SCENES = ROOT / "assets" / "scenes"


def run_once(scene: Scene, whole: bool) -> tuple[np.ndarray, list[tuple[int, str]]]:
    """Every push of ``scene`` with the compiled engine; the final positions and (steps, reason)."""
    state = scene.initial_state()
    ends = []
    for spec in scene.pushes:
        run = PushRun.from_spec(state, scene.params, spec, engine="compiled")
        if whole:
            run.run()
        else:
            while not run.done:
                run.step()
        ends.append((run.steps, str(run.reason)))
    return state.positions.copy(), ends


def best_cpu(scene: Scene, whole: bool, repeats: int) -> float:
    """Best CPU seconds of one scene run over ``repeats``."""
    best = float("inf")
    for _ in range(repeats):
        start = time.process_time()
        run_once(scene, whole)
        best = min(best, time.process_time() - start)
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    args = parser.parse_args()
    print(describe())
    warm_up()
    fig2a = load_scene(SCENES / "fig2a.json")
    cases = [
        (f"fig2a {r}", replace(fig2a, params=fig2a.params.with_changes(reading=r)))
        for r in ("follow", "two-sided", "net")
    ]
    slow = load_scene(SCENES / "fig2b-alpha-0.2.json")
    two_sided = replace(slow, params=slow.params.with_changes(reading="two-sided"))
    cases.append(("fig2b alpha 0.2 two-sided", two_sided))
    cases.append(("2,000 points, 6 pushes", load_scene(ROOT / "bench" / "scenes" / "long-robot-2000.json")))
    print(f"\n{'scene':32} {'steps':>7} {'stepped':>10} {'whole':>10} {'ratio':>6}  same")
    for name, scene in cases:
        a_pos, a_ends = run_once(scene, whole=False)
        b_pos, b_ends = run_once(scene, whole=True)
        same = a_ends == b_ends and np.array_equal(a_pos, b_pos)
        stepped = best_cpu(scene, False, args.repeats)
        whole = best_cpu(scene, True, args.repeats)
        steps = sum(s for s, _ in a_ends)
        print(
            f"{name:32} {steps:7d} {stepped * 1e3:8.2f}ms {whole * 1e3:8.2f}ms "
            f"{stepped / whole:5.1f}x  {same}"
        )
    print("\nCPU time per scene run (best of --repeats), compiled engine both ways")


if __name__ == "__main__":
    main()
