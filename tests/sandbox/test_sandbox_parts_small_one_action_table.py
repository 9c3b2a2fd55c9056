"""The sandbox's shape: small parts, no import circles, one table from key or button to handler.

The limits (no class over :data:`MAX_CLASS_LINES` lines, no function over
:data:`MAX_FUNCTION_LINES`) are read from the source with :mod:`ast`, so a
part that grows past them fails here, not in review.
"""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import pygame
import pygame_gui
import pytest

from sandbox import controls
from sandbox.actions import Actions
from sandbox.controls import Control, Key
from tests.conftest import ROOT
from tests.sandbox.test_sandbox_driven_by_posted_events import key, make_app

SANDBOX = ROOT / "sandbox"
MAX_CLASS_LINES = 300
MAX_FUNCTION_LINES = 60
EXCEPTIONS: dict[tuple[str, str], int] = {}
"""(file, function) -> a larger limit; none left since cli.add_arguments was split by group."""


def oversized(source: str, filename: str) -> list[str]:
    """``file: kind name (N lines)`` for each class or function over its limit in ``source``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.ClassDef):
            limit, kind = MAX_CLASS_LINES, "class"
        elif isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            limit, kind = MAX_FUNCTION_LINES, "function"
        else:
            continue
        limit = EXCEPTIONS.get((filename, node.name), limit)
        lines = node.end_lineno - node.lineno + 1  # type: ignore[operator]
        if lines > limit:
            found.append(f"{filename}: {kind} {node.name} ({lines} lines)")
    return found


def test_the_size_check_flags_one_line_over_the_limit() -> None:
    def function(lines: int) -> str:
        return "def f():\n" + "    x = 1\n" * (lines - 1)

    assert oversized(function(MAX_FUNCTION_LINES), "x.py") == []
    assert oversized(function(MAX_FUNCTION_LINES + 1), "x.py") == [
        f"x.py: function f ({MAX_FUNCTION_LINES + 1} lines)"
    ]
    big_class = "class C:\n" + "    x = 1\n" * MAX_CLASS_LINES
    assert oversized(big_class, "x.py") == [f"x.py: class C ({MAX_CLASS_LINES + 1} lines)"]


def test_no_sandbox_class_or_function_is_over_its_limit() -> None:
    files = sorted(SANDBOX.glob("*.py"))
    assert len(files) > 10
    found = [line for p in files for line in oversized(p.read_text(encoding="utf-8"), p.name)]
    assert found == []


def sandbox_imports(path: Path) -> set[str]:
    """The sandbox modules ``path`` imports (anywhere in it, functions included), by file stem."""
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom):
            if node.level == 1 or node.module == "sandbox":
                base = node.module if node.level == 1 else None
                names |= {base.split(".")[0]} if base else {a.name for a in node.names}
            elif node.module and node.module.startswith("sandbox."):
                names.add(node.module.split(".")[1])
        elif isinstance(node, ast.Import):
            names |= {a.name.split(".")[1] for a in node.names if a.name.startswith("sandbox.")}
    return names - {path.stem}


def test_sandbox_modules_import_each_other_without_circles() -> None:
    graph = {p.stem: sandbox_imports(p) for p in SANDBOX.glob("*.py")}
    assert {"actions", "events", "hud", "state", "storage"} <= graph["app"]  # the reader finds imports
    done: set[str] = set()

    def visit(name: str, path: tuple[str, ...]) -> None:
        assert name not in path, "import circle: " + " -> ".join([*path, name])
        if name in done:
            return
        for other in sorted(graph.get(name, ())):
            visit(other, (*path, name))
        done.add(name)

    for name in sorted(graph):
        visit(name, ())


def test_every_row_names_a_handler_that_takes_its_arguments_or_is_a_mouse_gesture(tmp_path: Path) -> None:
    handlers = make_app(tmp_path).actions.handlers
    for row in controls.TABLE:
        if row.mouse:
            assert not (row.handler or row.keys or row.button), row.action
            continue
        assert row.keys or row.button, f"{row.action}: neither a key nor a button"
        inspect.signature(handlers[row.handler]).bind(*row.args)  # TypeError if the arguments do not fit
    assert len({c.action for c in controls.TABLE}) == len(controls.TABLE)


def test_a_row_naming_no_handler_stops_the_sandbox_at_start(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    typo = Control("typo", "a row whose handler is misspelt", (Key(pygame.K_F12),), handler="tgogle_ui")
    monkeypatch.setattr(controls, "TABLE", (*controls.TABLE, typo))
    with pytest.raises(AttributeError, match="tgogle_ui"):
        make_app(tmp_path)


def test_the_image_tools_rows_are_dispatched_by_name_to_the_image_tools(tmp_path: Path) -> None:
    app = make_app(tmp_path)
    image = app.image_tools.handlers()
    rows = [c.action for c in controls.TABLE if c.handler in image]
    assert rows == [
        "toggle_background",
        "background_fainter",
        "background_stronger",
        "calibrate",
        "trace_by_hand",
    ]
    for row in controls.TABLE:
        if row.handler in image:  # the bound method of this app's image tools, not a copy by number
            assert app.actions.handlers[row.handler] == image[row.handler] and not row.args, row.action


def test_the_panel_grid_comes_from_the_table_cells() -> None:
    rows = controls.button_rows()
    cells = {c.panel_cell: c.action for c in controls.TABLE if c.panel_cell is not None}
    assert len(cells) == sum(c.panel_cell is not None for c in controls.TABLE), "two buttons in one cell"
    assert all(c.button for c in controls.TABLE if c.panel_cell is not None), "a cell with no label"
    assert rows[0] == ("pause", "step", "run") and rows[-1] == ("plan",)
    for r, row in enumerate(rows):
        assert row == tuple(cells[(r, k)] for k in range(len(row))), f"row {r} has a gap or is out of order"


def test_every_key_and_button_runs_the_handler_its_row_names(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    app = make_app(tmp_path)
    calls: list[tuple[str, tuple[float, ...]]] = []
    for row in controls.TABLE:
        if row.handler:
            monkeypatch.setitem(
                app.actions.handlers, row.handler, lambda *a, h=row.handler: calls.append((h, a))
            )
    keyed = 0
    for row in controls.CONTROLS:
        for k in row.keys:
            calls.clear()
            key(app, k.code, k.mods)
            assert calls == [(row.handler, row.args)], k.label
            keyed += 1
    assert keyed == sum(len(c.keys) for c in controls.TABLE) > 25
    labelled = {c.action: c.button for c in controls.TABLE if c.button}
    assert sorted(app.panel.buttons.values()) == sorted(labelled)  # each labelled row has its button
    for button, action in app.panel.buttons.items():
        row = controls.control(action)
        assert button.text == row.button  # the panel is labelled from the table
        calls.clear()
        pygame.event.post(pygame.event.Event(pygame_gui.UI_BUTTON_PRESSED, {"ui_element": button}))
        app.frame()
        assert calls == [(row.handler, row.args)], row.button


def test_a_new_button_is_one_table_row_plus_one_handler(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    row = Control("hello", "say hello", handler="say_hello", button="Hello", panel_cell=(7, 0))
    monkeypatch.setattr(controls, "TABLE", (*controls.TABLE, row))
    monkeypatch.setattr(Actions, "say_hello", lambda self: self.status.say("hello"), raising=False)
    app = make_app(tmp_path)
    button = next(b for b, action in app.panel.buttons.items() if action == "hello")
    assert button.text == "Hello"
    pygame.event.post(pygame.event.Event(pygame_gui.UI_BUTTON_PRESSED, {"ui_element": button}))
    app.frame()
    assert app.message == "hello"


def test_actions_that_change_pushes_or_step_are_refused_while_planning(tmp_path: Path) -> None:
    app = make_app(
        tmp_path, scene=ROOT / "assets" / "scenes" / "fig4b-U.json", target="U", plan_evaluations=400
    )
    key(app, pygame.K_l)
    app.confirm()
    assert app.play_state.planner is not None
    blocked = [c for c in controls.TABLE if c.blocked_while_planning]
    expected = {"step", "run", "undo", "redo", "reset", "apply_params", "plan_from_rod"}
    assert {c.action for c in blocked} == expected
    before = app.session.state.positions.copy()
    for row in blocked:
        app.status.clear()
        app.do(row.action)
        assert "planning: wait for the plan" in app.message, row.action
    assert app.play_state.planner is not None and (app.session.state.positions == before).all()
    key(app, pygame.K_ESCAPE)  # cancel, and wait for the worker to stop
    while app.play_state.planner is not None:
        app.frame()
