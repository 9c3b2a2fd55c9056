"""What the status line says about the cursor: its position (µm) and the point under it.

The hover readout names the robot and the point's index in it, its role, how
far it has moved during the current push (the push in progress, else the
last one) and the stretch of its two springs, ``(length - rest) / rest``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from draw.palette import ROLE_LABELS

from .session import Session
from .state import ViewState

UM = "\u00b5m"


@dataclass(frozen=True)
class PointReadout:
    """The numbers of one hovered point."""

    robot: str
    index: int
    role: str
    displacement_um: float
    stretch: tuple[float | None, float | None]
    """Stretch of the spring toward the previous and the next point (fractions; None at an end)."""

    def text(self) -> str:
        springs = ", ".join("-" if s is None else f"{100 * s:+.1f} %" for s in self.stretch)
        return (
            f"{self.robot}[{self.index}] {self.role}, moved {self.displacement_um:.2f} {UM} this push, "
            f"springs {springs}"
        )


def cursor_text(view: ViewState) -> str:
    """``cursor (x, y) µm`` of the mouse over the view, or "" when it is elsewhere."""
    if not view.in_view(view.mouse_pos):
        return ""
    ux, uy = view.view.to_um(view.mouse_pos)
    return f"cursor ({ux:.1f}, {uy:.1f}) {UM}"


def hover_readout(hover: int | None, s: Session, roles: np.ndarray) -> PointReadout | None:
    """The readout of the hovered point (flat index ``hover``) of session ``s``, or None."""
    k = hover
    if k is None:
        return None
    chain = s.state
    robot = next(r for r in chain.robots if r.start <= k < r.stop)
    before = s.drag.before.positions if s.drag is not None else (
        s.history[-1].before.positions if s.history else chain.positions
    )  # fmt: skip
    moved = float(np.hypot(*(chain.positions[k] - before[k])))
    stretch = (_stretch(chain.positions, chain.rest_um, k - 1) if k > robot.start else None,
               _stretch(chain.positions, chain.rest_um, k) if k + 1 < robot.stop else None)  # fmt: skip
    return PointReadout(robot.name, k - robot.start, ROLE_LABELS[int(roles[k])], moved, stretch)


def _stretch(positions: np.ndarray, rest_um: np.ndarray, i: int) -> float:
    """Stretch of spring (i, i + 1) as a fraction of its rest length."""
    length = float(np.hypot(*(positions[i + 1] - positions[i])))
    return (length - float(rest_um[i])) / float(rest_um[i])
