"""The figure check of tests/draw/figure_check.py for the figures drawn with the project's own
renderer (:class:`draw.plot.Plot`): the same rules, read from the plot's record of what it draws
(every text's box as its font measures it, every line's pixels, every colour) instead of from
matplotlib's drawn extents. :func:`plot_problems` returns one line per fault, empty when the
plot passes."""

from __future__ import annotations

import numpy as np

from draw.plot import Box, Panel, Plot
from tests.draw.figure_check import (
    COLOUR_TOLERANCE,
    DIMENSIONLESS,
    LABEL_WITH_UNIT,
    MAX_EMPTY_BAND,
    MIN_FILL,
    _densify,
    _largest_gap,
    _notation,
    _overlaps,
    allowed_colours,
    covering,
)


def plot_problems(plot: Plot) -> list[str]:
    """Every fault of ``plot`` as one line each."""
    texts = [(t.owner, t.text, t.box) for t in plot.texts if t.text.strip()]
    out = _overlaps(texts)
    out += [f"text {t!r} is cut off at the figure's edge" for _, t, b in texts
            if b.x0 < -1 or b.y0 < -1 or b.x1 > plot.width + 1 or b.y1 > plot.height + 1]  # fmt: skip
    out += _covers(plot, texts)
    out += _axis_labels(plot)
    out += _notation(texts)
    out += _colours(plot)
    out += _fill(plot, " ".join(t for _, t, _ in texts))
    out += _canvas_fill(plot, [b for _, _, b in texts])
    return out


def data_points(panel: Panel) -> np.ndarray:
    """(n, 2) pixels of a panel's data inside its box: line vertices and points every 2 px along
    the segments, marks."""
    parts = [_densify(s.xy) if s.joined else s.xy for s in panel.series]
    if not parts:
        return np.zeros((0, 2))
    pts = np.vstack(parts)
    pts = pts[np.isfinite(pts).all(axis=1)]
    b = panel.box
    inside = (pts[:, 0] >= b.x0 - 0.5) & (pts[:, 0] <= b.x1 + 0.5) & (pts[:, 1] >= b.y0 - 0.5)
    return pts[inside & (pts[:, 1] <= b.y1 + 0.5)]


def _covers(plot: Plot, texts: list[tuple[str, str, Box]]) -> list[str]:
    """Legends over other texts or data; any text over data (the matplotlib check's rule)."""
    data = [p for p in (data_points(panel) for panel in plot.panels) if len(p)]
    boxes = [(f"legend {n}", lg.box) for n, lg in enumerate(plot.legends)]
    return covering(np.vstack(data) if data else np.zeros((0, 2)), boxes, texts)


def _axis_labels(plot: Plot) -> list[str]:
    out = []
    for panel in plot.panels:
        for name, label, shown in (("x", panel.xlabel, panel.x_tick_labels and panel.xticks),
                                   ("y", panel.ylabel, panel.y_tick_labels and panel.yticks)):  # fmt: skip
            if not shown:
                continue  # no tick labels shown (a shared axis): no label needed
            if not label.strip():
                out.append(f"{name} axis of {panel.title!r} has no label")
            elif not (LABEL_WITH_UNIT.match(label) or label.startswith(DIMENSIONLESS)):
                out.append(f"{name} axis label {label!r} names no unit as 'quantity (unit)'")
    return out


def _colours(plot: Plot) -> list[str]:
    allowed = allowed_colours()
    used = [s.colour for p in plot.panels for s in p.series] + [t.colour for t in plot.texts]
    used += [s.edge for p in plot.panels for s in p.series if s.edge] + [
        c for p in plot.panels for c in p.bands
    ]
    used += [s.colour for lg in plot.legends for s, _ in lg.entries]
    bad = set()
    for colour in used:
        rgb = np.asarray(colour, dtype=float) / 255.0
        if abs(rgb[0] - rgb[1]) + abs(rgb[1] - rgb[2]) < COLOUR_TOLERANCE:
            continue  # a neutral grey
        if np.abs(allowed - rgb).max(axis=1).min() > COLOUR_TOLERANCE:
            bad.add("#{:02x}{:02x}{:02x}".format(*colour))
    return [f"colour {c} is not in draw/palette.py" for c in sorted(bad)]


def _fill(plot: Plot, all_text: str) -> list[str]:
    if "exaggerat" in all_text:
        return []
    out = []
    for panel in plot.panels:
        pts = data_points(panel)
        if len(pts) < 2:
            continue
        share = np.ptp(pts, axis=0) / np.array([panel.box.width, panel.box.height])
        for k, name in enumerate("xy"):
            if share[k] < MIN_FILL and np.ptp(pts[:, k]) > 0.5:  # a constant has no extent
                out.append(f"data fill {share[k]:.0%} of the {name} extent of panel {panel.title!r}")
    return out


def _canvas_fill(plot: Plot, text_boxes: list[Box]) -> list[str]:
    """No empty band wider than :data:`MAX_EMPTY_BAND` of the canvas across the figure."""
    boxes = text_boxes + [p.box for p in plot.panels] + [lg.box for lg in plot.legends]
    out = []
    sides = (("height", plot.height, [(b.y0, b.y1) for b in boxes], ("top", "bottom")),
             ("width", plot.width, [(b.x0, b.x1) for b in boxes], ("left", "right")))  # fmt: skip
    for name, size, spans, ends in sides:
        gap, where = _largest_gap(spans, size, ends)
        if gap > MAX_EMPTY_BAND * size:
            out.append(f"empty band of {gap / size:.0%} of the figure's {name} {where}")
    return out
