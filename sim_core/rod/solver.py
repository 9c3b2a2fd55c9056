"""Incremental quasi-static equilibrium of the rod: one time step, by banded Newton.

Each time step the stress points are placed on their paths and the free
points move to the minimum of the step's energy (:mod:`sim_core.rod.energy`):
elastic energy plus the work done against friction over the step. That is
the backward-Euler step of a rate-independent system (elasticity plus
Coulomb friction), so the result depends on how the paths are sampled (the
step length ``speed * dt``), never on ``dt`` itself; there is no inertia.

Friction is regularised: the work ``f |slip|`` is replaced by
``f (sqrt(slip^2 + eps^2) - eps)``, so a point loaded below its Coulomb
force creeps by about ``eps`` per step instead of sticking exactly, and a
sliding point (slip much larger than ``eps``) feels the full ``f``.

Newton: the full Hessian when it is positive definite (a banded Cholesky
factorisation, :func:`scipy.linalg.cholesky_banded`), else the convex part
of it, else that plus a small diagonal shift; a backtracking (Armijo) line
search on the energy. A step is in equilibrium when a Newton step moves no
point more than ``tolerance_um``; after ``max_iterations`` it is reported
as not converged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from sim_core.model.chain import ChainState, RobotSlice

from .energy import BANDS, RodLayout, compiled_kernel, energy, turning_angles
from .params import RodParams

ARMIJO = 1e-4
MAX_HALVINGS = 40
DECREMENT_FLOOR = 1e-13
"""Newton has converged when the energy a full step would gain is below this share of
the energy (its floating-point rounding is about 1e-16 of it)."""
PRECISION_FLOOR = 1e3
"""A Newton step within this many tolerances that no line search can make lower the
energy is at the floor of floating-point precision and counts as converged."""


class RodModel:
    """The rod of a scene: natural shape, stiffnesses and friction, fixed for the whole run.

    The natural (stress-free) shape is the scene's initial state as resampled
    at the rest length: natural spring lengths are the initial distances of
    neighbouring points, natural turning angles the initial ones.
    """

    def __init__(self, initial: ChainState, rod: RodParams) -> None:
        self.rod = rod
        self.robots = initial.robots
        pos = initial.positions
        self.natural_um = pos.copy()
        d = np.diff(pos, axis=0)
        lengths = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
        self.spring_um = np.append(lengths, np.nan)
        self.spring_um[np.isnan(initial.rest_um)] = np.nan
        longest = max(float(np.nansum(self.spring_um[r.start : r.stop - 1])) for r in self.robots)
        self.longest_um = max(longest, 1e-12)
        self.stretch_nN = rod.stretch_for(self.longest_um)

    def layout(self, state: ChainState, stress: Sequence[int]) -> tuple[RodLayout, tuple[RobotSlice, ...]]:
        """The discrete rod for a push with stress points ``stress`` (flat indices):
        every robot holding one is solved, the others do not move."""
        moved = tuple(r for r in self.robots if any(r.start <= s < r.stop for s in stress))
        points = np.concatenate([np.arange(r.start, r.stop) for r in moved]).astype(np.int64)
        local_start = np.cumsum([0] + [r.count for r in moved])
        held = state.pinned[points].copy()
        fixed = held.copy()
        index = {int(p): k for k, p in enumerate(points.tolist())}
        for s in stress:
            fixed[index[int(s)]] = True
        s0_parts, j0_parts = [], []
        for k, r in enumerate(moved):
            base = int(local_start[k])
            s0_parts.append(base + np.arange(r.count - 1))
            j0_parts.append(base + np.arange(r.count - 2))
        s0 = np.concatenate([np.zeros(0, np.int64), *s0_parts]).astype(np.int64)
        j0 = np.concatenate([np.zeros(0, np.int64), *j0_parts]).astype(np.int64)
        rest = self.spring_um[points[s0]]
        ei = self.rod.bending_stiffness
        # A spring between two pins is held (glued), not elastic: it adds nothing to
        # the bending length of its joints, so a clamp made of two pins bends from
        # the second pin on (second-order accurate, see tests/rod/test_rod_against_beam_mechanics.py).
        elastic = np.where(held[s0] & held[s0 + 1], 0.0, rest)
        # Joint at j0 + 1 joins springs j0 and j0 + 1 (local spring index = local point index
        # minus the robot's number, so look springs up by their first point).
        spring_of = {int(p): i for i, p in enumerate(s0.tolist())}
        left = np.array([spring_of[int(j)] for j in j0.tolist()], dtype=np.int64)
        right = np.array([spring_of[int(j) + 1] for j in j0.tolist()], dtype=np.int64)
        lb = 0.5 * (elastic[left] + elastic[right]) if len(j0) else np.zeros(0)
        k_bend = np.where(lb > 0, ei / np.where(lb > 0, lb, 1.0), 0.0)
        nat = self.natural_um[points]
        theta0 = turning_angles(nat, j0)
        share = np.zeros(len(points))
        np.add.at(share, s0, 0.5 * rest)
        np.add.at(share, s0 + 1, 0.5 * rest)
        layout = RodLayout(
            points=points,
            fixed=fixed,
            s0=s0,
            rest_um=rest,
            k_stretch=self.stretch_nN / rest,
            j0=j0,
            theta0=theta0,
            k_bend=k_bend,
            friction_force=self.rod.friction_per_length * share,
            eps_um=self.rod.regularisation_um,
        )
        return layout, moved


@dataclass
class StepSolution:
    """Outcome of one time step's equilibrium.

    Attributes:
        converged: a Newton step fell below the tolerance within the limit.
        iterations: Newton iterations taken.
        residual_force: largest force imbalance on a free point at the end, nN.
        last_step_um: how far the last Newton step moved a point, um.
    """

    converged: bool
    iterations: int
    residual_force: float
    last_step_um: float


def _solve_banded(ab: np.ndarray, rhs: np.ndarray) -> np.ndarray | None:
    """``ab``'s system solved by its banded Cholesky factor; None when it is not positive definite.

    LAPACK's ``pbtrf`` and ``pbtrs`` called directly: the routines ``cholesky_banded``
    and ``cho_solve_banded`` call, without their argument checks, which took 80 % of the
    solve's time on the letters' rods (the same numbers)."""
    from scipy.linalg.lapack import dpbtrf, dpbtrs

    factor, info = dpbtrf(ab, lower=1)
    if info != 0:
        return None
    step, info = dpbtrs(factor, rhs, lower=1)
    return step if info == 0 else None


def _pin_dofs(ab: np.ndarray, fixed_dofs: np.ndarray) -> None:
    """Rows and columns of fixed DOFs become the identity (their step is zero)."""
    cols = np.flatnonzero(fixed_dofs)
    kernel = compiled_kernel()
    if kernel is not None:
        kernel.pin_dofs(ab, cols)
        return
    for k in range(BANDS):
        ab[k, cols] = 0.0
        rows = cols - k
        rows = rows[rows >= 0]
        ab[k, rows] = 0.0
    ab[0, cols] = 1.0


def newton_direction(
    x: np.ndarray, x0: np.ndarray, lay: RodLayout, grad: np.ndarray, fixed_dofs: np.ndarray
) -> np.ndarray:
    """A descent direction (2m,): Newton on the full Hessian, else on its convex part,
    else on that plus a diagonal shift."""
    rhs = -grad
    for convex in (False, True):
        ab = energy(x, x0, lay, order=2, convex=convex)[2]
        assert ab is not None
        _pin_dofs(ab, fixed_dofs)
        step = _solve_banded(ab, rhs)
        if step is not None and (float(step @ grad) < 0 or not grad.any()):
            return step
    assert ab is not None  # the loop above ran at least once
    scale = float(np.abs(ab[0]).max()) or 1.0
    shift = 1e-10 * scale
    while True:
        shifted = ab.copy()
        shifted[0] += shift
        step = _solve_banded(shifted, rhs)
        if step is not None:
            return step
        shift *= 100.0


def solve_step(
    x: np.ndarray, x0: np.ndarray, lay: RodLayout, max_iterations: int, tolerance_um: float
) -> StepSolution:
    """Move the free points of ``x`` (m, 2, fixed points already placed) to the step's
    equilibrium, in place. ``x0`` are the positions at the start of the step."""
    fixed_dofs = np.repeat(lay.fixed, 2)
    free = ~fixed_dofs
    value, grad, _ = energy(x, x0, lay, order=1)
    assert grad is not None
    grad[fixed_dofs] = 0.0
    last = math.inf
    for it in range(1, max_iterations + 1):
        if not free.any():
            return StepSolution(True, it - 1, 0.0, 0.0)
        step = newton_direction(x, x0, lay, grad, fixed_dofs)
        step[fixed_dofs] = 0.0
        move = step.reshape(-1, 2)
        last = math.sqrt(float((move * move).sum(axis=1).max()))
        slope = float(step @ grad)
        if last <= tolerance_um or -slope <= DECREMENT_FLOOR * abs(value):
            # Converged: the step is below the tolerance, or the energy it would gain
            # (the Newton decrement) is below the energy's rounding.
            x[:] = x + move
            value, grad, _ = energy(x, x0, lay, order=1)
            assert grad is not None
            grad[fixed_dofs] = 0.0
            return StepSolution(True, it, float(np.abs(grad).max()), last)
        t = 1.0
        for _ in range(MAX_HALVINGS):
            trial = x + t * move
            v = energy(trial, x0, lay, order=0)[0]
            if v <= value + ARMIJO * t * slope:
                break
            t *= 0.5
        else:
            # No decrease at all: the energy's rounding (about 1e-16 of its value) hides
            # what is left. A small step is the floor of floating-point precision: done.
            if last <= PRECISION_FLOOR * tolerance_um:
                return StepSolution(True, it, float(np.abs(grad).max()), last)
            return StepSolution(False, it, float(np.abs(grad).max()), last)
        x[:] = trial
        value, grad, _ = energy(x, x0, lay, order=1)
        assert grad is not None
        grad[fixed_dofs] = 0.0
    return StepSolution(False, max_iterations, float(np.abs(grad).max()), last)


def reactions(x: np.ndarray, x0: np.ndarray, lay: RodLayout) -> np.ndarray:
    """Force (m, 2) in nN that the holders (probes, pins) exert on each fixed point
    (zero on free points): the energy's gradient there, so that the point is in
    equilibrium."""
    grad = energy(x, x0, lay, order=1)[1]
    assert grad is not None
    out = grad.reshape(-1, 2).copy()
    out[~lay.fixed] = 0.0
    return out


def tensions(x: np.ndarray, lay: RodLayout) -> np.ndarray:
    """Axial force per spring, ``EA (d - l) / l``, nN (positive in tension)."""
    e = x[lay.s0 + 1] - x[lay.s0]
    d = np.sqrt(e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1])
    return lay.k_stretch * (d - lay.rest_um)


DIRECT_BUDGET = 30
"""Newton iterations a step first gets without the continuation (most steps need 4 to 30)."""

CONTINUATION_START_UM = 0.1
"""The smoothest friction regularisation a step starts from (um of slip)."""


def solve_smoothed(
    x: np.ndarray, x0: np.ndarray, lay: RodLayout, max_iterations: int, tolerance_um: float
) -> StepSolution:
    """:func:`solve_step`, and if it does not converge within :data:`DIRECT_BUDGET`
    iterations, again through a continuation in the friction regularisation: first
    with a slip scale of 0.1 um (smooth, Newton converges in a few iterations), then ten
    times sharper each time down to the rod's own ``eps``, each stage starting from the
    last. Only the final stage's equilibrium is the answer; the stages just lead Newton
    through the stick-slip transitions. The iteration limit applies to every stage."""
    direct = x.copy()
    first = solve_step(direct, x0, lay, min(max_iterations, DIRECT_BUDGET), tolerance_um)
    if first.converged:
        x[:] = direct
        return first
    stages = []
    eps = max(CONTINUATION_START_UM, lay.eps_um)
    while eps > lay.eps_um * (1 + 1e-12):
        stages.append(eps)
        eps /= 10.0
    total = first.iterations
    for e in stages:
        trial = x.copy()
        sol = solve_step(trial, x0, replace(lay, eps_um=e), max_iterations, max(tolerance_um, 1e-6))
        total += sol.iterations
        if sol.converged:
            x[:] = trial
    sol = solve_step(x, x0, lay, max_iterations, tolerance_um)
    return StepSolution(sol.converged, total + sol.iterations, sol.residual_force, sol.last_step_um)
