"""A scene's pushes for many parameter sets at once: the batched counterpart of ``run_scene``.

Variants of one scene that share the robots (the same reading and rest length, so the same
resampled chain) and the pushes, and differ only in model numbers (alpha, threshold, sub-steps,
speed, dt, step limit, tolerance), run each push in one compiled call over all of them (the
reading's batched push, :mod:`sim_core.model.readings.batch`): positions as a (V, P, 2) array,
one stop rule per variant. Each variant's positions, steps and stop reasons are bit-identical
to those of :func:`sim_core.model.runner.run_scene` on that variant alone, because each runs the
very compiled whole push a one-at-a-time run uses, with the same inputs.

A later push resolves its stress points (``near_um``) and starts its paths from each
variant's own positions; variants whose stress points resolve differently run as separate
batches. The plain engine uses the reading's NumPy batched push where it has one (``net``:
:mod:`sim_core.model.readings.net_batch_plain`, bit-identical to the plain one-at-a-time run).
Where no batched push exists (no numba, a reading without one under the plain engine, the
rod) :func:`run_scene_batch` returns None and the caller runs the variants one at a time.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim_core.errors import InputError
from sim_core.model.readings.batch import PushBatch
from sim_core.model.readings.loop import REASONS, push_loop
from sim_core.model.readings.registry import ChainReading, get

from .chain import ChainState, RobotSlice
from .params import ModelParams
from .path import StressPath
from .push import apply_pins
from .specs import PushSpec, Scene

BATCH_ROWS = 256
"""Variants per compiled call: a call of Fig. 2A's 256 variants is about 6 M point visits
(tens of ms), so Ctrl+C, which waits for a compiled call to return, is never kept waiting."""

PLAIN_BATCH_ROWS = 1024
"""Variants per NumPy batched call: NumPy checks for Ctrl+C between its operations, so the rows
are chosen for speed (each operation's fixed cost spread over more variants, its arrays still in
the cache): Fig. 2A x 4,096 thresholds took 5.2, 2.1, 1.7, 2.1 s CPU at 64, 256, 1,024, 4,096 rows
(load 9-10 on the 2-core machine)."""


@dataclass(frozen=True)
class BatchOutcome:
    """One variant's run: final (P, 2) positions (um, every robot's points in order), the time
    steps and the stop reason of each push, and (when asked for) the (P, 2) positions after
    each push, the last one equal to ``final``."""

    final: np.ndarray
    steps: tuple[int, ...]
    reasons: tuple[str, ...]
    after_pushes: tuple[np.ndarray, ...] = ()


def run_scene_batch(
    scene: Scene, params: Sequence[ModelParams], engine: str = "auto", *, keep_pushes: bool = False
) -> list[BatchOutcome | InputError] | None:
    """Run every push of ``scene`` under each of ``params`` (one variant each), batched.

    With ``keep_pushes`` each outcome also holds the positions after every push (what a fit
    compares with one observed shape per push).

    All ``params`` must share the reading and the rest length (ValueError otherwise). Returns per
    variant its :class:`BatchOutcome`, or the :class:`InputError` ``run_scene`` would raise for
    it (a push that cannot start); None when ``engine`` gives no batched push for the reading.
    """
    if not params:
        return []
    first = params[0]
    if any(p.reading != first.reading or p.rest_length_um != first.rest_length_um for p in params):
        raise ValueError("batched variants must share the reading and the rest length")
    reading = get(first.reading)
    if not isinstance(reading, ChainReading):
        return None
    batch_fn = reading.batch_push(engine)
    if batch_fn is None:
        return None
    block = PLAIN_BATCH_ROWS if batch_fn is reading.batch_push("plain") else BATCH_ROWS
    state = scene.with_params(first).initial_state()
    pos = np.repeat(state.positions[None, :, :], len(params), axis=0)
    steps: list[list[int]] = [[] for _ in params]
    reasons: list[list[str]] = [[] for _ in params]
    errors: dict[int, InputError] = {}
    after: list[list[np.ndarray]] = [[] for _ in params]
    for i, spec in enumerate(scene.pushes):
        apply_pins(state, spec)
        live = np.array([v for v in range(len(params)) if v not in errors], dtype=np.int64)
        stress = _resolve_stress(state, pos[live], spec)
        keys, which = np.unique(stress, axis=0, return_inverse=True)
        for g, key in enumerate(keys.tolist()):
            members = live[which.reshape(-1) == g]
            problem = _stress_problem(state, key)
            if problem is not None:
                err = InputError(scene.source or scene.name, f"pushes[{i}].stress", problem)
                errors.update({int(v): err for v in members})
                continue
            plan, robots = reading.plan(state, key, first.threshold)
            for at in range(0, len(members), block):
                rows = members[at : at + block]
                batch = _push_batch(state, pos, rows, key, spec, [params[v] for v in rows], robots)
                part = pos[rows]
                n, codes = batch_fn(part, plan, batch)
                pos[rows] = part
                for v, n_v, code in zip(rows.tolist(), n.tolist(), codes.tolist()):
                    steps[v].append(n_v)
                    reasons[v].append(REASONS[code - 1])
        if keep_pushes:
            for v in live.tolist():
                after[v].append(pos[v].copy())
    return _outcomes(pos, steps, reasons, after, errors)


def _outcomes(
    pos: np.ndarray,
    steps: list[list[int]],
    reasons: list[list[str]],
    after: list[list[np.ndarray]],
    errors: dict[int, InputError],
) -> list[BatchOutcome | InputError]:
    """Per variant (row of ``pos``, (V, P, 2) um) its outcome, or the error that stopped it."""
    return [
        errors[v]
        if v in errors
        else BatchOutcome(pos[v].copy(), tuple(steps[v]), tuple(reasons[v]), tuple(after[v]))
        for v in range(len(pos))
    ]


def _resolve_stress(state: ChainState, pos: np.ndarray, spec: PushSpec) -> np.ndarray:
    """(V, S) flat stress indices per variant of ``pos`` (V, P, 2): what
    :func:`sim_core.model.push.resolve_stress` gives on each variant's positions."""
    out = np.empty((len(pos), len(spec.stress)), dtype=np.int64)
    for k, s in enumerate(spec.stress):
        robot = state.robot(s.robot)
        if s.index is not None:
            out[:, k] = robot.start + s.index
            continue
        assert s.near_um is not None
        d = pos[:, robot.start : robot.stop, :] - np.asarray(s.near_um, dtype=np.float64)
        dist2 = d[:, :, 0] * d[:, :, 0] + d[:, :, 1] * d[:, :, 1]
        dist2[:, state.pinned[robot.start : robot.stop]] = np.inf
        out[:, k] = robot.start + np.argmin(dist2, axis=1)  # ties to the lower index, as per variant
    return out


def _stress_problem(state: ChainState, stress: Sequence[int]) -> str | None:
    """Why a push cannot start on ``stress`` (the words of ``PushRun``), or None."""
    if len(set(stress)) != len(stress) or not stress:
        return "a push needs one or more distinct stress points"
    for s in stress:
        if state.pinned[s]:
            return f"stress point {s} is pinned"
    return None


def _push_batch(
    state: ChainState,
    pos: np.ndarray,
    rows: np.ndarray,
    stress: Sequence[int],
    spec: PushSpec,
    params: Sequence[ModelParams],
    robots: Sequence[RobotSlice],
) -> PushBatch:
    """The batch of variants ``rows`` of ``pos`` for push ``spec`` (their paths start where their
    stress points are: built once when every variant's start is the same to the bit)."""
    starts = pos[rows][:, list(stress), :]
    shared = bool(np.all(starts.view(np.uint64) == starts[:1].view(np.uint64)))
    loops = []
    for v in range(1 if shared else len(rows)):
        paths = [StressPath(starts[v, k], params[v].step_length_um) for k in range(len(stress))]
        for k, s in enumerate(spec.stress):
            for xy, known in zip(s.path_um, s.path_steps or (0,) * len(s.path_um)):
                paths[k].add(xy, known)
        loops.append(
            push_loop(
                stress,
                paths,
                [(r.start, r.stop) for r in robots],
                state.rest_um,
                step_length_um=params[v].step_length_um,
                threshold=params[v].threshold,
                tolerance_um=params[v].tolerance_um,
                released=True,
                release_step=spec.release_step,
                max_steps=params[v].max_steps,
            )
        )
    many = len(rows)

    def per_variant(name: str) -> np.ndarray:
        arrays = [getattr(loop, name) for loop in loops]
        return np.tile(arrays[0], (many, 1)) if shared else np.stack(arrays)

    return PushBatch(
        alpha=np.array([p.alpha for p in params], dtype=np.float64),
        substeps=np.array([p.substeps for p in params], dtype=np.int64),
        threshold=np.array([p.threshold for p in params], dtype=np.float64),
        tolerance_um=np.array([p.tolerance_um for p in params], dtype=np.float64),
        step_length_um=np.array([p.step_length_um for p in params], dtype=np.float64),
        max_steps=np.array([p.max_steps for p in params], dtype=np.int64),
        way_x=per_variant("way_x"),
        way_y=per_variant("way_y"),
        cum=per_variant("cum"),
        arc=per_variant("arc"),
        loop=loops[0],
    )
