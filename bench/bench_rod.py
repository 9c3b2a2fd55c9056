"""The rod reference's speed: Fig. 2A, the paper's other scenes, and scaling in the number of points.

Run from the project folder: ``python bench/bench_rod.py`` (``--quick``: fewer
sizes and repeats). Rod parameters: ``assets/rods/reference.json`` (bending
length 10 um). Prints, per case, the best wall time of a few ``run_scene``
calls in this process (SciPy already imported: the first call of a process
pays about 0.3 s more to import it), the time steps, the Newton iterations
and the time per Newton iteration. ``--letters``: only Fig. 4B P, U and K, and the
time per rod time step in the budget's visits (``ROD_STEP_COST`` of
``sim_core/studies/budget.py``: the slowest letter's ms per step times
``VISITS_PER_S``), the number ``loop``'s estimate prices a rod step at.

Scaling: a straight robot of N points (5 um apart) whose end is lifted by
50 um (Fig. 2A stretched out). The banded Cholesky and the element
assembly are O(N) per iteration, so the time per iteration should grow
linearly once N is large enough to hide NumPy's per-call overhead.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable

from machine import describe

from sim_core.files import REFERENCE_ROD, SCENES_DIR, load_scene, scene_from_dict
from sim_core.model import Scene, SceneResult, run_scene
from sim_core.rod import rod_from_dict

SCENES = SCENES_DIR
ROD = json.loads(REFERENCE_ROD.read_text())


def straight(points: int) -> Scene:
    """A straight rod of ``points`` points, its end lifted 50 um."""
    length = 5.0 * (points - 1)
    return scene_from_dict(
        {
            "format": "mfcr-scene",
            "version": 1,
            "name": f"straight-{points}",
            "model": {"reading": "rod", "rod": ROD},
            "robots": [{"name": "robot", "polyline_um": [[0, 0], [length, 0]]}],
            "pushes": [{"stress": [{"index": points - 1, "path_um": [[length, 50.0]]}]}],
        }
    )


def timed(
    scene: Scene, repeats: int, clock: Callable[[], float] = time.perf_counter
) -> tuple[float, SceneResult]:
    best, result = float("inf"), None
    for _ in range(repeats):
        t0 = clock()
        result = run_scene(scene)
        best = min(best, clock() - t0)
    assert result is not None
    return best, result


def row(name: str, seconds: float, result: SceneResult) -> str:
    steps = sum(p.steps for p in result.pushes)
    iterations = sum(sum(p.newton_iterations) for p in result.pushes)  # type: ignore[attr-defined]
    state = "converged" if result.converged else "NOT converged"
    return (
        f"{name:<16} {len(result.state.positions):>7} {seconds:>9.3f} {steps:>6} {iterations:>7} "
        f"{1e3 * seconds / max(iterations, 1):>9.3f}  {state}"
    )


def letters(repeats: int) -> None:
    """The letters' rods: ms per time step and the step's cost in the budget's visits."""
    from sim_core.studies import ROD_STEP_COST, VISITS_PER_S

    print(describe())
    run_scene(straight(10))  # import SciPy and load the compiled kernel outside the timings
    worst = 0.0
    for name in ("fig4b-P", "fig4b-U", "fig4b-K"):
        scene = load_scene(SCENES / f"{name}.json").with_rod(rod_from_dict(ROD))
        scene = scene.with_params(scene.params.with_changes(reading="rod"))
        # CPU time of this process, not wall time: on a machine shared at a load of 15 the
        # wall time is 10 times the idle machine's, the CPU time near it.
        seconds, result = timed(scene, repeats, clock=time.process_time)
        steps = sum(p.steps for p in result.pushes)
        worst = max(worst, seconds / steps)
        print(f"{row(name, seconds, result)}  {1e3 * seconds / steps:.2f} ms/step (CPU)")
    print(f"a rod step: {worst * VISITS_PER_S:.3g} visits at {VISITS_PER_S:.3g} visits/s "
          f"(ROD_STEP_COST is {ROD_STEP_COST:.3g})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer sizes and repeats")
    parser.add_argument("--letters", action="store_true", help="P, U, K and the cost of a rod step")
    args = parser.parse_args()
    if args.letters:
        letters(3)
        return
    repeats = 2 if args.quick else 3
    print(describe())
    print(f"rod: {ROD}")
    print(f"{'case':<16} {'points':>7} {'best s':>9} {'steps':>6} {'Newton':>7} {'ms/iter':>9}")
    run_scene(straight(10))  # import SciPy outside the timings
    names = ["fig2a"] if args.quick else ["fig2a", "fig3b", "fig3c", "fig4b-P", "fig4b-U", "fig4b-K"]
    for name in names:
        scene = load_scene(SCENES / f"{name}.json").with_rod(rod_from_dict(ROD))
        print(row(name, *timed(scene, repeats)))
    sizes = (29, 100, 1000) if args.quick else (29, 100, 300, 1000, 3000, 10000)
    for n in sizes:
        print(row(f"straight-{n}", *timed(straight(n), 1 if n >= 3000 else repeats)))


if __name__ == "__main__":
    main()
