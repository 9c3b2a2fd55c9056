"""The side panel (pygame_gui): scene picker, buttons, steps per frame, parameters.

The panel only reads and writes values; what a button does (and its label)
is its action's row of :data:`sandbox.controls.TABLE`, as for the keys.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pygame
import pygame_gui
from pygame_gui.elements import UIButton, UIDropDownMenu, UILabel, UIPanel, UITextEntryLine

from sim_core.model import ModelParams, get_reading, reading_names

from . import controls
from .sliders import ParamSliders

PANEL_WIDTH = 300

RECENT_PREFIX = "recent: "
"""How the scene picker lists a recently opened or saved file (its whole path follows)."""
STEP_BUTTONS = ("slower", "faster")
"""The small buttons beside the steps-per-frame label."""


def _label(action: str) -> str:
    return controls.control(action).button


@dataclass(frozen=True)
class ParamField:
    """A numeric parameter entry: ModelParams field, label with units, parser."""

    name: str
    label: str
    integer: bool = False


PARAM_FIELDS = (
    ParamField("alpha", "\u03b1 (0-1]"),
    ParamField("threshold", "threshold (\u00d7 l)"),
    ParamField("rest_length_um", "rest l (\u00b5m)"),
    ParamField("substeps", "sub-steps N", integer=True),
    ParamField("speed_um_per_s", "speed (\u00b5m/s)"),
    ParamField("dt_s", "time step (s)"),
    ParamField("max_steps", "step limit", integer=True),
)


class Panel:
    """The widgets, laid out in a column at the right of the window."""

    def __init__(self, manager: pygame_gui.UIManager, rect: pygame.Rect, scene_names: list[str]) -> None:
        self.manager = manager
        self.panel = UIPanel(rect, manager=manager)
        w = rect.width - 20
        y = 8
        UILabel(pygame.Rect(10, y, w, 22), "Scene (assets/scenes)", manager, container=self.panel)
        y += 24
        self.scene_names = scene_names
        self.recent: list[str] = []
        self.scene_menu = UIDropDownMenu(
            scene_names or ["(none)"],
            scene_names[0] if scene_names else "(none)",
            pygame.Rect(10, y, w, 30),
            manager,
            container=self.panel,
        )
        y += 40
        self.buttons: dict[pygame_gui.core.UIElement, str] = {}
        for row in controls.button_rows():  # places, labels and handlers: sandbox.controls.TABLE
            bw = (w - 5 * (len(row) - 1)) // len(row)
            for k, action in enumerate(row):
                rect = pygame.Rect(10 + k * (bw + 5), y, bw, 30)
                b = UIButton(rect, _label(action), manager, container=self.panel)
                self.buttons[b] = action
                if action == "plan":
                    self.plan_button = b
            y += 34
        y += 4
        self.steps_label = UILabel(pygame.Rect(10, y, w - 80, 30), "", manager, container=self.panel)
        for k, action in enumerate(STEP_BUTTONS):
            b = UIButton(
                pygame.Rect(w - 65 + k * 37, y, 34, 30), _label(action), manager, container=self.panel
            )
            self.buttons[b] = action
        y += 40
        UILabel(pygame.Rect(10, y, w, 22), "Model parameters", manager, container=self.panel)
        y += 26
        UILabel(pygame.Rect(10, y, 110, 30), "reading", manager, container=self.panel)
        names = reading_names()  # asked of the registry: a registered plug-in is offered too
        self.reading_menu = UIDropDownMenu(
            _options(names), names[0], pygame.Rect(125, y, w - 115, 30), manager, container=self.panel
        )
        y += 34
        self.entries: dict[str, UITextEntryLine] = {}
        self.sliders = ParamSliders(self.entries, {f.name for f in PARAM_FIELDS if f.integer})
        for f in PARAM_FIELDS:  # label | slider | entry (the slider's value, or type an exact one)
            label = UILabel(pygame.Rect(4, y, 104, 28), f.label, manager, container=self.panel)
            if f.name == "alpha":
                self.alpha_label = label
            self.sliders.add(f.name, pygame.Rect(108, y + 2, w - 178, 26), 1.0, manager, self.panel)
            entry = UITextEntryLine(pygame.Rect(w - 66, y, 76, 28), manager, container=self.panel)
            self.entries[f.name] = entry
            y += 31
        self.apply_button = UIButton(
            pygame.Rect(10, y + 4, w, 30), _label("apply_params"), manager, container=self.panel
        )
        self.buttons[self.apply_button] = "apply_params"

    def show_params(self, params: ModelParams) -> None:
        """Fill the entries with ``params``."""
        for f in PARAM_FIELDS:
            value = getattr(params, f.name)
            self.entries[f.name].set_text(str(value) if f.integer else f"{value:.6g}")
        # The alpha slider covers what the reading accepts (net: up to 0.5), not always 0-1.
        alpha_max = get_reading(params.reading).alpha_max
        self.sliders.limit("alpha", alpha_max)
        self.alpha_label.set_text(f"\u03b1 (0-{alpha_max:g}]")
        self.sliders.show({f.name: getattr(params, f.name) for f in PARAM_FIELDS})
        if self.reading_menu.selected_option[0] != params.reading:
            rect = self.reading_menu.relative_rect
            container = self.reading_menu.ui_container
            self.reading_menu.kill()
            self.reading_menu = UIDropDownMenu(
                _options(reading_names()), params.reading, rect, self.manager, container=container
            )

    def read_params(self, current: ModelParams) -> ModelParams:
        """The parameters the entries hold; ValueError naming the field if one is bad."""
        values: dict[str, object] = {"reading": self.reading_menu.selected_option[0]}
        for f in PARAM_FIELDS:
            text = self.entries[f.name].get_text().strip()
            try:
                value: float | int = int(text) if f.integer else float(text)
            except ValueError:
                kind = "an integer" if f.integer else "a number"
                raise ValueError(f"{f.label}: expected {kind}, got {text!r}") from None
            if not f.integer and not math.isfinite(value):
                raise ValueError(f"{f.label}: expected a finite number, got {text!r}")
            values[f.name] = value
        try:
            return current.with_changes(**values)
        except ValueError as err:
            raise ValueError(str(err)) from None

    def set_planning(self, planning: bool) -> None:
        """The plan button says what pressing it does: start a plan, or cancel the one running."""
        self.plan_button.set_text("Cancel plan" if planning else _label("plan"))

    def set_steps_per_frame(self, n: int) -> None:
        self.steps_label.set_text(f"steps per frame: {n}")

    def select_scene(self, name: str) -> None:
        """Show ``name`` as the picked scene without sending an event.

        A file from outside ``assets/scenes/`` is shown as an extra first entry
        (picking it again does nothing; the app ignores unknown names).
        """
        options = [f"{RECENT_PREFIX}{p}" for p in self.recent] + list(self.scene_names)
        if name not in options:
            name = f"(file) {name}"
            options.insert(0, name)
        if self.scene_menu.selected_option[0] == name:
            return
        rect = self.scene_menu.relative_rect
        container = self.scene_menu.ui_container
        self.scene_menu.kill()
        self.scene_menu = UIDropDownMenu(options, name, rect, self.manager, container=container)

    def set_recent(self, recent: list[str]) -> None:
        """List ``recent`` files (full paths) first in the scene picker."""
        self.recent = list(recent)
        shown = self.scene_menu.selected_option[0]
        self.scene_menu.selected_option = ("", "")  # force select_scene to rebuild the menu
        self.select_scene(shown.removeprefix("(file) "))

    def focused_entry(self) -> bool:
        """True while a text entry has the keyboard (keys then go to it, not to the app)."""
        return any(e.is_focused for e in self.entries.values())

    def set_visible(self, visible: bool) -> None:
        if visible:
            self.panel.show()
        else:
            self.panel.hide()


def _options(names: tuple[str, ...]) -> list[str | tuple[str, str]]:
    """A drop-down menu's options: each name as it is."""
    return list(names)
