"""The ``net`` reading's batched push in NumPy: many variants of one push, vectorised across them.

The plain counterpart of :mod:`.net_batch_kernel` for small sweeps, where importing numba and
loading its cache costs more than the whole push. Positions are held as (V, P) x and y arrays;
each time step works on the variants still running, and a variant ends on its own stop rule.
Per variant every element goes through the operations of :class:`sim_core.model.push.PushRun`
with :func:`.net.relax_net_plain`, in their order: the path advance of
:class:`sim_core.model.path.StressPath`, the Jacobi sub-steps (a variant with fewer sub-steps
than the batch's largest keeps its positions in the sub-steps past its own count), the largest
move and the stop rules. Only elementwise operations and maxima are used (a maximum's value does
not depend on the order it is taken in), so each variant's bits are those of its own run.
"""

from __future__ import annotations

import numpy as np

from .batch import PushBatch, check_positions, variant_limits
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
    v = len(batch)
    x = positions[:, :, 0].copy()
    y = positions[:, :, 1].copy()
    steps = np.zeros(v, dtype=np.int64)
    codes = np.full(v, RUNNING, dtype=np.int64)
    springs = _Springs(plan, batch)
    n = 0
    while True:
        live = np.flatnonzero(codes == RUNNING)
        if len(live) == 0:
            break
        n += 1
        bx, by = x[live], y[live]
        ax, ay = bx.copy(), by.copy()
        _advance_paths(ax, ay, batch, live, n)
        if len(plan):
            springs.relax(ax, ay, live)
        code = _end_of_step(ax, ay, bx, by, batch, live, n)
        back = code == _CODE["diverged"]
        ax[back], ay[back] = bx[back], by[back]
        x[live], y[live] = ax, ay
        steps[live] = n
        codes[live] = code
    positions[:, :, 0] = x
    positions[:, :, 1] = y
    return steps, codes


class _Springs:
    """The plan's two springs per row as 2n-entry arrays (left pulls, then right ones), as
    :func:`.net.relax_net_plain` lays them out, with per-variant deadbands and numbers."""

    def __init__(self, plan: NetPlan, batch: PushBatch) -> None:
        self.n = len(plan.point)
        self.point = np.concatenate([plan.point, plan.point])
        self.has = np.concatenate([plan.left >= 0, plan.right >= 0])
        # A missing neighbour reads the point itself (distance 0); its pull is masked off.
        self.other = np.where(self.has, np.concatenate([plan.left, plan.right]), self.point)
        self.rest = np.concatenate([plan.rest_left, plan.rest_right])
        # Each variant's deadband bits are those of its own plan (threshold * rest per element).
        limits = [variant_limits(batch.threshold, rest) for rest in (plan.rest_left, plan.rest_right)]
        self.limit = np.concatenate(limits, axis=1)
        self.inner = plan.point
        self.alpha = batch.alpha
        self.substeps = batch.substeps

    def relax(self, x: np.ndarray, y: np.ndarray, live: np.ndarray) -> None:
        """The sub-steps of the variants ``live`` on their (L, P) coordinates ``x``, ``y``, in place."""
        n = self.n
        alpha = self.alpha[live][:, None]
        count = self.substeps[live]
        limit = self.limit[live]
        for k in range(int(count.max(initial=0))):
            on = (count > k)[:, None]  # variants with fewer sub-steps stop moving here
            px = x[:, self.point]
            py = y[:, self.point]
            dx = x[:, self.other] - px
            dy = y[:, self.other] - py
            d = np.sqrt(dx * dx + dy * dy)
            s = d - self.rest
            acts = self.has & (s > limit)
            f = np.divide(s, d, out=np.zeros_like(s), where=acts)  # d > l > 0 wherever it acts
            pull_x = np.where(acts, f * dx, 0.0)
            pull_y = np.where(acts, f * dy, 0.0)
            # As relax_net_plain: 0.0 + left, then + right (the scalar visit's order and zeros).
            fx = (0.0 + pull_x[:, :n]) + pull_x[:, n:]
            fy = (0.0 + pull_y[:, :n]) + pull_y[:, n:]
            x[:, self.inner] = np.where(on, px[:, :n] + alpha * fx, px[:, :n])
            y[:, self.inner] = np.where(on, py[:, :n] + alpha * fy, py[:, :n])


def _advance_paths(x: np.ndarray, y: np.ndarray, batch: PushBatch, live: np.ndarray, n: int) -> None:
    """Move the stress points of the variants ``live`` along their paths for time step ``n``
    (``StressPath.advance``: the arc walked, capped at the waypoints known, then the point on it)."""
    loop = batch.loop
    rows = np.arange(len(live))
    for k, s in enumerate(loop.stress.tolist()):
        a, b = int(loop.offsets[k]), int(loop.offsets[k + 1])
        # available_um: the waypoints known before step n (bisect_left(known_after, n) - 1).
        m = a + int(np.searchsorted(loop.known[a:b], n)) - 1
        cum = batch.cum[live]
        limit = cum[:, m]
        walked = batch.arc[live, k] + batch.step_length_um[live]
        arc = np.where(limit < walked, limit, walked)  # Python's min(walked, limit)
        batch.arc[live, k] = arc
        end = arc >= cum[:, b - 1]
        # bisect_right(cum, arc) - 1 per variant: how many waypoints lie at or before arc, less one.
        j = np.minimum(a + np.sum(cum[:, a:b] <= arc[:, None], axis=1) - 1, b - 2)
        j1 = np.minimum(j + 1, b - 1)
        wx, wy = batch.way_x[live], batch.way_y[live]
        c0, c1 = cum[rows, j], cum[rows, j1]
        with np.errstate(divide="ignore", invalid="ignore"):  # only where the path has not ended
            t = (arc - c0) / (c1 - c0)
            sx = wx[rows, j] + (wx[rows, j1] - wx[rows, j]) * t
            sy = wy[rows, j] + (wy[rows, j1] - wy[rows, j]) * t
        x[:, s] = np.where(end, wx[:, b - 1], sx)
        y[:, s] = np.where(end, wy[:, b - 1], sy)


def _end_of_step(
    x: np.ndarray, y: np.ndarray, bx: np.ndarray, by: np.ndarray, batch: PushBatch, live: np.ndarray, n: int
) -> np.ndarray:
    """(L,) stop codes of the variants ``live`` after step ``n`` (``RUNNING``: go on), the rules of
    ``PushRun.step`` in its order: diverged, then (path done) within threshold or fixed point, then
    the step limit."""
    dx = x - bx
    dy = y - by
    move = np.sqrt(np.max(dx * dx + dy * dy, axis=1, initial=0.0))
    wide = np.maximum(np.max(np.abs(x), axis=1, initial=0.0), np.max(np.abs(y), axis=1, initial=0.0))
    # NaN fails both comparisons (np.max and np.maximum carry it), as in PushRun.step.
    diverged = ~(move <= DIVERGED_UM) | ~(wide <= DIVERGED_UM)
    code = np.full(len(live), RUNNING, dtype=np.int64)
    done = _path_finished(batch, live, n)
    if done.any():
        within = done & _within_threshold(x, y, batch, live)
        code[within] = _CODE["within_threshold"]
        code[done & ~within & (move <= batch.tolerance_um[live])] = _CODE["fixed_point"]
    code[(code == RUNNING) & (n >= batch.max_steps[live])] = _CODE["step_limit"]
    code[diverged] = _CODE["diverged"]
    return code


def _path_finished(batch: PushBatch, live: np.ndarray, n: int) -> np.ndarray:
    """(L,) True where released, past the release step and every path at its last waypoint, none pending."""
    loop = batch.loop
    done = np.full(len(live), bool(loop.released and loop.release_step < n))
    for k in range(len(loop.stress)):
        last = int(loop.offsets[k + 1]) - 1
        done &= (batch.arc[live, k] >= batch.cum[live, last]) & bool(loop.known[last] < n)
    return done


def _within_threshold(x: np.ndarray, y: np.ndarray, batch: PushBatch, live: np.ndarray) -> np.ndarray:
    """(L,) True where no spring of the push's robots is beyond its deadband
    (``ChainState.max_stretch_excess <= 0``: ``length - rest - threshold * rest`` per spring)."""
    loop = batch.loop
    threshold = batch.threshold[live][:, None]
    worst = np.full(len(live), -np.inf)
    for a, b in zip(loop.robot_start.tolist(), loop.robot_stop.tolist()):
        if b - a < 2:
            continue
        dx = np.diff(x[:, a:b], axis=1)
        dy = np.diff(y[:, a:b], axis=1)
        rest = loop.rest_um[a : b - 1]
        excess = np.sqrt(dx * dx + dy * dy) - rest - threshold * rest
        worst = np.maximum(worst, np.max(excess, axis=1))
    return worst <= 0
