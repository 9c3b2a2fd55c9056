"""``fit`` against an observed curve of many rows, in one process: CPU time and the fit found.

Run from the project folder: ``python bench/bench_fit_rows.py [--rows 100000] [--evaluations 120]``.
The observed curve is the Fig. 2A scene's own prediction under ``net`` after
its push (29 points), given with ``--rows`` rows (points evenly spaced along it,
the corners kept), so the fit should find the scene's parameters back at a
distance near 0. Prints the CPU and wall time of :func:`sim_core.studies.fit`
with the compiled engine (its cache loaded first), the best reading, its
parameters and its distance, then the same against the 29-point curve itself.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from machine import ROOT, describe

from sim_core.files import load_scene
from sim_core.model import run_scene, warm_up
from sim_core.studies import fit


def dense(points: np.ndarray, rows: int) -> np.ndarray:
    """``points`` (n, 2) given as ``rows`` rows: evenly spaced by arc length, every corner kept."""
    seg = np.sqrt((np.diff(points, axis=0) ** 2).sum(axis=1))
    cum = np.concatenate(([0.0], np.cumsum(seg)))
    arc = np.union1d(np.linspace(0.0, cum[-1], rows - len(points)), cum)
    return np.column_stack((np.interp(arc, cum, points[:, 0]), np.interp(arc, cum, points[:, 1])))


def timed_fit(scene: object, observed: np.ndarray, name: str, evaluations: int) -> str:
    wall, cpu = time.perf_counter(), time.process_time()
    result = fit(scene, [{name: observed}], evaluations=evaluations, engine="compiled")  # type: ignore[arg-type]
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    best = result.best
    params = ", ".join(f"{k} {v:.4g}" for k, v in best.params.items())
    return f"{len(observed):>8,} rows: {wall:6.2f} s wall, {cpu:6.2f} s CPU; {best.reading} {params}, " + (
        f"distance {best.distance_um:.4g} um"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=100_000)
    parser.add_argument("--evaluations", type=int, default=120)
    args = parser.parse_args()
    print(describe())
    warm_up()
    scene = load_scene(ROOT / "assets" / "scenes" / "fig2a.json")
    scene = scene.with_params(scene.params.with_changes(reading="net"))
    result = run_scene(scene, engine="compiled")
    name, shape = next(iter(result.final_points().items()))
    print(timed_fit(scene, dense(shape, args.rows), name, args.evaluations))
    print(timed_fit(scene, shape, name, args.evaluations))


if __name__ == "__main__":
    main()
