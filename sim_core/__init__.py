"""The geometrical prediction engine for micro-fabricated continuum robots.

Pure NumPy (plus an optional compiled kernel); it never imports a front end.
Units: micrometres and seconds throughout.
"""

from .chain import ChainState, RobotSlice, resample_polyline
from .engines import get_engine
from .errors import InputError, ParamError
from .params import READINGS, Material, ModelParams, material_alpha
from .push import STOP_REASONS, PushResult, PushRun, PushSpec, StressSpec
from .relax import build_plan, relax_plain
from .roles import ROLE_NAMES, classify
from .runner import SceneResult, run_scene
from .scene import RobotSpec, Scene, load_scene, save_scene, scene_from_dict, scene_to_json

__all__ = [
    "READINGS",
    "ROLE_NAMES",
    "STOP_REASONS",
    "ChainState",
    "InputError",
    "Material",
    "ModelParams",
    "ParamError",
    "PushResult",
    "PushRun",
    "PushSpec",
    "RobotSlice",
    "RobotSpec",
    "Scene",
    "SceneResult",
    "StressSpec",
    "build_plan",
    "classify",
    "get_engine",
    "load_scene",
    "material_alpha",
    "relax_plain",
    "resample_polyline",
    "run_scene",
    "save_scene",
    "scene_from_dict",
    "scene_to_json",
]
