"""The one table of the sandbox's keys and mouse actions.

Each row names the action, its keys, mouse gesture or panel button, and the
handler that carries it out (:class:`sandbox.actions.Actions`). Key presses
are looked up with :func:`action_for_key`, panel buttons are labelled from
:data:`TABLE`, the help overlay lists :data:`CONTROLS`, and the README's key
table is generated from it (:func:`markdown_table`; a test keeps the README in
step), so the keys a user reads about are always the keys that work.

Run ``python -m sandbox.controls`` to print the README table.
"""

from __future__ import annotations

from dataclasses import dataclass

import pygame

CTRL = pygame.KMOD_CTRL
SHIFT = pygame.KMOD_SHIFT


@dataclass(frozen=True)
class Key:
    """One key chord: a pygame key code and the modifiers it needs (CTRL, SHIFT)."""

    code: int
    mods: int = 0

    @property
    def label(self) -> str:
        """How the help overlay and README spell the chord, e.g. ``Ctrl+S``."""
        name = pygame.key.name(self.code)
        name = _KEY_NAMES.get(name, name.upper() if len(name) == 1 else name.title())
        parts = []
        if self.mods & CTRL:
            parts.append("Ctrl")
        if self.mods & SHIFT:
            parts.append("Shift")
        return "+".join([*parts, name])


_KEY_NAMES = {
    "space": "Space",
    "return": "Enter",
    "escape": "Esc",
    "left": "Left",
    "right": "Right",
    "up": "Up",
    "down": "Down",
    "[": "[",
    "]": "]",
    "=": "=",
    "-": "-",
    "f1": "F1",
    "home": "Home",
    "tab": "Tab",
    "backspace": "Backspace",
    "page up": "PageUp",
    "page down": "PageDown",
}


@dataclass(frozen=True)
class Control:
    """A row of the table: an action, what triggers it, what it does and who carries it out.

    ``keys`` are dispatched by :func:`action_for_key`, ``button`` labels the
    panel's button for the action (:mod:`sandbox.panel`), placed at
    ``panel_cell`` (row, column) of the panel's grid of buttons; both run the
    handler named ``handler`` (:attr:`sandbox.actions.Actions.handlers`) with
    ``args``. ``mouse``
    describes a mouse gesture, which :mod:`sandbox.events` handles itself
    (listed here so that the help and the README name it; no handler).
    ``blocked_while_planning``: the action changes the pushes or takes time
    steps, so it is refused while a plan is being made.
    """

    action: str
    description: str
    keys: tuple[Key, ...] = ()
    mouse: str = ""
    handler: str = ""
    args: tuple[float, ...] = ()
    button: str = ""
    panel_cell: tuple[int, int] | None = None
    blocked_while_planning: bool = False

    @property
    def trigger(self) -> str:
        """The keys and/or mouse gesture as one label, e.g. ``H / F1``."""
        labels = [k.label for k in self.keys]
        if self.mouse:
            labels.append(self.mouse)
        return " / ".join(labels)


K = pygame
PAN_PX = 60
"""How far (px) one arrow key pans the view."""
TABLE: tuple[Control, ...] = (
    Control("push", "push a point: it follows the cursor at the model's speed", mouse="left-drag"),
    Control("pin", "pin or unpin the point under the cursor", mouse="Shift+left-click"),
    Control("pan_drag", "pan the view", mouse="right-drag"),
    Control("zoom_wheel", "zoom at the cursor", mouse="wheel"),
    Control(
        "help",
        "show or hide this help",
        (Key(K.K_h), Key(K.K_F1)),
        handler="toggle_help",
        button="Help",
        panel_cell=(2, 2),
    ),
    Control(
        "pause",
        "pause or resume stepping",
        (Key(K.K_SPACE),),
        handler="pause",
        button="Pause",
        panel_cell=(0, 0),
    ),
    Control(
        "step",
        "one time step (while paused)",
        (Key(K.K_o),),
        handler="step",
        button="Step",
        panel_cell=(0, 1),
        blocked_while_planning=True,
    ),
    Control(
        "run",
        "run the current push to stationary",
        (Key(K.K_RETURN),),
        handler="run",
        button="Run",
        panel_cell=(0, 2),
        blocked_while_planning=True,
    ),
    Control(
        "faster",
        "more time steps per frame",
        (Key(K.K_EQUALS), Key(K.K_PLUS)),
        handler="faster",
        button="+",
    ),
    Control("slower", "fewer time steps per frame", (Key(K.K_MINUS),), handler="slower", button="-"),
    Control(
        "undo",
        "undo the last push (positions and pins)",
        (Key(K.K_z, CTRL),),
        handler="undo",
        button="Undo",
        panel_cell=(1, 0),
        blocked_while_planning=True,
    ),
    Control(
        "redo",
        "redo a push",
        (Key(K.K_y, CTRL), Key(K.K_z, CTRL | SHIFT)),
        handler="redo",
        button="Redo",
        panel_cell=(1, 1),
        blocked_while_planning=True,
    ),
    Control(
        "reset",
        "reset to the scene's initial state (redo replays the pushes)",
        (Key(K.K_r),),
        handler="reset",
        button="Reset",
        panel_cell=(1, 2),
        blocked_while_planning=True,
    ),
    Control(
        "prev_scene",
        "previous scene of assets/scenes/",
        (Key(K.K_LEFTBRACKET),),
        handler="next_scene",
        args=(-1,),
    ),
    Control(
        "next_scene",
        "next scene of assets/scenes/",
        (Key(K.K_RIGHTBRACKET),),
        handler="next_scene",
        args=(1,),
    ),
    Control(
        "save",
        "save the scene with its pushes",
        (Key(K.K_s, CTRL),),
        handler="save",
        button="Save",
        panel_cell=(2, 0),
    ),
    Control(
        "save_as",
        "save the scene with its pushes where you choose (file dialog)",
        (Key(K.K_s, CTRL | SHIFT),),
        handler="save_as",
        button="Save as...",
        panel_cell=(5, 1),
    ),
    Control(
        "open_file",
        "open any scene or session file (file dialog; the picker lists recent files)",
        (Key(K.K_o, CTRL),),
        handler="open_file",
        button="Open...",
        panel_cell=(5, 0),
    ),
    Control(
        "screenshot",
        "save a PNG of the view (no panel)",
        (Key(K.K_p),),
        handler="screenshot",
        button="Screenshot",
        panel_cell=(2, 1),
    ),
    Control(
        "record",
        "start or stop recording the window to a video (MP4, or GIF with --record-format gif), "
        "one frame per time step",
        (Key(K.K_v),),
        handler="toggle_recording",
        button="Record",
        panel_cell=(4, 0),
    ),
    Control(
        "ruler", "measure a distance (\u00b5m) and an angle; it stays until Backspace", mouse="Ctrl+left-drag"
    ),
    Control("clear_ruler", "remove the ruler", (Key(K.K_BACKSPACE),), handler="clear_ruler"),
    Control(
        "frame",
        "frame the whole scene",
        (Key(K.K_HOME), Key(K.K_f)),
        handler="frame",
        button="Frame",
        panel_cell=(3, 2),
    ),
    Control("zoom_in", "zoom in at the view's centre", (Key(K.K_PAGEUP),), handler="zoom", args=(1.25,)),
    Control("zoom_out", "zoom out at the view's centre", (Key(K.K_PAGEDOWN),), handler="zoom", args=(0.8,)),
    Control("pan_left", "pan left", (Key(K.K_LEFT),), handler="pan", args=(PAN_PX, 0)),
    Control("pan_right", "pan right", (Key(K.K_RIGHT),), handler="pan", args=(-PAN_PX, 0)),
    Control("pan_up", "pan up", (Key(K.K_UP),), handler="pan", args=(0, PAN_PX)),
    Control("pan_down", "pan down", (Key(K.K_DOWN),), handler="pan", args=(0, -PAN_PX)),
    Control(
        "toggle_path",
        "show or hide the stress point's path",
        (Key(K.K_t),),
        handler="toggle_path",
        button="Path",
        panel_cell=(3, 0),
    ),
    Control(
        "toggle_ghosts",
        "show or hide outlines of the shape before each push",
        (Key(K.K_g),),
        handler="toggle_ghosts",
        button="Ghosts",
        panel_cell=(3, 1),
    ),
    Control(
        "toggle_target",
        "show or hide the target shape (with --target)",
        (Key(K.K_k),),
        handler="toggle_target",
    ),
    Control(
        "toggle_rod",
        "show or hide the rod reference (elastic rod with friction) as a teal ghost; off at start",
        (Key(K.K_m),),
        handler="toggle_rod",
    ),
    Control(
        "plan",
        "plan pushes from the initial state to the target (with --target), then play them back; "
        "again: cancel",
        (Key(K.K_l),),
        handler="plan",
        button="Plan to target",
        panel_cell=(6, 0),
    ),
    Control(
        "plan_from_rod",
        "plan again from here: from the rod ghost's shape (M shows it) to the target, "
        "drawing the new path over the ghost (the pushes made stay)",
        (Key(K.K_l, SHIFT),),
        handler="plan_from_rod",
        blocked_while_planning=True,
    ),
    Control(
        "toggle_background",
        "show or hide the background image (with --background)",
        (Key(K.K_b),),
        handler="toggle_background",
    ),
    Control(
        "background_fainter", "background image fainter", (Key(K.K_COMMA),), handler="background_fainter"
    ),
    Control(
        "background_stronger",
        "background image stronger",
        (Key(K.K_PERIOD),),
        handler="background_stronger",
    ),
    Control(
        "calibrate",
        "calibrate: click the scale bar's ends, type its length in um, Enter",
        (Key(K.K_c),),
        handler="start_calibration",
    ),
    Control(
        "trace_by_hand",
        "add a robot: click along the filament, Enter adds it",
        (Key(K.K_a),),
        handler="start_trace",
        button="Draw robot",
        panel_cell=(4, 1),
    ),
    Control("toggle_ui", "show or hide the panel", (Key(K.K_TAB),), handler="toggle_ui"),
    Control(
        "quit",
        "quit (the recovery file keeps unsaved pushes); while planning: cancel the plan",
        (Key(K.K_ESCAPE),),
        handler="quit",
    ),
    Control(
        "apply_params",
        "apply the model parameters typed in the panel",
        handler="apply_params",
        button="Apply parameters",
        blocked_while_planning=True,
    ),
)
"""Every action of the sandbox: mouse gestures, keys and the panel's buttons."""

CONTROLS: tuple[Control, ...] = tuple(c for c in TABLE if c.keys or c.mouse)
"""The rows with a key or a mouse gesture: what the help overlay and the README list
(a button-only row is labelled on its button)."""


def control(action: str) -> Control:
    """The row of ``action`` (KeyError if there is none)."""
    for row in TABLE:  # a few dozen rows, looked up once per key press or button
        if row.action == action:
            return row
    raise KeyError(action)


def button_rows() -> tuple[tuple[str, ...], ...]:
    """The actions of the panel's grid of buttons, row by row (from each row's ``panel_cell``)."""
    placed = sorted((c.panel_cell, c.action) for c in TABLE if c.panel_cell is not None)
    rows: dict[int, list[str]] = {}
    for (row, _), action in placed:
        rows.setdefault(row, []).append(action)
    return tuple(tuple(rows[r]) for r in sorted(rows))


def action_for_key(key: int, mods: int) -> str | None:
    """The action bound to a key press with modifiers ``mods``, or None.

    Ctrl and Shift must match the chord exactly (Ctrl+Z is undo, Ctrl+Shift+Z
    redoes); other modifiers (Alt, Num Lock...) are ignored.
    """
    want = (CTRL if mods & CTRL else 0) | (SHIFT if mods & SHIFT else 0)
    for row in CONTROLS:
        for k in row.keys:
            if k.code == key and k.mods == want:
                return row.action
    # '+' is typed with Shift on most layouts; accept the chord without the Shift too.
    if want == SHIFT:
        return action_for_key(key, 0) if key in (pygame.K_EQUALS, pygame.K_PLUS) else None
    return None


def help_lines() -> list[tuple[str, str]]:
    """(trigger, description) per control, in table order, for the help overlay."""
    return [(c.trigger, c.description) for c in CONTROLS]


def markdown_table() -> str:
    """The controls as a Markdown table (the README's copy is checked against it)."""
    rows = ["| keys / mouse | action |", "|---|---|"]
    for trigger, description in help_lines():
        cells = " / ".join(f"`{part}`" for part in trigger.split(" / "))
        rows.append(f"| {cells} | {description} |")
    return "\n".join(rows) + "\n"


if __name__ == "__main__":
    print(markdown_table(), end="")
