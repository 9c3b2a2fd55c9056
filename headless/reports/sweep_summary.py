"""The summary figure of a sweep (``summary.png``) and the words for a swept parameter.

A thousand overlaid shapes show only the top line; the summary shows what
changed, one number per variant against the first swept parameter (one line
per value of the others, up to :data:`MAX_SERIES`):

- the far end's displacement (µm): the end of the first push's robot
  farther from its stress point, from the initial shape to the end of the run;
- the number of active points (the roles of :func:`sim_core.model.roles.classify`
  between the initial and the final shape, as if the run were one push:
  exactly the last push's roles for a one-push scene such as Fig. 2A);
- the peak curvature (1/µm) of the final shape
  (:func:`headless.reports.push_profile.curvature_per_um`).
"""

from __future__ import annotations

import functools
import math
import os
from collections.abc import Mapping, Sequence

import numpy as np

from draw import plot_paint
from draw.palette import PUSH_COLOURS
from draw.plot import Box, Panel, Plot, limits
from headless.reports.push_profile import curvature_per_um
from sim_core.model import ACTIVE, ChainState, ModelParams, PushSpec, RobotSpec, Scene, classify

UM_LABEL = "\u00b5m"
"""µm, as :data:`headless.reports.figure.UM_LABEL` (not imported: it loads matplotlib)."""
SIZE_IN = (7.0, 7.2)
"""The summary's canvas, inches."""
DPI = 150
"""The summary's pixels per inch (1,050 x 1,080 px)."""
MARGINS_IN = (0.95, 0.12, 0.38, 0.55, 0.3)
"""Left, right, top, bottom and between panels, inches (the fixed layout)."""
TITLE_ROW_IN = 0.2
"""Added at the top for the "all values of ..." title over the first panel, inches."""
LEGEND_ROW_IN = 0.22
"""Added at the bottom per row of the legend, inches."""
MAX_SERIES = 6
"""Up to this many combinations of the other parameters get a line each; more share one scatter."""

WORDS: dict[str, tuple[str, str, float]] = {
    "reading": ("reading", "", 1.0),
    "rest_length_um": ("rest length", UM_LABEL, 1.0),
    "alpha": ("\u03b1", "", 1.0),
    "threshold": ("threshold", "%", 100.0),
    "substeps": ("sub-steps per time step", "", 1.0),
    "dt_s": ("time step", "s", 1.0),
    "speed_um_per_s": ("stress-point speed", f"{UM_LABEL}/s", 1.0),
    "max_steps": ("step limit", "steps", 1.0),
}
"""Parameter name -> (words, unit, factor from the model's value to the shown one)."""


def param_axis_label(name: str) -> str:
    """``threshold (%)``, ``rest length (µm)``: an axis title for a swept parameter."""
    words, unit, _ = WORDS.get(name, (name, "", 1.0))
    return f"{words} ({unit})" if unit else words


def param_range_text(name: str, values: Sequence[float | str]) -> str:
    """``threshold 1..30 %``, ``α 0.2..0.8``, ``reading follow, net``: a swept range in words."""
    words, unit, factor = WORDS.get(name, (name, "", 1.0))
    if any(isinstance(v, str) for v in values):
        return f"{words} {', '.join(str(v) for v in values)}"
    lo, hi = (f"{float(v) * factor:.4g}" for v in (values[0], values[-1]))
    return f"{words} {lo}..{hi} {unit}".rstrip()


def param_value_text(name: str, value: float | str) -> str:
    """``threshold = 10 %``, ``rest length = 5 µm``, ``α = 0.5``: a value in words with its unit."""
    words, unit, factor = WORDS.get(name, (name, "", 1.0))
    if isinstance(value, str):
        return f"{words} = {value}"
    shown = f"{float(value) * factor:.4g}"
    return f"{words} = {shown} {unit}".rstrip()


def variant_numbers(scene: Scene, final: Mapping[str, np.ndarray]) -> tuple[float, int, float]:
    """(far-end displacement µm, active points, peak |curvature| 1/µm) of one variant's run,
    from its final points per robot name (µm)."""
    state, stress = _initial(scene.robots, scene.pushes[:1], scene.params.rest_length_um)
    start = state.positions
    end_pos = start.copy()
    for r in state.robots:
        end_pos[r.start : r.stop] = final[r.name]
    far = np.nan
    if stress:
        robot = next(r for r in state.robots if r.start <= stress[0] < r.stop)
        ends = (robot.start, robot.stop - 1)
        end = max(ends, key=lambda e: float(np.hypot(*(start[e] - start[stress[0]]))))
        far = float(np.hypot(*(end_pos[end] - start[end])))
    roles, _ = classify(state, start, end_pos, stress, scene.params.threshold)
    peak = max((float(np.abs(curvature_per_um(p)).max()) for p in final.values()), default=0.0)
    return far, int((roles == ACTIVE).sum()), peak


@functools.lru_cache(maxsize=8)
def _initial(
    robots: tuple[RobotSpec, ...], first: tuple[PushSpec, ...], rest_length_um: float
) -> tuple[ChainState, list[int]]:
    """The initial state and the first push's stress points, made once for all the variants that
    share the robots and the rest length (a sweep's summary asks for up to 1,000 of them); the
    state is only read."""
    scene = Scene(params=ModelParams(rest_length_um=rest_length_um), robots=robots, pushes=first)
    return scene.initial_state(), _stress_points(scene)


def _stress_points(scene: Scene) -> list[int]:
    """Flat indices (in the initial state) of the first push's stress points."""
    if not scene.pushes:
        return []
    state = scene.initial_state()
    out = []
    for s in scene.pushes[0].stress:
        r = state.robot(s.robot)
        if s.index is not None:
            out.append(r.start + s.index)
        else:
            pts = state.positions[r.start : r.stop]
            out.append(r.start + int(np.argmin(np.hypot(*(pts - np.asarray(s.near_um)).T))))
    return out


def summary_figure(
    variants: Sequence[Scene],
    finals: Sequence[Mapping[str, np.ndarray]],
    grid: Sequence[Mapping[str, float | int]],
    names: Sequence[str],
    title: str,
) -> Plot:
    """Three panels against the first swept parameter: far end, active points, peak curvature."""
    first, rest = names[0], list(names[1:])
    numbers = np.array([variant_numbers(v, f) for v, f in zip(variants, finals)], dtype=np.float64)
    factor = WORDS.get(first, (first, "", 1.0))[2]
    names_taken = list(dict.fromkeys(str(g[first]) for g in grid))
    categorical = isinstance(grid[0][first], str)  # a reading: names, drawn at positions 0, 1, ...
    x = np.array(
        [names_taken.index(str(g[first])) if categorical else float(g[first]) * factor for g in grid]
    )
    combos = sorted({tuple(g[n] for n in rest) for g in grid})
    legend_rows = math.ceil(len(combos) / 3) if rest and len(combos) <= MAX_SERIES else 0
    plot = Plot(SIZE_IN, dpi=DPI)
    panels = [plot.panel(box, limits(x), limits(numbers[:, col]))
              for col, box in enumerate(_fixed_layout(plot, legend_rows, bool(rest)))]  # fmt: skip
    drawn = []
    for j, combo in enumerate(combos if len(combos) <= MAX_SERIES else [None]):
        members = [i for i, g in enumerate(grid) if combo is None or tuple(g[n] for n in rest) == combo]
        members.sort(key=lambda i: x[i])
        label = ", ".join(param_value_text(n, v) for n, v in zip(rest, combo)) if combo else None
        colour = PUSH_COLOURS[j % len(PUSH_COLOURS)]
        for panel, col in zip(panels, range(3)):
            if combo is None and rest:  # too many to tell apart: one scatter of them all
                plot.marks(panel, x[members], numbers[members, col], PUSH_COLOURS[0], 3.0)
            else:
                marker = 2.5 if len(members) < 60 else 0.0
                series = plot.line(panel, x[members], numbers[members, col], colour, 1.4, marker, label)
                drawn += [series] if col == 0 else []
    _panel_texts(plot, panels, first, rest, names_taken if categorical else None)
    if rest and len(combos) <= MAX_SERIES:  # below the panels: inside, it hid a line's end
        plot.legend(drawn, plot.width / 2, plot.height - plot.px(2.0), min(3, len(combos)), 7.0)
    plot.text(plot.width / 2, plot.px(0.06 * 72), title, 11.0, va="top")
    return plot


def _panel_texts(
    plot: Plot, panels: list[Panel], first: str, rest: list[str], x_names: list[str] | None
) -> None:
    """Axis titles, ticks and the panels' notes (x tick labels on the lowest panel only)."""
    ylabels = (f"far end's displacement ({UM_LABEL})", "number of active points",
               f"peak curvature (1/{UM_LABEL})")  # fmt: skip
    for n, (panel, ylabel) in enumerate(zip(panels, ylabels)):
        panel.ylabel = ylabel
        panel.x_tick_labels = n == len(panels) - 1
        panel.xlabel = param_axis_label(first) if panel.x_tick_labels else ""
    # A count of points: it jumps wherever the swept value moves one point across the threshold.
    panels[1].title = "a whole number of points: it steps where a point crosses the threshold"
    if rest and not any(s.label for s in panels[0].series):
        panels[0].title = f"all values of {', '.join(param_axis_label(n) for n in rest)}"
    for n, panel in enumerate(panels):
        # a count: whole-number ticks; the shared x: the same ticks on every panel
        plot.axes_texts(panel, 10.0, 7.0 if n == 1 else 8.0, integer_y=n == 1, x_names=x_names)


def _fixed_layout(plot: Plot, legend_rows: int, top_title: bool) -> list[Box]:
    """The panels' boxes (pixels), the same for every sweep.

    Margins in inches (:data:`MARGINS_IN`) hold the widest tick labels the three
    quantities take (``0.0125``, ``150``), the y labels, the title, the note over the
    middle panel and ``legend_rows`` rows of legend under the x label."""
    left, right, top, bottom, gap = (m * plot.dpi for m in MARGINS_IN)
    top += TITLE_ROW_IN * plot.dpi if top_title else 0.0
    bottom += LEGEND_ROW_IN * plot.dpi * legend_rows
    panel = (plot.height - top - bottom - 2 * gap) / 3
    return [Box(left, top + k * (panel + gap), plot.width - right, top + k * (panel + gap) + panel)
            for k in range(3)]  # fmt: skip


def write_summary(
    path: str | os.PathLike[str],
    variants: Sequence[Scene],
    finals: Sequence[Mapping[str, np.ndarray]],
    grid: Sequence[Mapping[str, float | int]],
    names: Sequence[str],
) -> str:
    """Build the summary figure and write it atomically to ``path`` (a PNG); return its name."""
    title = f"{variants[0].name}: sweep of {', '.join(WORDS.get(n, (n, '', 1.0))[0] for n in names)}"
    plot_paint.save_plot(summary_figure(variants, finals, grid, names, title), path)
    return os.path.basename(os.fspath(path))
