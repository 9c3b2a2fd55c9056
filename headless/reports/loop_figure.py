"""``loop.png``: the distance to the target per round, closed against open loop, and the target,
the open-loop end and the closed-loop end side by side (matplotlib object API, no pyplot; um)."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from draw.palette import BLUE, GHOST, ORANGE, TARGET, VERMILLION, hex_colour
from headless.reports.figure import UM_LABEL, frame_to, style_axes
from sim_core.studies import LoopResult


def loop_figure(result: LoopResult, title: str) -> Figure:
    """The figure of one loop run."""
    fig = Figure(figsize=(14.0, 4.6), dpi=150, layout="constrained")
    axes = fig.subplots(1, 4)
    _distance_axes(axes[0], result)
    everything = np.concatenate(
        [*result.targets.values(), *result.open_loop.final.values(), *result.final.values()]
    )
    panels = (
        ("target", {}, TARGET),
        ("open-loop end", result.open_loop.final, ORANGE),
        (f"closed-loop end (round {result.rounds[-1].round})", result.final, BLUE),
    )
    for ax, (name, shapes, colour) in zip(axes[1:], panels):
        _shape_axes(ax, result.targets, shapes, hex_colour(colour), name)
        frame_to(ax, everything)
    fig.suptitle(title)
    return fig


def _distance_axes(ax: Axes, result: LoopResult) -> None:
    rounds = [r.round for r in result.rounds]
    seen = [r.observed.mean_um for r in result.rounds]
    true = [r.true.mean_um for r in result.rounds]
    ax.plot(rounds, true, "o-", color=hex_colour(BLUE), label="closed loop (plant)")
    if seen != true:
        ax.plot(rounds, seen, "s--", color=hex_colour(VERMILLION), label="closed loop (observed)")
    ax.axhline(result.open_loop.true.mean_um, color=hex_colour(ORANGE), linestyle=":", label="open loop")
    ax.set_xlabel("round")
    ax.set_ylabel(f"mean distance to the target ({UM_LABEL})")
    ax.set_xticks(rounds)
    ax.set_ylim(bottom=0.0)
    ax.grid(True, color="0.9", linewidth=0.6)
    ax.legend(fontsize="small")
    ax.set_title("distance per round")


def _shape_axes(
    ax: Axes, targets: Mapping[str, np.ndarray], shapes: Mapping[str, np.ndarray], colour: str, name: str
) -> None:
    for k, t in enumerate(targets.values()):
        style = (
            {"color": hex_colour(TARGET), "linewidth": 2.0} if not shapes else {"color": hex_colour(GHOST)}
        )
        ax.plot(t[:, 0], t[:, 1], label="target" if k == 0 else None, **style)  # type: ignore[arg-type]
    for k, pts in enumerate(shapes.values()):
        ax.plot(pts[:, 0], pts[:, 1], "o-", color=colour, markersize=2.5, label=name if k == 0 else None)
    style_axes(ax, name)
    ax.legend(fontsize="small", loc="best")
