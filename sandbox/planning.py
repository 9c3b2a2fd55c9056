"""Plan pushes to the target from inside the sandbox, and play them back visibly.

:class:`PlanJob` runs :func:`sim_core.studies.plan.plan` in a worker thread (the
planner takes a second or more; the window must keep drawing), with the same
options the ``plan`` command uses by default, so the plan is the one
``main.py plan`` finds for the same scene, target and budget. Cancelling sets
a flag that the progress callback turns into an exception, which stops the
optimiser at its next model run.

:class:`Playback` then makes the planned pushes, which wait on the session's
redo stack, one time step at a time through :class:`sim_core.model.push.PushRun`,
as a headless run would: the user watches them, and each finished push is
recorded in the session exactly as a redo records it.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping

import numpy as np

from sim_core.model import PushRun, PushSpec, RelaxFn, Scene
from sim_core.studies import PlanOptions, PlanResult, default_driven, plan

from .session import Session, Snapshot


class _CancelledError(Exception):
    """Raised from the progress callback to stop the optimiser."""


class PlanJob:
    """One plan of ``scene``'s initial state toward ``targets``, in a worker thread.

    ``origin`` names that state for the HUD: the scene's initial state, or the
    rod ghost's shape when ``scene`` starts there (:class:`sim_core.studies.StartedScene`).

    Read :attr:`count`, :attr:`budget` and :attr:`best_um` for progress; once
    :attr:`finished`, exactly one of :attr:`result`, :attr:`error` or
    :attr:`cancelled` says how it ended.
    """

    def __init__(
        self,
        scene: Scene,
        targets: Mapping[str, np.ndarray],
        *,
        evaluations: int = 400,
        engine: str | RelaxFn = "auto",
        origin: str = "the initial state",
    ) -> None:
        self.scene = scene.with_pushes(())
        self.origin = origin
        """Where the plan starts, in words (the HUD says it while the planner works)."""
        self.targets = dict(targets)
        self.options = PlanOptions(
            driven=default_driven(self.scene, self.targets),
            evaluations=evaluations,
            engine=engine,  # type: ignore[arg-type]  # run_scene takes a relax function too
        )
        self.count = 0
        self.budget = 0
        self.best_um = math.inf
        self.result: PlanResult | None = None
        self.error: str | None = None
        self.cancelled = False
        self._stop = threading.Event()
        self.thread = threading.Thread(target=self._work, name="sandbox-plan", daemon=True)

    @property
    def has_driven(self) -> bool:
        """False if every target is the robot's present shape already (nothing to plan)."""
        return bool(self.options.driven)

    def start(self) -> None:
        self.thread.start()

    def cancel(self) -> None:
        """Ask the optimiser to stop at its next model run (returns at once)."""
        self._stop.set()

    @property
    def finished(self) -> bool:
        return self.thread.ident is not None and not self.thread.is_alive()

    def _progress(self, count: int, budget: int, best: float) -> None:
        if self._stop.is_set():
            raise _CancelledError
        self.count, self.budget, self.best_um = count, budget, best

    def _work(self) -> None:
        try:
            self.result = plan(self.scene, self.targets, self.options, progress=self._progress)
        except _CancelledError:
            self.cancelled = True
        except Exception as err:  # shown on the status line: the window must not die with the plan
            self.error = f"{type(err).__name__}: {err}"

    def progress_text(self) -> str:
        """``Planning... N/B model runs, best X um`` (X: the planner's objective, mean + max/10)."""
        best = f"{self.best_um:.2f} um" if math.isfinite(self.best_um) else "-"
        return f"Planning... {self.count}/{self.budget or '?'} model runs, best {best}"


class Playback:
    """Step the next ``count`` pushes of a session's redo stack, visibly.

    A push in progress is a :class:`PushRun` on the session's own state;
    when it ends it is recorded with :meth:`Session.record_run`, so the
    session then holds exactly what :meth:`Session.redo` would have made.
    """

    def __init__(self, session: Session, count: int) -> None:
        self.session = session
        self.total = count
        self.remaining = count
        self.run: PushRun | None = None
        self.spec: PushSpec | None = None
        self.before: Snapshot | None = None

    @property
    def active(self) -> bool:
        return self.run is not None or self.remaining > 0

    @property
    def number(self) -> int:
        """1-based number of the push playing (or about to)."""
        return self.total - self.remaining + (0 if self.run is not None else 1)

    def step(self, n: int) -> int:
        """Take up to ``n`` time steps (starting pushes as needed); return the steps taken."""
        taken = 0
        while taken < n and self.active:
            if self.run is None and not self._start_next():
                break
            assert self.run is not None
            self.run.step()
            taken += 1
            if self.run.done:
                self._record()
        return taken

    def finish_current(self, limit: int | None = None) -> None:
        """Run the push in progress (or the next) to its end, within ``limit`` steps."""
        if self.run is None and not self._start_next():
            return
        steps = 0
        while self.run is not None and (limit is None or steps < limit):
            self.step(1)
            steps += 1

    def finish_all(self) -> None:
        """Play every remaining planned push to its end at once."""
        while self.active:
            self.finish_current()

    def abandon(self) -> None:
        """Stop playing: a push in progress goes back to the state before it (still on redo)."""
        if self.run is not None and self.before is not None:
            self.before.restore(self.session.state)
        self.run = self.spec = self.before = None
        self.remaining = 0

    def _start_next(self) -> bool:
        s = self.session
        if self.remaining <= 0 or not s.redo_stack:
            self.remaining = 0
            return False
        self.spec = s.redo_stack[-1]
        self.before = Snapshot.of(s.state)
        self.run = PushRun.from_spec(s.state, s.params, self.spec, engine=s.engine)
        self.remaining -= 1
        return True

    def _record(self) -> None:
        assert self.run is not None and self.spec is not None and self.before is not None
        self.session.record_run(self.spec, self.before, self.run)
        self.run = self.spec = self.before = None

    # -------------------------------------------------------------- display
    def roles(self) -> np.ndarray | None:
        return self.run.roles_now()[0] if self.run is not None else None

    def paths(self) -> list[np.ndarray]:
        """The planned paths of the push playing (start first), um."""
        if self.run is None or self.spec is None or self.before is None:
            return []
        return [
            np.array([self.before.positions[k], *s.path_um], dtype=np.float64)
            for k, s in zip(self.run.stress, self.spec.stress)
        ]

    def status(self) -> str:
        steps = self.run.steps if self.run is not None else 0
        return f"playing the plan: push {self.number}/{self.total}, step {steps}"
