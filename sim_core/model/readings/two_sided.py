"""The ``two-sided`` reading: the literal equations ``jia``/``rRequation``: each free point is
pulled toward its inner neighbour, then back toward its outer neighbour.

Its plan is the outward sweep of :mod:`.sweeps` (no return sweeps), marked two-sided; its
kernels are the sweep kernels it shares with ``follow``.
"""

from __future__ import annotations

from collections.abc import Sequence

from sim_core.model.chain import ChainState, RobotSlice

from .registry import ChainReading, register
from .sweeps import SWEEP_COMPILED_FROM_VISITS, SweepPlan, build_plan, relax_plain


def build_two_sided_plan(
    state: ChainState, stress: Sequence[int], threshold: float
) -> tuple[SweepPlan, tuple[RobotSlice, ...]]:
    """The two-sided sweep for stress points ``stress`` (flat indices)."""
    return build_plan(state, stress, threshold, two_sided=True)


TWO_SIDED: ChainReading[SweepPlan] = ChainReading(
    name="two-sided",
    description="pulled toward the inner neighbour, then back toward the outer (the literal equations)",
    plan=build_two_sided_plan,
    plain=relax_plain,
    compiled="sim_core.model.readings.sweep_kernel:relax_compiled",
    compiled_push="sim_core.model.readings.sweep_kernel:sweep_push",
    compiled_from_visits=SWEEP_COMPILED_FROM_VISITS,
    compiled_batch="sim_core.model.readings.sweep_batch_kernel:sweep_push_batch",
)
register(TWO_SIDED)
