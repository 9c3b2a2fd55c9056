"""The readings of the paper's equations: plan builders and the plain and compiled
relaxation kernels, behind one registry (:mod:`.registry`)."""

from __future__ import annotations

from .net import NetPlan, build_net_plan, relax_net_plain
from .registry import compile_status, get_engine, get_net_engine, warm_up
from .sweeps import RelaxFn, SweepPlan, build_plan, relax_plain

__all__ = [
    "NetPlan",
    "RelaxFn",
    "SweepPlan",
    "build_net_plan",
    "build_plan",
    "compile_status",
    "get_engine",
    "get_net_engine",
    "relax_net_plain",
    "relax_plain",
    "warm_up",
]
