"""The readings of the paper's equations, each a plug-in registered in :mod:`.registry`.

Each reading's module (:mod:`.follow`, :mod:`.two_sided`, :mod:`.net`; the rod's is
:mod:`sim_core.rod.reading`) holds its plan builder, its plain kernel, where its compiled
kernel is, its alpha limit and its description, and registers itself once.
"""

from __future__ import annotations

from .net import NetPlan, build_net_plan, relax_net_plain
from .registry import (
    ChainReading,
    Kernel,
    PlanBuilder,
    PushReading,
    PushStarter,
    Reading,
    RelaxFn,
    chain_names,
    compile_status,
    get,
    get_chain,
    get_engine,
    names,
    readings,
    register,
    unregister,
    warm_up,
)
from .sweeps import SweepPlan, build_plan, relax_plain

__all__ = [
    "ChainReading",
    "Kernel",
    "NetPlan",
    "PlanBuilder",
    "PushReading",
    "PushStarter",
    "Reading",
    "RelaxFn",
    "SweepPlan",
    "build_net_plan",
    "build_plan",
    "chain_names",
    "compile_status",
    "get",
    "get_chain",
    "get_engine",
    "names",
    "readings",
    "register",
    "relax_net_plain",
    "relax_plain",
    "unregister",
    "warm_up",
]
