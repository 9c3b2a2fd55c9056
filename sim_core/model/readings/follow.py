"""The ``follow`` reading: each free point is pulled toward its inner neighbour only (the
neighbour on the side of its stress point), as the paper's pseudocode does for point 1.

Its plan is the sweep of :mod:`.sweeps` with return sweeps from the anchors; its
kernels are the sweep kernels it shares with ``two-sided`` (the plan says which
reading it is): :func:`.sweeps.relax_plain` and, compiled,
:func:`.sweep_kernel.relax_compiled`.
"""

from __future__ import annotations

from collections.abc import Sequence

from sim_core.model.chain import ChainState, RobotSlice

from .registry import ChainReading, register
from .sweeps import SWEEP_COMPILED_FROM_VISITS, SweepPlan, build_plan, relax_plain


def build_follow_plan(
    state: ChainState, stress: Sequence[int], threshold: float
) -> tuple[SweepPlan, tuple[RobotSlice, ...]]:
    """The follow sweep for stress points ``stress`` (flat indices): outward rows, then return rows."""
    return build_plan(state, stress, threshold, two_sided=False)


FOLLOW: ChainReading[SweepPlan] = ChainReading(
    name="follow",
    description="each point pulled toward its inner neighbour only (the paper's pseudocode)",
    plan=build_follow_plan,
    plain=relax_plain,
    compiled="sim_core.model.readings.sweep_kernel:relax_compiled",
    compiled_push="sim_core.model.readings.sweep_kernel:sweep_push",
    compiled_from_visits=SWEEP_COMPILED_FROM_VISITS,
    compiled_batch="sim_core.model.readings.sweep_batch_kernel:sweep_push_batch",
)
register(FOLLOW)
