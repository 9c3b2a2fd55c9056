"""The mechanical reference registered as a reading (``model.reading: "rod"``).

The rod is selected like a reading but is no spring chain: its push is
:class:`sim_core.rod.push.RodPushRun`, not :class:`sim_core.model.push.PushRun`.
It comes through the same door as the readings (a
:class:`~sim_core.model.readings.registry.PushReading`), so the scene runner
asks the registry and never imports this room: the model room stays free of
rod imports, and the registry imports this module by name, lazily.
"""

from __future__ import annotations

from sim_core.errors import InputError
from sim_core.model.chain import ChainState
from sim_core.model.push import FrameCallback
from sim_core.model.readings.registry import PushReading, PushStarter, register
from sim_core.model.specs import PushSpec, Scene

from .params import RodParams
from .push import RodPushResult, RodPushRun
from .solver import RodModel

ROD_NAME = "rod"


def rod_model(scene: Scene, initial: ChainState) -> RodModel:
    """The scene's rod (natural shape = ``initial``); InputError when the scene has no ``model.rod``."""
    if not isinstance(scene.rod, RodParams):  # files.scene builds the block as RodParams
        raise InputError(scene.source or scene.name, "model.rod", f'required with model.reading "{ROD_NAME}"')
    return RodModel(initial, scene.rod)


def start_rod_pushes(scene: Scene, state: ChainState) -> PushStarter:
    """Build the scene's rod once from its initial state; return what starts each push on ``state``."""
    model = rod_model(scene, state)

    def start(spec: PushSpec, *, keep_frames: bool, on_frame: FrameCallback | None) -> RodPushRun:
        return RodPushRun.from_spec(
            state, scene.params, model, spec, keep_frames=keep_frames, on_frame=on_frame
        )

    return start


ROD: PushReading = PushReading(
    name=ROD_NAME,
    description="the mechanical reference: an inextensible elastic rod with friction (needs model.rod)",
    start=start_rod_pushes,
    runs_as="sim_core.rod.push.RodPushRun",
)
register(ROD)

__all__ = ["ROD", "ROD_NAME", "RodPushResult", "rod_model", "start_rod_pushes"]
