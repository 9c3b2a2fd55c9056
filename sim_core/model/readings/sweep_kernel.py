"""The compiled sweep kernel (numba) of the ``follow`` and ``two-sided`` readings: the same
sweeps as :func:`sim_core.model.readings.sweeps.relax_plain`, fast.

Imported only when the compiled engine of one of those readings is asked for
(:meth:`sim_core.model.readings.registry.ChainReading.kernel`), so importing
sim_core never needs numba.

:func:`relax_compiled` has the signature of :func:`~sim_core.model.readings.sweeps.relax_plain`
and does, per visit of a point, the same floating-point operations in the
same order (``sqrt``, not ``hypot``; no fastmath, so no reassociation or fused
multiply-add). It may interleave the visits of different sub-steps, but only
in an order where every visit reads exactly the values it reads in the plain
order (see :func:`_sweep`), so results equal the plain path's to the last bit
(the tests require 1e-9 um and check bit equality on long chains).

Plans from :func:`sim_core.model.readings.sweeps.build_plan` (int64 / float64, contiguous)
all share one compiled specialisation; other array types work but compile
their own. Caching on disk: see :mod:`sim_core.model.readings.kernel`.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from . import loop_kernel
from .kernel import _jit, _jit_depending, numba, on_float64
from .loop import PushLoop, tiny_loop
from .loop_kernel import advance_paths, end_of_step
from .sweeps import SweepPlan


@_jit
def _wavefront_ok(
    n_points: int, point: np.ndarray, inner: np.ndarray, outer: np.ndarray, two_sided: bool
) -> bool:
    # True if every point a row reads is written by no row or by a row next to it in
    # the plan (row r - 1 or r + 1), and every point is written by one row only. Holds
    # for a plan with one stress point per robot and no pins; a two-sided plan with two
    # stress points on one robot reads across their boundary, and a follow plan with
    # return sweeps (pins, several stress points) writes points twice: both fail it.
    # Also checks every index (the sweep then indexes without sign checks).
    n = point.shape[0]
    ok_unique = True
    row_of = np.full(n_points, -1, dtype=np.int64)
    for k in range(n):
        if not (0 <= point[k] < n_points and 0 <= inner[k] < n_points and -1 <= outer[k] < n_points):
            raise IndexError("sweep plan refers to a point outside the positions array")
        if row_of[point[k]] >= 0:
            # Written by two rows (a follow plan's return sweep): only the plain
            # order is known to read the right values.
            ok_unique = False
        row_of[point[k]] = k
    ok = ok_unique
    for k in range(n):
        w = row_of[inner[k]]
        if w >= 0 and abs(w - k) != 1:
            ok = False
        if two_sided and outer[k] >= 0:
            w = row_of[outer[k]]
            if w >= 0 and abs(w - k) != 1:
                ok = False
    return ok


@_jit
def _sweep(
    positions: np.ndarray,
    point: np.ndarray,
    inner: np.ndarray,
    outer: np.ndarray,
    rest_inner: np.ndarray,
    limit_inner: np.ndarray,
    rest_outer: np.ndarray,
    limit_outer: np.ndarray,
    alpha: float,
    substeps: int,
    two_sided: bool,
) -> None:
    if point.shape[0] == 0:
        return
    lag = _sweep_lag(positions.shape[0], point, inner, outer, substeps, two_sided)
    _sweep_visits(
        positions, point, inner, outer, rest_inner, limit_inner, rest_outer, limit_outer, alpha, substeps,
        two_sided, lag,
    )


@_jit
def _sweep_lag(
    n_points: int, point: np.ndarray, inner: np.ndarray, outer: np.ndarray, substeps: int, two_sided: bool
) -> int:
    # Visit order. Sub-step j visits row k at "wave" t = k + lag * j; within a wave,
    # sub-steps in ascending order. With lag = n that is the plain order (sub-step by
    # sub-step, row by row). When every row reads only its neighbouring rows
    # (_wavefront_ok), a lag of 1 (follow) or 2 (two-sided, which also reads row k + 1)
    # gives every visit exactly the values it reads in the plain order (row k - 1
    # already in sub-step j, row k + 1 still in sub-step j - 1), so results are
    # bit-identical; but the visits of one wave do not wait for each other, and the CPU
    # overlaps them instead of waiting out each visit's sqrt and division in turn.
    if _wavefront_ok(n_points, point, inner, outer, two_sided) and substeps > 1:
        return 2 if two_sided else 1
    return point.shape[0]


@_jit
def _sweep_visits(
    positions: np.ndarray,
    point: np.ndarray,
    inner: np.ndarray,
    outer: np.ndarray,
    rest_inner: np.ndarray,
    limit_inner: np.ndarray,
    rest_outer: np.ndarray,
    limit_outer: np.ndarray,
    alpha: float,
    substeps: int,
    two_sided: bool,
    lag: int,
) -> None:
    # Every visit of the sub-steps in the order of lag (see _sweep_lag; plan indices checked).
    n = point.shape[0]
    oldest = 0  # the lowest sub-step that still has rows to visit
    for t in range(n + lag * (substeps - 1)):
        if t - lag * oldest >= n:
            oldest += 1
        j = oldest
        k = t - lag * j
        while j < substeps and k >= 0:
            # One visit: statement for statement the loop body of relax_plain.
            # Unsigned: indices were checked, so no negative-index wrap-around per access.
            p = np.uint64(point[k])
            q = np.uint64(inner[k])
            px = positions[p, 0]
            py = positions[p, 1]
            dx = positions[q, 0] - px
            dy = positions[q, 1] - py
            d = math.sqrt(dx * dx + dy * dy)
            s = d - rest_inner[k]
            if s > limit_inner[k]:
                f = alpha * s / d
                px = px + f * dx
                py = py + f * dy
            o = outer[k]
            if two_sided and o >= 0:
                dx = positions[np.uint64(o), 0] - px
                dy = positions[np.uint64(o), 1] - py
                d = math.sqrt(dx * dx + dy * dy)
                s = d - rest_outer[k]
                if s > limit_outer[k]:
                    f = alpha * s / d
                    px = px + f * dx
                    py = py + f * dy
            positions[p, 0] = px
            positions[p, 1] = py
            j += 1
            k -= lag


def relax_compiled(positions: np.ndarray, plan: SweepPlan, alpha: float, substeps: int) -> None:
    """Run ``substeps`` sub-steps of ``plan``, updating ``positions`` (P, 2, um) in place.

    Same contract and results as :func:`sim_core.model.readings.sweeps.relax_plain` (a
    :class:`~sim_core.model.readings.kernel.Kernel` of sweep plans, follow or two-sided). Arguments
    are normalised to one type signature (C-contiguous float64 positions,
    int64 / float64 plan arrays, Python scalars) so a single compiled
    specialisation serves every call and the on-disk cache always matches.
    """
    if len(plan) == 0:
        return
    on_float64(positions, lambda work: _sweep(*_sweep_args(work, plan, alpha, substeps)))


@_jit_depending(loop_kernel.__file__)
def _sweep_push(
    positions: np.ndarray,
    point: np.ndarray,
    inner: np.ndarray,
    outer: np.ndarray,
    rest_inner: np.ndarray,
    limit_inner: np.ndarray,
    rest_outer: np.ndarray,
    limit_outer: np.ndarray,
    alpha: float,
    substeps: int,
    two_sided: bool,
    stress: np.ndarray,
    offsets: np.ndarray,
    way_x: np.ndarray,
    way_y: np.ndarray,
    cum: np.ndarray,
    known: np.ndarray,
    arc: np.ndarray,
    step_length: float,
    robot_start: np.ndarray,
    robot_stop: np.ndarray,
    rest_um: np.ndarray,
    threshold: float,
    tolerance: float,
    released: bool,
    release_step: int,
    max_steps: int,
    steps: int,
    step_cap: int,
    frames: np.ndarray,
) -> tuple[int, int, float]:
    # PushRun.step, time step after time step: advance the paths, relax, the stop rules.
    lag = _sweep_lag(positions.shape[0], point, inner, outer, substeps, two_sided)
    before = np.empty_like(positions)
    n = steps
    move = 0.0
    while n - steps < step_cap and (frames.shape[0] == 0 or n - steps < frames.shape[0]):
        n += 1
        before[:, :] = positions
        advance_paths(positions, stress, offsets, way_x, way_y, cum, known, arc, step_length, n)
        if point.shape[0] > 0:
            _sweep_visits(
                positions, point, inner, outer, rest_inner, limit_inner, rest_outer, limit_outer, alpha,
                substeps, two_sided, lag,
            )
        code, move = end_of_step(
            positions, before, n, offsets, cum, known, arc, robot_start, robot_stop, rest_um, threshold,
            tolerance, released, release_step, max_steps,
        )
        if code == 4:
            return n, code, move
        if frames.shape[0] > 0:
            frames[n - steps - 1, :, :] = positions
        if code != 0:
            return n, code, move
    return n, 0, move


def sweep_push(
    positions: np.ndarray, plan: SweepPlan, alpha: float, substeps: int, loop: PushLoop, steps: int,
    step_cap: int, frames: np.ndarray,
) -> tuple[int, int, float]:
    """Run time steps ``steps + 1 ..`` of a sweep push in one call (a :data:`.loop.WholePush`).

    Bit-identical to as many calls of :meth:`sim_core.model.push.PushRun.step` with
    :func:`relax_compiled`; ``positions`` must be C-contiguous float64 (the push's own array is).
    """
    if positions.dtype != np.float64 or not positions.flags.c_contiguous or not positions.flags.writeable:
        raise TypeError("a whole push needs the positions as a writable C-contiguous float64 array")
    args = _sweep_args(positions, plan, alpha, substeps)
    return _sweep_push(*args, *loop.args(), int(steps), int(step_cap), frames)


def _sweep_args(positions: np.ndarray, plan: SweepPlan, alpha: float, substeps: int) -> tuple[Any, ...]:
    """The arguments of ``_sweep``, in its one type signature (the on-disk cache key)."""
    return (
        positions,
        plan.point,
        plan.inner,
        plan.outer,
        plan.rest_inner,
        plan.limit_inner,
        plan.rest_outer,
        plan.limit_outer,
        float(alpha),
        int(substeps),
        bool(plan.two_sided),
    )


def _tiny_plan() -> tuple[np.ndarray, SweepPlan]:
    """A three-point chain, stress point 0, in the canonical argument types (two-sided)."""
    positions = np.array([[0.0, 1.0], [5.0, 0.0], [10.0, 0.0]])
    i64 = np.int64
    f64 = np.float64
    plan = SweepPlan(
        point=np.array([1, 2], dtype=i64),
        inner=np.array([0, 1], dtype=i64),
        outer=np.array([2, -1], dtype=i64),
        rest_inner=np.array([5.0, 5.0], dtype=f64),
        rest_outer=np.array([5.0, 0.0], dtype=f64),
        limit_inner=np.array([0.25, 0.25], dtype=f64),
        limit_outer=np.array([0.25, 0.0], dtype=f64),
        two_sided=True,
    )
    return positions, plan


def signatures() -> list[tuple[Any, tuple[object, ...]]]:
    """Each compiled function of this module with its one argument signature (the cache key)."""
    positions, plan = _tiny_plan()
    relax = _sweep_args(positions, plan, 0.5, 1)
    push = (*relax, *_tiny_loop(positions).args(), 0, 1, np.zeros((0, 3, 2)))
    return [
        (_sweep, tuple(numba.typeof(a) for a in relax)),
        (_sweep_push, tuple(numba.typeof(a) for a in push)),
    ]


def _tiny_loop(positions: np.ndarray) -> PushLoop:
    """The tiny chain's loop: its stress point 0 walks 1 um, the chain's rest lengths 5 um."""
    return tiny_loop(positions, 0, np.array([5.0, 5.0, np.nan]))


def warm_up() -> None:
    """Compile the sweep, or load it from the disk cache, by running it on a tiny chain."""
    positions, plan = _tiny_plan()
    relax_compiled(positions, plan, 0.5, 1)
    relax_compiled(positions, replace(plan, two_sided=False), 0.5, 1)
    sweep_push(positions, plan, 0.5, 1, _tiny_loop(positions), 0, 3, np.zeros((0, 3, 2)))
