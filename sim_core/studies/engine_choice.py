"""What ``--engine auto`` means for a command: plain for small work, compiled for large.

The two engines give bit-identical results (tested), so the choice only
changes how long a command takes, never what it predicts. The compiled kernel
runs a point visit about 50 times faster, but using it first costs a fixed
start-up: importing numba (and LLVM, and SciPy through it) and loading the
kernel from numba's disk cache. Measured on the 2-core test machine
(``python bench/bench_engine_auto.py``): about 0.45 s of start-up against a
plain visit of about 0.15 us, so the plain path wins below a few million visits.

The rule: a command estimates the point visits of all the model runs it will
make (:func:`estimated_visits` per scene, times the number of runs) and
:func:`choose_engine` picks ``"plain"`` below :data:`COMPILED_FROM_VISITS`,
else ``"auto"`` (the compiled kernel where numba is installed). A process that
has already loaded the kernel (the sandbox after its warm-up, a test run) uses
it whatever the size: its start-up is paid.

The estimate is cheap and deliberately rough (no model run): per push, the
rows of the sweep (points of the robots that push touches) times the
sub-steps times the time steps needed to walk the longest path at the
model's speed, plus one. Relaxing after the path is usually a few steps under
the follow reading; under the two-sided reading it can be much longer, which
only makes a "plain" choice slower, never wrong.
"""

from __future__ import annotations

import math
import sys

from sim_core.model.specs import Scene

COMPILED_FROM_VISITS = 3_000_000
"""Estimated point visits from which ``auto`` uses the compiled kernel
(start-up about 0.45 s / saving about 0.15 us per visit on the test machine)."""

KNOWN_ENGINES = ("auto", "plain", "compiled")


def estimated_visits(scene: Scene) -> int:
    """Rough number of point visits (plan rows x sub-steps x time steps) of one run of ``scene``."""
    state = scene.initial_state()
    params = scene.params
    total = 0
    for spec in scene.pushes:
        names = {s.robot for s in spec.stress}
        rows = sum(r.count for r in state.robots if r.name in names)
        longest = 0.0
        for s in spec.stress:
            pts = state.points(s.robot)
            if s.index is not None and 0 <= s.index < len(pts):
                x, y = (float(v) for v in pts[s.index])
            elif s.near_um is not None:
                x, y = s.near_um
            else:
                x, y = s.path_um[0] if s.path_um else (0.0, 0.0)
            length = 0.0
            for nx, ny in s.path_um:
                length += math.hypot(nx - x, ny - y)
                x, y = nx, ny
            longest = max(longest, length)
        steps = min(params.max_steps, math.ceil(longest / params.step_length_um) + 1)
        if spec.release_step:
            steps = min(params.max_steps, max(steps, spec.release_step + 1))
        total += rows * params.substeps * steps
    return total


def estimated_plan_visits(scene: Scene, pushes: int) -> int:
    """Rough point visits of one planner run: ``pushes`` pushes of every robot point, each
    as long as walking the longest robot's length (a planned path runs along the target)."""
    state = scene.initial_state()
    longest = max(state.robot_lengths_um().values(), default=0.0)
    steps = min(scene.params.max_steps, math.ceil(longest / scene.params.step_length_um) + 1)
    return len(state.positions) * scene.params.substeps * steps * pushes


def kernel_loaded() -> bool:
    """True if this process has already imported the compiled kernel (its start-up is paid)."""
    return "sim_core.model.readings.kernel" in sys.modules and "numba" in sys.modules


def choose_engine(name: str, visits: int) -> str:
    """The engine to run ``visits`` estimated point visits with.

    Names other than ``"auto"`` are returned unchanged (the user chose).
    ``"auto"`` gives ``"plain"`` below :data:`COMPILED_FROM_VISITS` unless the
    kernel is already loaded, else ``"auto"`` (compiled where available).
    """
    if name != "auto":
        return name
    if visits < COMPILED_FROM_VISITS and not kernel_loaded():
        return "plain"
    return "auto"
