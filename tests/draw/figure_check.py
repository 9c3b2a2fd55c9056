"""The figure check: what every still figure the project writes must satisfy.

Fed a :class:`matplotlib.figure.Figure` as the report code builds it, drawn
once on the Agg canvas; :func:`figure_problems` returns one line per fault
(empty when the figure passes). Everything is measured in display pixels from
matplotlib's own drawn extents (``get_window_extent``), not guessed:

- no text overlaps other text (titles, axis labels, tick labels, legend entries), and
  none is cut off at the canvas's edge;
- no legend and no text covers data (a line's vertices and the segments
  between them, scatter marks) or another label;
- every axis that shows tick labels names a quantity and a unit, ``words (unit)``,
  in the one notation (µm, α, %): never ``um``, ``alpha``, ``$\\mu$``, and a
  threshold value always in % (``threshold = 5 %``);
- every colour drawn is one of :mod:`draw.palette` (Okabe-Ito, the palette's
  sequential map) or a neutral grey;
- the data fill at least half of each panel in both directions (a constant, such
  as a count that never changes, has no extent to fill), unless the figure says it
  is exaggerated;
- the drawn content fills the canvas (no empty band over 10 % of the figure).
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterator
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import Collection, LineCollection
from matplotlib.colors import to_rgba_array
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.text import Text
from matplotlib.transforms import Bbox

from draw import palette

MIN_FILL = 0.5
"""Least share of a panel's width and height the data must span."""
MAX_EMPTY_BAND = 0.10
"""Largest share of the figure's width or height left empty at one edge."""
COLOUR_TOLERANCE = 1.5 / 255
DIMENSIONLESS = ("number of ", "\u03b1", "reading")
"""Axis labels that are a pure number or a name need no unit."""
LABEL_WITH_UNIT = re.compile(r"^\S.* \([^()]+\)(, .+)?$")
"""``quantity (unit)``, perhaps with a note after a comma (``, vertical exaggeration ×4``)."""
WRONG_NOTATION = (
    (re.compile(r"(?<![A-Za-z\\])um\b"), "'um' (write µm)"),
    (re.compile(r"\balpha\b"), "'alpha' (write α)"),
    (re.compile(r"\\mu"), "'\\mu' (write µ)"),
    (
        re.compile(r"threshold = -?\d[\d.]*(?:e-?\d+)?(?![\d.e]| ?%)"),
        "a threshold not in % (write 'threshold = 5 %')",
    ),
)


def figure_problems(fig: Figure) -> list[str]:
    """Every fault of ``fig`` as one line each, after drawing it once on the Agg canvas."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    renderer = canvas.get_renderer()
    texts = list(_texts(fig, renderer))
    out = _overlaps(texts)
    out += _cut_off(fig, texts)
    out += _covers(fig, texts, renderer)
    out += _axis_labels(fig)
    out += _notation(texts)
    out += _colours(fig)
    out += _fill(fig, " ".join(t for _, t, _ in texts))
    out += _canvas_fill(fig, renderer)
    return out


# ---- what is drawn -------------------------------------------------------------------------------


def _visible(artist: Artist) -> Iterator[Artist]:
    """``artist`` and its children, skipping whatever is hidden (with all it holds)."""
    if not artist.get_visible():
        return
    yield artist
    for child in artist.get_children():
        yield from _visible(child)


def _all_axes(fig: Figure) -> list[Axes]:
    """Visible axes, with the secondary axes they hold."""
    out: list[Axes] = []
    for ax in fig.axes:
        if ax.get_visible():
            out.append(ax)
            out += [c for c in ax.child_axes if c.get_visible()]
    return out


def _texts(fig: Figure, renderer: object) -> Iterator[tuple[str, str, Bbox]]:
    """(owner, text, pixel box) of every drawn, non-empty text; the owner names a legend."""
    owned: dict[int, str] = {}
    for n, legend in enumerate(_legends(fig)):
        for t in legend.get_texts():
            owned[id(t)] = f"legend {n}"
        if legend.get_title().get_text():
            owned[id(legend.get_title())] = f"legend {n}"
    drawn = {id(t) for ax in _all_axes(fig) for t in _drawn_tick_labels(ax)}
    every_tick = {id(t) for ax in fig.axes + [c for a in fig.axes for c in a.child_axes]
                  for t in _tick_labels(ax)}  # fmt: skip
    for artist in _visible(fig):
        if not isinstance(artist, Text) or not artist.get_text().strip():
            continue
        if id(artist) in every_tick and id(artist) not in drawn:
            continue  # a tick outside the view: not drawn
        box = artist.get_window_extent(renderer)
        if box.width > 0 and box.height > 0:
            yield owned.get(id(artist), "text"), artist.get_text(), box


def _tick_labels(ax: Axes) -> list[Text]:
    """Every tick label ``ax`` holds, drawn or not."""
    ticks = [*ax.xaxis.majorTicks, *ax.xaxis.minorTicks, *ax.yaxis.majorTicks, *ax.yaxis.minorTicks]
    return [t for tick in ticks for t in (tick.label1, tick.label2)]


def _drawn_tick_labels(ax: Axes) -> list[Text]:
    """The tick labels drawn: visible, with text, at a tick inside the axis's view."""
    out = []
    for axis, lim in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        lo, hi = sorted(lim)
        tol = 1e-9 * (hi - lo)
        for tick in axis._update_ticks():
            if lo - tol <= tick.get_loc() <= hi + tol:
                out += [t for t in (tick.label1, tick.label2) if t.get_visible() and t.get_text()]
    return out


def _legends(fig: Figure) -> list[Legend]:
    out = [lg for lg in fig.legends if lg.get_visible()]
    for ax in _all_axes(fig):
        lg = ax.get_legend()
        if lg is not None and lg.get_visible():
            out.append(lg)
    return out


def _data_points(ax: Axes) -> np.ndarray:
    """(n, 2) display pixels of the data drawn in ``ax`` inside its box: line vertices and
    points every 2 px along their segments, scatter marks."""
    parts = []
    for artist in [*ax.lines, *ax.collections]:
        if not artist.get_visible() or not _in_data_coordinates(artist, ax):
            continue
        if isinstance(artist, Line2D):
            xy = artist.get_transform().transform(np.asarray(artist.get_xydata(), dtype=float))
            joined = artist.get_linestyle() not in ("None", "none", "", " ")
            parts.append(_densify(xy) if joined else xy)
        elif isinstance(artist, LineCollection):
            for seg in artist.get_segments():
                parts.append(_densify(artist.get_transform().transform(np.asarray(seg, dtype=float))))
        elif isinstance(artist, Collection) and len(artist.get_offsets()):
            parts.append(artist.get_offset_transform().transform(np.asarray(artist.get_offsets(), float)))
    if not parts:
        return np.zeros((0, 2))
    pts = np.vstack(parts)
    pts = pts[np.isfinite(pts).all(axis=1)]
    box = ax.get_window_extent()
    inside = (pts[:, 0] >= box.x0 - 0.5) & (pts[:, 0] <= box.x1 + 0.5)
    inside &= (pts[:, 1] >= box.y0 - 0.5) & (pts[:, 1] <= box.y1 + 0.5)
    return pts[inside]


def _in_data_coordinates(artist: Artist, ax: Axes) -> bool:
    """Data (plotted in the axes' data coordinates), not a reference line such as ``axhline``."""
    transform = artist.get_offset_transform() if isinstance(artist, Collection) and not isinstance(
        artist, LineCollection) else artist.get_transform()  # fmt: skip
    return bool(transform.contains_branch(ax.transData))


def _densify(xy: np.ndarray, step_px: float = 2.0) -> np.ndarray:
    """A polyline's vertices with points every ``step_px`` along each segment."""
    xy = xy[np.isfinite(xy).all(axis=1)]
    if len(xy) < 2:
        return xy
    out = [xy[:1]]
    for a, b in itertools.pairwise(xy):
        n = max(1, int(np.ceil(np.hypot(*(b - a)) / step_px)))
        out.append(a + (b - a) * (np.arange(1, n + 1)[:, None] / n))
    return np.vstack(out)


# ---- the rules -----------------------------------------------------------------------------------


def _overlap(a: Bbox, b: Bbox, slack: float = 0.5) -> bool:
    return min(a.x1, b.x1) - max(a.x0, b.x0) > slack and min(a.y1, b.y1) - max(a.y0, b.y0) > slack


def _overlaps(texts: list[tuple[str, str, Bbox]]) -> list[str]:
    out = []
    for i, (_, ta, a) in enumerate(texts):
        for _, tb, b in texts[i + 1 :]:
            if _overlap(a, b):
                out.append(f"text {ta!r} overlaps text {tb!r}")
    return out


def _cut_off(fig: Figure, texts: list[tuple[str, str, Bbox]]) -> list[str]:
    """Texts reaching past the canvas's edge (a layout that could not make room cuts them)."""
    e = fig.bbox
    return [f"text {t!r} is cut off at the figure's edge" for _, t, b in texts
            if b.x0 < e.x0 - 1 or b.y0 < e.y0 - 1 or b.x1 > e.x1 + 1 or b.y1 > e.y1 + 1]  # fmt: skip


def _covers(fig: Figure, texts: list[tuple[str, str, Bbox]], renderer: object) -> list[str]:
    """Legends over other texts or data; any text over data."""
    data = [p for p in (_data_points(ax) for ax in _all_axes(fig)) if len(p)]
    boxes = [(f"legend {n}", lg.get_window_extent(renderer)) for n, lg in enumerate(_legends(fig))]
    return covering(np.vstack(data) if data else np.zeros((0, 2)), boxes, texts)


def covering(
    points: np.ndarray, legends: list[tuple[str, Any]], texts: list[tuple[str, str, Any]]
) -> list[str]:
    """The rule behind :func:`_covers`, for any boxes with ``x0 y0 x1 y1`` (px): each legend
    ``(owner, box)`` over a text of another owner, and a legend or a plain text over any of the
    data ``points`` (N, 2) px (the own renderer's check, tests/draw/plot_check.py, shares it)."""
    out = []
    for owner, box in legends:
        for other, text, tbox in texts:
            if other != owner and _overlap(box, tbox):
                out.append(f"{owner} covers text {text!r}")
    for owner, box in legends + [(repr(t), b) for o, t, b in texts if o == "text"]:
        inside = ((points[:, 0] > box.x0 + 1) & (points[:, 0] < box.x1 - 1)
                  & (points[:, 1] > box.y0 + 1) & (points[:, 1] < box.y1 - 1))  # fmt: skip
        if inside.any():
            out.append(f"{owner} covers {int(inside.sum())} data point(s)")
    return out


def _axis_labels(fig: Figure) -> list[str]:
    out = []
    for ax in _all_axes(fig):
        shown = _drawn_tick_labels(ax)
        for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            if not any(t in shown for t in (tk.label1 for tk in axis.majorTicks)) and not any(
                t in shown for t in (tk.label2 for tk in axis.majorTicks)
            ):
                continue  # no tick labels shown (a shared axis): no label needed
            label = axis.get_label_text().strip()
            if not label:
                out.append(f"{name} axis of {ax.get_title()!r} has no label")
            elif not (LABEL_WITH_UNIT.match(label) or label.startswith(DIMENSIONLESS)):
                out.append(f"{name} axis label {label!r} names no unit as 'quantity (unit)'")
    return out


def _notation(texts: list[tuple[str, str, Bbox]]) -> list[str]:
    out = []
    for _, text, _ in texts:
        for pattern, what in WRONG_NOTATION:
            if pattern.search(text):
                out.append(f"text {text!r} uses {what}")
    return out


def allowed_colours() -> np.ndarray:
    """(n, 3) RGB in 0..1: every colour :mod:`draw.palette` names and its sequential map."""
    named = [v for v in vars(palette).values() if isinstance(v, tuple) and len(v) == 3
             and all(isinstance(c, int) for c in v)]  # fmt: skip
    rgb = np.array(named, dtype=float) / 255.0
    return np.vstack([rgb, np.array(palette.sequential_table(), dtype=float) / 255.0])


def _colours_of(artist: Artist) -> list[object]:
    if isinstance(artist, Line2D):
        out = [artist.get_color()]
        if artist.get_marker() not in ("None", "none", "", " ", None):
            out += [artist.get_markerfacecolor(), artist.get_markeredgecolor()]
        return out
    if isinstance(artist, Collection):
        return [*artist.get_facecolor(), *artist.get_edgecolor()]
    if isinstance(artist, Text):
        return [artist.get_color()]
    if isinstance(artist, Patch):
        return [artist.get_facecolor(), artist.get_edgecolor()]
    return []


def _colours(fig: Figure) -> list[str]:
    allowed = allowed_colours()
    bad: set[str] = set()
    for artist in _visible(fig):
        for colour in _colours_of(artist):
            if isinstance(colour, str) and colour.lower() == "none":
                continue
            for rgba in to_rgba_array(colour):
                if rgba[3] == 0 or abs(rgba[0] - rgba[1]) + abs(rgba[1] - rgba[2]) < COLOUR_TOLERANCE:
                    continue  # transparent or a neutral grey
                if np.abs(allowed - rgba[:3]).max(axis=1).min() > COLOUR_TOLERANCE:
                    bad.add("#{:02x}{:02x}{:02x}".format(*(round(c * 255) for c in rgba[:3])))
    return [f"colour {c} is not in draw/palette.py" for c in sorted(bad)]


def _fill(fig: Figure, all_text: str) -> list[str]:
    if "exaggerat" in all_text:
        return []
    out = []
    for ax in _all_axes(fig):
        pts = _data_points(ax)
        if len(pts) < 2:
            continue
        box = ax.get_window_extent()
        share = np.ptp(pts, axis=0) / np.array([box.width, box.height])
        for name, s in zip("xy", share):
            if s < MIN_FILL and np.ptp(pts[:, "xy".index(name)]) > 0.5:  # a constant has no extent
                out.append(f"data fill {s:.0%} of the {name} extent of panel {ax.get_title()!r}")
    return out


def _canvas_fill(fig: Figure, renderer: object) -> list[str]:
    """No empty band wider than :data:`MAX_EMPTY_BAND` of the canvas, across the figure,
    between everything drawn (texts, panels, legends) or at an edge."""
    boxes = [t.get_window_extent(renderer) for a in _visible(fig) if isinstance(a, Text)
             for t in [a] if t.get_text().strip()]  # fmt: skip
    boxes += [ax.get_window_extent(renderer) for ax in _all_axes(fig)]
    boxes += [lg.get_window_extent(renderer) for lg in _legends(fig)]
    w, h = fig.bbox.width, fig.bbox.height
    # a tick label beyond its axis' view limits still has an extent, off the canvas, but is never
    # drawn (matplotlib draws only the ticks inside the view): it must not count as content
    boxes = [b for b in boxes if b.x1 > 0 and b.y1 > 0 and b.x0 < w and b.y0 < h]
    out = []
    sides = (("height", h, [(b.y0, b.y1) for b in boxes], ("bottom", "top")),
             ("width", w, [(b.x0, b.x1) for b in boxes], ("left", "right")))  # fmt: skip
    for name, size, spans, ends in sides:
        gap, where = _largest_gap(spans, size, ends)
        if gap > MAX_EMPTY_BAND * size:
            out.append(f"empty band of {gap / size:.0%} of the figure's {name} {where}")
    return out


def _largest_gap(spans: list[tuple[float, float]], size: float, ends: tuple[str, str]) -> tuple[float, str]:
    """The widest stretch of 0..``size`` px no span covers, and where it is (``ends``: the
    names of the two edges)."""
    edge, best, where = 0.0, 0.0, f"at the {ends[0]}"
    for lo, hi in sorted(spans):
        if lo - edge > best:
            best, where = lo - edge, f"at the {ends[0]}" if edge == 0.0 else f"inside, from {edge:.0f} px"
        edge = max(edge, hi)
    if size - edge > best:
        best, where = size - edge, f"at the {ends[1]}"
    return best, where
