"""The ``net`` reading's batched push in NumPy: many variants of one push, vectorised across them.

The plain counterpart of :mod:`.net_batch_kernel` for small and middle sweeps, where importing
numba and loading its cache (about 2.6 s of CPU) costs more than the whole push. Positions are
held transposed, as (P, L) x and y arrays over the L variants still running, so a spring's
neighbours are adjacent rows and every operation is one contiguous slice over points and
variants at once; a variant that ends is written out and dropped from the working arrays
(:class:`_Live`), so the arrays shrink as the batch finishes.

Per variant every element goes through the operations of :class:`sim_core.model.push.PushRun`
with :func:`.net.relax_net_plain`, in their order, so each variant's bits are those of its own
run: the path advance of :class:`sim_core.model.path.StressPath`; the Jacobi sub-steps (a
variant with fewer sub-steps than the batch's largest keeps its positions past its own count);
the largest move and the stop rules. The one rearrangement is exact: each spring (i, i + 1) is
computed once, and its pull on point i is the negation of its pull on point i + 1 (``a - b`` is
``-(b - a)`` and ``f * -d`` is ``-(f * d)`` to the bit), added as ``0.0 - pull`` where the
reference adds ``0.0 + pull`` of the negated difference; both give +0.0 for a zero pull. Only
elementwise operations and maxima are used (a maximum does not depend on its order).
"""

from __future__ import annotations

import numpy as np

from .batch import PushBatch, check_positions
from .loop import REASONS, RUNNING
from .net import NetPlan

__all__ = ["net_push_batch_plain"]

DIVERGED_UM = 1e12
"""The same limit as :data:`sim_core.model.push.DIVERGED_UM` (a test holds them equal)."""

_CODE = {reason: 1 + k for k, reason in enumerate(REASONS)}


def net_push_batch_plain(
    positions: np.ndarray, plan: NetPlan, batch: PushBatch
) -> tuple[np.ndarray, np.ndarray]:
    """Run every variant of ``batch`` (a :data:`.batch.BatchPush`): ``positions`` (V, P, 2, um) and
    ``batch.arc`` updated in place; returns (V,) int64 steps and stop codes.

    The plan's limits are ignored: each variant's are ``batch.threshold[v] * rest``.
    """
    check_positions(positions, batch)
    steps = np.zeros(len(batch), dtype=np.int64)
    codes = np.full(len(batch), RUNNING, dtype=np.int64)
    live = _Live(positions, plan, batch)
    springs = _Springs(plan, positions.shape[1])
    n = 0
    while live.count:
        n += 1
        np.copyto(live.bx, live.x)
        np.copyto(live.by, live.y)
        _advance_paths(live, batch, n)
        if len(plan):
            springs.relax(live)
        code = _end_of_step(live, batch, n)
        back = np.flatnonzero(code == _CODE["diverged"])
        if len(back):
            live.x[:, back] = live.bx[:, back]
            live.y[:, back] = live.by[:, back]
        ended = np.flatnonzero(code != RUNNING)
        if len(ended):
            ids = live.ids[ended]
            steps[ids] = n
            codes[ids] = code[ended]
            live.finish(ended, positions, batch)
    return steps, codes


class _Live:
    """The variants still running: their (P, L) positions (and the step's start), their numbers,
    paths and arcs, and their places ``ids`` in the batch. :meth:`finish` writes variants out and
    drops them, so every array holds running variants only."""

    def __init__(self, positions: np.ndarray, plan: NetPlan, batch: PushBatch) -> None:
        self.ids = np.arange(len(batch))
        self.x = np.ascontiguousarray(positions[:, :, 0].T)
        self.y = np.ascontiguousarray(positions[:, :, 1].T)
        self.bx = np.empty_like(self.x)
        self.by = np.empty_like(self.y)
        self.alpha = batch.alpha.copy()
        self.substeps = batch.substeps.copy()
        self.threshold = batch.threshold.copy()
        self.tolerance = batch.tolerance_um.copy()
        self.step_length = batch.step_length_um.copy()
        self.max_steps = batch.max_steps.copy()
        self.way_x, self.way_y, self.cum = batch.way_x, batch.way_y, batch.cum
        self.arc = batch.arc.copy()
        # (P - 1, L) deadbands of the springs (i, i + 1): threshold * rest, the product each
        # variant's own plan holds; +inf where (i, i + 1) is no spring of the plan (never acts).
        rest = _spring_rest(plan, positions.shape[1])
        with np.errstate(invalid="ignore"):  # 0 * inf: a variant at threshold 0 off the springs
            self.limit = np.where(np.isfinite(rest)[:, None], rest[:, None] * self.threshold[None, :], np.inf)
        self.rest = np.where(np.isfinite(rest), rest, 0.0)[:, None]

    @property
    def count(self) -> int:
        return len(self.ids)

    def finish(self, ended: np.ndarray, positions: np.ndarray, batch: PushBatch) -> None:
        """Write the variants at working columns ``ended`` into ``positions`` and ``batch.arc``,
        then keep only the others."""
        ids = self.ids[ended]
        positions[ids, :, 0] = self.x[:, ended].T
        positions[ids, :, 1] = self.y[:, ended].T
        batch.arc[ids] = self.arc[ended]
        keep = np.ones(self.count, dtype=bool)
        keep[ended] = False
        if not keep.any():
            self.ids = self.ids[:0]
            return
        self.ids = self.ids[keep]
        self.x = np.ascontiguousarray(self.x[:, keep])
        self.y = np.ascontiguousarray(self.y[:, keep])
        self.bx = np.empty_like(self.x)
        self.by = np.empty_like(self.y)
        self.limit = np.ascontiguousarray(self.limit[:, keep])
        for name in ("alpha", "substeps", "threshold", "tolerance", "step_length", "max_steps"):
            setattr(self, name, getattr(self, name)[keep])
        self.way_x, self.way_y, self.cum = self.way_x[keep], self.way_y[keep], self.cum[keep]
        self.arc = self.arc[keep]


def _spring_rest(plan: NetPlan, points: int) -> np.ndarray:
    """(P - 1,) rest length of spring (i, i + 1) where it pulls a point of the plan, +inf elsewhere
    (between robots, or springs of robots the push leaves alone)."""
    rest = np.full(max(points - 1, 0), np.inf)
    has_left = plan.left >= 0
    rest[plan.left[has_left]] = plan.rest_left[has_left]
    has_right = plan.right >= 0
    rest[plan.point[has_right]] = plan.rest_right[has_right]
    return rest


def _runs(point: np.ndarray) -> list[tuple[int, int]]:
    """The sorted flat indices ``point`` as ``(start, stop)`` runs of consecutive indices."""
    if len(point) == 0:
        return []
    cuts = np.flatnonzero(np.diff(point) != 1) + 1
    starts = np.concatenate([[0], cuts])
    stops = np.concatenate([cuts, [len(point)]])
    return [(int(point[a]), int(point[b - 1]) + 1) for a, b in zip(starts, stops)]


class _Springs:
    """The Jacobi sub-steps of the plan on the live variants, one spring (i, i + 1) per row."""

    def __init__(self, plan: NetPlan, points: int) -> None:
        # The free points as runs of consecutive indices: each run is moved with slices.
        self.runs = _runs(np.sort(plan.point))
        self.points = points

    def relax(self, live: _Live) -> None:
        """The sub-steps of every live variant, on ``live.x``, ``live.y`` in place."""
        x, y = live.x, live.y
        shape = (self.points - 1, live.count)
        dx, dy, d, s = (np.empty(shape) for _ in range(4))
        fx, fy = np.empty(x.shape), np.empty(x.shape)
        acts = np.empty(shape, dtype=bool)
        idle = np.empty(shape, dtype=bool)
        alpha = live.alpha[None, :]
        count = live.substeps
        for k in range(int(count.max(initial=0))):
            on = None if count.min() > k else (count > k)[None, :]  # fewer sub-steps stop here
            np.subtract(x[1:], x[:-1], out=dx)
            np.subtract(y[1:], y[:-1], out=dy)
            np.multiply(dx, dx, out=d)
            np.multiply(dy, dy, out=s)
            np.add(d, s, out=d)
            np.sqrt(d, out=d)
            np.subtract(d, live.rest, out=s)
            np.greater(s, live.limit, out=acts)
            with np.errstate(divide="ignore", invalid="ignore"):  # d > l > 0 wherever it acts
                np.divide(s, d, out=s)
            # The pull of spring (i, i + 1) on point i + 1 toward i; 0 where it does not act.
            np.multiply(s, dx, out=dx)
            np.multiply(s, dy, out=dy)
            np.logical_not(acts, out=idle)
            np.copyto(dx, 0.0, where=idle)
            np.copyto(dy, 0.0, where=idle)
            # As relax_net_plain: 0.0 + left, then + right (the scalar visit's order and zeros).
            for f, pull in ((fx, dx), (fy, dy)):
                f[0] = 0.0
                np.subtract(0.0, pull, out=f[1:])
                np.add(f[:-1], pull, out=f[:-1])
                np.multiply(f, alpha, out=f)
            for a, b in self.runs:
                np.add(x[a:b], fx[a:b], out=x[a:b], where=True if on is None else on)
                np.add(y[a:b], fy[a:b], out=y[a:b], where=True if on is None else on)


def _advance_paths(live: _Live, batch: PushBatch, n: int) -> None:
    """Move the stress points of the live variants along their paths for time step ``n``
    (``StressPath.advance``: the arc walked, capped at the waypoints known, then the point on it)."""
    loop = batch.loop
    rows = np.arange(live.count)
    cum, wx, wy = live.cum, live.way_x, live.way_y
    for k, s in enumerate(loop.stress.tolist()):
        a, b = int(loop.offsets[k]), int(loop.offsets[k + 1])
        # available_um: the waypoints known before step n (bisect_left(known_after, n) - 1).
        m = a + int(np.searchsorted(loop.known[a:b], n)) - 1
        limit = cum[:, m]
        walked = live.arc[:, k] + live.step_length
        arc = np.where(limit < walked, limit, walked)  # Python's min(walked, limit)
        live.arc[:, k] = arc
        end = arc >= cum[:, b - 1]
        # bisect_right(cum, arc) - 1 per variant: how many waypoints lie at or before arc, less one.
        j = np.minimum(a + np.sum(cum[:, a:b] <= arc[:, None], axis=1) - 1, b - 2)
        j1 = np.minimum(j + 1, b - 1)
        c0, c1 = cum[rows, j], cum[rows, j1]
        with np.errstate(divide="ignore", invalid="ignore"):  # only where the path has not ended
            t = (arc - c0) / (c1 - c0)
            sx = wx[rows, j] + (wx[rows, j1] - wx[rows, j]) * t
            sy = wy[rows, j] + (wy[rows, j1] - wy[rows, j]) * t
        live.x[s] = np.where(end, wx[:, b - 1], sx)
        live.y[s] = np.where(end, wy[:, b - 1], sy)


def _end_of_step(live: _Live, batch: PushBatch, n: int) -> np.ndarray:
    """(L,) stop codes of the live variants after step ``n`` (``RUNNING``: go on), the rules of
    ``PushRun.step`` in its order: diverged, then (path done) within threshold or fixed point, then
    the step limit."""
    x, y = live.x, live.y
    dx = x - live.bx
    dy = y - live.by
    np.multiply(dx, dx, out=dx)
    np.multiply(dy, dy, out=dy)
    move = np.sqrt(np.max(np.add(dx, dy, out=dx), axis=0, initial=0.0))
    wide = np.maximum(np.max(np.abs(x), axis=0, initial=0.0), np.max(np.abs(y), axis=0, initial=0.0))
    # NaN fails both comparisons (np.max and np.maximum carry it), as in PushRun.step.
    diverged = ~(move <= DIVERGED_UM) | ~(wide <= DIVERGED_UM)
    code = np.full(live.count, RUNNING, dtype=np.int64)
    done = _path_finished(live, batch, n)
    if done.any():
        within = done & _within_threshold(live, batch)
        code[within] = _CODE["within_threshold"]
        code[done & ~within & (move <= live.tolerance)] = _CODE["fixed_point"]
    code[(code == RUNNING) & (n >= live.max_steps)] = _CODE["step_limit"]
    code[diverged] = _CODE["diverged"]
    return code


def _path_finished(live: _Live, batch: PushBatch, n: int) -> np.ndarray:
    """(L,) True where released, past the release step and every path at its last waypoint, none pending."""
    loop = batch.loop
    done = np.full(live.count, bool(loop.released and loop.release_step < n))
    for k in range(len(loop.stress)):
        last = int(loop.offsets[k + 1]) - 1
        done &= (live.arc[:, k] >= live.cum[:, last]) & bool(loop.known[last] < n)
    return done


def _within_threshold(live: _Live, batch: PushBatch) -> np.ndarray:
    """(L,) True where no spring of the push's robots is beyond its deadband
    (``ChainState.max_stretch_excess <= 0``: ``length - rest - threshold * rest`` per spring)."""
    loop = batch.loop
    threshold = live.threshold[None, :]
    worst = np.full(live.count, -np.inf)
    for a, b in zip(loop.robot_start.tolist(), loop.robot_stop.tolist()):
        if b - a < 2:
            continue
        dx = np.diff(live.x[a:b], axis=0)
        dy = np.diff(live.y[a:b], axis=0)
        rest = loop.rest_um[a : b - 1][:, None]
        excess = np.sqrt(dx * dx + dy * dy) - rest - threshold * rest
        worst = np.maximum(worst, np.max(excess, axis=0))
    return worst <= 0
