"""The model's inputs as plain data: robots, stress points, pushes and the scene.

These are what a scene file states, already validated; running a push needs
nothing else (no file reader). Reading and writing the file format is
:mod:`sim_core.files.scene`'s job; :meth:`Scene.to_dict` gives the plain,
JSON-ready form it writes. Units: micrometres, time steps.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from .chain import ChainState
from .params import ROD_READING, Material, ModelParams

FORMAT = "mfcr-scene"
VERSION = 1


class ReadingBlock(Protocol):
    """A reading's own parameters as a scene carries them (the rod's ``model.rod`` block,
    :class:`sim_core.rod.params.RodParams`). The model only keeps and writes it back; the
    reading that owns it reads it, so the model room needs no import of that reading."""

    def to_dict(self) -> dict[str, Any]:
        """The block as the scene file writes it."""
        ...


@dataclass(frozen=True)
class StressSpec:
    """One stress point of a push, as a scene file states it.

    Exactly one of ``index`` (into the robot's resampled points) and
    ``near_um`` (the nearest free point when the push starts) is set.
    ``path_um`` are the waypoints after the start position; ``path_steps``,
    if given, the time steps taken when each waypoint became known.
    """

    robot: str
    path_um: tuple[tuple[float, float], ...]
    index: int | None = None
    near_um: tuple[float, float] | None = None
    path_steps: tuple[int, ...] | None = None


@dataclass(frozen=True)
class PushSpec:
    """A push: its stress points, when a live drag was released, and pin changes.

    ``pins`` maps robot names to the full set of pinned indices from this
    push on (applied before the push starts).
    """

    stress: tuple[StressSpec, ...]
    release_step: int = 0
    pins: tuple[tuple[str, tuple[int, ...]], ...] = ()
    label: str = ""


@dataclass(frozen=True)
class RobotSpec:
    """A robot as the scene states it: a polyline (um) and pinned point indices."""

    name: str
    polyline_um: tuple[tuple[float, float], ...]
    pinned: tuple[int, ...] = ()


@dataclass(frozen=True)
class Scene:
    """A validated scene: model parameters, robots and pushes.

    ``material`` is kept (when the file gave one) so that saving writes it
    back; ``params.alpha`` already holds its converted value.
    """

    params: ModelParams
    robots: tuple[RobotSpec, ...]
    pushes: tuple[PushSpec, ...] = ()
    name: str = "scene"
    description: str = ""
    material: Material | None = None
    view: dict[str, Any] | None = None
    image: dict[str, Any] | None = None
    """The micrograph the robots were traced from (see docs/scene-format.md, ``image``)."""
    rod: ReadingBlock | None = None
    source: str | None = field(default=None, compare=False)

    def initial_state(self) -> ChainState:
        """The robots resampled at the rest length, pins applied."""
        return ChainState.from_polylines(
            [(r.name, r.polyline_um, r.pinned) for r in self.robots], self.params.rest_length_um
        )

    def with_pushes(self, pushes: Sequence[PushSpec]) -> Scene:
        """The same scene with other pushes."""
        return _replace(self, pushes=tuple(pushes))

    def with_params(self, params: ModelParams) -> Scene:
        """The same scene with other model parameters (material route dropped; the
        rod block kept only under the rod reading)."""
        rod = self.rod if params.reading == ROD_READING else None
        return _replace(self, params=params, material=None, rod=rod)

    def with_rod(self, rod: ReadingBlock) -> Scene:
        """The same scene under the rod reference with the rod parameters ``rod``."""
        return _replace(self, params=self.params.with_changes(reading=ROD_READING), material=None, rod=rod)

    def to_dict(self) -> dict[str, Any]:
        """The scene as a JSON-ready dict in the file format."""
        model = self.params.to_dict()
        if self.material is not None:
            del model["alpha"]
            model["material"] = dict(self.material)
        if self.rod is not None:
            model["rod"] = self.rod.to_dict()
        out: dict[str, Any] = {"format": FORMAT, "version": VERSION, "name": self.name}
        if self.description:
            out["description"] = self.description
        out["model"] = model
        out["robots"] = [
            {
                "name": r.name,
                "polyline_um": [list(p) for p in r.polyline_um],
                "pinned": list(r.pinned),
            }
            for r in self.robots
        ]
        out["pushes"] = [_push_to_dict(p) for p in self.pushes]
        if self.view is not None:
            out["view"] = self.view
        if self.image is not None:
            out["image"] = self.image
        return out


def _replace(scene: Scene, **changes: Any) -> Scene:
    from dataclasses import replace

    return replace(scene, **changes)


def _push_to_dict(push: PushSpec) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if push.label:
        out["label"] = push.label
    if push.pins:
        out["pins"] = [{"robot": n, "pinned": list(p)} for n, p in push.pins]
    stress = []
    for s in push.stress:
        entry: dict[str, Any] = {"robot": s.robot}
        if s.index is not None:
            entry["index"] = s.index
        else:
            entry["near_um"] = list(s.near_um or ())
        entry["path_um"] = [list(p) for p in s.path_um]
        if s.path_steps is not None:
            entry["path_steps"] = list(s.path_steps)
        stress.append(entry)
    out["stress"] = stress
    if push.release_step:
        out["release_step"] = push.release_step
    return out
