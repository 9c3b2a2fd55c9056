"""Figures for planning and calibration: target, planned paths, predicted shape.

Built as :class:`matplotlib.figure.Figure` objects (no pyplot, no GUI
backend), in the look of :mod:`headless.reports.figure`, whose helpers they reuse.
``python -m headless.reports.shape_figures DIR`` plans the letters P, K and U
(``assets/targets``) for the paper's Fig. 4B scenes under the scenes' own
reading and writes DIR/pku.png and DIR/pku.svg. The README's pictures, all
under the default reading, come from ``python -m headless.reports.readme_figures``.
"""

from __future__ import annotations

import math
import os
import sys

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")  # run as a script: no banner on stdout
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from draw.palette import DRIVEN_COLOURS, PREDICTED, TARGET, VERMILLION, hex_colour
from sim_core.model import Scene

from .figure import INITIAL_STYLE, UM_LABEL, frame_to, plot_points, save_figure, style_axes

TARGET_STYLE = {"color": hex_colour(TARGET), "linewidth": 7.0, "alpha": 0.5, "solid_capstyle": "round"}
PREDICTED_STYLE = {"color": hex_colour(PREDICTED), "linewidth": 1.6, "marker": "o", "markersize": 2.2}
OBSERVED_STYLE = TARGET_STYLE
"""An observed shape is what the model should reach, as a target is: drawn alike."""
BEFORE_FIT_STYLE = {"color": hex_colour(VERMILLION), "linewidth": 1.4, "linestyle": "-.", "marker": "^",
                    "markersize": 2.5, "markevery": 4}  # fmt: skip
"""The prediction with the scene's own parameters: a colour, line and marker the initial
shape (grey dashes) does not have."""
DRIVEN_MARKERS = ("*", "^", "s", "v", "P", "X")


def draw_shapes(ax: Axes, shapes: Mapping[str, np.ndarray], label: str, **style: object) -> None:
    """Draw robot-name -> (n, 2) um polylines, one legend entry for all."""
    for n, pts in enumerate(shapes.values()):
        p = np.asarray(pts, dtype=np.float64)
        ax.plot(p[:, 0], p[:, 1], label=label if n == 0 else None, **style)


def draw_paths(ax: Axes, scene: Scene, starts: Sequence[np.ndarray]) -> None:
    """Draw every push's stress-point paths from where each push found its point.

    ``starts[k]`` is the state (P, 2) at the start of push ``k``. Each driven
    point (robot and index) has its own colour and end marker, in every push.
    """
    state = scene.initial_state()
    keys: list[tuple[str, int]] = []
    for k, push in enumerate(scene.pushes):
        for s in push.stress:
            r = state.robot(s.robot)
            assert s.index is not None
            key = (s.robot, s.index)
            new = key not in keys
            if new:
                keys.append(key)
            j = keys.index(key)
            colour = hex_colour(DRIVEN_COLOURS[j % len(DRIVEN_COLOURS)])
            start = starts[k][r.start + s.index]
            path = np.vstack([start, np.asarray(s.path_um)])
            ax.plot(path[:, 0], path[:, 1], color=colour, linestyle=":", linewidth=1.3, zorder=3)
            plot_points(ax, start[None, :], None, marker="o", facecolors="none", edgecolors=colour, s=30)
            label = f"driven point {s.robot}:{s.index} (path, end)" if new else None
            plot_points(ax, path[-1:], label, marker=DRIVEN_MARKERS[j % len(DRIVEN_MARKERS)], color=colour,
                        s=60, edgecolors="0.2", linewidths=0.4)  # fmt: skip


def plan_axes(
    ax: Axes,
    scene: Scene,
    targets: Mapping[str, np.ndarray],
    starts: Sequence[np.ndarray],
    final: Mapping[str, np.ndarray],
    title: str,
    *,
    legend: bool = True,
) -> None:
    """One panel: initial shape, target, planned paths and predicted final shape."""
    initial = scene.initial_state()
    draw_shapes(
        ax, {r.name: initial.points(r.name) for r in initial.robots}, "initial shape", **INITIAL_STYLE
    )
    draw_shapes(ax, targets, "target", **TARGET_STYLE)
    draw_paths(ax, scene, starts)
    draw_shapes(ax, final, "predicted final shape", **PREDICTED_STYLE)
    style_axes(ax, title)
    if legend:
        ax.legend(loc="best", fontsize=7, framealpha=0.9)


def plan_figure(
    scene: Scene,
    targets: Mapping[str, np.ndarray],
    starts: Sequence[np.ndarray],
    final: Mapping[str, np.ndarray],
    title: str,
) -> Figure:
    """The plan command's figure (one panel, the legend below it: inside, it covered a bar of K),
    placed once in inches round the panel's own aspect (no layout engine: the constrained
    layouts that cut the canvas to the panel cost 2-9 s of CPU a plan)."""
    fig = Figure(figsize=(6.5, 6.5), dpi=150)
    ax = fig.add_subplot()
    plan_axes(ax, scene, targets, starts, final, "", legend=False)
    handles, labels = ax.get_legend_handles_labels()
    _place_one_panel(fig, ax, title, labels)
    # Over the figure, not the panel: a title wider than a narrow panel (P) stays whole.
    fig.suptitle(title, y=1 - PLAN_TITLE_GAP_IN / fig.get_size_inches()[1], va="top")
    fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 0.02 / fig.get_size_inches()[1]),
               ncols=2, fontsize=7, frameon=False)  # fmt: skip
    return fig


PLAN_PANEL_IN = 5.0
"""The plan panel's longer side, inches."""
PLAN_MARGINS_IN = (0.85, 0.3, 0.5, 0.6)
"""Left (y tick labels and title), right, top (the title), bottom (x tick labels and title),
inches; the legend's rows are added under the bottom."""
PLAN_TITLE_GAP_IN = 0.08
"""From the canvas's top edge to the title's, inches."""
TITLE_LINE_IN = 0.24
"""A line of the 12 pt title, inches."""
LEGEND_ROW_7PT_IN = 0.17
"""A row of a 7 pt legend, inches."""


def _place_one_panel(fig: Figure, ax: Axes, title: str, labels: Sequence[str]) -> None:
    """Size ``fig`` to its one equal-aspect panel (as its data limits have it) plus fixed margins,
    widened for the title (12 pt) and a two-column legend of ``labels`` (7 pt), whose widths are
    estimated from their characters (DejaVu Sans: about 0.55 of the size a character)."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    aspect = abs(y1 - y0) / max(abs(x1 - x0), 1e-9)
    w, h = (PLAN_PANEL_IN, PLAN_PANEL_IN * aspect) if aspect <= 1 else (PLAN_PANEL_IN / aspect, PLAN_PANEL_IN)
    left, right, top, bottom = PLAN_MARGINS_IN
    top += TITLE_LINE_IN * (len(title.splitlines()) - 1)  # a title of two lines (K: per robot)
    bottom += LEGEND_ROW_7PT_IN * math.ceil(len(labels) / 2)
    char_in = 0.55 / 72
    legend_in = 2 * (0.45 + 7 * char_in * max((len(t) for t in labels), default=0)) + 0.3
    title_in = 12 * char_in * max((len(t) for t in title.splitlines()), default=0)
    width = max(left + w + right, legend_in + 0.3, title_in + 0.4)
    spare = width - (left + w + right)
    left, right = left + spare / 2, right + spare / 2
    height = top + h + bottom
    fig.set_size_inches(width, height)
    fig.subplots_adjust(
        left=left / width, right=1 - right / width, top=1 - top / height, bottom=bottom / height
    )


def fit_figure(
    observed: Sequence[Mapping[str, np.ndarray]],
    before: Sequence[Mapping[str, np.ndarray]],
    after: Sequence[Mapping[str, np.ndarray]],
    initial: Mapping[str, np.ndarray],
    titles: Sequence[str],
    suptitle: str,
) -> Figure:
    """The fit command's figure: per observed shape, the observation and the
    predictions before and after fitting."""
    n = len(observed)
    every = np.vstack([*initial.values(), *(p for group in (observed, before, after) for s in group
                                             for p in s.values())])  # fmt: skip
    span = np.ptp(every, axis=0)
    flat = span[1] < 0.3 * span[0]
    cols = 1 if flat else n  # flat shapes: one wide panel a row, not a strip each
    fig = Figure(figsize=(9.0 if flat else 5.0 * n, 4.8 * (n if flat else 1)), dpi=150)
    axes = fig.subplots(n // cols, cols, squeeze=False).ravel()
    for k, ax in enumerate(axes):
        draw_shapes(ax, initial, "initial shape", **INITIAL_STYLE)
        draw_shapes(ax, observed[k], "observed", **OBSERVED_STYLE)
        draw_shapes(ax, before[k], "predicted with the scene's parameters", **BEFORE_FIT_STYLE)
        draw_shapes(ax, after[k], "predicted, fitted parameters", **PREDICTED_STYLE)
        style_axes(ax, titles[k])
        frame_to(ax, every)
    # Below the panels: inside, the legend covered the data and the x label of a flat scene.
    handles, labels = axes[0].get_legend_handles_labels()
    _place_fit_panels(fig, axes[0], n // cols, cols, suptitle, labels, flat)
    fig.legend(handles, labels, loc="lower center", bbox_to_anchor=(0.5, 0.02 / fig.get_size_inches()[1]),
               ncols=2, fontsize=7, frameon=False)  # fmt: skip
    fig.suptitle(suptitle, fontsize=10, y=1 - PLAN_TITLE_GAP_IN / fig.get_size_inches()[1], va="top")
    return fig


FIT_PANEL_IN = (4.2, 8.0)
"""A fit panel's width, inches: side by side, and a flat scene's panel alone in its row."""
FIT_GAPS_IN = (0.95, 0.8)
"""Between panels: across (the next panel's y tick labels and title), down (x tick labels and
title, the next panel's title), inches."""


def _place_fit_panels(
    fig: Figure, ax: Axes, rows: int, cols: int, title: str, labels: Sequence[str], flat: bool
) -> None:
    """Size ``fig`` to ``rows`` x ``cols`` equal-aspect panels of ``ax``'s limits (all share them)
    plus fixed margins in inches, widened for the 10 pt title and a two-column 7 pt legend of
    ``labels`` (widths estimated from their characters, as :func:`_place_one_panel`)."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    aspect = abs(y1 - y0) / max(abs(x1 - x0), 1e-9)
    w = FIT_PANEL_IN[1] if flat else FIT_PANEL_IN[0]
    w, h = (w, w * aspect) if w * aspect <= 4.5 else (4.5 / aspect, 4.5)  # a tall shape: narrower
    gap_c, gap_r = FIT_GAPS_IN
    left, right, top, bottom = PLAN_MARGINS_IN
    top += 0.1  # each panel's own title (12 pt) under the figure's (10 pt, a line smaller)
    bottom -= 0.05  # a flat figure is short: slack under the x label would be a band of white
    bottom += LEGEND_ROW_7PT_IN * math.ceil(len(labels) / 2)
    char_in = 0.55 / 72
    legend_in = 2 * (0.45 + 7 * char_in * max((len(t) for t in labels), default=0)) + 0.3
    width = max(
        left + cols * w + (cols - 1) * gap_c + right, legend_in + 0.3, 10 * char_in * len(title) + 0.4
    )
    spare = width - (left + cols * w + (cols - 1) * gap_c + right)
    left, right = left + spare / 2, right + spare / 2
    height = top + rows * h + (rows - 1) * gap_r + bottom
    fig.set_size_inches(width, height)
    fig.subplots_adjust(left=left / width, right=1 - right / width, top=1 - top / height,
                        bottom=bottom / height, wspace=gap_c / w, hspace=gap_r / h)  # fmt: skip


LETTERS = (("P", "fig4b-P", ("robot:-1",)), ("K", "fig4b-K", ("right:0", "right:14", "right:16", "right:30")))
LETTERS += (("U", "fig4b-U", ("robot:0", "robot:-1")),)
"""The README's letters: target name, scene, driven points."""


def pku_figure(out_dir: str, evaluations: int = 400, reading: str | None = None) -> list[str]:
    """Plan P, K and U for the Fig. 4B scenes and write ``out_dir``/pku.png/.svg.

    ``reading`` replaces the scenes' own reading (None keeps it).
    """
    from sim_core.files import SCENES_DIR, load_scene, load_targets
    from sim_core.studies import PlanOptions, parse_driven, plan_starts
    from sim_core.studies import plan as run_plan

    fig = Figure(figsize=(12.0, 4.6), dpi=150, layout="constrained")
    axes = fig.subplots(1, 3)
    for ax, (letter, scene_name, driven) in zip(axes, LETTERS):
        scene = load_scene(SCENES_DIR / f"{scene_name}.json")
        if reading is not None:
            scene = scene.with_params(scene.params.with_changes(reading=reading))
        targets = load_targets(letter, scene)
        options = PlanOptions(driven=parse_driven(list(driven), scene), evaluations=evaluations)
        result = run_plan(scene, targets, options)
        d = result.distance
        title = (
            f"{letter}: mean {d.mean_um:.1f} {UM_LABEL} ({d.mean_pct:.1f} %), max {d.max_um:.1f} {UM_LABEL}"
        )
        if len(result.per_robot) > 1:
            title += "\n" + ", ".join(f"{n} robot: {r.mean_pct:.1f} %" for n, r in result.per_robot.items())
        plan_axes(
            ax, result.scene, targets, plan_starts(result.scene), result.final_points, title, legend=False
        )
    handles, labels = axes[0].get_legend_handles_labels()
    # One panel's driven points stand for all: each panel colours its own points.
    driven = "driven point: path and end (a colour each)"
    labels = [driven if t.startswith("driven point") else t for t in labels]
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    shown = reading or scene.params.reading
    fig.suptitle(f"Letters PKU: planned pushes and predicted shapes ({shown} reading)", fontsize=11)
    return save_figure(fig, Path(out_dir) / "pku", formats=("png", "svg"))


def main(argv: Sequence[str]) -> int:
    """``python -m headless.reports.shape_figures [DIR]``: make DIR (default docs/img), write the letters."""
    out = Path(argv[0] if argv else "docs/img")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        print(f"error: {out}: cannot make the folder: {err.strerror or err}", file=sys.stderr)
        return 2
    try:
        print(", ".join(pku_figure(str(out))))
    except OSError as err:
        print(f"error: {out}: cannot write the figures: {err.strerror or err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
