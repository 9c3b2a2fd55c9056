"""Which micrometres-per-pixel a command uses, and the scene's record of its image.

Order (the first that gives one wins): ``--um-per-px`` on the command line,
the file's own tags (TIFF, see :mod:`observe.tiff_scale`), the scene's
``image.um_per_px`` (written by ``trace`` or the sandbox's calibration).
None of them: an :class:`~sim_core.errors.InputError` naming the file.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

from sim_core import InputError
from sim_core.model import Scene

from .pixels import PixelMap


def check_um_per_px(value: float | None, option: str = "--um-per-px") -> None:
    """Raise :class:`InputError` unless ``value`` is None or a finite number > 0."""
    if value is not None and not (math.isfinite(value) and 0 < value <= 1e9):
        raise InputError("command line", option, f"expected a number of um per pixel > 0, got {value!r}")


def resolve_um_per_px(
    where: str, arg: float | None, file_value: float | None, file_source: str, scene: Scene | None = None
) -> tuple[float, str]:
    """(um per px, where it came from) by the order of the module docstring."""
    check_um_per_px(arg)
    if arg is not None:
        return float(arg), "--um-per-px"
    if file_value is not None:
        return float(file_value), file_source
    if scene is not None and scene.image is not None:
        return float(scene.image["um_per_px"]), f"the scene's image record ({scene.source})"
    raise InputError(
        where, "", "no scale: the file has no resolution tags; give --um-per-px (micrometres per pixel)"
    )


def scene_pixel_map(scene: Scene, um_per_px: float, height_px: int) -> PixelMap:
    """The pixel map of a video seen against ``scene``: the scene's recorded origin, if any."""
    origin = (0.0, 0.0)
    if scene.image is not None:
        ox, oy = scene.image.get("origin_um", (0.0, 0.0))
        origin = (float(ox), float(oy))
    return PixelMap(um_per_px, height_px, origin)


def image_record(
    image_path: str, scene_path: str | os.PathLike[str], pixel_map: PixelMap, size_px: tuple[int, int]
) -> dict[str, Any]:
    """The scene's ``image`` field: the path relative to the scene's folder where possible."""
    img = Path(image_path).absolute()
    folder = Path(scene_path).absolute().parent
    try:
        rel = os.path.relpath(img, folder)
    except ValueError:  # another drive on Windows
        rel = str(img)
    return {
        "path": Path(rel).as_posix(),
        "um_per_px": pixel_map.um_per_px,
        "origin_um": [pixel_map.origin_um[0], pixel_map.origin_um[1]],
        "size_px": [int(size_px[0]), int(size_px[1])],
    }


def recorded_image_path(scene: Scene) -> Path | None:
    """The scene's recorded image as a path (relative ones are relative to the scene file)."""
    if scene.image is None:
        return None
    p = Path(scene.image["path"])
    if not p.is_absolute() and scene.source:
        p = Path(scene.source).absolute().parent / p
    return p
