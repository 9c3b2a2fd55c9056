"""Observed shapes: the traced centrelines of a frame, matched to a scene's robots."""

from __future__ import annotations

import numpy as np

from sim_core import InputError
from sim_core.model import Scene

from .candidates import listing, require_filaments
from .pixels import PixelMap
from .trace import TraceResult, find_filaments


def observed_shapes(
    grey: np.ndarray, scene: Scene, pixel_map: PixelMap, where: str, polarity: str = "auto"
) -> dict[str, np.ndarray]:
    """Robot name -> traced centreline (n, 2) in um, for a frame showing the scene's robots.

    The frame must show exactly as many filaments as the scene has robots (else
    an :class:`InputError` listing them); each robot gets the filament whose
    centre is nearest the centre of its polyline in the scene, nearest pairs first.
    """
    return shapes_of(find_filaments(grey, polarity), scene, pixel_map, where)


def shapes_of(result: TraceResult, scene: Scene, pixel_map: PixelMap, where: str) -> dict[str, np.ndarray]:
    """:func:`observed_shapes` of a frame already traced (``result``): the same matching, the same
    errors."""
    require_filaments(result, where)
    fil = result.filaments
    if len(fil) != len(scene.robots):
        need = len(scene.robots)
        raise InputError(
            where,
            "",
            f"{len(fil)} filaments where {need} {'is' if need == 1 else 'are'} needed "
            f"(the scene's robots): {listing(fil, pixel_map)}",
        )
    lines = [pixel_map.to_um(_refined(c.centreline_px)) for c in fil]
    centres = np.array([ln.mean(axis=0) for ln in lines])
    robots = [np.asarray(r.polyline_um).mean(axis=0) for r in scene.robots]
    d = np.linalg.norm(np.asarray(robots)[:, None, :] - centres[None, :, :], axis=2)
    out: dict[str, np.ndarray] = {}
    for _ in range(len(robots)):
        i, j = np.unravel_index(int(np.argmin(d)), d.shape)
        out[scene.robots[i].name] = lines[j]
        d[i, :] = np.inf
        d[:, j] = np.inf
    return {r.name: out[r.name] for r in scene.robots}


def _refined(line: np.ndarray | None) -> np.ndarray:
    """An accepted filament's centreline (px); every accepted filament has one."""
    assert line is not None
    return line
