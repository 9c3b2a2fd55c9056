"""Run a scene's pushes in sequence: the one path live and headless runs share.

The scene's reading (asked of :mod:`sim_core.model.readings.registry`) decides how each push
runs; this module names none, and never imports the rod room (the rod registers itself).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sim_core.errors import InputError
from sim_core.model.readings.registry import PushReading, PushStarter, RelaxFn, get

from .chain import ChainState
from .push import FrameCallback, PushResult, PushRun
from .specs import PushSpec, Scene


def push_starter(scene: Scene, state: ChainState, *, engine: str | RelaxFn = "auto") -> PushStarter:
    """What starts each push of ``scene`` on ``state`` under the scene's reading (asked of the registry).

    A spring-chain reading runs :class:`PushRun` with the ``engine`` asked for; a reading with its
    own push (the rod) builds what it needs from ``state`` now, before the first push moves it.
    """
    reading = get(scene.params.reading)
    if isinstance(reading, PushReading):
        return reading.start(scene, state)

    def start(spec: PushSpec, *, keep_frames: bool, on_frame: FrameCallback | None) -> PushRun:
        return PushRun.from_spec(
            state, scene.params, spec, keep_frames=keep_frames, on_frame=on_frame, engine=engine
        )

    return start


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
    start = push_starter(scene, state, engine=engine)
    for i, spec in enumerate(scene.pushes):
        callback: FrameCallback | None = None
        if on_frame is not None:

            def callback(step: int, pos: np.ndarray, _i: int = i) -> None:
                on_frame(_i, step, pos)

        try:
            run = start(spec, keep_frames=keep_frames, on_frame=callback)
        except ValueError as err:
            raise InputError(scene.source or scene.name, f"pushes[{i}].stress", str(err)) from None
        result = run.run()
        results.append(result)
        if on_push is not None:
            on_push(i, result)
    return SceneResult(scene=scene, initial=initial, pushes=results, state=state)
