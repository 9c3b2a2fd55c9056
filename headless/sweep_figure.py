"""The overlay figure of a parameter sweep, in the style of the paper's Fig. 2B-D.

One line per variant (its final shape), coloured by the value of the first
swept parameter: a legend for a few values, a colour bar for many. With more
than one swept parameter, one panel per combination of the others (up to
:data:`MAX_PANELS`; beyond that all variants share one panel). The initial
shape is drawn dashed grey underneath. Axes in um, equal aspect. Drawn with
matplotlib's Agg backend (no screen needed).
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.colors import Colormap, Normalize
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from sim_core.atomic import atomic_write_with

MAX_PANELS = 12
MAX_LEGEND = 6
"""Up to this many values of the first parameter get a legend, more a colour bar."""


def _fmt(value: float) -> str:
    return f"{value:.6g}"


def overlay_figure(
    initial: Mapping[str, np.ndarray],
    finals: Sequence[Mapping[str, np.ndarray]],
    grid: Sequence[Mapping[str, float]],
    names: Sequence[str],
    title: str,
) -> Figure:
    """Build the figure.

    ``initial``: (n, 2) points per robot before the pushes, um; ``finals``: the
    same per variant; ``grid``: each variant's swept values; ``names``: the
    swept parameters in order (the first one colours the lines).
    """
    first, rest = names[0], list(names[1:])
    values = sorted({float(g[first]) for g in grid})
    combos = sorted({tuple(float(g[n]) for n in rest) for g in grid})
    panels = combos if rest and len(combos) <= MAX_PANELS else [None]
    every = np.concatenate([*initial.values(), *(p for f in finals for p in f.values())])
    extent = np.ptp(every, axis=0)
    aspect = float(np.clip(extent[1] / extent[0], 0.15, 1.3)) if extent[0] > 0 else 1.0
    # Long flat robots (Fig. 3C) read best as wide panels stacked in one column.
    cols = 1 if aspect < 0.5 else min(len(panels), 3)
    rows = math.ceil(len(panels) / cols)
    panel_w = 10.0 if aspect < 0.5 else 6.4
    fig, axes = plt.subplots(
        rows,
        cols,
        figsize=(panel_w * cols + 1.8, (panel_w * aspect + 0.9) * rows + 0.5),
        squeeze=False,
        layout="constrained",
    )
    lo, hi = values[0], values[-1]
    norm = Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1.0)
    cmap = plt.get_cmap("viridis")
    legend = len(values) <= MAX_LEGEND
    for ax, combo in zip(axes.flat, panels):
        members = [
            i for i, g in enumerate(grid) if combo is None or tuple(float(g[n]) for n in rest) == combo
        ]
        colour = [float(grid[i][first]) for i in members]
        _draw_panel(ax, initial, [finals[i] for i in members], colour, cmap, norm)
        sub = "" if combo is None else ", ".join(f"{n} = {_fmt(v)}" for n, v in zip(rest, combo))
        if combo is None and rest:
            sub = f"all values of {', '.join(rest)} overlaid"
        ax.set_title(sub, fontsize=9)
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    if legend:  # one legend for the figure, outside the axes so it never hides a shape
        handles = [Line2D([], [], color=cmap(norm(v)), lw=1.6, label=f"{first} = {_fmt(v)}") for v in values]
        handles.append(Line2D([], [], color="0.6", ls="--", lw=1.0, label="initial"))
        fig.legend(handles=handles, loc="outside right upper", fontsize=8, frameon=False)
    else:
        sm = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
        fig.colorbar(sm, ax=axes.ravel().tolist(), label=first, shrink=0.9)
    fig.suptitle(title, fontsize=11)
    return fig


def _draw_panel(
    ax: Axes,
    initial: Mapping[str, np.ndarray],
    finals: Sequence[Mapping[str, np.ndarray]],
    colour: list[float],
    cmap: Colormap,
    norm: Normalize,
) -> None:
    for pts in initial.values():
        ax.plot(pts[:, 0], pts[:, 1], color="0.6", ls="--", lw=1.0, zorder=1)
    segments, values = [], []
    for shape, v in zip(finals, colour):
        for pts in shape.values():
            segments.append(pts)
            values.append(v)
    # One collection for all lines: a thousand variants draw in a fraction of a second.
    lines = LineCollection(segments, linewidths=1.4, zorder=2, cmap=cmap, norm=norm)
    lines.set_array(np.asarray(values, dtype=np.float64))
    ax.add_collection(lines)
    every = np.concatenate([*initial.values(), *itertools.chain.from_iterable(f.values() for f in finals)])
    lo, hi = every.min(axis=0), every.max(axis=0)
    pad = 0.05 * (float((hi - lo).max()) or 1.0)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x (um)")
    ax.set_ylabel("y (um)")
    ax.grid(True, lw=0.3, alpha=0.5)


def save_overlay(path: str | os.PathLike[str], fig: Figure, dpi: int = 150) -> None:
    """Write the figure atomically (format from the suffix) and close it."""
    try:
        atomic_write_with(path, lambda tmp: fig.savefig(tmp, dpi=dpi))
    finally:
        plt.close(fig)
