"""Sliders for the model parameters, each beside its text entry (which shows its value).

Moving a slider writes its value into the entry at once; the parameters are
applied when the mouse is released (:meth:`ParamSliders.released`), as the
Apply button would apply them. The entries stay for exact values.
"""

from __future__ import annotations

from dataclasses import dataclass

import pygame
import pygame_gui
from pygame_gui.elements import UIHorizontalSlider, UITextEntryLine


@dataclass(frozen=True)
class SliderRange:
    """The range a slider covers and its arrow buttons' step (model units)."""

    low: float
    high: float
    step: float


RANGES: dict[str, SliderRange] = {
    "alpha": SliderRange(0.01, 1.0, 0.01),  # the top is the reading's own limit (see limit())
    "threshold": SliderRange(0.0, 0.5, 0.01),
    "rest_length_um": SliderRange(1.0, 20.0, 0.5),
    "substeps": SliderRange(1, 50, 1),
    "speed_um_per_s": SliderRange(1.0, 500.0, 5.0),
    "dt_s": SliderRange(0.01, 1.0, 0.01),
    "max_steps": SliderRange(100, 200_000, 100),
}
"""The useful range of each parameter; a value typed outside it pins the slider at an end."""


class ParamSliders:
    """One slider per parameter of :data:`RANGES`, writing into the panel's entries."""

    def __init__(self, entries: dict[str, UITextEntryLine], integer: set[str]) -> None:
        self.entries = entries
        self.integer = integer
        self.sliders: dict[UIHorizontalSlider, str] = {}
        self.moved = False
        """A slider moved since the last release: the release applies the parameters."""

    def add(
        self, name: str, rect: pygame.Rect, value: float, manager: pygame_gui.UIManager, container: object
    ) -> None:
        r = RANGES[name]
        low, high = (int(r.low), int(r.high)) if name in self.integer else (r.low, r.high)
        start = min(max(value, low), high)
        slider = UIHorizontalSlider(
            rect, start, (low, high), manager, container=container, click_increment=r.step  # type: ignore[arg-type]
        )
        self.sliders[slider] = name

    def limit(self, name: str, high: float) -> None:
        """Let the slider ``name`` reach at most ``high`` (model units), e.g. alpha to the
        reading's limit; at most its :data:`RANGES` top."""
        for slider, n in self.sliders.items():
            if n == name:
                slider.value_range = (RANGES[name].low, min(high, RANGES[name].high))

    def show(self, values: dict[str, float]) -> None:
        """Set every slider to ``values`` (clamped to its range), sending no event."""
        for slider, name in self.sliders.items():
            low, high = slider.value_range
            slider.set_current_value(min(max(values[name], low), high), warn=False)

    def handle(self, event: pygame.event.Event, mouse_held: bool) -> bool:
        """A slider moved: its value goes into the entry. True if the parameters are to be
        applied now (the slider moved while no mouse button is held: an arrow click, a key)."""
        name = self.sliders.get(getattr(event, "ui_element", None))  # type: ignore[arg-type]
        if event.type != pygame_gui.UI_HORIZONTAL_SLIDER_MOVED or name is None:
            return False
        value = event.value
        self.entries[name].set_text(str(round(value)) if name in self.integer else f"{value:.4g}")
        self.moved = mouse_held
        return not mouse_held

    def released(self) -> bool:
        """The mouse was released: True once after a slider moved (the caller applies)."""
        moved, self.moved = self.moved, False
        return moved
