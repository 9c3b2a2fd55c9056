"""Sandbox undo and redo of every kind of action, in every order (no window).

Actions: a push (a live drag), a pin change, a parameter change, a plan (its
pushes put on the redo stack and played back as the app's playback does,
through :meth:`Session.record_run`), undo and redo. Every sequence of three
of them is run from a fresh session, so every action comes first (before
any push) somewhere. After every action the session is compared with an
oracle that does not use the session's own state:

- the recorded pushes and the redo stack follow the bookkeeping a user
  expects (undo moves the last push to the redo stack, redo moves it back,
  a new push or a plan replaces the redo stack);
- the positions equal a headless run (``run_scene``, plain engine) of the
  recorded pushes under the parameters in force, bit for bit;
- the pins are those of that run, plus the changes made since its last
  push; after an undo, those the user had when the undone push started.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from sandbox.session import Session, Snapshot
from sim_core.files.scene import scene_from_dict
from sim_core.model.push import PushRun, apply_pins
from sim_core.model.runner import run_scene
from sim_core.model.specs import PushSpec, Scene, StressSpec
from tests.builders import scene_dict

BASE = scene_dict(
    [{"name": "robot", "polyline_um": [[0, 0], [40, 0]]}],
    name="undo",
    model={"reading": "follow", "alpha": 0.45, "substeps": 4},
)
ACTIONS = ("push", "pin", "params", "plan", "undo", "redo")


class Oracle:
    """What the user expects, kept without looking at the session's state."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.params = scene.params
        self.done: list[PushSpec] = []
        self.redo: list[PushSpec] = []  # next one last, as the session keeps it
        self.pins = scene.initial_state().pinned.copy()
        self.count = 0

    def replay(self, specs: list[PushSpec]):
        return run_scene(self.scene.with_params(self.params).with_pushes(specs), engine="plain").state

    def pins_before(self, k: int) -> np.ndarray:
        """The pins the user had when push ``k`` (0-based) of ``done`` started."""
        state = self.replay(self.done[:k])
        apply_pins(state, self.done[k])
        return state.pinned.copy()


def act(s: Session, o: Oracle, action: str) -> None:
    """Do ``action`` on the session and update the oracle's expectation."""
    o.count += 1
    n = len(s.state.positions)
    if action == "push":
        free = [i for i in (n - 1, n // 2, 2) if not s.state.pinned[i]]
        k = free[o.count % len(free)]
        x, y = s.state.positions[k]
        s.begin_push(k)
        s.add_waypoint((x + 3.0, y + 4.0 + o.count))
        s.step(2)
        s.add_waypoint((x - 2.0, y + 9.0))
        s.finish()
        o.done.append(s.history[-1].spec)
        spec = o.done[-1].stress[0]
        assert (spec.index, spec.path_um[-1]) == (k, (x - 2.0, y + 9.0))
        o.redo.clear()
        o.pins = o.replay(o.done).pinned.copy()
    elif action == "pin":
        s.toggle_pin(3)
        o.pins[3] = not o.pins[3]
    elif action == "params":
        new = s.params.with_changes(alpha=0.7 if s.params.alpha != 0.7 else 0.3)
        s.set_params(new)
        o.params = new
    elif action == "plan":
        # The app's plan (SandboxApp._poll_plan and Playback): a plan is a sequence of pushes
        # from the initial state that replaces the pushes made (the user confirmed that):
        # reset, its pushes on the redo stack, then played back one by one via record_run.
        planned = PushSpec(
            stress=(StressSpec(robot="robot", index=0, path_um=((-4.0, 6.0 + o.count),)),),
            label="planned push",
        )
        s.reset()
        s.redo_stack = [planned]
        before = Snapshot.of(s.state)
        run = PushRun.from_spec(s.state, s.params, planned, engine="plain")
        run.run()
        s.record_run(planned, before, run)
        o.done = [planned]
        o.redo = []
        o.pins = o.replay(o.done).pinned.copy()
    elif action == "undo":
        changed = s.undo()
        if o.done:
            assert changed
            o.pins = o.pins_before(len(o.done) - 1)
            o.redo.append(o.done.pop())
        else:
            initial = o.scene.initial_state().pinned
            assert changed == (not np.array_equal(o.pins, initial))
            o.pins = initial.copy()
    elif action == "redo":
        changed = s.redo()
        assert changed == bool(o.redo)
        if o.redo:
            o.done.append(o.redo.pop())
            o.pins = o.replay(o.done).pinned.copy()
    else:  # pragma: no cover - the table above is the whole list
        raise AssertionError(action)


def check(s: Session, o: Oracle, where: str) -> None:
    assert not s.running, where
    assert [e.spec for e in s.history] == o.done, where
    assert s.redo_stack == o.redo, where
    assert s.params == o.params, where
    assert np.array_equal(s.state.positions, o.replay(o.done).positions), where
    assert np.array_equal(s.state.pinned, o.pins), where
    # The saved scene replays to the screen (what a user's file would give).
    saved = run_scene(s.recorded_scene(), engine="plain").state
    assert np.array_equal(saved.positions, s.state.positions), where


@pytest.mark.parametrize("sequence", list(itertools.product(ACTIONS, repeat=3)), ids="-".join)
def test_every_order_of_three_actions_matches_the_oracle(sequence: tuple[str, ...]) -> None:
    scene = scene_from_dict(BASE)
    s = Session(scene, engine="plain")
    o = Oracle(scene)
    check(s, o, "start")
    for k, action in enumerate(sequence):
        act(s, o, action)
        check(s, o, f"after {' '.join(sequence[: k + 1])}")


@pytest.mark.parametrize("first", ["push", "plan"])
def test_undo_all_then_redo_all_is_exact(first: str) -> None:
    """Undo back to the initial shape and redo forward again: every state bit for bit."""
    scene = scene_from_dict(BASE)
    s = Session(scene, engine="plain")
    o = Oracle(scene)
    for action in (first, "pin", "push", "params", "push", "push"):
        act(s, o, action)
    final = (s.state.positions.copy(), s.state.pinned.copy())
    while o.done:
        act(s, o, "undo")
        check(s, o, f"undo back to {len(o.done)} pushes")
    assert np.array_equal(s.state.positions, s.initial.positions)
    assert np.array_equal(s.state.pinned, s.initial.pinned)
    while o.redo:
        act(s, o, "redo")
        check(s, o, f"redo up to {len(o.done)} pushes")
    assert np.array_equal(s.state.positions, final[0])
    assert np.array_equal(s.state.pinned, final[1])


def test_undo_before_any_push_reverts_pin_changes_only() -> None:
    s = Session(scene_from_dict(BASE), engine="plain")
    assert not s.undo() and not s.redo()  # nothing to undo or redo: no change
    s.toggle_pin(2)
    s.toggle_pin(4)
    assert s.state.pinned[[2, 4]].all()
    assert s.undo()
    assert not s.state.pinned.any()
    assert np.array_equal(s.state.positions, s.initial.positions)
    assert not s.undo()


@pytest.mark.parametrize("seed", range(30), ids=lambda s: f"seed{s}")
def test_longer_random_sequences_match_the_oracle(seed: int) -> None:
    """Seven actions drawn from ``default_rng(seed)``: orders that three actions cannot
    reach (an undo of a push that a redo made after a parameter change, and so on)."""
    rng = np.random.default_rng(seed)
    sequence = [str(a) for a in rng.choice(ACTIONS, size=7)]
    scene = scene_from_dict(BASE)
    s = Session(scene, engine="plain")
    o = Oracle(scene)
    for k, action in enumerate(sequence):
        act(s, o, action)
        check(s, o, f"seed {seed}: after {' '.join(sequence[: k + 1])}")
