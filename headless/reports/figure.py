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

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from draw.palette import GHOST, PATH, ROLE_COLOURS, ROLE_LABELS, ROLE_MARKERS, hex_colour, push_colour
from sim_core.files import atomic_write_with
from sim_core.model import ACTIVE, PASSIVE, STRESS, THRESHOLD, RobotSlice, SceneResult

INITIAL_STYLE = {"color": hex_colour(GHOST), "linestyle": "--", "linewidth": 1.8}
"""The shape before the pushes (or before a push): grey dashes wide enough to read beside the
shapes drawn over it (a 1.2 pt line was a hairline in print)."""
STRESS_COLOUR = hex_colour(ROLE_COLOURS[STRESS])
THRESHOLD_COLOUR = hex_colour(ROLE_COLOURS[THRESHOLD])
PATH_COLOUR = hex_colour(PATH)
MARGIN = 0.08
"""Share of the data's span left free on each side when a figure is framed to its data."""
FIGURE_FORMATS = ("png", "svg", "pdf")
UM_LABEL = "\u00b5m"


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


def style_axes(ax: Axes, title: str = "", *, exaggeration: float = 1.0) -> None:
    """The paper's look: x and y in µm, equal aspect (or y stretched ``exaggeration`` times,
    said on the y axis), a light grid."""
    ax.set_aspect(exaggeration, adjustable="box")
    ax.set_xlabel(f"x ({UM_LABEL})")
    ylabel = f"y ({UM_LABEL})"
    if exaggeration != 1.0:
        ylabel += f", vertical exaggeration \u00d7{exaggeration:g}"
    ax.set_ylabel(ylabel)
    ax.grid(True, color="0.9", linewidth=0.6)
    ax.set_axisbelow(True)
    if title:
        ax.set_title(title)


def frame_to(ax: Axes, points: np.ndarray, margin: float = MARGIN) -> None:
    """Limit the axes to ``points`` (n, 2) µm with ``margin`` of the larger span on each side,
    so a flat scene (9 µm waves on a 285 µm robot) fills the width instead of a square box."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if not len(pts):
        return
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = _pads(hi - lo, margin)
    ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
    ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])


def _pads(span: np.ndarray, margin: float) -> np.ndarray:
    """Per axis, ``margin`` of its own span, at least a tenth of that of the larger span
    (a flat robot keeps a visible band around it) and at least 1 µm."""
    big = float(span.max())
    return np.maximum(np.maximum(margin * span, 0.1 * margin * big), 1.0)


def units_in_words(text: str) -> str:
    """A scene's own label with ``um`` written ``µm`` ("moved 10 um up" -> "moved 10 µm up")."""
    import re

    return re.sub(r"(?<![A-Za-z])um\b", UM_LABEL, text)


def push_label(result: SceneResult, k: int) -> str:
    """Legend text for the shape after push ``k`` (0-based)."""
    spec, push = result.scene.pushes[k], result.pushes[k]
    text = f"after push {k + 1}"
    if spec.label:
        text += f": {units_in_words(spec.label)}"
    if not push.stationary:
        text += " (not converged)"
    return text


def shape_figure(
    result: SceneResult,
    *,
    title: str | None = None,
    size_in: tuple[float, float] | None = None,
    exaggeration: float = 1.0,
) -> Figure:
    """A report figure of a scene run: shapes before and after each push, stress points, paths,
    and the roles (active, passive, threshold point) at the end of the last push.

    ``exaggeration`` stretches y for flat scenes (labelled on the axis); 1 draws true shape.
    """
    everything = np.concatenate([result.initial, *(p.final for p in result.pushes),
                                 *(p.start for p in result.pushes)])  # fmt: skip
    fig = Figure(figsize=size_in or _size_for(everything, exaggeration), dpi=150, layout="constrained")
    ax = fig.add_subplot()
    robots = result.state.robots
    n = len(result.pushes)
    plot_chain(ax, result.initial, robots, "initial shape", markers=False, **INITIAL_STYLE)
    for k, push in enumerate(result.pushes):
        # Earlier pushes wider and under later ones: a later shape on top never hides an earlier one.
        width = 1.2 + 1.6 * (n - 1 - k) / max(1, n - 1)
        plot_chain(
            ax, push.final, robots, push_label(result, k), markers=False,
            color=push_colour(k), linewidth=width, zorder=2 + k / max(1, n),
        )  # fmt: skip
    from headless.reports.snapshots import stress_paths  # it loads pygame: not for plan and fit figures

    first = True
    for k in range(n):
        for path in stress_paths(result, k):
            ax.plot(path[:, 0], path[:, 1], color=PATH_COLOUR, linestyle=":", linewidth=1.2, zorder=1.5,
                    label="stress-point path" if first else None)  # fmt: skip
            first = False
    if n:
        _roles_of_last_push(ax, result)
    pinned = result.state.pinned
    if pinned.any():
        plot_points(
            ax, result.state.positions[pinned], "pinned", marker="s", facecolors="none", edgecolors="k", s=36
        )
    frame_to(ax, everything)
    style_axes(ax, exaggeration=exaggeration)
    # Over the whole figure, not the panel: a tall robot's narrow panel would put a long title
    # over its tick labels.
    fig.suptitle(title if title is not None else _default_title(result), fontsize=11)
    fig.legend(loc="outside lower center", ncol=2, fontsize=7, framealpha=0.9)
    if size_in is None:
        fit_canvas(fig)
    return fig


def fit_canvas(fig: Figure, tolerance_in: float = 0.04) -> None:
    """Shrink ``fig`` until its panels of fixed aspect fill their layout boxes.

    A panel of equal aspect fills its width or its height, not both, and a
    constrained layout leaves the rest as white round it: an empty band under
    the title (figure.png), a thin strip in a tall canvas (a flat scene's
    fit.png). The decorations (titles, legends outside) do not scale with the
    figure, so the figure shrinks in steps from above, each by most of the
    slack left (times the panels stacked that way), a step that overshoots
    taken back and halved: ten layouts at most, run without rendering.
    """
    fixed = [ax for ax in fig.axes if ax.get_visible() and ax.get_aspect() != "auto"]
    if not fixed:
        return
    slack = _slack_in(fig, fixed)
    side = int(np.argmax(slack))
    stacked = len({round(ax.get_position(original=True).bounds[side], 3) for ax in fixed})
    size = np.array(fig.get_size_inches(), dtype=float)
    factor = 0.9
    for _ in range(10):
        if slack[side] < tolerance_in:
            break
        trial = size.copy()
        trial[side] = max(1.0, size[side] - factor * stacked * slack[side])
        fig.set_size_inches(*trial)
        new = _slack_in(fig, fixed)
        if new[1 - side] > tolerance_in or new[side] >= slack[side]:
            factor /= 2  # overshot (the other side now has the slack) or no gain: a smaller step
            continue
        size, slack = trial, new
    fig.set_size_inches(*size)
    # Never narrower or lower than the titles and legends: those a layout cannot shrink, it cuts.
    fig.draw_without_rendering()
    tight = fig.get_tightbbox()
    need = np.array([tight.width, tight.height]) + 0.1
    if (need > size).any():
        fig.set_size_inches(*np.maximum(size, need))


def _slack_in(fig: Figure, axes: Sequence[Axes]) -> np.ndarray:
    """The white (in) a layout leaves beside and above the fixed-aspect ``axes`` (the least of any)."""
    # Twice: a constrained layout starts from the positions of the last one, so one pass after
    # a resize can still carry the old size's slack.
    fig.draw_without_rendering()
    fig.draw_without_rendering()
    w, h = fig.get_size_inches()
    out = np.array([np.inf, np.inf])
    for ax in axes:
        full, used = ax.get_position(original=True), ax.get_position()
        out = np.minimum(out, [(full.width - used.width) * w, (full.height - used.height) * h])
    return np.maximum(out, 0.0)


def _size_for(points: np.ndarray, exaggeration: float) -> tuple[float, float]:
    """A figure size (in) whose plot area has about the data's aspect (legend below)."""
    span = np.ptp(points, axis=0) + 2 * _pads(np.ptp(points, axis=0), MARGIN)
    aspect = float(span[1] * exaggeration / max(span[0], 1e-9))
    return (7.0, float(np.clip(5.6 * aspect + 2.4, 2.6, 8.0)))


def _roles_of_last_push(ax: Axes, result: SceneResult) -> None:
    """The last push's roles as the renderer shows them (colour and marker of draw.palette)."""
    push = result.pushes[-1]
    plot_points(ax, push.start[list(push.stress)], "stress point (start)", marker="o",
                facecolors="none", edgecolors=STRESS_COLOUR, s=40)  # fmt: skip
    for role, size in ((PASSIVE, 10), (ACTIVE, 14), (THRESHOLD, 30), (STRESS, 90)):
        where = np.flatnonzero(push.roles == role)
        label = f"{ROLE_LABELS[role]} (end of push {len(result.pushes)})"
        colour = hex_colour(ROLE_COLOURS[role])
        plot_points(ax, push.final[where], label, marker=ROLE_MARKERS[role], color=colour, s=size,
                    edgecolors="0.2", linewidths=0.3)  # fmt: skip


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
        f"\u03b1 = {p.alpha:g}, threshold = {p.threshold * 100:.4g} %"
    )


def reproducible_metadata(fmt: str) -> dict[str, object]:
    """``savefig(metadata=...)`` for a file that is byte-identical from run to run.

    PDF and SVG carry a creation date (``CreationDate`` in PDF, ``Date`` in SVG):
    dropped, unless ``$SOURCE_DATE_EPOCH`` is set, whose date matplotlib then
    writes (the reproducible-builds convention). PNG holds no date. SVG's
    element ids come from ``svg.hashsalt``, fixed by :func:`save_figure`.
    """
    if os.environ.get("SOURCE_DATE_EPOCH"):
        return {}
    return {"pdf": {"CreationDate": None}, "svg": {"Date": None}}.get(fmt, {})


def save_figure(
    fig: Figure, base: str | os.PathLike[str], formats: Sequence[str] = FIGURE_FORMATS
) -> list[str]:
    """Save ``fig`` as ``base.<fmt>`` for each format, atomically; return the file names."""
    names = []
    for fmt in formats:
        path = f"{os.fspath(base)}.{fmt}"
        with matplotlib.rc_context({"svg.hashsalt": "mfcr-shape"}):
            atomic_write_with(
                path,
                lambda tmp, fmt=fmt: fig.savefig(tmp, format=fmt, metadata=reproducible_metadata(fmt)),
            )
        names.append(os.path.basename(path))
    return names
