"""The model: the chain of mass points, its parameters, the stress paths, the roles of
the points, one push stepped in time, and a whole scene run. Units: um, s.

This is the face of the room: front ends import from here, never from the
modules inside.
"""

from __future__ import annotations

from .chain import ChainState, RobotSlice, arc_lengths, resample_polyline
from .params import PARAM_NAMES, READINGS, ROD_READING, Material, ModelParams, material_alpha
from .push import STATIONARY_REASONS, STOP_REASONS, PushResult, PushRun, apply_pins
from .readings import RelaxFn, SweepPlan, compile_status, get_engine, relax_net_plain, relax_plain, warm_up
from .roles import ACTIVE, PASSIVE, ROLE_NAMES, STRESS, THRESHOLD, classify
from .runner import SceneResult, run_scene
from .specs import PushSpec, RobotSpec, Scene, StressSpec

__all__ = [
    "ACTIVE",
    "PARAM_NAMES",
    "PASSIVE",
    "READINGS",
    "ROD_READING",
    "ROLE_NAMES",
    "STATIONARY_REASONS",
    "STOP_REASONS",
    "STRESS",
    "THRESHOLD",
    "ChainState",
    "Material",
    "ModelParams",
    "PushResult",
    "PushRun",
    "PushSpec",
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
    "material_alpha",
    "relax_net_plain",
    "relax_plain",
    "resample_polyline",
    "run_scene",
    "warm_up",
]
