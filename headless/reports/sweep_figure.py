"""The overlay figure of a parameter sweep, in the style of the paper's Fig. 2B-D.

One line per variant (its final shape), coloured by the value of the first
swept parameter: a legend for a few values, a colour bar for many. With more
than one swept parameter, one panel per combination of the others (up to
:data:`MAX_PANELS`; beyond that all variants share one panel), laid out as a
grid with shared axes: with exactly two other parameters their values are the
rows and columns. The initial shape is drawn dashed grey underneath and has
its own legend entry. Axes in µm (as :mod:`headless.reports.figure`), equal aspect.
Drawn with the project's own renderer (:mod:`draw.plot`, :mod:`draw.plot_paint`): matplotlib's
import and drawing cost a sweep about 1.7 s of CPU, this about 0.15 s (docs/performance.md).

So that overlapping lines all stay visible, the colour map stops short of
viridis's pale yellow, and with a legend the lines are drawn widest first:
each later value sits as a thinner line on top of the earlier ones.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence

import numpy as np

from draw import plot_paint
from draw.palette import RGB, sequential_rgb
from draw.plot import Box, Panel, Plot, Series, nice_ticks
from headless.reports.sweep_summary import UM_LABEL, WORDS, param_axis_label, param_value_text

MAX_PANELS = 12
MAX_LINES = 12
"""At most this many variants (representative, evenly spread) are drawn in one panel."""
MAX_LEGEND = 6
"""Up to this many values of the first parameter get a legend, more a colour bar."""
MAX_COLUMNS = 4
FIGURE_WIDTH_IN = 11.0
"""Width of the whole figure (a grid's panels share it), inches."""
INITIAL_COLOUR: RGB = (115, 115, 115)
"""The initial shape's grey (matplotlib's ``0.45``), dashed, 1.1 pt."""
INITIAL_WIDTH_PT = 1.1
DASHES = (3.7, 1.6)
"""The initial shape's dash and gap, in line widths (matplotlib's dashed line)."""
DPI = 150
MIN_WIDTH_IN = 6.0
"""The canvas is never narrower (a tall robot's panel), so the title and the legend fit, inches."""
LEGEND_ROW_IN = 0.32
"""Height of a row of the legend under the panels, inches."""
BAR_BLOCK_IN = 0.85
"""Height of the colour bar with its ticks, label and the gap above it, inches."""
BAR_HEIGHT_IN = 0.14
"""The colour bar's own height, inches."""
LINE_WIDTHS = (3.6, 1.2)
"""Widest (first value) and thinnest (last value) line with a legend, points."""


def _fmt(value: float) -> str:
    return f"{value:.6g}"


def _labels(values: Sequence[float]) -> dict[float, str]:
    """Each value with the fewest significant digits (3 or more) that keep them all distinct."""
    for digits in range(3, 13):
        text = {v: f"{v:.{digits}g}" for v in values}
        if len(set(text.values())) == len(values):
            return text
    return {v: repr(v) for v in values}


def _layout(rest: Sequence[str], combos: list[tuple[float, ...]], aspect: float) -> tuple[int, int, list]:
    """Rows, columns and the panel (combo or None) of each cell, row by row."""
    if not rest or len(combos) > MAX_PANELS:
        return 1, 1, [None]
    if len(rest) == 2:
        row_values = sorted({c[0] for c in combos})
        col_values = sorted({c[1] for c in combos})
        if len(col_values) <= MAX_COLUMNS:
            cells = [(r, c) if (r, c) in combos else None for r in row_values for c in col_values]
            return len(row_values), len(col_values), cells
    # Long flat robots (Fig. 3C) read best as wide panels, so fewer columns.
    most = 1 if aspect < 0.2 else 2 if aspect < 0.45 else 3
    cols = min(len(combos), most)
    return math.ceil(len(combos) / cols), cols, list(combos)


class _Swept:
    """The swept parameters' values as the figure shows them. A swept reading takes names,
    not numbers: it is coloured and ordered by its position in the sweep, and labelled by name."""

    def __init__(self, grid: Sequence[Mapping[str, float | str]], names: Sequence[str]) -> None:
        self.categories = {n: _categories(grid, n) for n in names}
        cats = self.categories
        self.grid = [{n: cats[n].index(g[n]) if cats[n] else g[n] for n in names} for g in grid]

    def show(self, name: str, value: float) -> str:
        """The value as text (a reading's name, or the number)."""
        return self.categories[name][int(value)] if self.categories[name] else _fmt(value)

    def words(self, name: str, value: float, text: str | None = None) -> str:
        """``threshold = 10 %``, ``reading = net``: a value in words with its unit."""
        if self.categories[name]:
            return param_value_text(name, self.show(name, value))
        return _value_label(name, value, text if text is not None else _fmt(value))


def overlay_figure(
    initial: Mapping[str, np.ndarray],
    finals: Sequence[Mapping[str, np.ndarray]],
    grid: Sequence[Mapping[str, float | str]],
    names: Sequence[str],
    title: str,
) -> Plot:
    """Build the figure.

    ``initial``: (n, 2) points per robot before the pushes, um; ``finals``: the
    same per variant; ``grid``: each variant's swept values (numbers, or reading
    names); ``names``: the swept parameters in order (the first one colours
    the lines).
    """
    first, rest = names[0], list(names[1:])
    swept = _Swept(grid, names)
    values = sorted({float(g[first]) for g in swept.grid})
    combos = sorted({tuple(float(g[n]) for n in rest) for g in swept.grid})
    lo_xy, hi_xy = _extent(initial, finals)
    extent = hi_xy - lo_xy
    aspect = float(np.clip(extent[1] / extent[0], 0.12, 1.3)) if extent[0] > 0 else 1.0
    rows, cols, cells = _layout(rest, combos, aspect)
    legend = len(values) <= MAX_LEGEND
    true_aspect = float(extent[1] / extent[0]) if extent[0] > 0 else 1.0
    font = 10 if cols <= 2 else 9
    legend_rows, need = _legend_size(swept, first, values if legend else [], font)
    plot, boxes, bar = _figure(rows, cols, true_aspect, cells, legend_rows, not legend, bool(rest), need)
    colour = _colours(values)
    widths = _widths(values) if legend else dict.fromkeys(values, 1.3)
    limits = ((float(lo_xy[0]), float(hi_xy[0])), (float(lo_xy[1]), float(hi_xy[1])))
    placed: dict[int, Panel] = {}
    for n, (box, combo) in enumerate(zip(boxes, cells)):
        if combo is None and len(cells) > 1:
            continue  # a combination the grid does not have
        g = swept.grid
        members = representative([
            i for i, v in enumerate(g) if combo is None or tuple(float(v[k]) for k in rest) == combo
        ], [float(v[first]) for v in g])  # fmt: skip
        panel = plot.panel(_equal_aspect(box, extent), *limits)
        _draw_panel(plot, panel, initial, [finals[i] for i in members], [float(g[i][first]) for i in members],
                    widths, colour)  # fmt: skip
        if combo is None:
            panel.title = (
                f"all values of {', '.join(param_axis_label(k) for k in rest)} overlaid" if rest else ""
            )
        else:
            panel.title = ", ".join(swept.words(k, v) for k, v in zip(rest, combo))
        placed[n] = panel
    _axes(plot, placed, rows, cols, font)
    _legend(plot, swept, first, values, colour, widths if legend else None, font)
    if bar is not None:
        _colour_bar(plot, bar, values, first, font)
    plot.text(plot.width / 2, plot.px(0.25 * 72), title, 12.0)  # centred in the top half inch
    return plot


def _colours(values: Sequence[float]) -> dict[float, RGB]:
    """Each value of the first parameter's colour on the sequential map, lowest darkest."""
    lo, hi = values[0], values[-1]
    span = hi - lo if hi > lo else 1.0
    return {v: sequential_rgb((v - lo) / span) for v in values}


def _equal_aspect(cell: Box, extent: np.ndarray) -> Box:
    """The largest box of the data's own aspect (one µm as many pixels across as up), centred
    in ``cell``."""
    width, height = cell.width, cell.height
    if extent[0] > 0 and extent[1] > 0:
        scale = min(width / extent[0], height / extent[1])
        width, height = float(extent[0] * scale), float(extent[1] * scale)
    x0, y0 = cell.x0 + (cell.width - width) / 2, cell.y0 + (cell.height - height) / 2
    return Box(x0, y0, x0 + width, y0 + height)


def _axes(plot: Plot, placed: Mapping[int, Panel], rows: int, cols: int, font: int) -> None:
    """Shared ticks on every panel; y tick labels and title on the first column, x tick labels
    and title on the lowest panel of each column."""
    some = next(iter(placed.values()))
    xticks = nice_ticks(*some.xlim, most=max(2, min(9, int(some.box.width / plot.px(3.5 * font)))))
    yticks = nice_ticks(*some.ylim, most=max(2, min(9, int(some.box.height / plot.px(2.2 * font)))))
    for n, panel in placed.items():
        panel.xticks, panel.yticks = list(xticks), list(yticks)
        lowest = all(m not in placed for m in range(n + cols, rows * cols, cols))
        panel.x_tick_labels = lowest
        panel.xlabel = f"x ({UM_LABEL})" if lowest else ""
        panel.y_tick_labels = n % cols == 0
        panel.ylabel = f"y ({UM_LABEL})" if n % cols == 0 else ""
        plot.axes_texts(panel, font - 1, font, label_pt=font)


def _legend(
    plot: Plot,
    swept: _Swept,
    first: str,
    values: list[float],
    colour: Mapping[float, RGB],
    widths: Mapping[float, float] | None,
    font: int,
) -> None:
    """A line per value of ``first`` (or none when a colour bar shows them, ``widths`` None)
    and the initial shape, below the panels."""
    px = plot.px
    initial = Series(np.zeros((2, 2)), INITIAL_COLOUR, px(INITIAL_WIDTH_PT), label="initial shape",
                     dashes=(DASHES[0] * px(INITIAL_WIDTH_PT), DASHES[1] * px(INITIAL_WIDTH_PT)))  # fmt: skip
    entries = [initial]
    if widths is not None:
        text = _legend_texts(swept, first, values)
        entries = [Series(np.zeros((2, 2)), colour[v], px(widths[v]), label=swept.words(first, v, text[v]))
                   for v in values] + entries  # fmt: skip
    # Below the panels, outside them: never hides a shape, never clipped.
    plot.legend(
        entries, plot.width / 2, plot.height - plot.px(0.01 * 72), _legend_columns(len(entries)), font
    )


def _figure(
    rows: int,
    cols: int,
    aspect: float,
    cells: Sequence[object],
    legend_rows: int,
    bar: bool,
    titled: bool,
    legend_in: float,
) -> tuple[Plot, list[Box], Box | None]:
    """A canvas of ``rows`` x ``cols`` panel cells, each ``aspect`` (the data's height per width)
    high per width, placed once in inches: the canvas, each cell's box (pixels, row by row)
    and the colour bar's box if ``bar``. Under the panels: the x label, the colour bar and
    ``legend_rows`` rows of legend (``legend_in`` wide); a title over each panel if ``titled``."""
    panel_w = min(FIGURE_WIDTH_IN / cols, 9.0)
    # A tall robot: the panel as high as a 1.3 one would be, narrower (equal aspect fills its box).
    w, h = (panel_w, panel_w * aspect) if aspect <= 1.3 else (panel_w * 1.3 / aspect, panel_w * 1.3)
    left, right, top, xaxis = 0.8, 0.3, 0.5 + (0.3 if titled else 0.0), 0.55
    # A panel over a missing cell shows its own x tick labels and x label (_axes).
    gap_r = (0.3 if titled else 0.1) + (0.5 if rows > 1 and None in cells else 0.0)
    gap_c = 0.15
    bottom = xaxis + (BAR_BLOCK_IN if bar else 0.0) + LEGEND_ROW_IN * legend_rows
    width = left + cols * w + (cols - 1) * gap_c + right
    least = max(MIN_WIDTH_IN, legend_in + 0.2)
    if width < least:  # room for the title and the legend: the panels centred
        left, right = left + (least - width) / 2, right + (least - width) / 2
        width = least
    height = top + rows * h + (rows - 1) * gap_r + bottom
    plot = Plot((width, height), dpi=DPI)
    d = plot.dpi
    boxes = [Box((left + c * (w + gap_c)) * d, (top + r * (h + gap_r)) * d,
                 (left + c * (w + gap_c) + w) * d, (top + r * (h + gap_r) + h) * d)
             for r in range(rows) for c in range(cols)]  # fmt: skip
    colour_bar = None
    if bar:
        span = width - left - right
        y1 = height - LEGEND_ROW_IN * legend_rows - BAR_BLOCK_IN + 0.1 + BAR_HEIGHT_IN
        colour_bar = Box((left + 0.2 * span) * d, (y1 - BAR_HEIGHT_IN) * d, (left + 0.8 * span) * d, y1 * d)
    return plot, boxes, colour_bar


def _legend_texts(swept: _Swept, first: str, values: list[float]) -> dict[float, str]:
    """Each value of ``first`` as its legend shows it (a reading's name, or distinct digits)."""
    return {v: swept.show(first, v) for v in values} if swept.categories[first] else _labels(values)


def _legend_size(swept: _Swept, first: str, values: list[float], font: int) -> tuple[int, float]:
    """Rows and a generous width (in) of the legend of ``values`` and the initial shape: every
    column as wide as the longest entry, a handle and gaps of about 0.75 in and 0.08 in a
    character at 10 pt (DejaVu Sans); measured, not drawn, so the layout is placed once."""
    texts = [swept.words(first, v, t) for v, t in _legend_texts(swept, first, values).items()]
    entries = [*texts, "initial shape"]
    columns = _legend_columns(len(entries))
    per_entry = 0.75 + 0.08 * max(len(t) for t in entries) * font / 10
    return math.ceil(len(entries) / columns), columns * per_entry


def _legend_columns(handles: int) -> int:
    return handles if handles <= 5 else math.ceil(handles / 2)


def _extent(
    initial: Mapping[str, np.ndarray], finals: Sequence[Mapping[str, np.ndarray]]
) -> tuple[np.ndarray, np.ndarray]:
    """Lower-left and upper-right corners (um) of every shape drawn, each side padded by 5 % of
    its own span and at least 2 % of the larger one (a flat robot fills its panel's height)."""
    every = np.concatenate([*initial.values(), *(p for f in finals for p in f.values())])
    lo_xy, hi_xy = every.min(axis=0), every.max(axis=0)
    span = hi_xy - lo_xy
    pad = np.maximum(0.05 * span, 0.02 * (float(span.max()) or 50.0))
    return lo_xy - pad, hi_xy + pad


def _colour_bar(plot: Plot, box: Box, values: Sequence[float], first: str, font: int) -> None:
    """Too many values for a legend: a colour bar for the first swept parameter, in the unit the
    summary and the legends use (a threshold in %): the map's 256 colours side by side."""
    factor = WORDS.get(first, (first, "", 1.0))[2]
    lo, hi = values[0] * factor, values[-1] * factor
    hi = hi if hi > lo else lo + factor
    bar = plot.panel(box, (lo, hi), (0.0, 1.0))
    bar.grid, bar.y_tick_labels = False, False
    bar.bands = [sequential_rgb((k + 0.5) / 256) for k in range(256)]
    bar.xticks = nice_ticks(lo, hi, most=max(2, min(9, int(box.width / plot.px(4 * font)))))
    bar.xlabel = param_axis_label(first)
    plot.axes_texts(bar, font - 1, font, label_pt=font + 1)


def _value_label(name: str, value: float, text: str) -> str:
    """A legend entry in words (``threshold = 10 %``), keeping the distinct digits of ``text``."""
    return param_value_text(name, value) if name != "threshold" else f"threshold = {float(text) * 100:.4g} %"


def representative(members: Sequence[int], colour_values: Sequence[float]) -> list[int]:
    """At most :data:`MAX_LINES` of ``members``, evenly spread over their sorted values
    (both ends kept), so a thousand-variant panel stays readable."""
    order = sorted(members, key=lambda i: colour_values[i])
    if len(order) <= MAX_LINES:
        return order
    picks = np.unique(np.round(np.linspace(0, len(order) - 1, MAX_LINES)).astype(int))
    return [order[k] for k in picks]


def _categories(grid: Sequence[Mapping[str, object]], name: str) -> list[str] | None:
    """The names a non-numeric parameter takes, in sweep order; None for a number."""
    seen: list[str] = []
    for g in grid:
        v = g[name]
        if not isinstance(v, str):
            return None
        if v not in seen:
            seen.append(v)
    return seen


def _widths(values: Sequence[float]) -> dict[float, float]:
    """Line width per value: the first widest, so later (narrower) lines on top leave it visible."""
    wide, thin = LINE_WIDTHS
    if len(values) == 1:
        return {values[0]: 1.6}
    return {v: wide + (thin - wide) * k / (len(values) - 1) for k, v in enumerate(values)}


def _draw_panel(
    plot: Plot,
    panel: Panel,
    initial: Mapping[str, np.ndarray],
    finals: Sequence[Mapping[str, np.ndarray]],
    shown: list[float],
    widths: Mapping[float, float],
    colour: Mapping[float, RGB],
) -> None:
    """The initial shape dashed, each variant's final shape in its colour (first value first,
    widest), both ends of each marked."""
    for pts in initial.values():
        plot.line(panel, pts[:, 0], pts[:, 1], INITIAL_COLOUR, INITIAL_WIDTH_PT, dashes=DASHES)
    order = sorted(range(len(finals)), key=lambda i: shown[i])  # first value drawn first (widest)
    for i in order:
        for pts in finals[i].values():
            plot.line(panel, pts[:, 0], pts[:, 1], colour[shown[i]], widths[shown[i]])
    # Each line's two ends marked in its colour: where lines run on top of each other (Fig. 2A's
    # straight part under `follow`) the far end still shows how far each variant pulled it.
    for i in order:
        for pts in finals[i].values():
            ends = pts[[0, -1]]
            plot.marks(panel, ends[:, 0], ends[:, 1], colour[shown[i]], 4.0, edge=(255, 255, 255))


def save_overlay(path: str | os.PathLike[str], plot: Plot) -> None:
    """Write the figure atomically as ``path`` (a ``.png``); same plot, same bytes."""
    plot_paint.save_plot(plot, path)
