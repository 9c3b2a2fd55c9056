"""Side by side: the same scene under geometric readings and under the rod reference.

Every reading runs the scene's pushes from the same initial state with the
scene's other parameters unchanged; after each push the shape of every
robot under each geometric reading is compared with the rod's by the
project's shape distance (:mod:`sim_core.studies.metrics`): the symmetric mean
closest-point distance and the Hausdorff distance, in um and as a share of
the robot's length (robots of one push combined with
:func:`sim_core.studies.metrics.combine`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from sim_core.errors import InputError, ParamError
from sim_core.model.params import MODEL_READINGS, READINGS, ROD_READING
from sim_core.model.runner import SceneResult, run_scene
from sim_core.model.specs import Scene
from sim_core.rod.params import RodParams

from .metrics import ShapeDistance, scene_distance
from .plan import robot_lengths


@dataclass(frozen=True)
class ComparisonRow:
    """Distance of one reading's shape to the rod's after one push (0-based ``push``)."""

    push: int
    label: str
    reading: str
    distance: ShapeDistance


@dataclass
class Comparison:
    """The runs under every reading (rod last) and their distances to the rod."""

    scene: Scene
    results: dict[str, SceneResult]
    rows: list[ComparisonRow]

    @property
    def readings(self) -> list[str]:
        """The geometric readings compared, in order."""
        return [r for r in self.results if r != ROD_READING]

    @property
    def converged(self) -> bool:
        """True if every push under every reading ended stationary."""
        return all(r.converged for r in self.results.values())


def parse_readings(text: str, where: str = "command line", option: str = "--compare") -> list[str]:
    """``"rod"`` (every geometric reading against the rod) or a comma list that holds
    ``rod`` and at least one geometric reading; raise :class:`InputError`."""
    names = [t.strip() for t in text.split(",") if t.strip()]
    for n in names:
        if n not in MODEL_READINGS:
            raise InputError(where, option, f"expected readings from {', '.join(MODEL_READINGS)}, got {n!r}")
    if ROD_READING not in names:
        raise InputError(
            where, option, f"expected a list that holds {ROD_READING!r} (the reference), got {text!r}"
        )
    geometric = [n for n in dict.fromkeys(names) if n != ROD_READING]
    return geometric or list(READINGS)


def rod_for(scene: Scene, rod: RodParams | None, where: str = "command line") -> RodParams:
    """The rod parameters to compare with: ``rod`` if given, else the scene's own block."""
    if rod is not None:
        return rod
    if isinstance(scene.rod, RodParams):
        return scene.rod
    raise InputError(
        scene.source or where,
        "model.rod",
        'comparing with the rod needs its parameters: a scene with model.reading "rod" and a '
        "model.rod block, or --rod ROD.json",
    )


def compare(
    scene: Scene,
    readings: Sequence[str],
    rod: RodParams,
    *,
    keep_frames: bool = False,
    engine: str = "auto",
) -> Comparison:
    """Run ``scene`` under each geometric reading of ``readings`` and under the rod; the
    distances after each push to the rod's shape."""
    results: dict[str, SceneResult] = {}
    for reading in readings:
        try:
            variant = scene.with_params(scene.params.with_changes(reading=reading))
        except ParamError as err:  # e.g. net refuses alpha > 0.5
            others = ",".join([r for r in readings if r != reading] + [ROD_READING])
            raise InputError(
                scene.source or scene.name,
                f"model.{err.field}",
                f"under reading {reading}: {err.expected}; compare without it (--compare {others})",
            ) from None
        results[reading] = run_scene(variant, keep_frames=keep_frames, engine=engine)
    results[ROD_READING] = run_scene(scene.with_rod(rod), keep_frames=keep_frames)
    lengths = robot_lengths(scene)
    rows = []
    rod_result = results[ROD_READING]
    for reading in readings:
        for k, push in enumerate(results[reading].pushes):
            rod_push = rod_result.pushes[k]
            shapes = {r.name: push.final[r.start : r.stop] for r in rod_result.state.robots}
            target = {r.name: rod_push.final[r.start : r.stop] for r in rod_result.state.robots}
            combined, _ = scene_distance(shapes, target, lengths)
            rows.append(ComparisonRow(k, scene.pushes[k].label, reading, combined))
    return Comparison(scene=scene, results=results, rows=rows)
