"""The model: the chain of mass points, its parameters, the stress paths, the roles of
the points, one push stepped in time, and a whole scene run. Units: um, s.

This is the face of the room: front ends import from here, never from the
modules inside.
"""

from __future__ import annotations

from .chain import ChainState, RobotSlice, arc_lengths, resample_polyline
from .params import PARAM_NAMES, ROD_READING, Material, ModelParams, material_alpha
from .push import STATIONARY_REASONS, STOP_REASONS, PushResult, PushRun, apply_pins
from .readings import (
    ChainReading,
    Kernel,
    PushReading,
    Reading,
    RelaxFn,
    SweepPlan,
    compile_status,
    get_engine,
    relax_net_plain,
    relax_plain,
    warm_up,
)
from .readings import chain_names as reading_names
from .readings import get as get_reading
from .readings import register as register_reading
from .roles import ACTIVE, PASSIVE, ROLE_NAMES, STRESS, THRESHOLD, classify
from .runner import SceneResult, run_scene
from .specs import PushSpec, RobotSpec, Scene, StressSpec

__all__ = [
    "ACTIVE",
    "PARAM_NAMES",
    "PASSIVE",
    "ROD_READING",
    "ROLE_NAMES",
    "STATIONARY_REASONS",
    "STOP_REASONS",
    "STRESS",
    "THRESHOLD",
    "ChainReading",
    "ChainState",
    "Kernel",
    "Material",
    "ModelParams",
    "PushReading",
    "PushResult",
    "PushRun",
    "PushSpec",
    "Reading",
    "RelaxFn",
    "RobotSlice",
    "RobotSpec",
    "Scene",
    "SceneResult",
    "StressSpec",
    "SweepPlan",
    "apply_pins",
    "arc_lengths",
    "classify",
    "compile_status",
    "get_engine",
    "get_reading",
    "material_alpha",
    "reading_names",
    "register_reading",
    "relax_net_plain",
    "relax_plain",
    "resample_polyline",
    "run_scene",
    "warm_up",
]


def __getattr__(name: str) -> tuple[str, ...]:
    # READINGS (the spring-chain readings) is asked of the registry at each use, so a reading
    # registered at run time is offered too.
    if name == "READINGS":
        return reading_names()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
