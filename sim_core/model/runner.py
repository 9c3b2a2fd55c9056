"""Run a scene's pushes in sequence: the one path live and headless runs share."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sim_core.errors import InputError
from sim_core.model.readings.sweeps import RelaxFn
from sim_core.rod.push import RodPushRun
from sim_core.rod.solver import RodModel

from .chain import ChainState
from .params import ROD_READING
from .push import FrameCallback, PushResult, PushRun
from .specs import Scene


def rod_model(scene: Scene, initial: ChainState) -> RodModel | None:
    """The scene's rod (natural shape = ``initial``) under the rod reading, else None."""
    if scene.params.reading != ROD_READING:
        return None
    if scene.rod is None:
        raise InputError(scene.source or scene.name, "model.rod", 'required with model.reading "rod"')
    return RodModel(initial, scene.rod)


@dataclass
class SceneResult:
    """Initial state, each push's result, and the final state of a scene run."""

    scene: Scene
    initial: np.ndarray
    pushes: list[PushResult]
    state: ChainState

    @property
    def converged(self) -> bool:
        """True if every push ended stationary."""
        return all(p.stationary for p in self.pushes)

    def final_points(self) -> dict[str, np.ndarray]:
        """Final (n, 2) positions per robot name, um."""
        return {r.name: self.state.points(r.name).copy() for r in self.state.robots}


def run_scene(
    scene: Scene,
    *,
    keep_frames: bool = False,
    on_frame: Callable[[int, int, np.ndarray], None] | None = None,
    on_push: Callable[[int, PushResult], None] | None = None,
    engine: str | RelaxFn = "auto",
) -> SceneResult:
    """Run every push of ``scene`` from its initial state.

    ``on_frame(push_index, step, positions)`` is called after every time
    step (stream frames instead of keeping them); ``on_push(index, result)``
    after every push. Raises :class:`InputError` if a push cannot start
    (two stress points resolving to the same point).
    """
    state = scene.initial_state()
    initial = state.positions.copy()
    results: list[PushResult] = []
    rod = rod_model(scene, state)
    for i, spec in enumerate(scene.pushes):
        callback: FrameCallback | None = None
        if on_frame is not None:

            def callback(step: int, pos: np.ndarray, _i: int = i) -> None:
                on_frame(_i, step, pos)

        try:
            if rod is not None:
                run: PushRun | RodPushRun = RodPushRun.from_spec(
                    state, scene.params, rod, spec, keep_frames=keep_frames, on_frame=callback
                )
            else:
                run = PushRun.from_spec(
                    state, scene.params, spec, keep_frames=keep_frames, on_frame=callback, engine=engine
                )
        except ValueError as err:
            raise InputError(scene.source or scene.name, f"pushes[{i}].stress", str(err)) from None
        result = run.run()
        results.append(result)
        if on_push is not None:
            on_push(i, result)
    return SceneResult(scene=scene, initial=initial, pushes=results, state=state)
