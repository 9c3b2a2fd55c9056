"""A push under the mechanical reference (``model.reading: "rod"``).

Same interface as :class:`sim_core.model.push.PushRun` (``step``, ``run``,
``result``, live waypoints, frames), so the runner, the replay and the
sandbox drive it the same way. Per time step each stress point advances
along its path by ``speed * dt`` exactly as in the geometric readings, then
the rod is brought to that step's quasi-static equilibrium
(:func:`sim_core.rod.solver.solve_step`). Every step ends in equilibrium, so
the push ends (``"equilibrium"``) at the first step after which every path
is finished; if a step's Newton iteration does not converge within
``model.rod.max_iterations``, the push stops there (``"not_converged"``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from sim_core.model.chain import ChainState
from sim_core.model.params import ModelParams
from sim_core.model.push import DrivenPush, FrameCallback, PushResult, apply_pins, resolve_stress
from sim_core.model.specs import PushSpec

from . import solver as rod_solver
from .solver import RodModel, solve_smoothed

ROD_REASONS = ("equilibrium", "not_converged")
MAX_SPLITS = 4
"""How many times a time step that does not converge is halved (at most 16 pieces)."""


@dataclass
class RodPushResult(PushResult):
    """A rod push's result, with what the solver found.

    Attributes:
        newton_iterations: Newton iterations per time step.
        failed_step: the time step that did not converge (0 if none).
        residual_force: largest force imbalance left on a free point in that step, nN.
        reactions: (P, 2) force the probes and pins exert on their points at the
            end, nN (zero on free points).
        tensions: axial force of every spring of the pushed robots at the end,
            (P,) nN, NaN elsewhere.
    """

    newton_iterations: list[int] = field(default_factory=list)
    failed_step: int = 0
    residual_force: float = 0.0
    reactions: np.ndarray | None = None
    tensions: np.ndarray | None = None

    @property
    def stationary(self) -> bool:
        """True if every step reached equilibrium and the path finished."""
        return self.reason == "equilibrium"


class RodPushRun(DrivenPush[RodPushResult]):
    """One push of the rod on a :class:`ChainState` (updated in place)."""

    def __init__(
        self,
        state: ChainState,
        params: ModelParams,
        model: RodModel,
        stress: Sequence[int],
        *,
        released: bool = True,
        release_step: int = 0,
        keep_frames: bool = False,
        on_frame: FrameCallback | None = None,
    ) -> None:
        self._drive(state, params, stress, released, release_step)
        self.model = model
        self.layout, self.robots = model.layout(state, self.stress)
        local = {int(p): k for k, p in enumerate(self.layout.points.tolist())}
        self._local_stress = [local[s] for s in self.stress]
        self.start = state.positions.copy()
        self.keep_frames = keep_frames
        self.frames: list[np.ndarray] | None = [] if keep_frames else None
        self.on_frame = on_frame
        self.iterations: list[int] = []
        self.failed_step = 0
        self.residual_force = 0.0
        self._x0 = state.positions[self.layout.points].copy()
        self._prev_x0: np.ndarray | None = None

    @classmethod
    def from_spec(
        cls, state: ChainState, params: ModelParams, model: RodModel, spec: PushSpec, **kwargs: object
    ) -> RodPushRun:
        """Start the push ``spec`` (pins applied, stress points resolved)."""
        apply_pins(state, spec)
        stress = [resolve_stress(state, s) for s in spec.stress]
        run = cls(state, params, model, stress, release_step=spec.release_step, **kwargs)  # type: ignore[arg-type]
        run._add_spec_paths(spec)
        return run

    def step(self) -> None:
        """Advance one time step and solve its equilibrium (no-op once done)."""
        if self.reason is not None:
            return
        n = self.steps + 1
        lay = self.layout
        targets = np.array([path.advance(n) for path in self.paths], dtype=np.float64).reshape(-1, 2)
        guess = self._x0.copy()
        moving = bool(np.any(targets != self._x0[self._local_stress]))
        if self._prev_x0 is not None and moving:
            # Predictor: the free points continue the previous step's motion (quasi-static
            # sliding changes slowly); Newton starts closer, the equilibrium is the same. Not
            # while the stress points wait (a live drag): then nothing is moving.
            guess += self._x0 - self._prev_x0
        x, ok, iterations, residual = self._solve(self._x0, guess, targets, 0)
        self.iterations.append(iterations)
        self.state.positions[lay.points] = x
        self.steps = n
        if self.frames is not None:
            self.frames.append(self.state.positions.copy())
        if self.on_frame is not None:
            self.on_frame(n, self.state.positions)
        if not ok:
            self.reason = "not_converged"
            self.failed_step = n
            self.residual_force = residual
            return
        self._prev_x0 = self._x0
        self._x0 = x
        if self.path_finished():
            self.reason = "equilibrium"
        elif n >= self.params.max_steps:
            self.reason = "step_limit"

    def _solve(
        self, x0: np.ndarray, guess: np.ndarray, targets: np.ndarray, depth: int
    ) -> tuple[np.ndarray, bool, int, float]:
        """Equilibrium from ``x0`` with the stress points at ``targets``: positions,
        converged, Newton iterations, force residual (nN). A step that does not converge
        is tried again as two half steps of the stress points, up to :data:`MAX_SPLITS`
        times deep (a finer sampling of the same path), then reported."""
        rod = self.model.rod
        x = guess.copy()
        x[self._local_stress] = targets
        solution = solve_smoothed(x, x0, self.layout, rod.max_iterations, rod.tolerance_um)
        if solution.converged or depth >= MAX_SPLITS:
            return x, solution.converged, solution.iterations, solution.residual_force
        mid = 0.5 * (x0[self._local_stress] + targets)
        half, ok, first, residual = self._solve(x0, x0, mid, depth + 1)
        if not ok:
            return half, False, solution.iterations + first, residual
        x, ok, second, residual = self._solve(half, half, targets, depth + 1)
        return x, ok, solution.iterations + first + second, residual

    def result(self) -> RodPushResult:
        """The result so far."""
        lay = self.layout
        x = self.state.positions[lay.points]
        reactions = np.zeros_like(self.state.positions)
        tensions = np.full(len(self.state.positions), np.nan)
        # The reaction of the last step: the friction work is measured from its start.
        # After a failed step its start is _x0; after a converged one, _prev_x0.
        x_prev = self._x0 if self.reason == "not_converged" or self._prev_x0 is None else self._prev_x0
        reactions[lay.points] = rod_solver.reactions(x, x_prev, lay)
        tensions[lay.points[lay.s0]] = rod_solver.tensions(x, lay)
        return RodPushResult(
            **self._result_fields(),
            newton_iterations=list(self.iterations),
            failed_step=self.failed_step,
            residual_force=self.residual_force,
            reactions=reactions,
            tensions=tensions,
        )
