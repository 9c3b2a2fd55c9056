"""The files users make and read: scene files, CSV shapes, tracks and targets, the
shipped assets, and the atomic writer every output goes through.

The face of the room: front ends import from here.
"""

from __future__ import annotations

from .assets import DEFAULT_SCENE, REFERENCE_ROD, RODS_DIR, ROOT, SCENES_DIR
from .atomic import (
    UMASK,
    NotARegularFileError,
    atomic_write_bytes,
    atomic_write_text,
    atomic_write_with,
    check_out_file,
)
from .named import check_option_file, resolve_rod_path, resolve_scene_path
from .scene import load_scene, parse_json, save_scene, scene_from_dict, scene_to_json
from .targets import load_targets, resolve_target_path
from .track_csv import Track, read_track
from .userfile import MAX_INPUT_MB, check_user_file, file_kind, read_user_bytes, read_user_text

__all__ = [
    "DEFAULT_SCENE",
    "MAX_INPUT_MB",
    "REFERENCE_ROD",
    "RODS_DIR",
    "ROOT",
    "SCENES_DIR",
    "UMASK",
    "NotARegularFileError",
    "Track",
    "atomic_write_bytes",
    "atomic_write_text",
    "atomic_write_with",
    "check_option_file",
    "check_out_file",
    "check_user_file",
    "file_kind",
    "load_scene",
    "load_targets",
    "parse_json",
    "read_track",
    "read_user_bytes",
    "read_user_text",
    "resolve_rod_path",
    "resolve_scene_path",
    "resolve_target_path",
    "save_scene",
    "scene_from_dict",
    "scene_to_json",
]
