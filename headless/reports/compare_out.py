"""Files of a comparison with the rod reference (``replay --compare``).

Into one folder: a subfolder per reading with the usual replay files
(result.json, CSVs, PNGs), and

- ``compare.csv``: push, label, reading, mean_um, hausdorff_um, mean_pct,
  hausdorff_pct (percentages of the robot's length), one row per push and
  geometric reading, distances to the rod's shape after that push;
- ``compare.json``: the same table, the rod's parameters and whether every
  run converged;
- ``compare.png`` / ``compare.svg``: one panel per push, the rod's shape
  (wide orange band) overlaid with each geometric reading's (y stretched by
  ``replay --exaggerate``, said on the axis).

Imports pygame through the replay writers: call
:func:`headless.cli.headless_env.init_headless_display` first.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from draw.palette import BLACK, BLUE, BLUISH_GREEN, ORANGE, VERMILLION, hex_colour
from headless.reports.export import _csv_text
from headless.reports.outputs import not_converged_messages, write_scene_outputs
from sim_core.files import atomic_write_text
from sim_core.model import ROD_READING
from sim_core.studies import Comparison

COMPARE_COLUMNS = ("push", "label", "reading", "mean_um", "hausdorff_um", "mean_pct", "hausdorff_pct")
READING_STYLES: tuple[dict[str, Any], ...] = (
    {"color": hex_colour(BLUE), "marker": "o", "linestyle": "-"},
    {"color": hex_colour(BLUISH_GREEN), "marker": "s", "linestyle": "--"},
    {"color": hex_colour(VERMILLION), "marker": "^", "linestyle": "-."},
    {"color": hex_colour(BLACK), "marker": "D", "linestyle": ":"},
)
"""Each geometric reading's line in ``compare.png``: an Okabe-Ito colour, and a marker and a dash
of its own, so readers who cannot tell the colours apart still tell the readings."""
ROD_STYLE = {"color": hex_colour(ORANGE), "linewidth": 7.0, "alpha": 0.6, "solid_capstyle": "round"}


def table_rows(comparison: Comparison) -> list[tuple[Any, ...]]:
    """The rows of ``compare.csv`` (push numbered from 1)."""
    return [
        (
            r.push + 1,
            r.label,
            r.reading,
            r.distance.mean_um,
            r.distance.max_um,
            r.distance.mean_pct,
            r.distance.max_pct,
        )
        for r in comparison.rows
    ]


def comparison_dict(comparison: Comparison) -> dict[str, Any]:
    """The content of ``compare.json``."""
    rod = comparison.results[ROD_READING].scene.rod
    assert rod is not None
    return {
        "scene": comparison.scene.name,
        "reference": ROD_READING,
        "rod": rod.to_dict(),
        "rod_resolved": rod.summary(),
        "readings": comparison.readings,
        "converged": {name: r.converged for name, r in comparison.results.items()},
        "distances": [dict(zip(COMPARE_COLUMNS, row)) for row in table_rows(comparison)],
    }


def comparison_figure(comparison: Comparison, exaggeration: float = 1.0) -> Any:
    """One panel per push: the rod's shape and each geometric reading's, axes in µm.

    Flat scenes (Fig. 3B/3C) get one wide panel per row; ``exaggeration`` stretches y
    (said on the y axis) so the readings can be told apart there.
    """
    from matplotlib.figure import Figure

    from headless.reports.figure import fit_canvas, frame_to

    rod_result = comparison.results[ROD_READING]
    n = max(1, len(comparison.scene.pushes))
    finals = [p.final for res in comparison.results.values() for p in res.pushes]
    span = np.ptp(np.vstack([rod_result.initial, *finals]), axis=0)
    aspect = float(span[1] * exaggeration / max(span[0], 1e-9))
    cols = min(n, 1 if aspect < 0.3 else 3)
    rows = (n + cols - 1) // cols
    panel_w = 9.0 if cols == 1 else 4.6
    # Panels as tall as the shapes need, plus the title lines, so nothing floats in white.
    panel_h = float(np.clip(panel_w * aspect, 0.8, 4.6)) + 0.35 * (2 + len(comparison.readings))
    fig = Figure(figsize=(panel_w * cols + 0.6, panel_h * rows + 1.2), dpi=100, layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False, sharex=True)
    for k in range(n):
        ax = axes[k // cols][k % cols]
        # Each panel framed to its own push (a push that moves little is not a line in white).
        frame_to(ax, _push_panel(ax, comparison, k, exaggeration))
        if k + cols < n:
            ax.set_xlabel("")  # the panel below carries the shared x axis
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].set_visible(False)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(
        handles, labels, loc="outside lower center", ncols=min(3, len(labels)), fontsize=8, frameon=False
    )
    fig.suptitle(
        f"{comparison.scene.name}: geometric readings against the rod "
        "(distance as % of the robot's length)",
        fontsize=10,
    )
    fit_canvas(fig)
    return fig


def _push_panel(ax: Any, comparison: Comparison, k: int, exaggeration: float) -> np.ndarray:
    """Push ``k``'s panel: the shape before it, the rod's band, the paths, each reading's line;
    return every point drawn (n, 2) µm."""
    from headless.reports.figure import INITIAL_STYLE, style_axes, units_in_words

    rod_result = comparison.results[ROD_READING]
    robots = rod_result.state.robots
    start = rod_result.pushes[k].start if rod_result.pushes else rod_result.initial
    _draw_state(ax, start, robots, "before the push", INITIAL_STYLE)
    drawn = [start]
    if rod_result.pushes:
        _draw_state(ax, rod_result.pushes[k].final, robots, "rod (mechanics)", ROD_STYLE)
        drawn.append(rod_result.pushes[k].final)
    drawn += _draw_paths(ax, comparison, k)
    by_key = {(r.push, r.reading): r.distance for r in comparison.rows}
    lines = []
    for c, reading in enumerate(comparison.readings):
        pushes = comparison.results[reading].pushes
        if k >= len(pushes):
            continue
        d = by_key[(k, reading)]
        lines.append(f"{reading}: mean {d.mean_pct:.2f} %, max {d.max_pct:.2f} %")
        style = dict(READING_STYLES[c % len(READING_STYLES)], linewidth=1.4, markersize=3.0)
        _draw_state(ax, pushes[k].final, robots, reading, style)
        drawn.append(pushes[k].final)
    label = units_in_words(comparison.scene.pushes[k].label) if comparison.scene.pushes else ""
    ax.set_title(f"push {k + 1}{': ' + label if label else ''}\n" + "\n".join(lines), fontsize=8)
    # Shared axes (one scale for every push) need the box, not the data limits, to keep the aspect.
    style_axes(ax, exaggeration=exaggeration)
    return np.vstack(drawn)


def _draw_state(ax: Any, positions: np.ndarray, robots: Any, label: str, style: dict[str, Any]) -> None:
    """Every robot of a (P, 2) µm state, one legend entry."""
    for j, r in enumerate(robots):
        pts = positions[r.start : r.stop]
        ax.plot(pts[:, 0], pts[:, 1], label=label if j == 0 else None, **style)


def _draw_paths(ax: Any, comparison: Comparison, k: int) -> list[np.ndarray]:
    """The stress points' paths of push ``k``, from where the rod's push found them; return them."""
    from headless.reports.figure import PATH_COLOUR

    rod_result = comparison.results[ROD_READING]
    if k >= len(rod_result.pushes):
        return []
    push = rod_result.pushes[k]
    paths = []
    for n, (s, spec) in enumerate(zip(push.stress, comparison.scene.pushes[k].stress)):
        path = np.vstack([push.start[s], np.asarray(spec.path_um, dtype=np.float64)])
        paths.append(path)
        ax.plot(
            path[:, 0],
            path[:, 1],
            color=PATH_COLOUR,
            linestyle=":",
            linewidth=1.2,
            marker="x",
            markersize=4,
            label="stress-point path" if n == 0 else None,
        )
    return paths


def write_comparison(
    folder: Path,
    comparison: Comparison,
    *,
    figure: bool = False,
    frames: bool = False,
    exaggeration: float = 1.0,
) -> list[str]:
    """Write every reading's replay files into ``folder/<reading>/`` and the comparison
    files into ``folder``; return the names written."""
    from headless.reports.figure import save_figure

    files = []
    for name, result in comparison.results.items():
        sub = folder / name
        sub.mkdir(exist_ok=True)
        write_scene_outputs(
            sub, result, figure=figure, frames=frames, exaggeration=exaggeration
        )
        files.append(f"{name}/")
    atomic_write_text(folder / "compare.csv", _csv_text(COMPARE_COLUMNS, table_rows(comparison)))
    atomic_write_text(
        folder / "compare.json", json.dumps(comparison_dict(comparison), indent=2, allow_nan=False) + "\n"
    )
    files += ["compare.csv", "compare.json"]
    fig = comparison_figure(comparison, exaggeration)
    files += save_figure(fig, folder / "compare", formats=("png", "svg"))
    return files


def comparison_problems(comparison: Comparison) -> list[str]:
    """One line per push, under any reading, that did not end stationary."""
    out = []
    for name, result in comparison.results.items():
        out += [f"{name}: {m}" for m in not_converged_messages(result)]
    return out


def summary_lines(comparison: Comparison) -> list[str]:
    """The table as text lines for the terminal."""
    lines = ["push  reading     mean % of length   Hausdorff % of length"]
    for r in comparison.rows:
        lines.append(
            f"{r.push + 1:>4}  {r.reading:<10}  {r.distance.mean_pct:>16.2f}   {r.distance.max_pct:>20.2f}"
        )
    return lines
