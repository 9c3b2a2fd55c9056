"""The ruler: drag (Ctrl+left) to measure a distance (µm) and an angle, drawn until dismissed."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pygame

from draw.palette import RULER
from draw.render import font
from draw.view import View

UM = "\u00b5m"


@dataclass
class Ruler:
    """A measured segment in world coordinates (µm)."""

    start_um: tuple[float, float]
    end_um: tuple[float, float]

    @property
    def distance_um(self) -> float:
        return math.hypot(self.end_um[0] - self.start_um[0], self.end_um[1] - self.start_um[1])

    @property
    def angle_deg(self) -> float:
        """Direction from start to end, degrees counter-clockwise from +x, in (-180, 180]."""
        return math.degrees(math.atan2(self.end_um[1] - self.start_um[1], self.end_um[0] - self.start_um[0]))

    def text(self) -> str:
        return f"{self.distance_um:.2f} {UM}, {self.angle_deg:.1f}\u00b0"


def draw_ruler(surface: pygame.Surface, view: View, ruler: Ruler) -> None:
    """The segment with end ticks and its reading beside the end, on a white box."""
    a, b = view.to_px(ruler.start_um), view.to_px(ruler.end_um)
    pygame.draw.line(surface, RULER, a, b, 2)
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = math.hypot(dx, dy) or 1.0
    tx, ty = -dy / n * 6, dx / n * 6  # the ticks stand across the segment
    for p in (a, b):
        pygame.draw.line(surface, RULER, (p[0] - tx, p[1] - ty), (p[0] + tx, p[1] + ty), 2)
    label = font(18).render(ruler.text(), True, RULER)
    box = label.get_rect(topleft=(b[0] + 10, b[1] + 6))
    pygame.draw.rect(surface, (255, 255, 255), box.inflate(8, 4))
    pygame.draw.rect(surface, RULER, box.inflate(8, 4), 1)
    surface.blit(label, box)
