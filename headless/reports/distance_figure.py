"""``distance.png`` of ``compare``: the prediction's distance from the video, frame by frame.

Two lines against the video's time (s): the mean closest-point distance and the
Hausdorff (largest) distance between the predicted chain and the centreline
traced in each frame, in µm on the left axis and as % of the robot's length on
the right. Colours and line styles from :mod:`draw.palette`, so the two tell
apart in grey print too.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from matplotlib.figure import Figure

from draw.palette import BLUE, VERMILLION, hex_colour
from headless.reports.figure import UM_LABEL


def distance_figure(rows: Sequence[Mapping[str, Any]]) -> Figure:
    """The figure of ``rows`` (``time_s``, ``mean_um``, ``max_um``, ``robot_length_um`` per frame)."""
    t = [float(r["time_s"]) for r in rows]
    fig = Figure(figsize=(7.0, 3.6), dpi=120, layout="constrained")
    ax = fig.add_subplot()
    ax.plot(t, [r["mean_um"] for r in rows], label="mean closest-point distance", color=hex_colour(BLUE))
    ax.plot(t, [r["max_um"] for r in rows], label="Hausdorff (largest) distance",
            color=hex_colour(VERMILLION), linestyle="--")  # fmt: skip
    ax.set_xlabel("time in the video (s)")
    ax.set_ylabel(f"distance, prediction to video ({UM_LABEL})")
    ax.set_ylim(bottom=0)
    length = float(rows[0]["robot_length_um"]) if rows else 1.0
    pct = ax.secondary_yaxis("right", functions=(lambda u: 100 * u / length, lambda p: p * length / 100))
    pct.set_ylabel("distance (% of the robot's length)")
    ax.grid(True, color="0.9", linewidth=0.6)
    ax.set_axisbelow(True)
    # Above the panel, outside it: the lines may rise anywhere over the run.
    fig.legend(loc="outside upper center", ncols=2, fontsize=8, frameon=False)
    return fig
