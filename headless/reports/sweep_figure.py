"""The overlay figure of a parameter sweep, in the style of the paper's Fig. 2B-D.

One line per variant (its final shape), coloured by the value of the first
swept parameter: a legend for a few values, a colour bar for many. With more
than one swept parameter, one panel per combination of the others (up to
:data:`MAX_PANELS`; beyond that all variants share one panel), laid out as a
grid with shared axes: with exactly two other parameters their values are the
rows and columns. The initial shape is drawn dashed grey underneath and has
its own legend entry. Axes in µm (as :mod:`headless.reports.figure`), equal aspect.
Built with matplotlib's object API (no pyplot: :class:`~matplotlib.figure.Figure` on the Agg
canvas, drawn once when saved), so it needs no screen and never sets the process's backend.

So that overlapping lines all stay visible, the colour map stops short of
viridis's pale yellow, and with a legend the lines are drawn widest first:
each later value sits as a thinner line on top of the earlier ones.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from draw.palette import sequential_map
from headless.reports.figure import UM_LABEL
from headless.reports.sweep_summary import WORDS, param_axis_label, param_value_text

MAX_PANELS = 12
MAX_LINES = 12
"""At most this many variants (representative, evenly spread) are drawn in one panel."""
MAX_LEGEND = 6
"""Up to this many values of the first parameter get a legend, more a colour bar."""
MAX_COLUMNS = 4
FIGURE_WIDTH_IN = 11.0
"""Width of the whole figure (a grid's panels share it), inches."""
INITIAL = {"color": "0.45", "ls": "--", "lw": 1.1}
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
CMAP = sequential_map()
"""The palette's map for many ordered values (viridis without its palest yellow)."""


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
) -> Figure:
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
    fig, axes = _figure(rows, cols, true_aspect, cells, legend_rows, not legend, bool(rest), need)
    lo, hi = values[0], values[-1]
    norm = Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1.0)
    widths = _widths(values) if legend else dict.fromkeys(values, 1.3)
    for n, (ax, combo) in enumerate(zip(axes.flat, cells)):
        if combo is None and len(cells) > 1:
            ax.set_visible(False)  # a combination the grid does not have
            continue
        g = swept.grid
        members = representative([
            i for i, v in enumerate(g) if combo is None or tuple(float(v[k]) for k in rest) == combo
        ], [float(v[first]) for v in g])  # fmt: skip
        shown = [float(g[i][first]) for i in members]
        _draw_panel(ax, initial, [finals[i] for i in members], shown, widths, norm)
        ax.set_xlim(lo_xy[0], hi_xy[0])
        ax.set_ylim(lo_xy[1], hi_xy[1])
        if combo is None:
            sub = f"all values of {', '.join(param_axis_label(k) for k in rest)} overlaid" if rest else ""
        else:
            sub = ", ".join(swept.words(k, v) for k, v in zip(rest, combo))
        ax.set_title(sub, fontsize=font)
        ax.tick_params(labelsize=font - 1)
        if n % cols == 0:
            ax.set_ylabel(f"y ({UM_LABEL})", fontsize=font)
    for ax in list(axes.flat)[len(cells) :]:
        ax.set_visible(False)
    _label_lowest(axes, rows, cols, font)
    _legend(fig, axes, swept, first, values, norm, widths if legend else None, font)
    fig.suptitle(title, fontsize=12)
    return fig


def _legend(
    fig: Figure,
    axes: np.ndarray,
    swept: _Swept,
    first: str,
    values: list[float],
    norm: Normalize,
    widths: Mapping[float, float] | None,
    font: int,
) -> None:
    """A line per value of ``first`` (or a colour bar when there are too many, ``widths``
    None) and the initial shape, below the panels."""
    initial_handle = Line2D([], [], **INITIAL, label="initial shape")
    if widths is not None:
        text = _legend_texts(swept, first, values)
        handles = [
            Line2D([], [], color=CMAP(norm(v)), lw=widths[v], label=swept.words(first, v, text[v]))
            for v in values
        ]
        handles.append(initial_handle)
    else:
        _colour_bar(fig, norm, first, font)
        handles = [initial_handle]
    # Below the panels, outside the axes: never hides a shape, never clipped.
    fig.legend(
        handles=handles,
        loc="lower center",
        bbox_to_anchor=(0.5, 0.01),
        ncols=_legend_columns(len(handles)),
        fontsize=font,
        frameon=False,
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
) -> tuple[Figure, np.ndarray]:
    """A figure of ``rows`` x ``cols`` panels sharing their axes, each ``aspect`` (the data's
    height per width) high per width, placed once in inches (no layout engine: a constrained
    layout cost 0.4-0.8 s a save). Under the panels: the x label, a colour bar if ``bar`` and
    ``legend_rows`` rows of legend (``legend_in`` wide); a title over each panel if ``titled``."""
    panel_w = min(FIGURE_WIDTH_IN / cols, 9.0)
    # A tall robot: the panel as high as a 1.3 one would be, narrower (equal aspect fills its box).
    w, h = (panel_w, panel_w * aspect) if aspect <= 1.3 else (panel_w * 1.3 / aspect, panel_w * 1.3)
    left, right, top, xaxis = 0.8, 0.3, 0.5 + (0.3 if titled else 0.0), 0.55
    # A panel over a missing cell shows its own x tick labels and x label (_label_lowest).
    gap_r = (0.3 if titled else 0.1) + (0.5 if rows > 1 and None in cells else 0.0)
    gap_c = 0.15
    bottom = xaxis + (BAR_BLOCK_IN if bar else 0.0) + LEGEND_ROW_IN * legend_rows
    width = left + cols * w + (cols - 1) * gap_c + right
    least = max(MIN_WIDTH_IN, legend_in + 0.2)
    if width < least:  # room for the title and the legend: the panels centred
        left, right = left + (least - width) / 2, right + (least - width) / 2
        width = least
    height = top + rows * h + (rows - 1) * gap_r + bottom
    fig = Figure(figsize=(width, height), dpi=150)
    place = {"left": left / width, "right": 1 - right / width, "top": 1 - top / height,
             "bottom": bottom / height, "wspace": gap_c / w, "hspace": gap_r / h}  # fmt: skip
    axes = fig.subplots(rows, cols, squeeze=False, sharex=True, sharey=True, gridspec_kw=place)
    if bar:
        span = place["right"] - place["left"]
        y = (LEGEND_ROW_IN * legend_rows + BAR_BLOCK_IN - 0.1 - BAR_HEIGHT_IN) / height
        fig.add_axes((place["left"] + 0.2 * span, y, 0.6 * span, BAR_HEIGHT_IN / height))
    return fig, axes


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


def _label_lowest(axes: np.ndarray, rows: int, cols: int, font: int) -> None:
    for n, ax in enumerate(axes.flat):
        below = axes.flat[n + cols] if n + cols < rows * cols else None
        if ax.get_visible() and (below is None or not below.get_visible()):
            # The lowest panel of its column: x tick labels and the x label (shared axes hide them).
            ax.xaxis.set_tick_params(labelbottom=True)
            ax.set_xlabel(f"x ({UM_LABEL})", fontsize=font)


def _colour_bar(fig: Figure, norm: Normalize, first: str, font: int) -> None:
    """Too many values for a legend: a colour bar for the first swept parameter, in the unit the
    summary and the legends use (a threshold in %)."""
    factor = WORDS.get(first, (first, "", 1.0))[2]
    shown = Normalize(vmin=float(norm.vmin) * factor, vmax=float(norm.vmax) * factor)
    bar = fig.colorbar(ScalarMappable(norm=shown, cmap=CMAP), cax=fig.axes[-1], orientation="horizontal")
    bar.set_label(param_axis_label(first), fontsize=font + 1)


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
    ax: Axes,
    initial: Mapping[str, np.ndarray],
    finals: Sequence[Mapping[str, np.ndarray]],
    colour: list[float],
    widths: Mapping[float, float],
    norm: Normalize,
) -> None:
    for pts in initial.values():
        ax.plot(pts[:, 0], pts[:, 1], zorder=1, **INITIAL)
    order = sorted(range(len(finals)), key=lambda i: colour[i])  # first value drawn first (widest)
    segments, values = [], []
    for i in order:
        for pts in finals[i].values():
            segments.append(pts)
            values.append(colour[i])
    # One collection for all lines: a thousand variants draw in a fraction of a second.
    lines = LineCollection(
        segments, linewidths=[widths[v] for v in values], zorder=2, cmap=CMAP, norm=norm, capstyle="round"
    )
    lines.set_array(np.asarray(values, dtype=np.float64))
    ax.add_collection(lines)
    # Each line's two ends marked in its colour: where lines run on top of each other (Fig. 2A's
    # straight part under `follow`) the far end still shows how far each variant pulled it.
    ends = np.array([p[i] for p in segments for i in (0, -1)], dtype=np.float64).reshape(-1, 2)
    ax.scatter(ends[:, 0], ends[:, 1], c=np.repeat(values, 2), cmap=CMAP, norm=norm, s=16, zorder=3,
               edgecolors="white", linewidths=0.5)  # fmt: skip
    ax.set_aspect("equal", adjustable="box")
    ax.grid(True, color="0.9", lw=0.6)
    ax.set_axisbelow(True)


def save_overlay(path: str | os.PathLike[str], fig: Figure) -> None:
    """Write the figure atomically as ``path`` (a ``.png``), reproducibly (:func:`save_figure`)."""
    from headless.reports.figure import save_figure

    base = os.fspath(path)
    save_figure(fig, base[: -len(".png")] if base.endswith(".png") else base, formats=("png",))
