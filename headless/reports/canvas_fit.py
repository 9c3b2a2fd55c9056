"""A figure's canvas cut to its fixed-aspect panels in a few layouts, not 17 to 23.

:func:`headless.reports.figure.fit_canvas` shrinks a figure in halving steps, two
constrained layouts a step (17 to 23 layouts, 3 to 5 s of CPU for ``plan.png`` and
``fit.png``). The white a layout leaves beside an equal-aspect panel changes almost
linearly with the canvas size on either side of the size where the panel fills its box
(there it changes side: from white beside the panel to white above it), so a secant
on the signed white (beside the panel minus above it, in the shrinking side's
inches) finds that size in three to seven layouts. Then the canvas is widened until every
text is inside it (a layout cannot shrink a title or a legend, it cuts them). The
figure check (tests/draw/figure_check.py) allows an empty band of up to 10 % of the
canvas; this leaves the white within :data:`TOLERANCE_IN`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

TOLERANCE_IN = 0.04
"""White beside or above a panel accepted, in."""
FIRST_STEP = 0.9
"""The first step removes this share of the white (a step of all of it can collapse a flat
figure's layout: the white also hides part of the decorations' height)."""
MAX_SECANT_LAYOUTS = 9
"""Layouts spent at most on the secant."""
PAD_IN = 0.1
"""White kept round the drawn content when the canvas is widened to hold it, in."""
MAX_WIDENINGS = 4
"""Layouts spent at most on widening the canvas to its texts."""


def _fixed(fig: Figure) -> list[Axes]:
    return [ax for ax in fig.axes if ax.get_visible() and ax.get_aspect() != "auto"]


def slack_in(fig: Figure, axes: Sequence[Axes], layouts: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """After ``layouts`` layouts: the white (width, height, in) beside ``axes`` (least of any)
    and the size (width, height, in) of the panel it was measured at.

    A constrained layout starts from the positions of the one before, so after a resize one
    layout can still carry the old size's margins: measure a resized figure with two."""
    for _ in range(layouts):
        fig.draw_without_rendering()
    w, h = fig.get_size_inches()
    out = np.array([np.inf, np.inf])
    used_in = np.array([1.0, 1.0])
    for ax in axes:
        full, used = ax.get_position(original=True), ax.get_position()
        white = np.array([(full.width - used.width) * w, (full.height - used.height) * h])
        if white.sum() < out.sum():
            used_in = np.array([used.width * w, used.height * h])
        out = np.minimum(out, white)
    return np.maximum(out, 0.0), used_in


def _signed(slack: np.ndarray, used: np.ndarray, side: int) -> float:
    """White to remove along ``side`` (in): positive while the panel leaves white beside it that
    way, negative (the other side's white in this side's inches) once it overshot."""
    if slack[1 - side] <= TOLERANCE_IN:
        return float(slack[side])
    return -float(slack[1 - side] * used[side] / max(used[1 - side], 1e-9))


def fit_canvas_quick(fig: Figure) -> int:
    """Shrink ``fig`` until its fixed-aspect panels fill their layout boxes, then widen it to its
    texts; return the layouts it ran (never below 1 in a side)."""
    axes = _fixed(fig)
    if not axes:
        return 0
    slack, used = slack_in(fig, axes)
    layouts = 1
    side = int(np.argmax(slack))
    stacked = len({round(ax.get_position(original=True).bounds[side], 3) for ax in axes})
    size = np.array(fig.get_size_inches(), dtype=float)
    x0, f0 = size[side], stacked * float(slack[side])
    x = max(1.0, x0 - FIRST_STEP * f0)
    while abs(f0) > TOLERANCE_IN and layouts < MAX_SECANT_LAYOUTS:
        size[side] = x
        fig.set_size_inches(*size)
        slack, used = slack_in(fig, axes, 2)
        layouts += 2
        f = stacked * _signed(slack, used, side)
        if abs(f) <= TOLERANCE_IN or f == f0:
            break
        x0, f0, x = x, f, max(1.0, x - f * (x - x0) / (f - f0))
    layouts += _widen_to_texts(fig, size)
    return layouts


def _widen_to_texts(fig: Figure, size: np.ndarray) -> int:
    """Widen (or heighten) ``fig`` until its drawn content is inside the canvas; return the layouts."""
    for k in range(MAX_WIDENINGS):
        fig.draw_without_rendering()
        tight = fig.get_tightbbox()
        drawn = np.array([tight.width, tight.height])
        if not (drawn > size).any():
            return k + 1
        size = np.maximum(size, drawn + PAD_IN)
        fig.set_size_inches(*size)
    return MAX_WIDENINGS
