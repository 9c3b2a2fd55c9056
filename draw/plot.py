"""Line plots laid out in pixels: panels with nice ticks, lines, markers, texts and a legend.

The project's own small plotting layer for the headless figures that are plain line plots (the
sweep's summary), so that drawing them needs neither matplotlib nor its import (about 1.2 s of
CPU against pygame's 0.1 s; docs/performance.md, "Figures"). A :class:`Plot` only records what
is to be drawn, in canvas pixels (y down), as it is built: every text with the box its font
gives it, every line's pixels, every colour. :mod:`draw.plot_paint` paints that record onto a
pygame surface and writes the PNG, and a check can read the layout without drawing anything.

Sizes are given in points (1/72 in) and inches, as in print, and turned into pixels at the
plot's dpi. Texts use DejaVu Sans, the font matplotlib ships (found in its data folder without
importing it), so µ and α look as in the matplotlib figures; pygame's own font stands in if
that file is missing.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from importlib.util import find_spec
from pathlib import Path

import numpy as np
import pygame

from .palette import RGB
from .view import nice_step

INK: RGB = (0, 0, 0)
"""Texts, spines and ticks."""
GRID: RGB = (230, 230, 230)
"""The light grid behind the data (matplotlib's ``0.9``)."""
TICK_PT = 3.5
"""Tick length, points."""
PAD_PT = 3.5
"""Gap between a tick and its label, and between tick labels and an axis title, points."""
MARGIN = 0.05
"""Share of the data's span added on each side of a panel's limits."""

Values = Sequence[float] | np.ndarray
"""Numbers along an axis: a list or an array."""

_FONTS: dict[int, pygame.font.Font] = {}


def font_file() -> str | None:
    """DejaVu Sans from matplotlib's data folder (``find_spec`` does not import matplotlib), or
    None when it is not there (then pygame's bundled font is used)."""
    spec = find_spec("matplotlib")
    for folder in (spec.submodule_search_locations or []) if spec else []:
        path = Path(folder) / "mpl-data" / "fonts" / "ttf" / "DejaVuSans.ttf"
        if path.is_file():
            return str(path)
    return None


def font(size_px: int) -> pygame.font.Font:
    """The plots' font at ``size_px`` pixels, made once per size."""
    if not pygame.font.get_init():
        pygame.font.init()
        _FONTS.clear()  # fonts made before a pygame.quit() are dead
    if size_px not in _FONTS:
        _FONTS[size_px] = pygame.font.Font(font_file(), size_px)
    return _FONTS[size_px]


@dataclass(frozen=True)
class Box:
    """A rectangle on the canvas, pixels, y down."""

    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def width(self) -> float:
        return self.x1 - self.x0

    @property
    def height(self) -> float:
        return self.y1 - self.y0


@dataclass
class Text:
    """A text at ``box`` (its font's full line box), drawn in ``size_px``; ``turned`` reads
    bottom to top (a y axis title); ``owner`` is ``text`` or the legend it belongs to."""

    text: str
    box: Box
    size_px: int
    colour: RGB = INK
    turned: bool = False
    owner: str = "text"


@dataclass
class Series:
    """A polyline (``joined``) or marks through ``xy`` canvas pixels, (n, 2); NaN breaks it.
    ``width`` and ``marker`` (a disc's radius, 0 for none) in pixels; a ring round a mark
    is a tenth of its radius plus a pixel."""

    xy: np.ndarray
    colour: RGB
    width: float
    marker: float = 0.0
    joined: bool = True
    label: str | None = None
    dashes: tuple[float, float] | None = None
    """(on, off) pixels along the line, or None for a solid line."""
    edge: RGB | None = None
    """A ring round each mark (white keeps overlapping marks apart), or None."""


@dataclass
class Panel:
    """A panel: its box on the canvas, its data limits and what it holds."""

    box: Box
    xlim: tuple[float, float]
    ylim: tuple[float, float]
    series: list[Series] = field(default_factory=list)
    xticks: list[float] = field(default_factory=list)
    yticks: list[float] = field(default_factory=list)
    xlabel: str = ""
    ylabel: str = ""
    title: str = ""
    x_tick_labels: bool = True
    y_tick_labels: bool = True
    grid: bool = True
    bands: list[RGB] = field(default_factory=list)
    """Colours filling the box in equal columns, left to right (a colour bar), under the data."""

    def to_px(self, x: Values, y: Values) -> np.ndarray:
        """Data values to canvas pixels, (n, 2)."""
        (x0, x1), (y0, y1) = self.xlim, self.ylim
        px = self.box.x0 + (np.asarray(x, dtype=np.float64) - x0) / (x1 - x0) * self.box.width
        py = self.box.y1 - (np.asarray(y, dtype=np.float64) - y0) / (y1 - y0) * self.box.height
        return np.column_stack([px, py])


@dataclass
class Legend:
    """A legend's box and its entries (the series they stand for: colour, width, marker)."""

    box: Box
    entries: list[tuple[Series, Text]]


def limits(values: Values, margin: float = MARGIN) -> tuple[float, float]:
    """The finite values' range widened by ``margin`` of their span on each side; a single value
    gets +-5 % of itself (+-0.5 for zero); no finite value gives (0, 1)."""
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if not len(v):
        return 0.0, 1.0
    lo, hi = float(v.min()), float(v.max())
    pad = (hi - lo) * margin if hi > lo else (abs(lo) * 0.05 or 0.5)
    return lo - pad, hi + pad


def nice_ticks(lo: float, hi: float, most: int = 9, integer: bool = False) -> list[float]:
    """Round values (steps of 1, 2 or 5 times a power of ten; whole numbers if ``integer``)
    inside ``lo..hi``, at most about ``most`` of them."""
    step = nice_step((hi - lo) / most)
    if integer:
        step = max(1.0, float(round(step)))
    first, last = math.ceil(lo / step - 1e-9), math.floor(hi / step + 1e-9)
    return [k * step + 0.0 for k in range(first, last + 1)]  # + 0.0: no "-0"


def tick_text(value: float, ticks: Sequence[float]) -> str:
    """A tick's label with as many decimals as the step between ``ticks`` needs (``0.0125``)."""
    if len(ticks) < 2:
        return f"{value:g}"
    step = abs(ticks[1] - ticks[0])
    decimals = max(0, -math.floor(math.log10(step) + 1e-9)) if step > 0 else 0
    if step > 0 and abs(round(step / 10.0**-decimals) * 10.0**-decimals - step) > 1e-9 * step:
        decimals += 1  # a step such as 0.25
    text = f"{value:.{decimals}f}"
    return text.lstrip("-") if float(text) == 0 else text  # no "-0"


_ALONG = {"left": 0.0, "center": 0.5, "right": 1.0, "top": 0.0, "bottom": 1.0}


class Plot:
    """A canvas ``size_in`` inches at ``dpi``, with what is drawn on it recorded in pixels."""

    def __init__(self, size_in: tuple[float, float], dpi: int = 150) -> None:
        self.dpi = dpi
        self.width, self.height = (round(s * dpi) for s in size_in)
        self.panels: list[Panel] = []
        self.texts: list[Text] = []
        self.legends: list[Legend] = []

    def px(self, points: float) -> float:
        """``points`` (1/72 in) in pixels."""
        return points * self.dpi / 72.0

    def panel(self, box: Box, xlim: tuple[float, float], ylim: tuple[float, float]) -> Panel:
        """A new, empty panel at ``box`` showing ``xlim`` x ``ylim``."""
        self.panels.append(Panel(box, xlim, ylim))
        return self.panels[-1]

    def line(self, panel: Panel, x: Values, y: Values, colour: RGB, width_pt: float,
             marker_pt: float = 0.0, label: str | None = None,
             dashes: tuple[float, float] | None = None) -> Series:  # fmt: skip
        """A polyline through (x, y) data values, ``width_pt`` wide, a disc of ``marker_pt``
        diameter at each vertex if given; ``dashes`` (on, off) in line widths."""
        width = self.px(width_pt)
        dash = (dashes[0] * width, dashes[1] * width) if dashes else None
        s = Series(panel.to_px(x, y), colour, width, self.px(marker_pt) / 2, True, label, dash)
        panel.series.append(s)
        return s

    def marks(self, panel: Panel, x: Values, y: Values, colour: RGB,
              diameter_pt: float, edge: RGB | None = None) -> Series:  # fmt: skip
        """Discs of ``diameter_pt`` at (x, y) data values, unjoined, ringed in ``edge`` if given."""
        s = Series(panel.to_px(x, y), colour, 0.0, self.px(diameter_pt) / 2, False, edge=edge)
        panel.series.append(s)
        return s

    def text(self, x: float, y: float, text: str, size_pt: float, ha: str = "center", va: str = "center",
             turned: bool = False, owner: str = "text") -> Text:  # fmt: skip
        """``text`` placed at canvas pixel (x, y) by its ``ha`` (left, center, right) and ``va``
        (top, center, bottom) side; ``turned`` reads bottom to top."""
        size = max(1, round(self.px(size_pt)))
        w, h = font(size).size(text)
        if turned:
            w, h = h, w
        x0, y0 = x - w * _ALONG[ha], y - h * _ALONG[va]
        self.texts.append(Text(text, Box(x0, y0, x0 + w, y0 + h), size, INK, turned, owner))
        return self.texts[-1]

    def axes_texts(self, panel: Panel, size_pt: float = 10.0, title_pt: float = 12.0,
                   integer_y: bool = False, x_names: Sequence[str] | None = None,
                   label_pt: float | None = None) -> None:  # fmt: skip
        """Ticks and their labels (``size_pt``; names at 0, 1, ... if ``x_names``), the axis
        titles (``label_pt``, else ``size_pt``) and the panel's title, from what ``panel``
        holds; tick labels only where ``panel.x_tick_labels`` / ``y_tick_labels`` say, ticks
        chosen here only where the panel has none (a y axis without labels keeps none)."""
        box, tick, pad = panel.box, self.px(TICK_PT), self.px(PAD_PT)
        label_pt = label_pt or size_pt
        if not panel.xticks:
            panel.xticks = list(range(len(x_names))) if x_names else nice_ticks(*panel.xlim)
        if not panel.yticks and panel.y_tick_labels:
            panel.yticks = nice_ticks(*panel.ylim, integer=integer_y)
        low = box.y1
        if panel.x_tick_labels:
            for n, v in enumerate(panel.xticks):
                label = x_names[n] if x_names else tick_text(v, panel.xticks)
                x = float(panel.to_px([v], [0])[0, 0])
                t = self.text(x, box.y1 + tick + pad, label, size_pt, va="top")
                low = max(low, t.box.y1)
            if panel.xlabel:
                self.text((box.x0 + box.x1) / 2, low + pad, panel.xlabel, label_pt, va="top")
        left = box.x0
        for v in panel.yticks if panel.y_tick_labels else []:
            y = float(panel.to_px([0], [v])[0, 1])
            left = min(left, self.text(box.x0 - tick - pad, y, tick_text(v, panel.yticks), size_pt,
                                       ha="right").box.x0)  # fmt: skip
        if panel.ylabel:
            self.text(left - pad, (box.y0 + box.y1) / 2, panel.ylabel, label_pt, ha="right", turned=True)
        if panel.title:
            self.text((box.x0 + box.x1) / 2, box.y0 - pad, panel.title, title_pt, va="bottom")

    def legend(self, series: Sequence[Series], centre_x: float, bottom_y: float, columns: int,
               size_pt: float) -> Legend:  # fmt: skip
        """A frameless legend of the labelled ``series``, row by row in ``columns`` columns,
        centred on ``centre_x`` with its bottom at ``bottom_y`` (pixels): a line sample two
        font sizes long, the label after it."""
        shown = [s for s in series if s.label]
        em = self.px(size_pt)
        sizes = [font(max(1, round(em))).size(s.label or "") for s in shown]
        rows = math.ceil(len(shown) / columns)
        col_w = [max((sizes[k][0] for k in range(c, len(shown), columns)), default=0) for c in range(columns)]
        row_h = 1.4 * max((h for _, h in sizes), default=em)
        width = sum(2.8 * em + w for w in col_w) + 2.0 * em * (columns - 1)
        x0, y0 = centre_x - width / 2, bottom_y - rows * row_h
        entries = []
        for k, s in enumerate(shown):
            c, r = k % columns, k // columns
            x = x0 + sum(2.8 * em + w + 2.0 * em for w in col_w[:c])
            y = y0 + (r + 0.5) * row_h
            owner = f"legend {len(self.legends)}"
            text = self.text(x + 2.8 * em, y, s.label or "", size_pt, ha="left", owner=owner)
            sample = replace(s, xy=np.array([[x, y], [x + 2.0 * em, y]]), label=None)
            entries.append((sample, text))
        self.legends.append(Legend(Box(x0, y0, x0 + width, bottom_y), entries))
        return self.legends[-1]
