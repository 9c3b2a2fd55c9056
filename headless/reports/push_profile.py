"""Displacement and curvature along the robot for each push (the paper's Fig. 2 analysis).

``replay --figure`` writes ``profile.png/.svg/.pdf``: for every push, each
point's displacement during the push (µm) and the curvature of the shape at
the shape after the push (1/µm), against the point's arc length along its robot at the
push's start (µm, from the robot's first point).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from draw.palette import push_colour
from sim_core.model import SceneResult, arc_lengths

if TYPE_CHECKING:  # matplotlib loads in profile_figure only: the sweep's summary needs the curvature alone
    from matplotlib.figure import Figure


def curvature_per_um(points_um: np.ndarray) -> np.ndarray:
    """Discrete curvature (n,) of a polyline (n, 2) µm, in 1/µm: at an inner point the turning
    angle between its two segments over their mean length; 0 at both ends (and for n < 3).

    Signed: positive where the polyline turns left (counter-clockwise).
    """
    pts = np.asarray(points_um, dtype=np.float64)
    out = np.zeros(len(pts))
    if len(pts) < 3:
        return out
    a, b = pts[1:-1] - pts[:-2], pts[2:] - pts[1:-1]
    turn = np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], (a * b).sum(axis=1))
    mean_len = 0.5 * (np.hypot(*a.T) + np.hypot(*b.T))
    out[1:-1] = np.divide(turn, mean_len, out=np.zeros_like(turn), where=mean_len > 0)
    return out


def profile_figure(result: SceneResult) -> Figure:
    """Two panels sharing the arc-length axis: displacement and curvature, one line per push
    (and robot), in the push colours of ``figure.png``."""
    from matplotlib.figure import Figure

    from headless.reports.figure import UM_LABEL, push_label

    fig = Figure(figsize=(7.0, 5.6), dpi=150, layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True)
    robots = result.state.robots
    for k, push in enumerate(result.pushes):
        for n, r in enumerate(robots):
            s = arc_lengths(push.start[r.start : r.stop])
            moved = np.hypot(*(push.final[r.start : r.stop] - push.start[r.start : r.stop]).T)
            label = push_label(result, k) + (f" ({r.name})" if len(robots) > 1 else "")
            style = {"color": push_colour(k), "linewidth": 1.4, "marker": "o", "markersize": 2.0,
                     "linestyle": ("-", "--", ":")[n % 3]}  # fmt: skip
            top.plot(s, moved, label=label, **style)
            bottom.plot(s, curvature_per_um(push.final[r.start : r.stop]), **style)
    # Short axis labels (a long one outgrows its panel); the panel titles say what is measured.
    top.set_ylabel(f"displacement ({UM_LABEL})")
    top.set_title("each point's displacement during the push", fontsize=9)
    bottom.set_ylabel(f"curvature (1/{UM_LABEL})")
    bottom.set_title("curvature of the shape after the push", fontsize=9)
    bottom.set_xlabel(f"arc length along the robot at the push's start ({UM_LABEL})")
    for ax in (top, bottom):
        ax.grid(True, color="0.9", linewidth=0.6)
        ax.set_axisbelow(True)
    bottom.axhline(0.0, color="0.6", linewidth=0.6)
    fig.suptitle(f"{result.scene.name}: displacement and curvature along the robot")
    if result.pushes:
        # Below the panels: inside, "best" still hid a push's peak (Fig. 3C).
        fig.legend(*top.get_legend_handles_labels(), loc="outside lower center", ncols=1, fontsize=7,
                   frameon=False)  # fmt: skip
    return fig
