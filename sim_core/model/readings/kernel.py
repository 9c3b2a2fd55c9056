"""The compiled relaxation kernels (numba): the same sweeps as ``relax_plain`` and ``relax_net_plain``, fast.

:func:`relax_compiled` has the signature of :func:`sim_core.model.readings.sweeps.relax_plain`
and does, per visit of a point, the same floating-point operations in the
same order (``sqrt``, not ``hypot``; no fastmath, so no reassociation or fused
multiply-add). It may interleave the visits of different sub-steps, but only
in an order where every visit reads exactly the values it reads in the plain
order (see :func:`_sweep`), so results equal the plain path's to the last bit
(the tests require 1e-9 um and check bit equality on long chains). The engine
registry (:mod:`sim_core.model.readings.registry`) offers it as the ``"compiled"`` engine,
which ``get_engine("auto")`` then picks.

Plans from :func:`sim_core.model.readings.sweeps.build_plan` (int64 / float64, contiguous)
all share one compiled specialisation; other array types work but compile
their own.

Compiled code is cached on disk (``cache=True``): numba writes it to
``__pycache__`` beside this file, or, when that folder is not writable (an
installed read-only copy), to a per-user cache folder (``NUMBA_CACHE_DIR``
when set, else numba's own user cache directory). A cache entry is only used
by the same numba version on the same CPU model; otherwise the first call
compiles again (a few seconds). :func:`compile_status` tells which case
applies so a front end can say "compiling" instead of looking frozen, and
:func:`warm_up` does the compile (or the load) up front.

Without numba this module still imports: :func:`compile_status` says
``"unavailable"``, :func:`warm_up` does nothing, the registry offers no
compiled engine and ``get_engine("auto")`` gives the plain path.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from .net import NetPlan
from .sweeps import SweepPlan

try:
    import numba
except ImportError:  # the plain path still works; see compile_status()
    numba = None


def _jit(fn: Callable[..., Any]) -> Callable[..., Any]:
    # No fastmath: no reassociation and no fused multiply-add, so the arithmetic is
    # exactly that of relax_plain. Without numba the functions stay plain Python (unused).
    if numba is None:
        return fn
    try:
        return numba.njit(cache=True, fastmath=False, nogil=True)(fn)
    except RuntimeError:
        # No writable cache folder at all (a read-only install run by a user without a
        # home): compile in memory at every start rather than fail.
        return numba.njit(cache=False, fastmath=False, nogil=True)(fn)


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
    n = point.shape[0]
    if n == 0:
        return
    # Visit order. Sub-step j visits row k at "wave" t = k + lag * j; within a wave,
    # sub-steps in ascending order. With lag = n that is the plain order (sub-step by
    # sub-step, row by row). When every row reads only its neighbouring rows
    # (_wavefront_ok), a lag of 1 (follow) or 2 (two-sided, which also reads row k + 1)
    # gives every visit exactly the values it reads in the plain order (row k - 1
    # already in sub-step j, row k + 1 still in sub-step j - 1), so results are
    # bit-identical; but the visits of one wave do not wait for each other, and the CPU
    # overlaps them instead of waiting out each visit's sqrt and division in turn.
    lag = n
    if _wavefront_ok(positions.shape[0], point, inner, outer, two_sided) and substeps > 1:
        lag = 2 if two_sided else 1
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


def relax_compiled(
    positions: np.ndarray, plan: SweepPlan, alpha: float, substeps: int, two_sided: bool
) -> None:
    """Run ``substeps`` sub-steps of ``plan``, updating ``positions`` (P, 2, um) in place.

    Same contract and results as :func:`sim_core.model.readings.sweeps.relax_plain`. Arguments
    are normalised to one type signature (C-contiguous float64 positions,
    int64 / float64 plan arrays, Python scalars) so a single compiled
    specialisation serves every call and the on-disk cache always matches.
    """
    if len(plan) == 0:
        return
    work = positions
    if positions.dtype != np.float64 or not positions.flags.c_contiguous or not positions.flags.writeable:
        work = np.ascontiguousarray(positions, dtype=np.float64).copy()
    _sweep(*_sweep_args(work, plan, alpha, substeps, two_sided))
    if work is not positions:
        positions[...] = work


def _sweep_args(
    positions: np.ndarray, plan: SweepPlan, alpha: float, substeps: int, two_sided: bool
) -> tuple[Any, ...]:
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
        bool(two_sided),
    )


@_jit
def _net_sweep(
    positions: np.ndarray,
    point: np.ndarray,
    left: np.ndarray,
    right: np.ndarray,
    rest_left: np.ndarray,
    limit_left: np.ndarray,
    rest_right: np.ndarray,
    limit_right: np.ndarray,
    alpha: float,
    substeps: int,
) -> None:
    # Statement for statement the loop body of sim_core.model.readings.net.relax_net_plain: every pull
    # reads the sub-step's starting positions, the moves are written after all pulls.
    n = point.shape[0]
    n_points = positions.shape[0]
    for k in range(n):
        if not (0 <= point[k] < n_points and -1 <= left[k] < n_points and -1 <= right[k] < n_points):
            raise IndexError("net plan refers to a point outside the positions array")
    new_x = np.empty(n)
    new_y = np.empty(n)
    for _ in range(substeps):
        for k in range(n):
            # Unsigned: indices were checked, so no negative-index wrap-around per access.
            p = np.uint64(point[k])
            px = positions[p, 0]
            py = positions[p, 1]
            fx = 0.0
            fy = 0.0
            a = left[k]
            if a >= 0:
                dx = positions[np.uint64(a), 0] - px
                dy = positions[np.uint64(a), 1] - py
                d = math.sqrt(dx * dx + dy * dy)
                s = d - rest_left[k]
                if s > limit_left[k]:
                    f = s / d
                    fx = fx + f * dx
                    fy = fy + f * dy
            b = right[k]
            if b >= 0:
                dx = positions[np.uint64(b), 0] - px
                dy = positions[np.uint64(b), 1] - py
                d = math.sqrt(dx * dx + dy * dy)
                s = d - rest_right[k]
                if s > limit_right[k]:
                    f = s / d
                    fx = fx + f * dx
                    fy = fy + f * dy
            new_x[k] = px + alpha * fx
            new_y[k] = py + alpha * fy
        for k in range(n):
            p = np.uint64(point[k])
            positions[p, 0] = new_x[k]
            positions[p, 1] = new_y[k]


def relax_net_compiled(
    positions: np.ndarray, plan: NetPlan, alpha: float, substeps: int, two_sided: bool = False
) -> None:
    """Run ``substeps`` net sub-steps of ``plan``, updating ``positions`` (P, 2, um) in place.

    Same contract and bit-identical results as :func:`sim_core.model.readings.net.relax_net_plain`
    (``two_sided`` is ignored); arguments normalised as in :func:`relax_compiled`.
    """
    if len(plan) == 0:
        return
    work = positions
    if positions.dtype != np.float64 or not positions.flags.c_contiguous or not positions.flags.writeable:
        work = np.ascontiguousarray(positions, dtype=np.float64).copy()
    _net_sweep(*_net_args(work, plan, alpha, substeps))
    if work is not positions:
        positions[...] = work


def _net_args(positions: np.ndarray, plan: NetPlan, alpha: float, substeps: int) -> tuple[Any, ...]:
    """The arguments of ``_net_sweep``, in its one type signature (the on-disk cache key)."""
    return (
        positions,
        plan.point,
        plan.left,
        plan.right,
        plan.rest_left,
        plan.limit_left,
        plan.rest_right,
        plan.limit_right,
        float(alpha),
        int(substeps),
    )


def _tiny_plan() -> tuple[np.ndarray, SweepPlan]:
    """A three-point chain, stress point 0, in the canonical argument types."""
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
    )
    return positions, plan


def _tiny_net_plan(plan: SweepPlan) -> NetPlan:
    """The tiny chain's plan as a net plan (same canonical argument types)."""
    return NetPlan(
        point=plan.point,
        left=plan.inner,
        right=plan.outer,
        rest_left=plan.rest_inner,
        rest_right=plan.rest_outer,
        limit_left=plan.limit_inner,
        limit_right=plan.limit_outer,
    )


def _signatures() -> list[tuple[Any, tuple[object, ...]]]:
    """Each compiled function with its one argument signature."""
    positions, plan = _tiny_plan()
    sweep = tuple(numba.typeof(a) for a in _sweep_args(positions, plan, 0.5, 1, True))
    net = tuple(numba.typeof(a) for a in _net_args(positions, _tiny_net_plan(plan), 0.5, 1))
    return [(_sweep, sweep), (_net_sweep, net)]


def compile_status() -> str:
    """Whether the kernel can run now without a compile pause.

    ``"cached"``: already compiled in this process, or the on-disk cache holds
    an entry for this source, this numba version and this CPU (loading it
    takes well under a second). ``"needs-compile"``: the first call compiles
    (a few seconds). ``"unavailable"``: numba is not installed; the plain
    path is used.
    """
    if numba is None:
        return "unavailable"
    if _sweep.signatures and _net_sweep.signatures:
        return "cached"
    try:
        for fn, signature in _signatures():
            if fn.signatures:
                continue
            # numba's own FunctionCache: the index is {} when missing or stale (source changed),
            # and the key holds the argument types and the CPU (name and features).
            cache = fn._cache
            index = cache._cache_file._load_index()
            if cache._index_key(signature, fn.targetctx.codegen()) not in index:
                return "needs-compile"
    except Exception:  # numba's private cache API changed: assume a compile
        return "needs-compile"
    return "cached"


def warm_up() -> None:
    """Compile the kernel, or load it from the disk cache, by running it on a tiny chain.

    Does nothing when numba is unavailable.
    """
    if numba is None:
        return
    positions, plan = _tiny_plan()
    relax_compiled(positions, plan, 0.5, 1, True)
    relax_net_compiled(positions, _tiny_net_plan(plan), 0.5, 1)

