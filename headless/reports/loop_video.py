"""``loop.mp4``: one frame per round, the observed shape over the target with the round's
planned path (and, with ``--observe microscope``, the micrograph beneath, in um), written and
checked through :class:`observe.video_out.CheckedMp4`."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from draw.palette import BLUE, PATH, TARGET, hex_colour
from headless.reports.figure import frame_to, style_axes
from sim_core.studies import LoopResult, LoopRound

FPS = 2.0
HOLD_FRAMES = 2
"""Each round is shown for HOLD_FRAMES / FPS seconds."""
SIZE_IN = (6.4, 6.4)
DPI = 100
"""640 x 640 px frames (even sizes, as H.264 needs)."""


def _frame(
    result: LoopResult,
    r: LoopRound,
    everything: np.ndarray,
    micrograph: tuple[np.ndarray, tuple[float, float, float, float]] | None,
) -> np.ndarray:
    fig = Figure(figsize=SIZE_IN, dpi=DPI)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    if micrograph is not None:
        grey, (x0, y0, x1, y1) = micrograph
        ax.imshow(grey, cmap="gray", extent=(x0, x1, y0, y1), origin="upper")
    for k, t in enumerate(result.targets.values()):
        ax.plot(t[:, 0], t[:, 1], color=hex_colour(TARGET), linewidth=2.0, label="target" if k == 0 else None)
    for k, pts in enumerate(r.observed_shapes.values()):
        ax.plot(
            pts[:, 0],
            pts[:, 1],
            "o-",
            color=hex_colour(BLUE),
            markersize=2.5,
            label="observed" if k == 0 else None,
        )
    nxt = result.rounds[r.round + 1] if r.round + 1 < len(result.rounds) else None
    if nxt is not None and nxt.executed is not None:
        for j, s in enumerate(nxt.executed.stress):
            path = np.vstack([nxt.starts[j], np.reshape(s.path_um, (-1, 2))])
            ax.plot(path[:, 0], path[:, 1], color=hex_colour(PATH), label="next push" if j == 0 else None)
    style_axes(ax, f"round {r.round}: {r.observed.mean_pct:.2f} % of the robot's length")
    frame_to(ax, everything)
    ax.legend(fontsize="small", loc="best")
    canvas.draw()
    return np.ascontiguousarray(np.asarray(canvas.buffer_rgba())[..., :3])


def write_loop_video(
    path: Path,
    result: LoopResult,
    micrographs: Sequence[np.ndarray] = (),
    box_um: tuple[float, float, float, float] | None = None,
) -> str:
    """Write loop.mp4 (``micrographs[k]`` beneath round ``k`` when given); its name."""
    from observe.video_out import CheckedMp4

    pts = [*result.targets.values(), *(p for r in result.rounds for p in r.observed_shapes.values())]
    everything = np.concatenate(pts)
    size = (int(SIZE_IN[0] * DPI), int(SIZE_IN[1] * DPI))
    mp4 = CheckedMp4(
        path,
        size,
        FPS,
        pix_fmt_in="rgb24",
        quality=7,
        output_params=["-f", "mp4", "-preset", "veryfast"],
        name=path.name,
    )
    try:
        for r in result.rounds:
            under = (
                (micrographs[r.round], box_um) if box_um is not None and r.round < len(micrographs) else None
            )
            frame = _frame(result, r, everything, under)
            for _ in range(HOLD_FRAMES):
                mp4.add(frame)
    except BaseException:
        mp4.abandon()
        raise
    mp4.close()
    return path.name
