"""Report figures with matplotlib, in the style of the paper's figures.

Axes in um with equal aspect, the initial shape and the shape after each
push overlaid, the stress points and their paths marked, threshold points
and pins shown, a legend. No pyplot and no GUI backend: figures are built
as :class:`matplotlib.figure.Figure` objects, so this works without a
screen and never changes the process's matplotlib backend.

The helpers (:func:`plot_chain`, :func:`plot_points`) are meant for the
other batch commands too (sweep, plan, fit figures).
"""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from sim_core.atomic import atomic_write_with
from sim_core.chain import RobotSlice
from sim_core.runner import SceneResult

from .snapshots import stress_paths

INITIAL_STYLE = {"color": "0.55", "linestyle": "--", "linewidth": 1.2}
STRESS_COLOUR = "#d72828"
THRESHOLD_COLOUR = "#8236c8"
PATH_COLOUR = "#c83ca0"
FIGURE_FORMATS = ("png", "svg", "pdf")
UM_LABEL = r"$\mu$m"


def plot_chain(
    ax: Axes,
    positions: np.ndarray,
    robots: Sequence[RobotSlice],
    label: str | None = None,
    *,
    markers: bool = True,
    **style: object,
) -> None:
    """Draw every robot of a (P, 2) um state as a line through its mass points.

    ``label`` goes on the first robot only, so the legend has one entry per state.
    """
    for n, r in enumerate(robots):
        pts = positions[r.start : r.stop]
        kw = dict(style)
        if markers:
            kw.setdefault("marker", "o")
            kw.setdefault("markersize", 2.5)
        ax.plot(pts[:, 0], pts[:, 1], label=label if n == 0 else None, **kw)


def plot_points(ax: Axes, points: np.ndarray, label: str | None = None, **style: object) -> None:
    """Mark (n, 2) um points with a scatter (nothing drawn for none)."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(pts):
        ax.scatter(pts[:, 0], pts[:, 1], label=label, zorder=5, **style)


def style_axes(ax: Axes, title: str = "") -> None:
    """The paper's look: x and y in um, equal aspect, a light grid."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel(f"x ({UM_LABEL})")
    ax.set_ylabel(f"y ({UM_LABEL})")
    ax.grid(True, color="0.9", linewidth=0.6)
    ax.set_axisbelow(True)
    if title:
        ax.set_title(title)


def push_label(result: SceneResult, k: int) -> str:
    """Legend text for the shape after push ``k`` (0-based)."""
    spec, push = result.scene.pushes[k], result.pushes[k]
    text = f"after push {k + 1}"
    if spec.label:
        text += f": {spec.label}"
    if not push.stationary:
        text += " (not converged)"
    return text


def shape_figure(
    result: SceneResult, *, title: str | None = None, size_in: tuple[float, float] = (7.0, 5.0)
) -> Figure:
    """A report figure of a scene run: shapes before and after each push, stress points, paths."""
    fig = Figure(figsize=size_in, dpi=150, layout="constrained")
    ax = fig.add_subplot()
    robots = result.state.robots
    colours = _push_colours(len(result.pushes))
    plot_chain(ax, result.initial, robots, "initial shape", markers=False, **INITIAL_STYLE)
    for k, push in enumerate(result.pushes):
        plot_chain(ax, push.final, robots, push_label(result, k), color=colours[k], linewidth=1.6)
    for k, push in enumerate(result.pushes):
        first = k == 0
        for path in stress_paths(result, k):
            ax.plot(
                path[:, 0],
                path[:, 1],
                color=PATH_COLOUR,
                linestyle=":",
                linewidth=1.2,
                label="stress-point path" if first else None,
            )
            first = False
        plot_points(
            ax,
            push.start[list(push.stress)],
            "stress point (start)" if k == 0 else None,
            marker="o",
            facecolors="none",
            edgecolors=STRESS_COLOUR,
            s=40,
        )
        plot_points(
            ax,
            push.final[list(push.stress)],
            "stress point (end)" if k == 0 else None,
            marker="*",
            color=STRESS_COLOUR,
            s=80,
        )
        plot_points(
            ax,
            push.final[push.threshold_points],
            "threshold point" if k == 0 else None,
            marker="D",
            color=THRESHOLD_COLOUR,
            s=22,
        )
    pinned = result.state.pinned
    if pinned.any():
        plot_points(
            ax, result.state.positions[pinned], "pinned", marker="s", facecolors="none", edgecolors="k", s=36
        )
    style_axes(ax, title if title is not None else _default_title(result))
    ax.legend(loc="best", fontsize=7, framealpha=0.9)
    return fig


def _default_title(result: SceneResult) -> str:
    p = result.scene.params
    rod = result.scene.rod
    if rod is not None:  # alpha does not enter the rod reference
        return (
            f"{result.scene.name}: rod, EI = {rod.bending_stiffness:g} nN {UM_LABEL}$^2$, "
            rf"$\mu q$ = {rod.friction_per_length:g} nN/{UM_LABEL}, l = {p.rest_length_um:g} {UM_LABEL}"
        )
    return (
        f"{result.scene.name}: {p.reading}, l = {p.rest_length_um:g} {UM_LABEL}, "
        rf"$\alpha$ = {p.alpha:g}, threshold = {p.threshold:g}"
    )


def _push_colours(n: int) -> list[tuple[float, float, float, float]]:
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    if n <= 1:
        return [cmap(0.35)]
    return [cmap(0.1 + 0.75 * k / (n - 1)) for k in range(n)]


def save_figure(
    fig: Figure, base: str | os.PathLike[str], formats: Sequence[str] = FIGURE_FORMATS
) -> list[str]:
    """Save ``fig`` as ``base.<fmt>`` for each format, atomically; return the file names."""
    names = []
    for fmt in formats:
        path = f"{os.fspath(base)}.{fmt}"
        # metadata without a date keeps SVG/PDF output the same from run to run.
        meta = {"Date": None} if fmt in ("svg", "pdf") else {}
        atomic_write_with(path, lambda tmp, fmt=fmt, meta=meta: fig.savefig(tmp, format=fmt, metadata=meta))
        names.append(os.path.basename(path))
    return names
