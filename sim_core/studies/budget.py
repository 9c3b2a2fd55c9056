"""Refuse, up front, runs whose estimated cost is beyond a budget.

The scene format's bounds keep every number finite, but their product can
still mean hours (``max_steps`` 1e8 with ``release_step`` 1e8, a speed of
1e-300 um/s, 100,000 points with 1e5 sub-steps), and so can the writing: a
10^4-push replay writes 2 x 10^4 files, a 10^6-variant sweep runs 10^6
models. Before a command runs, it adds up what the run costs (a
:class:`Cost`): point *visits* (a point relaxed once in one sub-step), time
*steps*, model *runs*, *files* written and video *frames* (read, traced,
drawn or encoded), each weighed in visits (:meth:`Cost.work`):

    work = visits + steps x STEP_OVERHEAD + runs x RUN_OVERHEAD
           + files x FILE_COST + frames x FRAME_COST + rows x ROW_COST

The visits and steps of one push are *steps x points x substeps* with steps
the fewest time steps the push must take (its release step, its last
waypoint's step, the path length over the step length; at most
``max_steps``). Work above the budget (default :data:`DEFAULT_MAX_WORK`,
about a minute; raise it with ``main.py --max-work N``, which the command
passes down as ``budget``) is refused with one line naming ``--max-work``. The
weights were measured with ``python bench/bench_budget.py`` (docs/guarantees.md
gives the table: each estimate within 3x of the measured time).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable
from dataclasses import dataclass

from sim_core.errors import InputError
from sim_core.model.chain import ChainState
from sim_core.model.specs import Scene

DEFAULT_MAX_WORK = 2e10
"""Default budget, in visits (about a minute at :data:`VISITS_PER_S`)."""
VISITS_PER_S = 3e8
"""Point visits per second of the compiled kernel on the test machine (the plain one: about
7e6, used by ``--engine auto`` only for runs under a few million visits)."""
STEP_OVERHEAD = 3000
"""The Python work of one time step (path, stationarity, roles: about 10 us) in visits."""
COMMAND_OVERHEAD = 150_000_000
"""A command's fixed cost (its libraries, the display, the figures: about 0.5 s)."""
RUN_OVERHEAD = 300_000
"""One model run's set-up and result (a sweep's variant: scene, chain, result, its row;
about 1 ms: 60,000 variants of Fig. 2A take about a minute on two workers) in visits."""
POOL_OVERHEAD = 900_000_000
"""Starting a sweep's pool of workers (processes, their imports: about 3 s)."""
FIT_RUN_OVERHEAD = 9_000_000
"""What a fit's model run costs beyond that (the distance to the observed shape, the
optimiser: about 30 ms; a default fit of Fig. 2A, 1,860 runs, measured 139 s on the loaded
test machine against 59 s estimated: the weight is kept low so that a default fit of a
small scene stays inside the default budget)."""
PLAN_GUESS_OVERHEAD = 165_000_000
"""One first guess of the planner (a full search of driven paths: about 0.55 s measured on
Fig. 2A; the optimiser's runs after them cost a model run each)."""
FILE_COST = 20_000_000
"""One output file written (a push's CSV or PNG; rendering included: about 65 ms)."""
REPLAY_FRAME_FILES = 2
"""A ``--frames`` PNG of a replay, drawn at full size, costs about two files."""
FRAME_COST = 30_000_000
"""One video frame read and matched by ``track`` (about 0.1 s at the test videos' sizes)."""
COMPARE_FRAME_COST = 30_000_000
"""One frame of ``compare``: read, followed from the frame before (traced from scratch only
where that fails), measured, drawn, encoded (about 0.03 s; priced as a track frame, 0.1 s)."""
SYNTH_FRAME_COST = 45_000_000
"""One frame rendered by ``synth`` (optics, noise, debris, encoding: about 0.15 s)."""
ROW_COST = 60
"""One row of a target or observed shape measured against a model shape (about 0.2 us: the
KD-tree query of a row; measured from a default fit of Fig. 2A against 2,000 and 100,000
observed rows, 64.7 s and 94.4 s, docs/guarantees.md)."""


@dataclass(frozen=True)
class Cost:
    """What a run costs, in its own units; :meth:`work` weighs them in visits."""

    visits: float = 0.0
    steps: float = 0.0
    runs: float = 0.0
    files: float = 0.0
    frames: float = 0.0
    rows: float = 0.0
    """Target or observed rows measured against a model shape (once per run)."""
    overhead: float = 0.0
    """Fixed costs already in visits (a command's start, a fit's or planner's runs)."""

    def __add__(self, other: Cost) -> Cost:
        return Cost(
            self.visits + other.visits,
            self.steps + other.steps,
            self.runs + other.runs,
            self.files + other.files,
            self.frames + other.frames,
            self.rows + other.rows,
            self.overhead + other.overhead,
        )

    def times(self, n: float) -> Cost:
        """``n`` runs like this one."""
        return Cost(
            self.visits * n,
            self.steps * n,
            self.runs * n,
            self.files * n,
            self.frames * n,
            self.rows * n,
            self.overhead * n,
        )

    def work(self) -> float:
        """The cost in visits (the budget's unit)."""
        return (
            self.visits
            + self.steps * STEP_OVERHEAD
            + self.runs * RUN_OVERHEAD
            + self.files * FILE_COST
            + self.frames * FRAME_COST
            + self.rows * ROW_COST
            + self.overhead
        )

    def seconds(self) -> float:
        """The estimated time at :data:`VISITS_PER_S` (process start-up not included)."""
        return self.work() / VISITS_PER_S


def push_steps(scene: Scene, k: int, state: ChainState | None = None) -> int:
    """The fewest time steps push ``k`` of ``scene`` takes (capped at ``max_steps``).

    The path is measured from the stress point's place in ``state`` (default: the
    initial state; later pushes start elsewhere, so this is an estimate)."""
    p = scene.params
    push = scene.pushes[k]
    state = scene.initial_state() if state is None else state
    need = max(1, push.release_step)
    for s in push.stress:
        if s.path_steps:
            need = max(need, s.path_steps[-1] + 1)
        robot = state.robot(s.robot)
        # Pushes built in code are not validated: an index past the robot's end is measured
        # from the first waypoint, and a stress point without waypoints walks nothing.
        if s.index is not None and 0 <= s.index < robot.count:
            start = tuple(state.positions[robot.start + s.index])
        elif s.near_um is not None:
            start = s.near_um
        elif s.path_um:
            start = s.path_um[0]
        else:
            continue
        waypoints = [start, *s.path_um]
        length = sum(math.dist(a, b) for a, b in itertools.pairwise(waypoints))
        if length > 0:
            ratio = length / p.step_length_um
            need = max(need, p.max_steps if not math.isfinite(ratio) else min(p.max_steps, math.ceil(ratio)))
    return min(need, p.max_steps)


def run_cost(scene: Scene, files_per_push: float = 0.0, files_per_step: float = 0.0) -> Cost:
    """The cost of one run of every push of ``scene`` (the one estimate of it: the budget and
    ``--engine auto``'s choice both use it), writing ``files_per_push`` files per push and
    ``files_per_step`` per time step (``--frames``)."""
    state = scene.initial_state()
    steps = float(sum(push_steps(scene, k, state) for k in range(len(scene.pushes))))
    visits = steps * len(state.positions) * scene.params.substeps
    files = files_per_push * len(scene.pushes) + files_per_step * steps
    return Cost(visits=visits, steps=steps, runs=1.0, files=files)


def scene_work(scene: Scene) -> float:
    """Estimated work (visits) of replaying every push of ``scene`` once, writing nothing."""
    return run_cost(scene).work()


REPLAY_FILES_PER_SCENE = 4
"""A replay writes result.json, final.csv, final.png and the figure's data per scene ..."""
REPLAY_FILES_PER_PUSH = 2
"""... and push-NN.csv, push-NN.png per push (``--frames``: one PNG per time step more)."""


def replay_cost(scene: Scene, frames: bool = False) -> Cost:
    """The cost of ``replay`` of ``scene``, its files included."""
    per_step = REPLAY_FRAME_FILES if frames else 0.0
    return run_cost(scene, REPLAY_FILES_PER_PUSH, per_step) + Cost(files=REPLAY_FILES_PER_SCENE)


def check_budget(
    scenes: Iterable[Scene], what: str, budget: float = DEFAULT_MAX_WORK, *, frames: bool = False
) -> float:
    """Raise :class:`InputError` when replaying the scenes (files included) exceeds the
    budget; return the work."""
    limit = budget
    total = float(COMMAND_OVERHEAD)
    for scene in scenes:
        total += replay_cost(scene, frames).work()
        refuse_over_budget(total, limit, what)
    return total


def check_cost(cost: Cost, what: str, budget: float = DEFAULT_MAX_WORK) -> float:
    """Raise :class:`InputError` when ``cost`` (plus the command's own start,
    :data:`COMMAND_OVERHEAD`) is beyond the budget; return the work."""
    work = cost.work() + COMMAND_OVERHEAD
    refuse_over_budget(work, budget, what)
    return work


def video_cost(
    frames: int, scene: Scene | None = None, files: float = 0.0, frame_cost: float = FRAME_COST
) -> Cost:
    """A command going once through ``frames`` video frames (``track``; ``compare`` and
    ``synth`` with ``frame_cost`` :data:`COMPARE_FRAME_COST`, :data:`SYNTH_FRAME_COST`), with
    one model run of ``scene`` if it needs one, writing ``files``."""
    model = run_cost(scene) if scene is not None else Cost()
    return model + Cost(files=files, frames=frames, overhead=frames * (frame_cost - FRAME_COST))


def refuse_over_budget(total: float, limit: float, what: str) -> None:
    """Raise :class:`InputError` (at ``what``) when ``total`` visits exceed ``limit``."""
    if total > limit:
        raise InputError(
            what,
            "",
            f"the estimated work is over {total:.3g} visits (steps x points x substeps, runs, "
            f"files and frames; about {total / VISITS_PER_S:.3g} s), beyond the budget of "
            f"{limit:.3g}; expected a smaller run, or raise the budget with --max-work N",
        )


def plan_cost(scene: Scene, pushes: int, runs: int, target_rows: int, guesses: int = 0) -> Cost:
    """``runs`` planner model runs of ``pushes`` pushes of every robot point, each as long
    as walking the longest robot's length (a planned path runs along the target), each
    measured against ``target_rows`` rows, ``guesses`` of them first guesses."""
    state = scene.initial_state()
    longest = max(state.robot_lengths_um().values(), default=0.0)
    steps = min(scene.params.max_steps, math.ceil(longest / scene.params.step_length_um) + 1) * pushes
    one = Cost(visits=float(steps * len(state.positions) * scene.params.substeps), steps=steps, runs=1.0)
    return (one + Cost(rows=target_rows)).times(runs) + Cost(overhead=guesses * PLAN_GUESS_OVERHEAD)


def fit_cost(scene: Scene, runs: int, observed_rows: int) -> Cost:
    """``runs`` model runs of ``scene``, each measured against ``observed_rows`` rows."""
    return (run_cost(scene) + Cost(rows=observed_rows, overhead=FIT_RUN_OVERHEAD)).times(runs)


ROD_STEP_COST = 4_000_000
"""One time step of the rod reference (a banded Newton solve, 15 to 40 iterations with the
compiled energy), in visits: measured by ``python bench/bench_rod.py --letters`` (the
reference rod on Fig. 4B P, U and K, CPU time of the process at load 15 on the 2-core
machine): 5.5, 8.3 and 12.0 ms per step on K, P and U; the slowest, 12 ms at
:data:`VISITS_PER_S`, is 3.6e6 visits, rounded up."""


def loop_cost(
    scene: Scene, rounds: int, plan_runs: int, target_rows: int, *, pushes: int = 1, rod: bool = False
) -> Cost:
    """``loop``: ``rounds`` plans of ``plan_runs`` model runs (:func:`plan_cost`), and the plant's
    pushes (one per round and the open loop's ``pushes``), each as long as the longest robot,
    under the rod at :data:`ROD_STEP_COST` per time step when ``rod``."""
    planning = plan_cost(scene, pushes, plan_runs, target_rows, guesses=1).times(rounds)
    plant = plan_cost(scene, 1, rounds + pushes, target_rows)
    extra = plant.steps * ROD_STEP_COST if rod else 0.0
    return planning + plant + Cost(files=4.0, overhead=extra)
